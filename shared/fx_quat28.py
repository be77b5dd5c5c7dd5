"""High-resolution quaternions (Q28) for gyro integration on the board, allocation-free.

Why: a Q14 quaternion resolves 6.1e-5 of half-angle, so at 100 Hz a rotation slower
than ~0.35 deg/s rounds away every step and a constant rate gains up to 0.5 LSB of
systematic error per step (shared.fx_quat.qdelta_into). In Q28 (1.0 = 2^28, LSB
3.7e-9) one gyro count of an LSM6DSOX at 2000 deg/s over 10 ms (1.2e-5 rad) is 3300
LSB. Keep the filter state here and take a Q14 copy (`q28_to_q14_into`) for
rotating vectors with shared.fx_quat / shared.fx_vec.

Products of two Q28 numbers would need 56 bits, so each operand is split into a Q14
high part h = round(a / 2^14) and a balanced low part l = a - h*2^14 (|l| <= 2^13):
a*b / 2^28 = h_a*h_b + (h_a*l_b + l_a*h_b) / 2^14 + l_a*l_b / 2^28. The last term
is below 1 LSB and dropped; every other partial sum is bounded by Cauchy-Schwarz.

| function                       | inputs                                           | error |
|--------------------------------|--------------------------------------------------|-------|
| q28_mul_into(o, p, q)          | Q28, |p|, |q| <= 1.9                             | <= 2 LSB (Q28) per component |
| q28_integrate_into(o, q, t...) | q Q28 unit; theta rad Q30, |t_i| sat. at 2^29   | <= 4 LSB per step + series 2e-8 |
| q28_renorm_into(o, q)          | Q28, |q| <= 1.9; exact step if ||q|^2-1|<=2^-13  | <= 2 LSB |
| q28_normalize_into(o, q)       | any ints; zero gives identity                    | <= 2 LSB (|q_i| < 2^27), 3 LSB beyond |
| q28_to_q14_into / from_q14     | Q28 <-> Q14                                      | 0.5 LSB (Q14) / exact |

Checked against float references by tests/test_fx_quat28.py and for intermediates by
tests/test_fx_bounds.py; in the VM under heap_lock by tests/test_fx_vm.py.
"""
from shared.compat import const
from shared.fx import ONE_Q28, div, isqrt, mul, rshift

_E_LIM = const(32768)  # clamp of (1 - |q|^2) in Q28 for q28_renorm_into (= 2^-13)
_D = [0, 0, 0, 0]  # scratch: the increment quaternion (delta - 1) of q28_integrate_into


def q28_mul_into(out, p, q):
    """out = p * q (Hamilton product) in Q28. |p|, |q| <= 1.9. out may alias p or q."""
    a = p[0]
    aw = (a + 8192) >> 14  # high parts, round half up: low parts in [-2^13, 2^13)
    lw = a - (aw << 14)
    a = p[1]
    ax = (a + 8192) >> 14
    lx = a - (ax << 14)
    a = p[2]
    ay = (a + 8192) >> 14
    ly = a - (ay << 14)
    a = p[3]
    az = (a + 8192) >> 14
    lz = a - (az << 14)
    a = q[0]
    bw = (a + 8192) >> 14
    mw = a - (bw << 14)
    a = q[1]
    bx = (a + 8192) >> 14
    mx = a - (bx << 14)
    a = q[2]
    by = (a + 8192) >> 14
    my = a - (by << 14)
    a = q[3]
    bz = (a + 8192) >> 14
    mz = a - (bz << 14)
    # high x high (Q28 directly); |.| <= |p| |q| 2^28 <= 3.61 * 2^28
    hw = aw * bw - ax * bx - ay * by - az * bz
    hx = aw * bx + ax * bw + ay * bz - az * by
    hy = aw * by - ax * bz + ay * bw + az * bx
    hz = aw * bz + ax * by - ay * bx + az * bw
    # high x low + low x high (Q42 -> Q28 after >> 14): |low| <= 2^14, each group
    # <= 1.9 * 2^28 and their sum <= 3.8 * 2^28
    cw = (aw * mw - ax * mx - ay * my - az * mz) + (lw * bw - lx * bx - ly * by - lz * bz)
    cx = (aw * mx + ax * mw + ay * mz - az * my) + (lw * bx + lx * bw + ly * bz - lz * by)
    cy = (aw * my - ax * mz + ay * mw + az * mx) + (lw * by - lx * bz + ly * bw + lz * bx)
    cz = (aw * mz + ax * my - ay * mx + az * mw) + (lw * bz + lx * by - ly * bx + lz * bw)
    # rshift(c, 14) inlined (a call costs more than the arithmetic; same rounding, tests/test_fx*)
    out[0] = hw + (((cw >> 13) + 1) >> 1 if cw >= 0 else -((((-cw) >> 13) + 1) >> 1))
    out[1] = hx + (((cx >> 13) + 1) >> 1 if cx >= 0 else -((((-cx) >> 13) + 1) >> 1))
    out[2] = hy + (((cy >> 13) + 1) >> 1 if cy >= 0 else -((((-cy) >> 13) + 1) >> 1))
    out[3] = hz + (((cz >> 13) + 1) >> 1 if cz >= 0 else -((((-cz) >> 13) + 1) >> 1))


def q28_integrate_into(out, q, tx, ty, tz):
    """out = q * exp(theta / 2): one gyro step. q: Q28 unit; theta = omega*dt, rad in Q30.

    Components of theta saturate at ±2^29 (0.5 rad). exp uses the series of
    shared.fx_quat.qdelta_into, evaluated in Q30 with exact multiplies; then
    out = q + q * (exp - 1), so the small increment is formed at full resolution.
    Renormalise (q28_renorm_into) every step or every few steps."""
    # inlined (same results as the shared.fx calls they replace, tests/test_fx_inline.py):
    # fx_quat._sat29; mul(t, t, 30) as h^2 + (h l + (l^2 >> 16) + 2^13) >> 14 with |t| = h 2^15 + l
    # (the rounding half 2^29 of t^2 / 2^30 folded into the l^2 term); div(a, b, 0) of a >= 0
    # by an even constant b as (a + b / 2) // b
    if tx > 0x20000000:
        tx = 0x20000000
    elif tx < -0x20000000:
        tx = -0x20000000
    if ty > 0x20000000:
        ty = 0x20000000
    elif ty < -0x20000000:
        ty = -0x20000000
    if tz > 0x20000000:
        tz = 0x20000000
    elif tz < -0x20000000:
        tz = -0x20000000
    a = tx if tx >= 0 else -tx
    h = a >> 15
    lo = a & 0x7FFF
    s = h * h + ((h * lo + (lo * lo >> 16) + 8192) >> 14)
    a = ty if ty >= 0 else -ty
    h = a >> 15
    lo = a & 0x7FFF
    s += h * h + ((h * lo + (lo * lo >> 16) + 8192) >> 14)
    a = tz if tz >= 0 else -tz
    h = a >> 15
    lo = a & 0x7FFF
    s += h * h + ((h * lo + (lo * lo >> 16) + 8192) >> 14)  # theta^2 in Q30, <= 0.75 * 2^30
    s2 = mul(s, s, 30)  # theta^4 in Q30
    s3 = mul(s2, s, 30)  # theta^6 in Q30
    # cos(t/2) - 1 = -t^2/8 + t^4/384 - t^6/46080 (Q30, then Q28); every sum < 2^30
    d = _D
    a = -((((s >> 2) + 1) >> 1)) + (s2 + 192) // 384 - (s3 + 23040) // 46080
    d[0] = ((a >> 1) + 1) >> 1 if a >= 0 else -((((-a) >> 1) + 1) >> 1)
    # sin(t/2)/t = 1/2 - t^2/48 + t^4/3840 - t^6/645120, in Q28 (the sum is > 0)
    a = 0x20000000 - (s + 24) // 48 + (s2 + 1920) // 3840 - (s3 + 322560) // 645120
    k = ((a >> 1) + 1) >> 1
    d[1] = mul(tx, k, 30)  # Q30 * Q28 / 2^30 -> Q28
    d[2] = mul(ty, k, 30)
    d[3] = mul(tz, k, 30)
    w = q[0]
    x = q[1]
    y = q[2]
    z = q[3]
    q28_mul_into(d, q, d)
    out[0] = w + d[0]
    out[1] = x + d[1]
    out[2] = y + d[2]
    out[3] = z + d[3]


def q28_renorm_into(out, q):
    """out = q * (3 - |q|^2) / 2 for a nearly unit Q28 quaternion (hot path).

    |q|^2 is formed from the split parts (12 small products); the Newton step is
    exact for | |q|^2 - 1 | <= 2^-13 and clamped beyond (use q28_normalize_into)."""
    # unrolled, rshift inlined (same rounding: round half away from zero)
    a0 = q[0]
    a1 = q[1]
    a2 = q[2]
    a3 = q[3]
    h0 = (a0 + 8192) >> 14
    h1 = (a1 + 8192) >> 14
    h2 = (a2 + 8192) >> 14
    h3 = (a3 + 8192) >> 14
    l0 = a0 - (h0 << 14)
    l1 = a1 - (h1 << 14)
    l2 = a2 - (h2 << 14)
    l3 = a3 - (h3 << 14)
    c = h0 * l0 + h1 * l1 + h2 * l2 + h3 * l3  # |sum| <= |h| |l| <= 1.9 * 2^28
    # |h|^2 (<= |q|^2 2^28 < 2^30) + 2 h l / 2^14; the l^2 / 2^28 term is < 1 LSB
    s = h0 * h0 + h1 * h1 + h2 * h2 + h3 * h3 \
        + (((c >> 12) + 1) >> 1 if c >= 0 else -((((-c) >> 12) + 1) >> 1))
    e = ONE_Q28 - s  # 1 - |q|^2 in Q28
    if e > _E_LIM:
        e = _E_LIM
    elif e < -_E_LIM:
        e = -_E_LIM
    # a * e / 2^29 = (h*e + l*e/2^14) / 2^15; |h*e| <= 2^15 * 2^15, |l*e| <= 2^28
    x = l0 * e
    x = h0 * e + (((x >> 13) + 1) >> 1 if x >= 0 else -((((-x) >> 13) + 1) >> 1))
    out[0] = a0 + (((x >> 14) + 1) >> 1 if x >= 0 else -((((-x) >> 14) + 1) >> 1))
    x = l1 * e
    x = h1 * e + (((x >> 13) + 1) >> 1 if x >= 0 else -((((-x) >> 13) + 1) >> 1))
    out[1] = a1 + (((x >> 14) + 1) >> 1 if x >= 0 else -((((-x) >> 14) + 1) >> 1))
    x = l2 * e
    x = h2 * e + (((x >> 13) + 1) >> 1 if x >= 0 else -((((-x) >> 13) + 1) >> 1))
    out[2] = a2 + (((x >> 14) + 1) >> 1 if x >= 0 else -((((-x) >> 14) + 1) >> 1))
    x = l3 * e
    x = h3 * e + (((x >> 13) + 1) >> 1 if x >= 0 else -((((-x) >> 13) + 1) >> 1))
    out[3] = a3 + (((x >> 14) + 1) >> 1 if x >= 0 else -((((-x) >> 14) + 1) >> 1))


def q28_normalize_into(out, q):
    """out = q / |q| in Q28 for any 4 ints; returns 0 for a zero q (out = identity), else 1.

    Shift so the largest |component| is in [2^26, 2^27) (exact or rounded: direction
    kept to 2^-27), scale by 1/|c| from an integer sqrt (|out| within 2^-12 of 1),
    then three clamped Newton steps (q28_renorm_into)."""
    m = 0
    for i in range(4):
        a = q[i]
        if a < 0:
            a = -a
        if a > m:
            m = a
    if m == 0:
        out[0] = ONE_Q28
        out[1] = 0
        out[2] = 0
        out[3] = 0
        return 0
    sh = 0
    while m >= 0x8000000:
        m >>= 1
        sh += 1
    while m < 0x4000000:
        m <<= 1
        sh -= 1
    s = 0
    c = 0
    for i in range(4):
        a = q[i]
        if sh > 0:
            a = rshift(a, sh)
            if a > 0x7FFFFFF:  # rounding can reach 2^27; keep |c|^2 < 2^28 (4 s < 2^30)
                a = 0x7FFFFFF
            elif a < -0x7FFFFFF:
                a = -0x7FFFFFF
        else:
            a = a << -sh
        out[i] = a
        h = (a + 8192) >> 14  # |h| <= 2^13
        s += h * h  # < 4 * 2^26
        c += h * (a - (h << 14))  # |.| <= 2^13 * 2^13 * 4
    s += rshift(c, 13)  # |c|^2 in Q28 (l^2 term dropped), in [2^24, 2^28 - 3]
    n = isqrt(s << 2)  # |c| in Q15, in [2^13, 2^15)
    f = div(1 << 29, n, 0)  # 1/|c| in Q14, in (2^14, 2^16]
    for i in range(4):
        out[i] = mul(out[i], f, 14)  # Q28, |out| within 2^-12 of 1
    for i in range(3):
        q28_renorm_into(out, out)
    return 1


def q28_to_q14_into(out, q):
    """out = q rounded to Q14 (for shared.fx_quat / shared.fx_vec rotations)."""
    a = q[0]  # rshift(a, 14) inlined
    out[0] = ((a >> 13) + 1) >> 1 if a >= 0 else -((((-a) >> 13) + 1) >> 1)
    a = q[1]
    out[1] = ((a >> 13) + 1) >> 1 if a >= 0 else -((((-a) >> 13) + 1) >> 1)
    a = q[2]
    out[2] = ((a >> 13) + 1) >> 1 if a >= 0 else -((((-a) >> 13) + 1) >> 1)
    a = q[3]
    out[3] = ((a >> 13) + 1) >> 1 if a >= 0 else -((((-a) >> 13) + 1) >> 1)


def q28_from_q14_into(out, q):
    """out = q (Q14) in Q28, exact. |q_i| < 2^16."""
    out[0] = q[0] << 14
    out[1] = q[1] << 14
    out[2] = q[2] << 14
    out[3] = q[3] << 14
