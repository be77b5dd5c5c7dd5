"""Magnetometer heading of one IMU's orientation filter (port of the float reference's
OrientationFilter._mag_update), integers.

The field, hard iron removed (host calibration, counts), is rotated into the inclination-corrected
frame with R(q6); its norm (counts) and dip (turn16) are learnt in the static start (running
mean, Q8) and later samples are used only while both match (mag_norm_tol, mag_dip_tol); a
different field steady for mag_relearn_s becomes the new reference. The first used sample sets
the heading offset delta (turn28) at once. After that, with settings.heading_kf, a 2-state
Kalman filter (OrientationFilter._heading_* of the float reference) holds delta and the gyro's
residual rate bias about the vertical, hk_b (turn28 per 2^20 us): heading_predict every sample,
the field's heading errors into a period's mean and a mean square (heading_measure), one update
per hk_period_us with that mean, its variance the mean square less P00 (clamped). Covariance
units: P00 turn16^2 Q4, P01 turn16 * (turn16 / 2^20 us) Q8, P11 (turn16 / 2^20 us)^2 Q12; the
process noise per step (Q24 remainders kept) is below one unit of them. While recovering (and
with heading_kf 0) delta moves toward the field with the gain of tau_mag_recover (tau_mag).
"""
from shared.compat import const
from shared.fx import div, mul, rshift
from shared.fx_trig import atan2_turn16
from shared.fx_vec import mrotate_into, norm3

_HALF_T28 = const(0x8000000)      # half a turn in turn28
_T28_MASK = const(0xFFFFFFF)
_QUARTER_T28 = const(0x4000000)


def wrap_t28(a):
    """Angle in turn28 wrapped to [-2^27, 2^27). |a| < 2^29."""
    return ((a + _HALF_T28) & _T28_MASK) - _HALF_T28


def mag_update(self, raw, at, gn, learning):
    """Heading correction of Orientation `self` from mag counts raw[at+6:at+9] (hard iron
    removed); True if the sample was used. learning: the declared static start."""
    s = self.s
    v = self.v
    m = self._m6
    h = self.hard
    for i in range(3):
        x = raw[at + 6 + i] - h[i]
        v[i] = x if -32768 <= x <= 32767 else (32767 if x > 0 else -32768)
    mrotate_into(v, m, v)
    norm = norm3(v[0], v[1], v[2])
    if norm <= 0:
        return False
    horiz = norm3(v[0], v[1], 0)
    dip = atan2_turn16(v[2], horiz)
    dt = gn.dt_us
    if learning or (not self.mag_ref_fixed and self.mag_learn_us < s.mag_learn_us):
        self.mag_n += 1
        if self.mag_learn_us < 0x20000000:
            self.mag_learn_us += dt
        self.mag_ref_norm += div((norm << 8) - self.mag_ref_norm, self.mag_n, 0)
        self.mag_ref_dip += div((dip << 8) - self.mag_ref_dip, self.mag_n, 0)
        ok = True
    else:
        self.mag_ref_fixed = True
        ref = rshift(self.mag_ref_norm, 8)
        tol = mul(ref, s.mag_norm_tol_q15, 15)
        dd = dip - rshift(self.mag_ref_dip, 8)
        dn = norm - ref
        ok = (-tol < dn < tol) and ((-s.mag_dip_tol_t16 < dd < s.mag_dip_tol_t16)
                                    or self.recover_us > 0)
        if ok:
            self.cand = False
        else:   # a different but steady field for mag_relearn_s becomes the new reference
            tol = mul(self.cand_norm, s.mag_norm_tol_q15, 15)
            dn = norm - self.cand_norm
            dd = dip - self.cand_dip
            if self.cand and -tol < dn < tol and -s.mag_dip_tol_t16 < dd < s.mag_dip_tol_t16:
                self.cand_us += dt
                if self.cand_us >= s.mag_relearn_us:
                    self.mag_ref_norm = self.cand_norm << 8
                    self.mag_ref_dip = self.cand_dip << 8
                    self.cand = False
                    ok = True
            else:
                self.cand = True
                self.cand_norm = norm
                self.cand_dip = dip
                self.cand_us = 0
    if not ok or horiz < mul(norm, s.mag_min_h_q15, 15):
        return False
    err = wrap_t28(_QUARTER_T28 - (atan2_turn16(v[1], v[0]) << 12) - self.delta)
    if not self.heading_init:
        self.delta = wrap_t28(self.delta + err)
        if s.heading_kf and not self.hk_on:     # (a snap's restart: Orientation.update)
            heading_start(self, True)
        self.heading_init = True
    else:
        heading_step(self, err, gn)
    return True


def heading_step(self, err, gn):
    """The ordinary correction by a field heading error err (turn28)."""
    if self.s.heading_kf and self.recover_mag_us <= 0:
        heading_measure(self, err, gn)
        return
    k = gn.k_mag_recover if self.recover_mag_us > 0 else gn.k_mag
    self.delta = wrap_t28(self.delta + mul(k, err, 30))
    if self.s.heading_kf:
        heading_start(self, False)          # recovering: the offset is not known well


def heading_start(self, first):
    """delta was just set from the field (first: the filter starts)."""
    s = self.s
    if first:
        self.hk_on = True
        self.hk_b = 0
        self.hk_p00 = s.hk_p0_p
        self.hk_p11 = s.hk_b0_p
    else:
        self.hk_p00 = s.hk_prec_p
    self.hk_p01 = 0
    self.hk_sum = 0
    self.hk_n = 0


def heading_measure(self, err, gn):
    """One field sample's heading error (turn28) into this period's mean and mean square."""
    e = (err >> 11) + 1 >> 1 if err >= 0 else -((-err >> 11) + 1 >> 1)    # turn16
    if e > 16384:
        e = 16384
    elif e < -16384:
        e = -16384
    if self.hk_n < 0x8000:                  # (sum < 2^29; a period is ~100 samples)
        self.hk_sum += e
        self.hk_n += 1
    self.hk_e2 += mul(gn.k_hk, e * e - self.hk_e2, 30)


def heading_predict(self, gn):
    """Every sample: delta follows the bias, the covariance grows; once per period the update."""
    s = self.s
    dt = gn.dt_us
    self.delta = wrap_t28(self.delta - mul(self.hk_b, dt, 20))
    p01 = self.hk_p01
    p11 = self.hk_p11
    a = self.hk_a00 + gn.hk_q00
    p00 = self.hk_p00 - mul(p01, dt, 23) + mul(mul(p11, dt, 20), dt, 28) + (a >> 24)
    self.hk_a00 = a & 0xFFFFFF
    self.hk_p00 = p00 if p00 < s.hk_prec_p else s.hk_prec_p
    p01 -= mul(p11, dt, 24)             # |P01| <= sqrt(P00 P11) at their caps: no field for hours
    lim = self.hk_p01_max
    self.hk_p01 = lim if p01 > lim else (-lim if p01 < -lim else p01)
    a = self.hk_a11 + gn.hk_q11
    p11 += a >> 24
    self.hk_a11 = a & 0xFFFFFF
    self.hk_p11 = p11 if p11 < s.hk_bvar_max_p else s.hk_bvar_max_p
    self.hk_t += dt
    if self.hk_t < s.hk_period_us:
        return
    self.hk_t = 0
    n = self.hk_n
    if not n:
        return
    z = div(self.hk_sum, n, 0) << 12        # the period's mean error, turn28
    self.hk_sum = 0
    self.hk_n = 0
    p00 = self.hk_p00
    p01 = self.hk_p01
    q = self.hk_e2 - (p00 >> 4)             # mean square - P00 at turn16^2 (may be < 0)
    if q > s.hk_rmax_p >> 4:                # R = mean square - P00 clamped as the float's:
        r = s.hk_rmax_p                     # (q << 4) stays within hk_rmax_p < 2^30
    else:
        r = (q << 4) - (p00 & 15)
        if r < s.hk_rmin_p:
            r = s.hk_rmin_p
        elif r > s.hk_rmax_p:
            r = s.hk_rmax_p
    sv = p00 + r
    k0 = div(p00, sv, 15)                   # Q15
    k1 = div(p01, sv, 16)                   # P01 / S in 2^-20 per 2^20 us
    self.delta = wrap_t28(self.delta + mul(k0, z, 15))
    b = self.hk_b + mul(k1, z, 20)
    lim = s.hk_bmax_t28
    self.hk_b = lim if b > lim else (-lim if b < -lim else b)
    self.hk_p11 -= mul(k1, p01, 16)
    self.hk_p01 = p01 - mul(k0, p01, 15)
    self.hk_p00 = p00 - mul(k0, p00, 15)
