"""Right-foot steps from the heel FSR's raw counts, for a device that runs no filter (none
configured yet, or shed by the load guard: runtime/estimator.py). The guided calibration's walk
(`calibrate_walk`) and the `state` packets' step count need steps either way; with the filter
running they are its foot-flat onsets instead.

The heel's range is learnt from the lowest and highest counts seen since the start; once it
spans MIN_RANGE_C counts, a step is counted each time the heel rises above half of it after
having fallen below a quarter (hysteresis: a heel resting on the ground counts once).
Integers only, nothing allocated per sample."""
from shared.compat import const

MIN_RANGE_C = const(2000)      # ADC counts (of 65535): the heel has been loaded and unloaded


class HeelSteps:
    def __init__(self):
        self.steps = 0
        self.lo = 65535
        self.hi = 0
        self.on = False

    def reset(self, steps=0):
        """Start over (a new start of the filter), counting on from `steps`."""
        self.steps = steps & 0xFFFF
        self.lo = 65535
        self.hi = 0
        self.on = False

    def update(self, heel_c):
        if heel_c < self.lo:
            self.lo = heel_c
        if heel_c > self.hi:
            self.hi = heel_c
        r = self.hi - self.lo
        if r < MIN_RANGE_C:
            return
        x = heel_c - self.lo
        if self.on:
            if 4 * x < r:
                self.on = False
        elif 2 * x > r:
            self.on = True
            self.steps = (self.steps + 1) & 0xFFFF
