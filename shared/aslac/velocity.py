"""Velocity filter with acceleration fine tuning (eq. 2, 4, 8-13), per world axis, integers.

Port of host/reference/velocity.run_filter in its "state" (settings.bias_state = 1, the float
default) and the paper's "window" (bias_state = 0) bias modes:
  eq. 2/4/9  v += (a_avg - b) dt;  pvv += -2 dt pvb + dt^2 pbb + q dt;  pvb -= dt pbb
             state mode also: pbb += q_b dt (random walk of the acceleration error)
  eq. 10-12  window mode, at a fix onset after a swing of T: e = b - innov / T, b = mean of the
             last `window`
  eq. 13     per-axis Kalman update with the kinematic velocity (eq. 5), chi^2 gated; state
             mode updates b with the gain kb = pvb / S as a 2-state (v, b) filter per axis.
Units: v um/s, a and b um/s^2 (|b| <= bmax), pvv (mm/s)^2 Q8 and pvb (mm/s)(mm/s^2) Q8 and
pbb (mm/s^2)^2 Q8, each saturated at 2^29 - 1 (pvv: sigma 1.45 m/s; pbb: sigma 1.45 m/s^2,
beyond bmax); kb 1/s Q24 (|kb| <= sqrt(pbb / pvv), saturated at 64/s). In window mode pbb is
the window estimate's variance, "considered": constant. The per-axis form is the float
reference's own (it runs per world axis too): nothing is simplified against it.

bias_frame "pelvis" (settings.bias_frame = 1, beyond the paper; float run_filter's `yaw`):
the horizontal acceleration error is held in the pelvis heading frame, so before each
prediction turn() rotates (b_x, b_y) by the increment of the pelvis y-axis heading, trig-free:
  u       = horizontal part of the pelvis y axis in the world (m y), unit, Q14
  (c, s)  = (u0 . u1, u0 x u1), Q28, scaled to unit by g0 g1, g = (3 - |u|^2) / 2 = 1 / |u|
            to one Newton step (|u|^2 is within 1.2e-4 of 1, so g is good to 6e-9); its angle
            is exactly angle(u1) - angle(u0), so the turns add up without drift
  b       <- [c -s; s c] b;  pvb_x, pvb_y *= c (cross terms v_i b_j not kept, as the float);
  pbb_x   += s^2 (pbb_y - pbb_x), pbb_y -= the same (= c^2 pbb_x + s^2 pbb_y with c^2 = 1 - s^2:
            the trace is kept exactly and both stay between the old two)
A rotation keeps |b|, so |b_x|, |b_y| <= sqrt(2) bmax (clipped at 1.5 bmax for safety). When the
pelvis y axis is within 0.9 deg of vertical (|m y| horizontal < 1/64) its heading is undefined:
the last direction is kept and the turn is taken when it is defined again.
"""
from shared.compat import const
from shared.fx import div, isqrt_round, lshift, mul
from shared.fx_vec import normalize3_into

FIX = const(1)
FIX_REJECTED = const(64)

_V29 = const(0x1FFFFFFF)
_CAP = const(0x20000000)
_T16_PER_US_Q30 = const(70368744)   # 2^16 / 1e6 in Q30
_C30 = const(30000)
_THREE_Q28 = const(0x30000000)      # 3.0 in Q28
_H_MIN_Q28 = const(0x400000)        # 1/64 in Q28: shorter horizontal pelvis y has no heading


def _sat(x, lim):
    if x > lim:
        return lim
    if x < -lim:
        return -lim
    return x


def huber_var(r, d_um, S, c_q8, s_q):
    """Eq. 13's fix variance r of one axis after the Huber weight (float
    velocity.FilterParams.huber_var): r |d| / (c sqrt(S)) where |d| > c sqrt(S), at most 256 r.
    r any variance (the result keeps its format), d the innovation um/s, S = P_vv + r in
    (mm/s)^2 Q(s_q) (s_q 4 or 8, S < 2^30), c_q8 the threshold in sigma, Q8 (0 < c < 16;
    0: off). Threshold and |d| in mm/s Q8: c_q8 sqrt(S) < 2^27, |d| < 2^28."""
    if c_q8 <= 0 or S <= 0:
        return r
    d = div(d_um, 1000, 8)
    if d < 0:
        d = -d
    thr = (c_q8 * isqrt_round(S)) >> (s_q >> 1)
    if d <= thr:
        return r
    if thr < 1:
        thr = 1
    w = div(d, thr, 16)
    if w > 0x1000000:
        w = 0x1000000
    return _sat(mul(r, w, 16), _V29)


class VelocityFilter:
    def __init__(self, s):
        self.s = s
        self.v = [0, 0, 0]
        self.b = [0, 0, 0]
        self.a_prev = [0, 0, 0]
        self.started = False
        self.pvv = [s.v0_var_q8] * 3
        self.pvb = [0, 0, 0]
        self.state_bias = s.bias_state != 0
        self.pbb = [s.pbb0_q8 if self.state_bias else s.pbb_q8] * 3
        self.hist = [0] * (3 * s.window)
        self.hist_n = 0
        self.hist_at = 0
        self.since_fix_us = 0
        self.was_fix = True
        self.innov = [0, 0, 0]
        self.e = [0, 0, 0]
        self.rejected_run = 0
        self.n = 0
        self.blim = min(_V29, s.bmax_um_s2 + (s.bmax_um_s2 >> 1))
        self.hw = [0, 0, 0]         # pelvis y axis in the world, Q28 (turn() scratch)
        self.u0 = [0, 0, 0]         # last horizontal pelvis y direction, unit Q14
        self.u1 = [0, 0, 0]
        self.g0 = 0                 # 1 / |u0|, Q28
        self.turned = False         # u0 is set

    def turn(self, m, y):
        """bias_frame pelvis: rotate the horizontal bias state by the pelvis heading increment.

        m: pelvis sensor -> world rotation (Q14, row-major 9-list); y: the pelvis y (flexion)
        axis in sensor axes (Q14 unit, calibration pelvis_y_*_q14). |row . y| <= 1.03 * 2^28
        (Cauchy-Schwarz), so w is inside +-2^29."""
        w = self.hw
        w[0] = m[0] * y[0] + m[1] * y[1] + m[2] * y[2]
        w[1] = m[3] * y[0] + m[4] * y[1] + m[5] * y[2]
        u0 = self.u0
        u1 = self.u1
        if normalize3_into(u1, w) < _H_MIN_Q28:
            return                  # heading undefined: keep u0
        if not self.turned:
            u0[0] = u1[0]
            u0[1] = u1[1]
            self.g0 = (_THREE_Q28 - u0[0] * u0[0] - u0[1] * u0[1]) >> 1
            self.turned = True
            return
        x0 = u0[0]
        y0 = u0[1]
        x1 = u1[0]
        y1 = u1[1]
        u0[0] = x1
        u0[1] = y1
        g0 = self.g0
        g1 = (_THREE_Q28 - x1 * x1 - y1 * y1) >> 1   # 1 / |u1| (one Newton step), Q28
        self.g0 = g1
        c = x0 * x1 + y0 * y1       # Q28, |c|, |s| <= 1.0002 * 2^28
        sn = x0 * y1 - y0 * x1
        if sn == 0 and c > 0:
            return                  # no turn (the float's dyaw == 0)
        f = mul(g0, g1, 28)         # 1 / |(c, s)| = 1 / (|u0| |u1|), Q28
        c = mul(c, f, 28)
        sn = mul(sn, f, 28)
        b = self.b
        b0 = b[0]
        b1 = b[1]
        lim = self.blim
        b[0] = _sat(mul(c, b0, 28) - mul(sn, b1, 28), lim)
        b[1] = _sat(mul(sn, b0, 28) + mul(c, b1, 28), lim)
        pvb = self.pvb
        pvb[0] = mul(c, pvb[0], 28)
        pvb[1] = mul(c, pvb[1], 28)
        pb = self.pbb
        d = mul(mul(sn, sn, 28), pb[1] - pb[0], 28)             # pbb >= 0, |difference| < 2^29
        pb[0] += d
        pb[1] -= d

    def predict(self, a, dt_q30, extra_q8, hold=False, step_q30=-1):
        """Eq. 2 / 4 / 9 with a (um/s^2, this sample) and the previous sample's a; extra_q8:
        variance added for an untrusted pelvis sample ((mm/s)^2 Q8, 0 normally); hold: the
        acceleration is unknown (a saturated or frozen pelvis sample, or the one after it):
        the velocity is held, only its variance grows (as the float reference's `hold`);
        step_q30: the time the acceleration is integrated for (Gains.step_q30: over a gap at
        most gap_trap_us; -1: dt), the variance growing over dt."""
        s = self.s
        ap = self.a_prev
        if not self.started:
            for i in range(3):
                ap[i] = a[i]
            self.started = True
        q = mul(s.q_acc_q8_s, dt_q30, 30) + extra_q8     # both < 2^29
        qb = mul(s.q_bias_q8_s, dt_q30, 30) if self.state_bias else 0
        pb = self.pbb
        st = dt_q30 if step_q30 < 0 else step_q30
        for i in range(3):
            avg = (a[i] + ap[i]) >> 1
            if not hold:
                self.v[i] = _sat(self.v[i] + mul(avg - self.b[i], st, 30), _V29)
            ap[i] = a[i]
            pbb = pb[i]
            dpb = mul(pbb, dt_q30, 30)
            d2 = mul(dpb, dt_q30, 30)
            pvb = self.pvb[i]
            x = self.pvv[i] - _sat(mul(pvb, dt_q30, 29), 0x10000000) + d2   # -2 dt pvb
            self.pvv[i] = _V29 if x > _V29 - q else x + q
            self.pvb[i] = _sat(pvb - dpb, _V29)
            if qb:
                pb[i] = _V29 if pbb > _V29 - qb else pbb + qb

    def update(self, fix, z, r, dt_us):
        """Eq. 8-13 when fix (foot flat): z kinematic velocity um/s, r its variance (Q8).

        Returns FIX, FIX_REJECTED or 0."""
        s = self.s
        flag = 0
        if self.n < 10:     # the recording does not open standing still: start velocity unknown
            self.n += 1
            if not fix:
                for i in range(3):
                    if self.pvv[i] < s.moving_var_q8:
                        self.pvv[i] = s.moving_var_q8
        if self.since_fix_us < _CAP:
            self.since_fix_us += dt_us
        if fix:
            innov = self.innov
            chi = 0
            for i in range(3):
                d = _sat(z[i] - self.v[i], _V29)
                innov[i] = d
                mm = _sat(div(d, 1000, 0), _C30)
                c = div(mm * mm, self.pvv[i] + r[i], 16)
                chi += c if c < 0x10000000 else 0x10000000
            if chi > s.gate_q8 and self.since_fix_us < s.regate_us \
                    and self.rejected_run < s.regate_count:
                flag = FIX_REJECTED
                self.rejected_run += 1
            else:
                if chi > s.gate_q8:         # re-lock: the filter, not the fix, has gone wrong
                    for i in range(3):
                        mm = _sat(div(innov[i], 1000, 0), 16383)
                        x = lshift(mm * mm, 8)
                        self.pvv[i] = _V29 if self.pvv[i] > _V29 - x else self.pvv[i] + x
                self.rejected_run = 0
                if not self.was_fix and not self.state_bias:   # eq. 10-12 at the fix onset
                    T = self.since_fix_us
                    if s.swing_min_us <= T <= s.swing_max_us:
                        t16 = mul(T, _T16_PER_US_Q30, 30)     # T in s, Q16
                        e = self.e
                        big = 0
                        for i in range(3):
                            x = self.b[i] - div(innov[i], t16, 16)
                            e[i] = x
                            if x < 0:
                                x = -x
                            if x > big:
                                big = x
                        if big < s.bmax_um_s2:
                            h = self.hist
                            at = 3 * self.hist_at
                            for i in range(3):
                                h[at + i] = e[i]
                            self.hist_at = (self.hist_at + 1) % s.window
                            if self.hist_n < s.window:
                                self.hist_n += 1
                            n = self.hist_n
                            for i in range(3):
                                tot = 0
                                for j in range(n):
                                    tot += h[3 * j + i]
                                self.b[i] = _sat(div(tot, n, 0), s.bmax_um_s2)
                pb = self.pbb
                for i in range(3):          # eq. 13 (Huber-weighted: huber_var)
                    S = self.pvv[i] + huber_var(r[i], innov[i], self.pvv[i] + r[i], s.huber_q8, 8)
                    kv = div(self.pvv[i], S, 30)
                    self.v[i] = _sat(self.v[i] + mul(kv, innov[i], 30), _V29)
                    if self.state_bias:     # the bias row of the 2-state update, kb = pvb / S
                        kb = div(self.pvb[i], S, 24)
                        self.b[i] = _sat(self.b[i] + mul(kb, innov[i], 24), s.bmax_um_s2)
                        x = pb[i] - mul(kb, self.pvb[i], 24)
                        pb[i] = x if x > 0 else 0
                    self.pvb[i] -= mul(self.pvb[i], kv, 30)
                    self.pvv[i] -= mul(self.pvv[i], kv, 30)
                flag = FIX
        if flag == FIX:
            self.since_fix_us = 0
        self.was_fix = flag == FIX
        return flag
