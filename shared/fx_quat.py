"""Fixed-point quaternions for the board (Q14), allocation-free.

Quaternions are lists ``[w, x, y, z]`` in Q14 (1.0 = 16384), Hamilton convention:
``v_world = q * v_body * conj(q)``, so `qmatrix_into(m, q)` is the body-to-world
rotation (a Q14 row-major 9-list, applied with shared.fx_vec.mrotate_into). Every
``*_into(out, ...)`` writes the caller's list (``out`` may be an input) and allocates nothing.
The Q28 quaternions of the orientation filter's integration are in shared.fx_quat28.

| function                 | inputs (stated so every intermediate is < 2^30)      | error |
|--------------------------|------------------------------------------------------|-------|
| qnormalize_into(o, q)    | any ints; zero gives identity                         | as fx_vec.normalize3_into |
| qrenorm_into(o, q)       | Q14, |q| <= 1.4; exact step if ||q|^2-1| <= 2^-10    | <= 1 LSB per component |
| qmul_into(o, p, q)       | Q14 with |p|, |q| <= 1.99                             | <= 0.5 LSB (one rounding) |
| qconj_into(o, q)         | any ints                                              | exact |
| qmatrix_into(m, q)       | Q14 unit, |q| <= 1.01                                 | 0.5 LSB per element |
| qrotate_into(o, q, v)    | |q| <= 1.01, |v_i| <= 32767; R(q) v                   | as fx_vec.mrotate_into |
| qrotate_inv_into(o,q,v)  | as qrotate_into; R(q)^T v                             | as fx_vec.mrotate_into |
| qdelta_into(o, tx,ty,tz) | rotation vector in rad Q30, |t_i| saturated at 2^29  | <= 1 LSB per component |

"LSB" is one unit of the output (1/16384 for Q14). Checked against float references by
tests/test_fx_vec.py and for intermediate bounds by tests/test_fx_bounds.py.
"""
from shared.compat import const
from shared.fx import ONE_Q14, ONE_Q28, rshift
from shared.fx_vec import _unit_into, mrotate_into, mrotate_t_into

_M = [0] * 9  # scratch matrix for qrotate_into / qrotate_inv_into (single-threaded use)
_E_LIM = const(16384)  # bound on the refinement term (1 - |q|^2) in Q24 = 2^-10


def qnormalize_into(out, q):
    """out = q / |q| (Q14); returns |q| in q's unit. q: 4 ints (any). Zero -> identity, 0."""
    r = _unit_into(out, q, 4)
    if r == 0:
        out[0] = ONE_Q14
    return r


def qrenorm_into(out, q):
    """Cheap renormalisation of a nearly unit Q14 quaternion: out = q * (3 - |q|^2) / 2.

    For | |q|^2 - 1 | <= 2^-10 (a quaternion renormalised every step drifts far less)
    one step leaves | |out| - 1 | <= 2^-21 plus rounding (<= 1 LSB per component).
    Farther off the correction is clamped (it still moves toward unit length); use
    qnormalize_into there. Requires |q| <= 1.4, so |q|^2 * 2^28 < 2^30."""
    w = q[0]
    x = q[1]
    y = q[2]
    z = q[3]
    s = w * w + x * x + y * y + z * z  # <= 1.96 * 2^28
    e = rshift(ONE_Q28 - s, 4)  # 1 - |q|^2 in Q24
    if e > _E_LIM:  # 2^14 in Q24 = 2^-10
        e = _E_LIM
    elif e < -_E_LIM:
        e = -_E_LIM
    out[0] = w + rshift(w * e, 25)  # |q_i| <= 1.4 * 2^14, |e| <= 2^15: product < 2^30
    out[1] = x + rshift(x * e, 25)
    out[2] = y + rshift(y * e, 25)
    out[3] = z + rshift(z * e, 25)


def qconj_into(out, q):
    """out = conj(q) = [w, -x, -y, -z]."""
    out[0] = q[0]
    out[1] = -q[1]
    out[2] = -q[2]
    out[3] = -q[3]


def qmul_into(out, p, q):
    """out = p * q (Hamilton product), Q14. |p|, |q| <= 1.99 (Euclidean norm).

    Each component is a dot product of 4-vectors, so by Cauchy-Schwarz every partial
    sum is <= |p| |q| 2^28 < 2^30; one rounding at the end (<= 0.5 LSB)."""
    pw = p[0]
    px = p[1]
    py = p[2]
    pz = p[3]
    qw = q[0]
    qx = q[1]
    qy = q[2]
    qz = q[3]
    w = pw * qw - px * qx - py * qy - pz * qz
    x = pw * qx + px * qw + py * qz - pz * qy
    y = pw * qy - px * qz + py * qw + pz * qx
    z = pw * qz + px * qy - py * qx + pz * qw
    out[0] = rshift(w, 14)
    out[1] = rshift(x, 14)
    out[2] = rshift(y, 14)
    out[3] = rshift(z, 14)


def qmatrix_into(m, q):
    """m = R(q), the body-to-world rotation matrix (Q14, row-major 9-list). |q| <= 1.01.

    Uses R = I + 2 w [v]x + 2 [v]x^2, i.e. m[0] = 1 - 2(y^2 + z^2): every sum of two
    Q14 products is <= 2 |q|^2 2^28 / 2 < 2^29."""
    w = q[0]
    x = q[1]
    y = q[2]
    z = q[3]
    # rshift(t, 13) inlined (a call costs more than the arithmetic; same rounding); the
    # squared sums are >= 0
    xx = x * x
    yy = y * y
    zz = z * z
    m[0] = ONE_Q14 - (((yy + zz) >> 12) + 1 >> 1)
    m[4] = ONE_Q14 - (((xx + zz) >> 12) + 1 >> 1)
    m[8] = ONE_Q14 - (((xx + yy) >> 12) + 1 >> 1)
    a = x * y
    b = w * z
    t = a - b
    m[1] = (t >> 12) + 1 >> 1 if t >= 0 else -(((-t) >> 12) + 1 >> 1)
    t = a + b
    m[3] = (t >> 12) + 1 >> 1 if t >= 0 else -(((-t) >> 12) + 1 >> 1)
    a = x * z
    b = w * y
    t = a + b
    m[2] = (t >> 12) + 1 >> 1 if t >= 0 else -(((-t) >> 12) + 1 >> 1)
    t = a - b
    m[6] = (t >> 12) + 1 >> 1 if t >= 0 else -(((-t) >> 12) + 1 >> 1)
    a = y * z
    b = w * x
    t = a - b
    m[5] = (t >> 12) + 1 >> 1 if t >= 0 else -(((-t) >> 12) + 1 >> 1)
    t = a + b
    m[7] = (t >> 12) + 1 >> 1 if t >= 0 else -(((-t) >> 12) + 1 >> 1)


def qrotate_into(out, q, v):
    """out = R(q) v (body to world). |q| <= 1.01, |v_i| <= 32767. Uses module scratch."""
    qmatrix_into(_M, q)
    mrotate_into(out, _M, v)


def qrotate_inv_into(out, q, v):
    """out = R(q)^T v (world to body). |q| <= 1.01, |v_i| <= 32767. Uses module scratch."""
    qmatrix_into(_M, q)
    mrotate_t_into(out, _M, v)


def qdelta_into(out, tx, ty, tz):
    """out = exp(theta / 2), the unit quaternion (Q14) of rotation vector theta (rad, Q30).

    theta = omega * dt is the gyro increment of one sample, e.g. 0.35 rad at 2000 deg/s
    and 100 Hz. Components are saturated to ±2^29 (0.5 rad), so |theta| <= 0.87 rad.
    Series to theta^6: cos(t/2) = 1 - t^2/8 + t^4/384 - t^6/46080 and
    sin(t/2)/t = 1/2 - t^2/48 + t^4/3840 - t^6/645120 (truncation < 2e-8).

    Note: Q14 resolves half-angles of 6.1e-5 rad, i.e. 0.7 deg/s at 100 Hz; a filter
    that integrates slow rotations should carry its rounding residue or use finer formats.
    """
    tx = _sat29(tx)
    ty = _sat29(ty)
    tz = _sat29(tz)
    ax = rshift(tx, 15)  # Q15, |ax| <= 2^14
    ay = rshift(ty, 15)
    az = rshift(tz, 15)
    s = ax * ax + ay * ay + az * az  # theta^2 in Q30, <= 3 * 2^28
    s15 = rshift(s, 15)  # theta^2 in Q15, <= 24576
    s2 = (s15 * s15 + 16384) >> 15  # theta^4 in Q15, <= 18432
    s3 = (s2 * s15 + 16384) >> 15  # theta^6 in Q15, <= 13824
    # Q28 sums; every term below is < 2^28
    w28 = ONE_Q28 - rshift(s, 5) + ((s2 << 13) + 192) // 384 - ((s3 << 13) + 23040) // 46080
    k28 = (ONE_Q28 >> 1) - (s + 96) // 192 + ((s2 << 13) + 1920) // 3840 \
        - ((s3 << 13) + 322560) // 645120
    k15 = rshift(k28, 13)  # Q15, <= 16384
    out[0] = rshift(w28, 14)
    out[1] = rshift(rshift(tx, 14) * k15, 17)  # Q16 * Q15 -> Q14; |.| <= 2^15 * 2^14
    out[2] = rshift(rshift(ty, 14) * k15, 17)
    out[3] = rshift(rshift(tz, 14) * k15, 17)


def _sat29(t):
    if t > 0x20000000:
        return 0x20000000
    if t < -0x20000000:
        return -0x20000000
    return t
