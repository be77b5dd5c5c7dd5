"""Root acceleration (eq. 1), kinematic root velocity (eq. 5) and its variance (eq. 6-7), integers.

Units: angular rates rad/s Q20 (world frame), lengths um, velocities um/s, accelerations
um/s^2, variances (mm/s)^2 Q8. Vectors are 3-lists; every *_into writes its first argument.
The float reference is host/reference/kinematics.py and host/reference/velocity.py.
"""
from shared.compat import const
from shared.fx import SMALL_MAX, div, lshift, mul

_C16 = const(16000)      # components clamped before squaring (mm/s): 3 * 16000^2 < 2^30
_V29 = const(0x1FFFFFFF)


def sat29(x):
    if x > _V29:
        return _V29
    if x < -_V29:
        return -_V29
    return x


def cross_into(out, w, r):
    """out = w x r: w rad/s Q20, r um -> um/s (each product rounded once, saturated at 2^29)."""
    wx = w[0]
    wy = w[1]
    wz = w[2]
    rx = r[0]
    ry = r[1]
    rz = r[2]
    # sat29 and _m20 inlined (a call costs more than the comparison); same results
    for i in range(3):
        if i == 0:
            p = mul(wy, rz, 20)
            q = mul(wz, ry, 20)
        elif i == 1:
            p = mul(wz, rx, 20)
            q = mul(wx, rz, 20)
        else:
            p = mul(wx, ry, 20)
            q = mul(wy, rx, 20)
        if p > _V29:
            p = _V29
        elif p < -_V29:
            p = -_V29
        if q > _V29:
            q = _V29
        elif q < -_V29:
            q = -_V29
        p -= q
        if p > _V29:
            p = _V29
        elif p < -_V29:
            p = -_V29
        out[i] = p


_ACC_UM_S2_Q16 = const(313632044)  # um/s^2 per acc count (4785.6452) * 2^16


def world_force_into(f, m, raw, at):
    """f = m @ raw[at:at+3]: an IMU's accelerometer counts rotated by its sensor -> world
    matrix m (Q14), um/s^2."""
    for i in range(3):
        x = m[3 * i] * raw[at] + m[3 * i + 1] * raw[at + 1] + m[3 * i + 2] * raw[at + 2]  # Q14 counts
        f[i] = mul(x, _ACC_UM_S2_Q16, 30)


def alpha_into(al, w, w_prev, dt, first):
    """al = (w - w_prev) / dt (rad/s^2 Q20, saturated at 2^29), the backward difference (the
    float reference's is central: not causal); 0 at the first sample (no earlier rate: not the
    rate over dt) or dt <= 0. w_prev takes w."""
    for i in range(3):
        if first or dt <= 0:
            al[i] = 0
        else:
            al[i] = sat29(mul(div(w[i] - w_prev[i], dt, 10), 1000000, 10))
        w_prev[i] = w[i]


def root_acceleration_into(a, f_um_s2, g_um_s2, alpha, w, r, t1, t2):
    """Eq. 1: a = f_world - g z - alpha x r - w x (w x r), um/s^2.

    f_um_s2: pelvis specific force in the world frame; alpha: angular acceleration (rad/s^2
    Q20); w: rate (rad/s Q20); r: pelvis sensor from the root, world, um; t1, t2 scratch."""
    cross_into(t1, alpha, r)
    cross_into(t2, w, r)
    cross_into(t2, w, t2)
    for i in range(3):
        x = f_um_s2[i] - t1[i]          # each difference saturated at 2^29 (sat29, inlined)
        if x > _V29:
            x = _V29
        elif x < -_V29:
            x = -_V29
        if i == 2:
            x -= g_um_s2
            if x > _V29:
                x = _V29
            elif x < -_V29:
                x = -_V29
        x -= t2[i]
        if x > _V29:
            x = _V29
        elif x < -_V29:
            x = -_V29
        a[i] = x


def _clamp(x):
    if x > _C16:
        return _C16
    if x < -_C16:
        return -_C16
    return x


def _sadd(a, b):
    """a + b for 0 <= a, b <= 2^30 - 1, saturated at 2^30 - 1."""
    if a > SMALL_MAX - b:
        return SMALL_MAX
    return a + b


def term_var_into(var, w, r_um, u_um_s, klen_q30, hip_sigma_mm, s, rm):
    """Add the diagonal of one chain term's covariance (eq. 6) to var ((mm/s)^2 Q8).

    w rad/s Q20; r_um the chain vector; u_um_s = w x r; klen_q30 > 0: segment length term
    (sigma_L / L / 1000), else the pelvis_to_hip term with hip_sigma_mm per component.
    s: Settings (sg2_q38 gyro, so2_q38 orientation); rm: 3-list scratch."""
    r2 = 0
    wr = 0
    for j in range(3):
        x = div(r_um[j], 1000, 0)          # mm
        if x > 8000:
            x = 8000
        elif x < -8000:
            x = -8000
        rm[j] = x
        r2 += x * x                         # < 3 * 6.4e7
        wr += mul(w[j], x, 20)              # w . r, mm/s
    wr = _clamp(wr)
    for i in range(3):
        ri = rm[i]
        # gyro noise: sg^2 (|r|^2 - r_i^2)
        acc = mul(r2 - ri * ri, s.sg2_q38, 30)
        # orientation: so^2 |r_i w - (w . r) e_i|^2
        sq = 0
        for j in range(3):
            c = mul(ri, w[j], 20)
            if j == i:
                c -= wr
            c = _clamp(c)
            sq += c * c
        acc = _sadd(acc, mul(sq, s.so2_q38, 30))
        # length
        if klen_q30 > 0:
            c = _clamp(mul(u_um_s[i], klen_q30, 30))
            acc = _sadd(acc, lshift(c * c, 8))
        else:
            sq = 0
            for j in range(3):
                if j != i:
                    c = _clamp(mul(w[j], hip_sigma_mm, 20))
                    sq += c * c
            acc = _sadd(acc, lshift(sq, 8))
        x = _sadd(var[i], acc)
        var[i] = x if x < _V29 else _V29       # so that pvv + var stays below 2^30
