"""Is the instrumented ankle still? From the shank IMU alone: port of
host/reference/kinematics.ankle_acceleration, for an insole without heel rise.

    a = AnkleStill()
    still = a.update(o, raw, cal, s, dt_us)   # every sample while contact.same; a.on = False off it

An insole whose heel and forefoot let go together (Contact.same) marks the whole stance as foot
flat, heel strike and heel rise too. There the step takes a flat sample as a fix only while the
ankle's own acceleration is below settings.ankle_still_mm_s2: eq. 1 with the ankle as the
reference point, a = f_world - g z - alpha x r - w x (w x r), r = the shank sensor from the
ankle (calibration shank_ank_um, sensor axes), all in the shank IMU's own world frame (a norm:
the frame's heading does not matter), alpha by the backward difference (0 at the first sample
of a run), each component clamped to +-16383 mm/s^2 before the norm (the squares fit in 2^30),
the norm low-passed with gain dt / (ankle_tau_us + dt), restarted at each run. Nothing is
allocated per sample.
"""
from shared.aslac.kinematics import alpha_into, root_acceleration_into, world_force_into
from shared.compat import const
from shared.fx import div, isqrt, mul
from shared.fx_vec import mrotate_wide_into

_MM_PER_UM_Q30 = const(1073742)    # 1/1000 in Q30
_LIM_MM_S2 = const(16383)
_SHANK_ACC = const(18)             # the shank's accelerometer counts in the raw packet


class AnkleStill:
    def __init__(self):
        self.on = False            # the previous sample was in the run
        self.w_prev = [0, 0, 0]    # shank world rate, rad/s Q20
        self.y_q8 = 0              # low-passed |a|, mm/s^2 Q8
        self.f = [0, 0, 0]
        self.w = [0, 0, 0]
        self.r = [0, 0, 0]
        self.al = [0, 0, 0]
        self.a = [0, 0, 0]
        self.t1 = [0, 0, 0]
        self.t2 = [0, 0, 0]

    def update(self, o, raw, cal, s, dt):
        """True while the ankle's low-passed acceleration is below s.ankle_still_mm_s2."""
        m = o.m
        world_force_into(self.f, m, raw, _SHANK_ACC)
        w = self.w
        mrotate_wide_into(w, m, o.w)
        mrotate_wide_into(self.r, m, cal.shank_ank_um)
        first = not self.on
        alpha_into(self.al, w, self.w_prev, dt, first)
        a = self.a
        root_acceleration_into(a, self.f, cal.g_um_s2, self.al, w, self.r, self.t1, self.t2)
        n2 = 0
        for i in range(3):
            x = mul(a[i], _MM_PER_UM_Q30, 30)
            if x > _LIM_MM_S2:
                x = _LIM_MM_S2
            elif x < -_LIM_MM_S2:
                x = -_LIM_MM_S2
            n2 += x * x
        x = isqrt(n2) << 8
        if first:
            self.y_q8 = x
        else:
            self.y_q8 += mul(div(dt, s.ankle_tau_us + dt, 30), x - self.y_q8, 30)
        self.on = True
        return self.y_q8 < s.ankle_still_mm_s2 << 8
