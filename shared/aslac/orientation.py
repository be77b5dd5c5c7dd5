"""Per-IMU orientation filter in fixed point: port of host/reference/orientation_filter.py.

    o = Orientation(settings)
    flags = o.update(raw, at, static, gains, use_mag)   # raw[at:at+9] = acc, gyro, mag counts
    o.m   # Q14 sensor->world rotation (9-list, row-major), heading offset of calibration included

Structure as the float reference: q = Rz(delta) * q_inc * q_gyr.
  q_gyr  Q28 strapdown integration of the bias-corrected gyro (shared.fx_quat28)
  q_inc  Q28 inclination correction: the specific force rotated into the gyro frame is low-passed
         (2nd order with the float Butterworth's poles, state-variable form, Q12 counts) and the
         smallest rotation taking it onto +z is applied every sample (shared.aslac.inclination)
  delta  heading offset, turn28 (2^28 = one turn), pulled to the magnetometer heading with
         tau_mag (shared.aslac.heading)
  bias   gyro bias, rad/s Q26, scalar-covariance Kalman update at rest ((rad/s)^2 Q40; the
         mean over the rest so far as one measurement), plus integral action on the inclination
         correction in motion.
Bad input as the float reference: a saturated accelerometer sample never enters the inclination;
a saturated gyro (the clipped rate is integrated) or a frozen stretch longer than gap_reset_us
loses the rotation, so the inclination restarts from the running mean (RECOVERING meanwhile, no
magnetometer) and after a saturated gyro a heading error above _SNAP_T28 is taken at once.
Not ported: the impact rejection (off by default in the float reference too) and the NaN branch
(counts cannot be NaN).
"""
from shared.compat import const
from shared.fx import SMALL_MAX, div, isqrt, mul, rshift
from shared.fx_quat28 import q28_integrate_into, q28_mul_into, q28_renorm_into, q28_to_q14_into
from shared.aslac.heading import (heading_predict, heading_start, heading_step, mag_update,
                                  wrap_t28)
from shared.aslac.inclination import init_mean, lowpass, tilt_correct
from shared.fx_trig import cos14, sin14
from shared.fx_quat import qmatrix_into
from shared.fx_vec import mrotate_into, norm3

ACC_REJECTED = const(1)
MAG_REJECTED = const(2)
REST = const(4)
SATURATED = const(8)
FROZEN = const(16)
GAP = const(32)
BAD_INPUT = const(64)
RECOVERING = const(128)

_ONE28 = const(0x10000000)
_GYR_Q30 = const(1311823)         # rad/s per gyro count (0.0012217304764) * 2^30
_GYR_HI = const(40)               # _GYR_Q30 >> 15
_GYR_LO = const(1103)             # _GYR_Q30 & 0x7FFF
_SNAP_T28 = const(22369621)       # 30 deg in turn28: the float reference's SNAP_RAD


class Orientation:
    """One IMU's orientation; update() once per sample."""

    def __init__(self, s, heading_t28=0, hard_c=None):
        self.s = s
        self.heading_t28 = heading_t28   # calibration: common-heading offset of this segment
        self.hard = [0, 0, 0] if hard_c is None else [hard_c[0], hard_c[1], hard_c[2]]  # counts
        self.q_gyr = [_ONE28, 0, 0, 0]
        self.q_inc = [_ONE28, 0, 0, 0]
        self.q6 = [_ONE28, 0, 0, 0]
        self.q14 = [16384, 0, 0, 0]      # scratch Q14 quaternion
        self.q = [16384, 0, 0, 0]        # output, Q14, sensor -> common world
        self.m = [16384, 0, 0, 0, 16384, 0, 0, 0, 16384]
        self._m = [0] * 9
        self._m6 = [0] * 9               # R(q6), shared by the motion bias and the heading
        self._c = [0, 0, 0, 0]
        self.v = [0, 0, 0]               # scratch vector
        self.u = [0, 0, 0]               # tilt_correct: the low-pass direction in E' (Q28)
        self.delta = 0                   # turn28
        self.heading_init = False
        # heading Kalman filter (shared.aslac.heading; settings.heading_kf)
        self.hk_on = False
        self.hk_b = 0                    # turn28 per 2^20 us
        self.hk_p00 = 0
        self.hk_p01 = 0
        self.hk_p11 = 0
        self.hk_a00 = 0                  # process-noise remainders, Q24
        self.hk_a11 = 0
        self.hk_sum = 0                  # this period's field heading errors, turn16
        self.hk_n = 0
        self.hk_t = 0                    # us into the period
        self.hk_e2 = s.hk_e2_init        # their mean square, turn16^2
        self.hk_p01_max = isqrt(s.hk_prec_p) * isqrt(s.hk_bvar_max_p)   # Q4 x Q12 -> Q8
        self.bias = [0, 0, 0]            # rad/s Q26
        self.bias_var = s.bias_var0_q40
        self.rb_sum = [0, 0, 0]          # this rest's gyro counts (|sum| < 4096 * 2^15)
        self.rb_n = 0                    # its samples (0: not in a rest)
        self.rb_us = 0                   # its duration, us
        self.rb_bias = [0, 0, 0]         # the bias (Q26) and its variance (Q40) at its start
        self.rb_var = 0
        self.acc_init = False
        self.lp_y = [0, 0, 0]            # low-pass output, Q12 counts
        self.lp_d = [0, 0, 0]            # its step per sample, Q12 counts * 2^8
        self._gl = [0, 0, 0]             # previous gyro counts (gap averaging)
        self._gd = [0, 0, 0]             # half the rate change across a gap, rad/s Q20
        self.lp_fast = False
        self.recover_us = 0
        self.recover_mag_us = 0          # > 0: faster heading correction (outlasts recover_us)
        self.recover_pending = False
        self.init_us = -1                # >= 0: inclination from the running mean (start, gap)
        self.init_n = 0
        self.init_sum = [0, 0, 0]        # counts, gyro frame
        self.init_moving = False
        self.rest_g = [0, 0, 0]          # rest low-passes, counts Q8
        self.rest_a = [0, 0, 0]
        self.rest_us = 0
        self.rest_init = False
        self.mag_ref_norm = 0            # counts Q8
        self.mag_ref_dip = 0             # turn16 Q8
        self.mag_n = 0
        self.mag_learn_us = 0
        self.mag_ref_fixed = False
        self.cand = False
        self.cand_norm = 0               # counts
        self.cand_dip = 0                # turn16
        self.cand_us = 0
        self.last = [0, 0, 0, 0, 0, 0]
        self.last_valid = False
        self.frozen_us = 0
        self.held_us = 0                 # time held over missing samples (hold())
        self.gap_reset = False
        self.reinit = False              # the running mean restarted after a fault: RECOVERING
        self.heading_snap = False        # after a saturated gyro: a large heading error taken at once
        self.w = [0, 0, 0]               # bias-corrected rate, sensor frame, rad/s Q20

    # -- pieces ---------------------------------------------------------------------------
    def _rest_detect(self, raw, at, k):
        """True when still (deviation from the rest low-passes below the thresholds)."""
        s = self.s
        rg = self.rest_g
        ra = self.rest_a
        if not self.rest_init:
            for i in range(3):
                rg[i] = raw[at + 3 + i] << 8
                ra[i] = raw[at + i] << 8
            self.rest_init = True
        dg = 0
        da = 0
        n2 = 0
        for i in range(3):
            e = (raw[at + 3 + i] << 8) - rg[i]
            ke = mul(k, e, 30)
            rg[i] += ke
            d = e - ke                      # counts * 16: rshift(e - ke, 4), inlined
            d = (d >> 3) + 1 >> 1 if d >= 0 else -((-d >> 3) + 1 >> 1)
            if d > 16383:
                d = 16383
            elif d < -16383:
                d = -16383
            dg += d * d
            e = (raw[at + i] << 8) - ra[i]
            ke = mul(k, e, 30)
            ra[i] += ke
            d = e - ke
            d = (d >> 3) + 1 >> 1 if d >= 0 else -((-d >> 3) + 1 >> 1)
            if d > 16383:
                d = 16383
            elif d < -16383:
                d = -16383
            da += d * d
            d = rg[i]
            d = (d >> 3) + 1 >> 1 if d >= 0 else -((-d >> 3) + 1 >> 1)
            if d > 16383:
                d = 16383
            elif d < -16383:
                d = -16383
            n2 += d * d
        return dg < s.rest_gyr_dev2_c4 and da < s.rest_acc_dev2_c4 and n2 < s.rest_lim2_c4

    def _bias_rest_update(self, raw, at, dt):
        """The float reference's bias at rest: the mean rate over the rest so far (counts summed,
        |sum| < 4096 * 2^15) as one measurement from the bias the rest began with, of variance
        gyro noise / n + (rest_sway_q14_us / T)^2 (the wearer's own sway angle over T us);
        rest_window_us = 0: sample by sample."""
        s = self.s
        lim = s.bias_max_q26
        b = self.bias
        if s.rest_window_us <= 0:
            k = div(self.bias_var, self.bias_var + s.gyr_noise_var_q40, 30)
            for i in range(3):
                g = mul(raw[at + 3 + i], _GYR_Q30, 4)      # rad/s Q26
                if g > 0x1FFFFFFF:
                    g = 0x1FFFFFFF
                elif g < -0x1FFFFFFF:
                    g = -0x1FFFFFFF
                x = b[i] + mul(k, g - b[i], 30)
                if x > lim:
                    x = lim
                elif x < -lim:
                    x = -lim
                b[i] = x
            self.bias_var -= mul(self.bias_var, k, 30)
            return
        sm = self.rb_sum
        b0 = self.rb_bias
        if self.rb_n == 0 or self.rb_n >= 4096 or self.rb_us >= s.rest_window_us:
            for i in range(3):                          # a rest (or its next window) starts
                b0[i] = b[i]
                sm[i] = 0
            self.rb_var = self.bias_var
            self.rb_n = 0
            self.rb_us = 0
        for i in range(3):
            sm[i] += raw[at + 3 + i]
        self.rb_n += 1
        n = self.rb_n
        if self.rb_us < 0x20000000:
            self.rb_us += dt
        if self.rb_us <= 0:
            return
        w = div(s.rest_sway_q14_us, self.rb_us, 0)     # the wearer's own mean rate, rad/s Q14
        if w > 16383:
            w = 16383
        vb = self.rb_var >> 12                          # Q28 (bias_var <= SMALL_MAX)
        k = div(vb, vb + ((s.gyr_noise_var_q40 // n) >> 12) + w * w, 30)   # sum < 2^29
        for i in range(3):
            m = div(sm[i], n, 8)                        # mean, counts Q8 (|m| < 2^23)
            e = mul(m, _GYR_Q30, 12) - b0[i]            # rad/s Q26
            if e > 0x1FFFFFFF:
                e = 0x1FFFFFFF
            elif e < -0x1FFFFFFF:
                e = -0x1FFFFFFF
            x = b0[i] + mul(k, e, 30)
            if x > lim:
                x = lim
            elif x < -lim:
                x = -lim
            b[i] = x
        self.bias_var = self.rb_var - mul(self.rb_var, k, 30)

    def hold(self):
        """A sample that did not arrive (its `fresh` bit clear): orientation held, recover after
        (held longer than gap_reset_us, e.g. a chip lost for a while: as a long gap).

        Returns the flag bits, as the float reference's NaN branch."""
        self.recover_pending = True
        if self.held_us < 0x20000000:
            self.held_us += self.s.nominal_us
        if self.held_us > self.s.gap_reset_us:
            self.gap_reset = True
        self._output()
        return BAD_INPUT | ACC_REJECTED | MAG_REJECTED

    # -- one sample -----------------------------------------------------------------------
    def update(self, raw, at, static, gn, use_mag):
        """raw[at:at+3] acc counts, [at+3:at+6] gyro counts, [at+6:at+9] mag counts.

        static: declared static start; gn: this step's Gains; use_mag: a fresh mag sample.
        Returns the flag bits (ACC_REJECTED .. GAP) and updates self.q, self.m, self.w."""
        s = self.s
        flags = 0
        dt = gn.dt_us
        if gn.gap:
            flags |= GAP
            if gn.gap_reset:
                self.gap_reset = True
        same = self.last_valid
        last = self.last
        for i in range(6):
            if last[i] != raw[at + i]:
                same = False
            last[i] = raw[at + i]
        self.last_valid = True
        self.held_us = 0
        if same:
            if self.frozen_us < 0x20000000:
                self.frozen_us += dt
        else:
            self.frozen_us = 0
        if self.frozen_us >= s.frozen_us and self.frozen_us > 0:
            self.recover_pending = True
            if self.frozen_us > s.gap_reset_us:     # held this long: treat as a long gap
                self.gap_reset = True
            self._output()
            return flags | FROZEN | ACC_REJECTED | MAG_REJECTED
        acc_sat = False
        gyr_sat = False
        for i in range(3):
            a = raw[at + i]
            g = raw[at + 3 + i]
            if a >= s.acc_sat_c or -a >= s.acc_sat_c:
                acc_sat = True
            if g >= s.gyr_sat_c or -g >= s.gyr_sat_c:
                gyr_sat = True
        sat = acc_sat or gyr_sat
        if sat:
            flags |= SATURATED
        if acc_sat:
            flags |= ACC_REJECTED
        # gyro bias: prediction, rest update
        self.bias_var += mul(s.bias_drift_q40_s, gn.dt_q30, 30)
        if self.bias_var > SMALL_MAX:
            self.bias_var = SMALL_MAX
        still = self._rest_detect(raw, at, gn.k_rest)
        if still:
            if self.rest_us < 0x20000000:
                self.rest_us += dt
        else:
            self.rest_us = 0
        at_rest = self.rest_us >= s.rest_min_us or (static and still)
        if at_rest and not sat:
            flags |= REST
            self._bias_rest_update(raw, at, dt)
        else:
            self.rb_n = 0                               # the rest ended: the next starts anew
        # strapdown integration of the bias-corrected rate
        w = self.w
        b = self.bias
        gd = self._gd
        for i in range(3):
            g = raw[at + 3 + i]
            x = b[i]                                # rshift(b[i], 6), inlined
            x = (x >> 5) + 1 >> 1 if x >= 0 else -((-x >> 5) + 1 >> 1)
            if flags & GAP:     # over a gap: mean of both ends' rates, and half their change
                w[i] = mul(g + self._gl[i], _GYR_Q30, 11) - x
                gd[i] = mul(g - self._gl[i], _GYR_Q30, 11)
            elif g >= 0:        # mul(g, _GYR_Q30, 10) inlined: |g| <= 2^15, two partial products
                w[i] = (g * _GYR_HI << 5) + ((g * _GYR_LO >> 9) + 1 >> 1) - x
            else:
                g = -g
                w[i] = -((g * _GYR_HI << 5) + ((g * _GYR_LO >> 9) + 1 >> 1)) - x
        big = False
        if flags & GAP and dt > s.short_gap_us:   # shorter: integrated through, no recovery
            if s.spread_q30:    # the pelvis: the trapezoid may be off by half the rate's change
                big = mul(norm3(gd[0], gd[1], gd[2]), gn.dt_q30, 20) > s.spread_q30  # x the gap
            else:               # turned by more than recover_q30 (2 deg) over the gap
                big = mul(norm3(w[0], w[1], w[2]), gn.dt_q30, 20) > s.recover_q30
        for i in range(3):
            self._gl[i] = raw[at + 3 + i]
        r2 = 0                                       # |w|^2 in (rad/s Q10)^2, clamped
        for i in range(3):
            x = w[i]                                 # rshift(w[i], 10), inlined
            x = (x >> 9) + 1 >> 1 if x >= 0 else -((-x >> 9) + 1 >> 1)
            if x > 16383:
                x = 16383
            elif x < -16383:
                x = -16383
            r2 += x * x
        slow = r2 < s.motion_max_rate2_q10
        if self.recover_pending or gyr_sat or big:
            self.recover_us = s.recover_us
            self.recover_mag_us = s.recover_mag_us
            self.recover_pending = False
        q = self.q_gyr
        tx = mul(w[0], gn.dt_q30, 20)               # rad Q30
        ty = mul(w[1], gn.dt_q30, 20)
        tz = mul(w[2], gn.dt_q30, 20)
        if (-0x20000000 < tx < 0x20000000 and -0x20000000 < ty < 0x20000000
                and -0x20000000 < tz < 0x20000000):
            q28_integrate_into(q, q, tx, ty, tz)
            q28_renorm_into(q, q)
        else:   # a gap (or a slow rate at full scale) past q28's 0.5 rad a component, which it
            # would clamp (a 0.12 s gap in a swinging thigh: 1.2 rad, the board 15 deg off the
            # float): in pieces of at most 0.5 rad, as the float's one exact rotation
            tx = mul(w[0], gn.dt_q30, 26)           # rad Q24 (35 rad/s x 1 s < 2^30)
            ty = mul(w[1], gn.dt_q30, 26)
            tz = mul(w[2], gn.dt_q30, 26)
            n = max(abs(tx), abs(ty), abs(tz)) // 0x800000 + 1
            tx = div(tx, n, 0) << 6
            ty = div(ty, n, 0) << 6
            tz = div(tz, n, 0) << 6
            for _ in range(n):
                q28_integrate_into(q, q, tx, ty, tz)
                q28_renorm_into(q, q)
        if flags & GAP:     # self.w is the rate at this sample (eq. 5, world rates), as the
            for i in range(3):      # float reference's; the mean of both ends was integrated
                x = b[i]
                x = (x >> 5) + 1 >> 1 if x >= 0 else -((-x >> 5) + 1 >> 1)
                w[i] = mul(raw[at + 3 + i], _GYR_Q30, 10) - x
        # inclination from the low-passed specific force in the gyro frame
        m = self._m
        v = self.v
        q28_to_q14_into(self.q14, q)
        qmatrix_into(m, self.q14)
        v[0] = raw[at]
        v[1] = raw[at + 1]
        v[2] = raw[at + 2]
        mrotate_into(v, m, v)
        if not self.acc_init or self.gap_reset or gyr_sat:   # start / long gap / rotation lost:
            if self.acc_init:                                 # the mean of gravity again
                self.reinit = True
            if gyr_sat:
                self.heading_snap = True
            self.acc_init = True
            self.init_us = 0
            self.init_n = 0
            for i in range(3):
                self.init_sum[i] = 0
            self.init_moving = False
        if self.reinit or self.heading_snap and self.recover_us > 0:   # tilt / heading not back
            flags |= RECOVERING
        corr_ok = True
        initialising = self.init_us >= 0     # attitude being found: no motion bias from it
        if initialising:
            if sat:
                corr_ok = False
            else:
                init_mean(self, v, dt, static)
        elif acc_sat:                                   # held: the low-pass output as it was
            for i in range(3):
                v[i] = self.lp_y[i]
        else:
            for i in range(3):
                v[i] = v[i] << 12                       # Q12 counts, |v_i| < 56755 * 2^12 < 2^28
            lowpass(self, v)
        qi = self.q_inc
        corr_ok = corr_ok and tilt_correct(self, v, m)
        ux = self.u[0]
        uy = self.u[1]
        q6 = self.q6
        q28_mul_into(q6, qi, q)
        q28_renorm_into(q6, q6)
        q28_to_q14_into(self.q14, q6)
        m = self._m6
        qmatrix_into(m, self.q14)
        if corr_ok and s.motion_gain_q30 > 0 and not at_rest and self.recover_us <= 0 \
                and slow and dt > 0 and not initialising:
            # the correction angle (world, rad Q28: 2 corr = [uy, -ux, 0]) as a sensor rate error
            lim = s.bias_max_q26
            for i in range(3):
                cs = mul(m[i], uy, 14) - mul(m[3 + i], ux, 14)   # (R^T c)_i
                x = b[i] - mul(cs, s.motion_gain_q30, 30)
                if x > lim:
                    x = lim
                elif x < -lim:
                    x = -lim
                b[i] = x
        # heading from the magnetometer
        if self.hk_on:
            heading_predict(self, gn)
        used = False
        if use_mag and not self.reinit:
            snap = self.heading_snap and self.init_us < 0 and self.heading_init
            d0 = self.delta
            if snap:                                      # tilt known again: take the field's
                self.heading_init = False                 # heading, if far off
            used = mag_update(self, raw, at, gn, static)
            if snap:
                self.heading_init = True
                if used:
                    self.heading_snap = False
                    err = wrap_t28(self.delta - d0)
                    if -_SNAP_T28 <= err <= _SNAP_T28:    # small: the ordinary filter step
                        self.delta = d0
                        heading_step(self, err, gn)
                    elif s.heading_kf:                    # taken at once: not known well
                        heading_start(self, False)
        if not used:
            flags |= MAG_REJECTED
        self.gap_reset = False
        if self.recover_us > 0:
            self.recover_us -= dt
        if self.recover_mag_us > 0:
            self.recover_mag_us -= dt
        self._output()
        return flags

    def _output(self):
        """q = Rz(delta + heading offset) * q6 in Q14, m = R(q)."""
        h = rshift(wrap_t28(self.delta + self.heading_t28), 13)    # half angle, turn16
        c = cos14(h)
        sn = sin14(h)
        q14 = self.q14
        q28_to_q14_into(q14, self.q6)        # (already there after update(); cheap)
        w = q14[0]
        x = q14[1]
        y = q14[2]
        z = q14[3]
        q = self.q
        t = c * w - sn * z                   # rshift(t, 14), inlined
        q[0] = (t >> 13) + 1 >> 1 if t >= 0 else -((-t >> 13) + 1 >> 1)
        t = c * x - sn * y
        q[1] = (t >> 13) + 1 >> 1 if t >= 0 else -((-t >> 13) + 1 >> 1)
        t = c * y + sn * x
        q[2] = (t >> 13) + 1 >> 1 if t >= 0 else -((-t >> 13) + 1 >> 1)
        t = c * z + sn * w
        q[3] = (t >> 13) + 1 >> 1 if t >= 0 else -((-t >> 13) + 1 >> 1)
        qmatrix_into(self.m, q)
