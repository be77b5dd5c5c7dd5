"""The one small wrapper around the filter (shared.aslac), so swapping the filter is one file.

    est = Estimator(cfg, enc)   # Aslac when cfg holds complete settings + calibration, else none
    est.reset()                 # `start`: a fresh filter (position and step count back to 0)
    frame = est.step(raw, t_us) # the state frame to send now (a memoryview of enc.buf) or None

The filter encodes its own `state` packets (shared.aslac.step.Aslac.frame); it is given the
device's Encoder so every frame the device sends shares one sequence counter. Without a
filter (no settings/calibration yet, or shared.aslac missing on this build) a zero `state` is
sent at the state rate with QUALITY initialising, so the host always sees the link alive; its
step count is the heel FSR's (runtime/heel_steps.py), so the guided calibration's walk ends
and the host sees the steps on a board that runs no filter.

Load guard: given the clock, the first GUARD_STEPS filter steps after each start are timed
(ticks_us) into a running mean (1/16 per step: one 30 ms pause moves it by under 2 ms). The
step's cost is set by the code and the rate, so later steps are not timed (the clock reads, which
allocate on CircuitPython's monotonic_ns, stop with the window). A board too slow for its sample
rate (docs/fixed-point.md: the bytecode step is estimated at ~37 ms on an RP2350, against a
10 ms period at 100 Hz) would fall further behind with every sample until its IMU FIFOs overrun
and raw samples are lost. So once the mean step exceeds SHED_FRACTION_Q8 / 256 of the sample
period (after GUARD_MIN_STEPS steps: at 37 ms a step that is 1.2 s, inside the IMU FIFOs' 1.7 s,
so nothing is lost), the on-board filter is switched off (`shed`; the mean stays in `step_us`,
untimed from then on, the budget in `budget_us`); the device then streams raw samples from that
sample on (firmware/runtime/loop.py) for the host to estimate from, and the state packets carry
QUALITY initialising as without a filter, until the next `start`.
"""
from firmware.runtime.heel_steps import HeelSteps
from shared.compat import const

_INITIALISING = const(0x80)
_HEEL_AT = const(27)               # the heel FSR in the raw packet's values (after 27 IMU counts)
SHED_FRACTION_Q8 = const(192)      # 3/4 of the period for the filter; the rest is I/O and framing
GUARD_MIN_STEPS = const(32)
GUARD_STEPS = const(256)           # timed after each start; the step's cost does not change later


def _aslac():
    try:
        from shared.aslac import calibration, settings, step
        return settings, calibration, step
    except ImportError:
        return None


def filter_sizes():
    """(len(Settings FIELDS), len(Calibration FIELDS)), (0, 0) when shared.aslac is absent."""
    m = _aslac()
    if m is None:
        return 0, 0
    return len(m[0].FIELDS), len(m[1].FIELDS)


def filter_layout():
    """shared.aslac.config_layout.LAYOUT_HASH, 0 when shared.aslac is absent."""
    try:
        from shared.aslac.config_layout import LAYOUT_HASH
        return LAYOUT_HASH
    except ImportError:
        return 0


class Estimator:
    def __init__(self, cfg, enc, ticks_us=None):
        self.cfg = cfg
        self.enc = enc
        self.ticks_us = ticks_us      # the clock for the load guard (None: no guard)
        self.filter = None
        self.error = ""
        self.every = 2
        self._n = 0
        self.shed = False
        self.step_us = 0              # running mean of the timed filter steps, us
        self.budget_us = 0
        self.heel = HeelSteps()       # the step count while no filter runs
        self.reset()

    def reset(self):
        cfg = self.cfg
        self.every = max(1, cfg.sample_hz // cfg.state_hz)
        self._n = 0
        self.filter = None
        self.heel.reset(0)
        self.shed = False
        self.step_us = 0
        self.budget_us = (1000000 // max(1, cfg.sample_hz)) * SHED_FRACTION_Q8 >> 8
        m = _aslac()
        if m is None:
            self.error = "shared.aslac not on this build"
            return
        if not cfg.aslac_ready():
            self.error = "no filter settings/calibration in the config"
            return
        settings_mod, cal_mod, step_mod = m
        values = list(cfg.values["aslac_settings"])
        rate = values[settings_mod.FIELDS.index("rate_hz")]
        if rate != cfg.sample_hz:      # the gains and low-passes are made for one rate
            self.error = "filter settings are for %d Hz, sampling at %d Hz: send new settings" % (
                rate, cfg.sample_hz)
            return
        values[settings_mod.FIELDS.index("state_every")] = self.every
        try:
            a = step_mod.Aslac(settings_mod.Settings(values),
                               cal_mod.Calibration(cfg.values["aslac_calibration"]))
        except ValueError as e:
            self.error = str(e)
            return
        a.enc = self.enc
        self.filter = a
        self.error = ""

    def set_static_us(self, us):
        """Length of the filter's static start (the calibration's static_us), for the next reset."""
        m = _aslac()
        c = self.cfg.values["aslac_calibration"]
        if m is not None and self.cfg.aslac_ready():
            c[m[1].FIELDS.index("static_us")] = us

    @property
    def steps(self):
        return self.filter.steps if self.filter is not None else self.heel.steps

    def step(self, raw, t_us):
        a = self.filter
        self._n += 1
        if a is not None:
            clock = self.ticks_us
            if clock is None or self._n > GUARD_STEPS:
                a.step(raw, t_us)
            else:
                t0 = clock()
                a.step(raw, t_us)
                d = (clock() - t0) & 0x3FFFFFFF            # ticks wrap at 2^30
                self.step_us += (d - self.step_us) >> 4
                if self._n >= GUARD_MIN_STEPS and self.step_us > self.budget_us:
                    self._shed()        # this sample's state is the no-filter one below
                    a = None
            if a is not None:
                if a.n % a.s.state_every == 0:
                    return a.frame
                return None
        self.heel.update(raw[_HEEL_AT])
        if self._n % self.every == 0:
            return self.enc.state(t_us, 0, 0, 0, 0, 0, 0, 255, 0, _INITIALISING, self.heel.steps)
        return None

    def _shed(self):
        self.shed = True
        self.heel.reset(self.filter.steps)      # the count carries on
        self.filter = None
        self.error = "on-board filter off: a step takes %d us, %d us allowed at %d Hz" % (
            self.step_us, self.budget_us, self.cfg.sample_hz)
