"""Fixed-point 3-vectors and rotation matrices for the board (Q14), allocation-free.

Rotation matrices are 9-lists in Q14 (1.0 = 16384), row-major, e.g. from
shared.fx_quat.qmatrix_into (the quaternions live there). Vectors are 3-lists of plain ints in
the caller's unit (mg, mm/s, ...). Every ``*_into(out, ...)`` writes the caller's list (``out``
may be an input: all inputs are read before out is written) and allocates nothing.

| function                 | inputs (stated so every intermediate is < 2^30)      | error |
|--------------------------|------------------------------------------------------|-------|
| norm3(x, y, z)           | any ints (±(2^30-1)); saturates at 2^30-1             | <= 0.5 (|v_i| < 2^15), 2^-14 relative beyond |
| normalize3_into(u, v)    | any ints; zero vector gives [0, 0, 0]                 | <= 1.05 LSB (|v_i| < 2^15), 1.5 LSB beyond |
| mrotate_into(o, m, v)    | m from qmatrix_into, |v_i| <= 32767 (int16)          | 0.5 vs m v; vs R(q) v + 0.5*sum|v_i|*2^-14 |
| mrotate_t_into(o, m, v)  | as mrotate_into; m^T v                                | as mrotate_into |
| mrotate_wide_into(o,m,v) | m from qmatrix_into, |v_i| <= 2^28                    | 1.5 vs m v; vs R(q) v as above |

"LSB" is one unit of the output (1/16384 for Q14). The bounds are checked against
float references by tests/test_fx_vec.py; that every intermediate stays inside
±(2^30-1) is checked with instrumented ints by tests/test_fx_bounds.py.
"""
from shared.compat import const
from shared.fx import ONE_Q28, div, isqrt, rshift

_E_LIM = const(16384)  # bound on the refinement term (1 - |u|^2) in Q24 = 2^-10


def _unit_into(out, v, count):
    """Scale v[0:count] to unit length in Q14 into out; return the norm of v (v's unit).

    1. shift so the largest |component| m is in [2^14, 2^15) (exact when shifting up);
    2. S = sum(c^2 >> 2) < count * 2^28 <= 2^30, n = isqrt(S) ~ |c| / 2;
    3. coarse u_i = c_i * 2^14 / n (Q15, |u| within 2^-12 of 1);
    4. one Newton step u_i *= (3 - |u|^2) / 2 with |u|^2 in Q28, rounded once to Q14;
    5. the norm 2 sqrt(S) ~ 2n + (S - n^2) / n, with 13 fraction bits, shifted back.
    """
    m = 0
    for i in range(count):
        c = v[i]
        if c < 0:
            c = -c
        if c > m:
            m = c
    if m == 0:
        for i in range(count):
            out[i] = 0
        return 0
    sh = 0  # > 0: shifted right by sh, < 0: shifted left
    while m >= 32768:
        m >>= 1
        sh += 1
    while m < 16384:
        m <<= 1
        sh -= 1
    # (rshift and the div fast path are inlined below: a call costs more than the arithmetic;
    # the rounding is the same, checked against shared.fx by tests/test_fx_vec.py)
    s = 0
    if sh > 0:
        h = sh - 1
        for i in range(count):
            c = v[i]
            if c >= 0:
                c = (c >> h) + 1 >> 1
                if c > 32767:  # rounding up can reach 2^15; keep c*c < 2^30
                    c = 32767
            else:
                c = -((-c >> h) + 1 >> 1)
                if c < -32767:
                    c = -32767
            out[i] = c
            s += (c * c) >> 2  # c*c < 2^30; s < count * 2^28
    else:
        h = -sh
        for i in range(count):
            c = v[i] << h
            out[i] = c
            s += (c * c) >> 2
    n = isqrt(s)  # 2^13 <= n < 2^15
    rem = s - n * n  # 0 <= rem <= 2n
    s = 0
    for i in range(count):
        # u = div(c, n, 14): Q15 coarse unit; |c| << 14 < 2^29 (div's fast path)
        c = out[i]
        if c >= 0:
            num = c << 14
            u = num // n
            if (num - u * n) << 1 >= n:  # remainder >= n / 2: round up
                u += 1
            if u > 32767:  # keep u*u < 2^30 (only an exact axis reaches 2^15)
                u = 32767
        else:
            num = (-c) << 14
            u = num // n
            if (num - u * n) << 1 >= n:
                u += 1
            u = -u
            if u < -32767:
                u = -32767
        out[i] = u
        s += (u * u + 2) >> 2  # |u|^2 in Q28: sum < 1.01 * 2^28
    e = ONE_Q28 - s  # (1 - |u|^2) in Q24 = rshift(., 4); |e| < 2^12 here, clamped for safety
    e = (e >> 3) + 1 >> 1 if e >= 0 else -((-e >> 3) + 1 >> 1)
    if e > _E_LIM:
        e = _E_LIM
    elif e < -_E_LIM:
        e = -_E_LIM
    for i in range(count):
        u = out[i]
        t = u * e  # u*(1 + e/2) -> Q14: |u*e| < 2^29
        t = u + ((t >> 24) + 1 >> 1 if t >= 0 else -((-t >> 24) + 1 >> 1))
        out[i] = (t + 1) >> 1 if t >= 0 else -((1 - t) >> 1)
    # |c| = 2 sqrt(S) = 2n + rem/n - O(2^-9), kept with 13 fraction bits: < 2^29
    r = (n << 14) + div(rem, n, 13)
    sh -= 13
    if sh > 0:
        if r > (0x3FFFFFFF >> sh):
            return 0x3FFFFFFF
        return r << sh
    return rshift(r, -sh)


def normalize3_into(out, v):
    """out = v / |v| in Q14; returns |v| in v's unit. v: 3 ints (any). |v| == 0: zeros, 0."""
    return _unit_into(out, v, 3)


def norm3(x, y, z):
    """Euclidean norm of (x, y, z), rounded, in their unit. x, y, z: any ints.

    Error <= 2^-14 relative + 0.5 (the result is exact to rounding for |v| < 2^15).
    The value is normalize3_into's return value (steps 1, 2 and 5 of _unit_into, without
    forming the unit vector)."""
    ax = x if x >= 0 else -x
    ay = y if y >= 0 else -y
    az = z if z >= 0 else -z
    m = ax if ax > ay else ay
    if az > m:
        m = az
    if m == 0:
        return 0
    sh = 0  # > 0: shifted right by sh, < 0: shifted left
    while m >= 32768:
        m >>= 1
        sh += 1
    while m < 16384:
        m <<= 1
        sh -= 1
    if sh > 0:  # round half away from zero (rshift), clamped to 32767 as in _unit_into
        h = sh - 1
        ax = (ax >> h) + 1 >> 1
        ay = (ay >> h) + 1 >> 1
        az = (az >> h) + 1 >> 1
        if ax > 32767:
            ax = 32767
        if ay > 32767:
            ay = 32767
        if az > 32767:
            az = 32767
    elif sh < 0:
        ax <<= -sh
        ay <<= -sh
        az <<= -sh
    s = (ax * ax >> 2) + (ay * ay >> 2) + (az * az >> 2)  # < 3 * 2^28
    n = isqrt(s)  # 2^13 <= n < 2^15
    rem = s - n * n  # 0 <= rem <= 2n
    r = (n << 14) + div(rem, n, 13)
    sh -= 13
    if sh > 0:
        if r > (0x3FFFFFFF >> sh):
            return 0x3FFFFFFF
        return r << sh
    return rshift(r, -sh)


def mrotate_into(out, m, v):
    """out = m v, m a Q14 rotation (from qmatrix_into), |v_i| <= 32767.

    Row norms of m are <= 1.03 (|q| <= 1.01), so |row . v| <= 1.03 * 2^14 * 56754 < 2^30."""
    a = v[0]
    b = v[1]
    c = v[2]
    t = m[0] * a + m[1] * b + m[2] * c
    out[0] = (t >> 13) + 1 >> 1 if t >= 0 else -(((-t) >> 13) + 1 >> 1)
    t = m[3] * a + m[4] * b + m[5] * c
    out[1] = (t >> 13) + 1 >> 1 if t >= 0 else -(((-t) >> 13) + 1 >> 1)
    t = m[6] * a + m[7] * b + m[8] * c
    out[2] = (t >> 13) + 1 >> 1 if t >= 0 else -(((-t) >> 13) + 1 >> 1)


def mrotate_t_into(out, m, v):
    """out = m^T v (the inverse rotation, world to body). Same ranges as mrotate_into."""
    a = v[0]
    b = v[1]
    c = v[2]
    t = m[0] * a + m[3] * b + m[6] * c
    out[0] = (t >> 13) + 1 >> 1 if t >= 0 else -(((-t) >> 13) + 1 >> 1)
    t = m[1] * a + m[4] * b + m[7] * c
    out[1] = (t >> 13) + 1 >> 1 if t >= 0 else -(((-t) >> 13) + 1 >> 1)
    t = m[2] * a + m[5] * b + m[8] * c
    out[2] = (t >> 13) + 1 >> 1 if t >= 0 else -(((-t) >> 13) + 1 >> 1)


def mrotate_wide_into(out, m, v):
    """out = m v for wide vectors |v_i| <= 2^28 (e.g. mm/s^2, mm): exact split products.

    Each product is rounded once (as shared.fx.mul(m_ij, v_j, 14)), then summed: <= 1.5 LSB
    from rounding. Inlined: |v_j| = h 2^15 + l, so |m_ij v_j| / 2^14 = 2 |m_ij| h + |m_ij| l / 2^14
    with |m_ij| < 2^15 (Q14 rotation): both products < 2^30, 2 |m_ij| h < 2^29."""
    a = v[0]
    b = v[1]
    c = v[2]
    na = a < 0
    if na:
        a = -a
    nb = b < 0
    if nb:
        b = -b
    nc = c < 0
    if nc:
        c = -c
    ah = a >> 15
    al = a & 0x7FFF
    bh = b >> 15
    bl = b & 0x7FFF
    ch = c >> 15
    cl = c & 0x7FFF
    for r in range(3):
        k = r + r + r
        x = m[k]
        if x < 0:
            x = -x
            t = -((x * ah << 1) + ((x * al >> 13) + 1 >> 1)) if not na \
                else (x * ah << 1) + ((x * al >> 13) + 1 >> 1)
        else:
            t = (x * ah << 1) + ((x * al >> 13) + 1 >> 1) if not na \
                else -((x * ah << 1) + ((x * al >> 13) + 1 >> 1))
        x = m[k + 1]
        if x < 0:
            x = -x
            t += -((x * bh << 1) + ((x * bl >> 13) + 1 >> 1)) if not nb \
                else (x * bh << 1) + ((x * bl >> 13) + 1 >> 1)
        else:
            t += (x * bh << 1) + ((x * bl >> 13) + 1 >> 1) if not nb \
                else -((x * bh << 1) + ((x * bl >> 13) + 1 >> 1))
        x = m[k + 2]
        if x < 0:
            x = -x
            t += -((x * ch << 1) + ((x * cl >> 13) + 1 >> 1)) if not nc \
                else (x * ch << 1) + ((x * cl >> 13) + 1 >> 1)
        else:
            t += (x * ch << 1) + ((x * cl >> 13) + 1 >> 1) if not nc \
                else -((x * ch << 1) + ((x * cl >> 13) + 1 >> 1))
        out[r] = t
