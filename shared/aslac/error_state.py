"""The 7-state velocity filter in integers (settings.error_state = 1): port of
host/reference/error_state.run_filter, the pelvis attitude error as a state.

State: v world um/s (3), phi pelvis sensor-frame attitude error rad Q20 (3, |phi| <= att_max),
b_z accelerometer offset along the world vertical um/s^2 (|b_z| <= bmax). Eq. 1':
  acceleration error  e = C x,  C = [[f_w x] M, -e_z]   (f_w um/s^2 world specific force,
                                                          M the pelvis sensor -> world, Q14)
  eq. 2:  v += (a_avg + [f_w x] M phi - e_z b_z) dt      (b = -(C x) is the error removed)
  P = F P F^T + Q dt with F = I + [[0, B], [0, 0]], B = C dt;  eq. 13 one axis at a time.
Covariance units (P is a full symmetric 7x7, row-major, Q4 of the product of the units):
  v 1 mm/s, phi 2^-15 rad (30.5 urad), b_z 0.125 mm/s^2; every entry saturated at 2^29 - 1,
  so sigma_v <= 5.8 m/s, sigma_phi <= 0.177 rad, sigma_b <= 0.72 m/s^2 (the defaults start at
  3 m/s (a moving start), 0.05 rad and 0.2 m/s^2). Per-sample noise: q_acc 144, q_phi 1546,
  q_b 256 (Q4 units at 100 Hz), far above the 1-LSB rounding of the products.
  B_v,phi = C_um dt 2^-15 / 1000 mm/s per unit, B_v,b = -dt / 8, both Q20 (3e-4 relative
  resolution at 1 g and 10 ms; below 2^15, mul's cheaper one-small-operand path, up to ~10 g).
  Gains K = P_ji / S in Q20 (|K| < 1024 units per mm/s: the largest, phi on v, is
  sigma_phi / sigma_v ~ 330 with a converged v).
Cost: ~90 multiplies per prediction, ~100 per fix sample (against ~12 / ~20 per axis pair in
velocity.VelocityFilter).
"""
from shared.aslac.velocity import FIX, FIX_REJECTED, _sat, huber_var
from shared.compat import const
from shared.fx import div, mul, rshift

_V29 = const(0x1FFFFFFF)
_CAP = const(0x20000000)
_C30 = const(30000)


class ErrorStateFilter:
    """Same interface as velocity.VelocityFilter (v, pvv, since_fix_us, predict, update) plus
    couple(m, f), called before predict with this sample's pelvis frame and specific force."""

    def __init__(self, s):
        self.s = s
        self.v = [0, 0, 0]
        self.ph = [0, 0, 0]           # rad Q20
        self.bz = 0                   # um/s^2
        self.b = [0, 0, 0]            # world acceleration error removed, um/s^2 (= -(C x))
        self.a_prev = [0, 0, 0]
        self.started = False
        p = [0] * 49
        v0 = rshift(s.v0_var_q8, 4)
        for i in range(3):
            p[8 * i] = v0
            p[8 * (i + 3)] = s.att_var0_p
        p[48] = s.off_var0_p
        self.p = p
        self.pvv = [0, 0, 0]          # (mm/s)^2 Q8, for the stride filter and sigma_v
        self._pvv()
        self.c = [0] * 9              # [f_w x] M, um/s^2 per rad
        self.bm = [0] * 9             # B_v,phi for this step, Q20 (below 2^15 up to ~10 g: the
                                      # one-small-operand path of mul)
        self.t = [0] * 12             # T = P_VX + B P_XX (3 x 4)
        self.row = [0] * 7
        self.k = [0] * 7
        self.innov = [0, 0, 0]
        self.nis = [256, 256, 256]    # running mean of (innov^2 - P_vv) / R per axis, Q8
        self.rs = [256, 256, 256]     # its clip to 1..fix_noise_max: the scale of R, Q8
        self.re = [0, 0, 0]           # R scaled, (mm/s)^2 Q8
        self.since_fix_us = 0
        self.was_fix = True
        self.rejected_run = 0
        self.n = 0

    def _pvv(self):
        p = self.p
        for i in range(3):
            x = p[8 * i] << 4 if p[8 * i] < 0x2000000 else _V29
            self.pvv[i] = x if x > 0 else 0

    def couple(self, m, f):
        """C = [f x] M for this sample: m pelvis sensor -> world (Q14, row-major), f world
        specific force um/s^2 (|f| < 2^28). Also b = -(C x), the error removed."""
        c = self.c
        f0 = f[0]
        f1 = f[1]
        f2 = f[2]
        for j in range(3):
            m0 = m[j]
            m1 = m[3 + j]
            m2 = m[6 + j]
            c[j] = mul(f1, m2, 14) - mul(f2, m1, 14)
            c[3 + j] = mul(f2, m0, 14) - mul(f0, m2, 14)
            c[6 + j] = mul(f0, m1, 14) - mul(f1, m0, 14)
        ph = self.ph
        b = self.b
        for i in range(3):
            b[i] = -(mul(c[3 * i], ph[0], 20) + mul(c[3 * i + 1], ph[1], 20)
                     + mul(c[3 * i + 2], ph[2], 20))
        b[2] += self.bz

    def predict(self, a, dt_q30, extra_q8, hold=False, step_q30=-1):
        """Eq. 2 / 4 / 9 with a (um/s^2, this sample) and the previous sample's a; extra_q8,
        hold and step_q30 as velocity.VelocityFilter.predict (the attitude coupling integrated
        for step_q30 too, as the float's F)."""
        s = self.s
        ap = self.a_prev
        if not self.started:
            for i in range(3):
                ap[i] = a[i]
            self.started = True
        b = self.b
        v = self.v
        st = dt_q30 if step_q30 < 0 else step_q30
        for i in range(3):
            if not hold:
                v[i] = _sat(v[i] + mul(((a[i] + ap[i]) >> 1) - b[i], st, 30), _V29)
            ap[i] = a[i]
        p = self.p
        if not hold and st:
            c = self.c
            bm = self.bm
            for j in range(9):
                bm[j] = div(mul(c[j], st, 25), 1000, 0)
            bb = -rshift(st, 13)
            t = self.t
            for i in range(3):        # T = P_VX + B P_XX
                for j in range(4):
                    x = p[7 * i + 3 + j]
                    for k in range(3):
                        x += mul(bm[3 * i + k], p[7 * (3 + k) + 3 + j], 20)
                    if i == 2:
                        x += mul(bb, p[45 + j], 20)
                    t[4 * i + j] = _sat(x, _V29)
            for i in range(3):        # P_VV += P_VX B^T + B T^T (i <= l), then P_VX = T
                for l in range(i, 3):
                    x = p[7 * i + l]
                    for k in range(3):
                        x += mul(p[7 * i + 3 + k], bm[3 * l + k], 20) \
                            + mul(bm[3 * i + k], t[4 * l + k], 20)
                    if l == 2:
                        x += mul(p[7 * i + 6], bb, 20)
                    if i == 2:
                        x += mul(bb, t[4 * l + 3], 20)
                    x = _sat(x, _V29)
                    p[7 * i + l] = x
                    p[7 * l + i] = x
            for i in range(3):
                for j in range(4):
                    x = t[4 * i + j]
                    p[7 * i + 3 + j] = x
                    p[7 * (3 + j) + i] = x
        q = rshift(mul(s.q_acc_q8_s, dt_q30, 30) + extra_q8, 4)
        qa = mul(s.q_att_p_s, dt_q30, 30)
        qb = mul(s.q_off_p_s, dt_q30, 30)
        for i in range(3):
            x = p[8 * i]
            p[8 * i] = _V29 if x > _V29 - q else x + q
            x = p[8 * (i + 3)]
            p[8 * (i + 3)] = _V29 if x > _V29 - qa else x + qa
        x = p[48]
        p[48] = _V29 if x > _V29 - qb else x + qb
        self._pvv()

    def update(self, fix, z, r, dt_us):
        """Eq. 13 when fix (foot flat): z kinematic velocity um/s, r its variance ((mm/s)^2
        Q8). Gate, re-lock and moving start as velocity.VelocityFilter. Returns FIX,
        FIX_REJECTED or 0."""
        s = self.s
        p = self.p
        flag = 0
        if self.n < 10:     # the recording does not open standing still: start velocity unknown
            self.n += 1
            if not fix:
                mv = rshift(s.moving_var_q8, 4)
                for i in range(3):
                    if p[8 * i] < mv:
                        p[8 * i] = mv
        if self.since_fix_us < _CAP:
            self.since_fix_us += dt_us
        if fix:
            innov = self.innov
            re = self.re
            chi = 0
            for i in range(3):
                re[i] = mul(r[i], self.rs[i], 8)
                d = _sat(z[i] - self.v[i], _V29)
                innov[i] = d
                mm = _sat(div(d, 1000, 0), _C30)
                c = div(mm * mm, p[8 * i] + rshift(re[i], 4), 12)
                chi += c if c < 0x10000000 else 0x10000000
            if chi > s.gate_q8 and self.since_fix_us < s.regate_us \
                    and self.rejected_run < s.regate_count:
                flag = FIX_REJECTED
                self.rejected_run += 1
            else:
                if chi > s.gate_q8:         # re-lock: the filter, not the fix, has gone wrong
                    for i in range(3):
                        mm = _sat(div(innov[i], 1000, 0), 16383)
                        x = (mm * mm) << 4 if mm * mm < 0x2000000 else _V29
                        p[8 * i] = _V29 if p[8 * i] > _V29 - x else p[8 * i] + x
                self.rejected_run = 0
                if s.fix_noise_n:           # the fixes' noise from their innovations
                    nis = self.nis
                    for i in range(3):
                        mm = _sat(div(innov[i], 1000, 0), 8191)
                        den = rshift(r[i], 4)           # R, Q4 (mm/s)^2
                        x = 0
                        if den > 0:
                            x = div((mm * mm << 4) - p[8 * i], den, 8)
                            mx = s.fix_noise_max_q8  # one fix moves the mean by <= max / n
                            x = 0 if x < 0 else (mx if x > mx else x)
                        nis[i] += div(x - nis[i], s.fix_noise_n, 0)
                        y = nis[i]
                        if y < 256:
                            y = 256
                        elif y > s.fix_noise_max_q8:
                            y = s.fix_noise_max_q8
                        self.rs[i] = y
                        re[i] = mul(r[i], y, 8)
                row = self.row
                k = self.k
                ph = self.ph
                for i in range(3):          # eq. 13, one axis at a time (Huber-weighted)
                    S = p[8 * i] + rshift(re[i], 4)
                    if S <= 0:
                        continue
                    d = _sat(z[i] - self.v[i], _V29)
                    S = p[8 * i] + rshift(huber_var(re[i], d, S, s.huber_q8, 4), 4)
                    for j in range(7):
                        row[j] = p[7 * i + j]
                        k[j] = div(row[j], S, 20)
                    for j in range(3):
                        self.v[j] = _sat(self.v[j] + mul(k[j], d, 20), _V29)
                    for j in range(3):
                        ph[j] += div(mul(k[3 + j], d, 20), 1000, 5)
                    self.bz += rshift(mul(k[6], d, 20), 3)
                    for j in range(7):
                        kj = k[j]
                        for l in range(j, 7):
                            x = _sat(p[7 * j + l] - mul(kj, row[l], 20), _V29)
                            if j == l and x < 0:
                                x = 0
                            p[7 * j + l] = x
                            p[7 * l + j] = x
                am = s.att_max_q20
                for j in range(3):
                    ph[j] = _sat(ph[j], am)
                self.bz = _sat(self.bz, s.bmax_um_s2)
                self._pvv()
                flag = FIX
        if flag == FIX:
            self.since_fix_us = 0
        self.was_fix = flag == FIX
        return flag
