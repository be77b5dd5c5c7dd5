"""The hot shared.fx_vec / shared.fx_quat28 functions inline rshift and div's fast path (a call
costs more than the arithmetic in MicroPython); here they must equal, bit for bit, the same
algorithms written with the shared.fx primitives (their form before the inlining), on random
inputs across the documented ranges and at the extremes."""
import random

from shared import fx, fx_quat28 as Q, fx_vec as V, fx_quat as QV
from shared.fx import ONE_Q14, ONE_Q28, div, isqrt, rshift


def ref_unit(v, count):
    m = max(abs(c) for c in v[:count])
    out = [0] * count
    if m == 0:
        return out, 0
    sh = 0
    while m >= 32768:
        m >>= 1
        sh += 1
    while m < 16384:
        m <<= 1
        sh -= 1
    s = 0
    for i in range(count):
        c = v[i]
        if sh > 0:
            c = min(32767, max(-32767, rshift(c, sh)))
        elif sh < 0:
            c <<= -sh
        out[i] = c
        s += (c * c) >> 2
    n = isqrt(s)
    rem = s - n * n
    s = 0
    for i in range(count):
        u = min(32767, max(-32767, div(out[i], n, 14)))
        out[i] = u
        s += (u * u + 2) >> 2
    e = min(16384, max(-16384, rshift(ONE_Q28 - s, 4)))
    for i in range(count):
        u = out[i]
        out[i] = rshift(u + rshift(u * e, 25), 1)
    r = (n << 14) + div(rem, n, 13)
    sh -= 13
    if sh > 0:
        return out, (0x3FFFFFFF if r > (0x3FFFFFFF >> sh) else r << sh)
    return out, rshift(r, -sh)


def ref_qmatrix(q):
    w, x, y, z = q
    return [ONE_Q14 - rshift(y * y + z * z, 13), rshift(x * y - w * z, 13), rshift(x * z + w * y, 13),
            rshift(x * y + w * z, 13), ONE_Q14 - rshift(x * x + z * z, 13), rshift(y * z - w * x, 13),
            rshift(x * z - w * y, 13), rshift(y * z + w * x, 13), ONE_Q14 - rshift(x * x + y * y, 13)]


def ref_q28_mul(p, q):
    def split(a):
        h = (a + 8192) >> 14
        return h, a - (h << 14)
    (aw, lw), (ax, lx), (ay, ly), (az, lz) = [split(a) for a in p]
    (bw, mw), (bx, mx), (by, my), (bz, mz) = [split(a) for a in q]
    hw = aw * bw - ax * bx - ay * by - az * bz
    hx = aw * bx + ax * bw + ay * bz - az * by
    hy = aw * by - ax * bz + ay * bw + az * bx
    hz = aw * bz + ax * by - ay * bx + az * bw
    cw = (aw * mw - ax * mx - ay * my - az * mz) + (lw * bw - lx * bx - ly * by - lz * bz)
    cx = (aw * mx + ax * mw + ay * mz - az * my) + (lw * bx + lx * bw + ly * bz - lz * by)
    cy = (aw * my - ax * mz + ay * mw + az * mx) + (lw * by - lx * bz + ly * bw + lz * bx)
    cz = (aw * mz + ax * my - ay * mx + az * mw) + (lw * bz + lx * by - ly * bx + lz * bw)
    return [hw + rshift(cw, 14), hx + rshift(cx, 14), hy + rshift(cy, 14), hz + rshift(cz, 14)]


def ref_q28_renorm(q):
    s = c = 0
    for a in q:
        h = (a + 8192) >> 14
        s += h * h
        c += h * (a - (h << 14))
    e = min(32768, max(-32768, ONE_Q28 - (s + rshift(c, 13))))
    out = []
    for a in q:
        h = (a + 8192) >> 14
        out.append(a + rshift(h * e + rshift((a - (h << 14)) * e, 14), 15))
    return out


def _vec(rng, lim, k):
    return [rng.randint(-lim, lim) for _ in range(k)]


def test_unit_norm_and_normalize_equal_the_primitive_form():
    rng = random.Random(5)
    cases = [[0, 0, 1], [1, 0, 0], [-1, -1, -1], [fx.SMALL_MAX, -fx.SMALL_MAX, fx.SMALL_MAX],
             [32768, 0, 0], [-32767, 32767, 0], [16383, 16384, -16385], [2, 3, 0]]
    for lim in (3, 300, 20000, 40000, 1 << 20, 1 << 28, fx.SMALL_MAX):
        cases += [_vec(rng, lim, 3) for _ in range(300)]
    for v in cases:
        out = [0, 0, 0]
        r = V.normalize3_into(out, v)
        assert (out, r) == ref_unit(v, 3), v
        assert V.norm3(*v) == r
    for v in [_vec(rng, 1 << rng.randint(1, 30) - 1, 4) for _ in range(500)]:
        out = [0, 0, 0, 0]
        r = QV.qnormalize_into(out, v)
        o, rr = ref_unit(v, 4)
        if rr == 0:
            o[0] = ONE_Q14
        assert (out, r) == (o, rr), v


def test_qmatrix_and_rotations_equal_the_primitive_form():
    rng = random.Random(6)
    for _ in range(3000):
        q = _vec(rng, 16384, 4)
        n = V.norm3(q[0], q[1], q[2])
        if n == 0 and q[3] == 0:
            continue
        QV.qnormalize_into(q, q)
        m = [0] * 9
        QV.qmatrix_into(m, q)
        assert m == ref_qmatrix(q)
        v = _vec(rng, 32767, 3)
        out = [0, 0, 0]
        V.mrotate_into(out, m, v)
        assert out == [rshift(m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2], 14)
                       for i in range(3)]
        V.mrotate_t_into(out, m, v)
        assert out == [rshift(m[i] * v[0] + m[3 + i] * v[1] + m[6 + i] * v[2], 14) for i in range(3)]


def test_q28_functions_equal_the_primitive_form():
    rng = random.Random(7)
    lim = int(1.9 / 2 * ONE_Q28)          # |components| <= 0.95: |q| <= 1.9
    for _ in range(3000):
        p = _vec(rng, lim, 4)
        q = _vec(rng, lim, 4)
        out = [0, 0, 0, 0]
        Q.q28_mul_into(out, p, q)
        assert out == ref_q28_mul(p, q)
        u = [0, 0, 0, 0]
        Q.q28_normalize_into(u, p)
        u = [x + rng.randint(-40000, 40000) for x in u]      # near unit, |e| up to and past the clamp
        Q.q28_renorm_into(out, u)
        assert out == ref_q28_renorm(u)
        Q.q28_to_q14_into(out, p)
        assert out == [rshift(x, 14) for x in p]
    alias = [ONE_Q28 - 5, 3, -7, 11]
    want = ref_q28_renorm(alias)
    Q.q28_renorm_into(alias, alias)
    assert alias == want


def test_mrotate_wide_equals_three_fx_mul_per_row():
    rng = random.Random(8)
    for _ in range(3000):
        q = _vec(rng, 16384, 4)
        if not any(q):
            continue
        QV.qnormalize_into(q, q)
        m = [0] * 9
        QV.qmatrix_into(m, q)
        lim = rng.choice((1, 300, 32767, 32768, 1 << 20, 1 << 28))
        v = _vec(rng, lim, 3)
        if rng.random() < 0.1:
            v = [rng.choice((-1, 1)) * (1 << 28) for _ in range(3)]
        want = [fx.mul(m[3 * i], v[0], 14) + fx.mul(m[3 * i + 1], v[1], 14)
                + fx.mul(m[3 * i + 2], v[2], 14) for i in range(3)]
        out = [0, 0, 0]
        V.mrotate_wide_into(out, m, v)
        assert out == want, (m, v)
        V.mrotate_wide_into(v, m, v)          # out aliasing the input
        assert v == want


def ref_q28_integrate(q, tx, ty, tz):
    tx, ty, tz = [max(-(1 << 29), min(1 << 29, t)) for t in (tx, ty, tz)]
    mul = fx.mul
    s = mul(tx, tx, 30) + mul(ty, ty, 30) + mul(tz, tz, 30)
    s2 = mul(s, s, 30)
    s3 = mul(s2, s, 30)
    d = [rshift(-rshift(s, 3) + div(s2, 384, 0) - div(s3, 46080, 0), 2)]
    k = rshift((1 << 29) - div(s, 48, 0) + div(s2, 3840, 0) - div(s3, 645120, 0), 2)
    d += [mul(tx, k, 30), mul(ty, k, 30), mul(tz, k, 30)]
    d = ref_q28_mul(q, d)
    return [q[i] + d[i] for i in range(4)]


def test_q28_integrate_equals_the_primitive_form():
    rng = random.Random(9)
    q = [ONE_Q28, 0, 0, 0]
    for _ in range(4000):
        lim = rng.choice((10, 32767, 32768, 1 << 20, 1 << 25, 1 << 29, (1 << 30) - 1))
        t = _vec(rng, lim, 3)
        want = ref_q28_integrate(q, *t)
        out = [0, 0, 0, 0]
        Q.q28_integrate_into(out, q, *t)
        assert out == want, (q, t)
        Q.q28_renorm_into(q, out)
    for t in ((1 << 29, -(1 << 29), 1 << 29), (32767, -32768, 32768), (0, 0, 0), (-1, 1, 0)):
        out = [0, 0, 0, 0]
        Q.q28_integrate_into(out, q, *t)
        assert out == ref_q28_integrate(q, *t)


def ref_mul(a, b, n):
    """shared.fx.mul before its one-small-operand path: the exact 15-bit digit split."""
    neg = (a < 0) != (b < 0)
    a = abs(a)
    b = abs(b)
    if a <= 0x7FFF and b <= 0x7FFF:
        p = a * b
        if n > 0:
            p = ((p >> (n - 1)) + 1) >> 1
        return -p if neg else p
    p = a * b              # CPython's exact product, rounded half away from zero, saturated
    if n > 0:
        p = (p + (1 << (n - 1))) >> n
    p = min(p, fx.SMALL_MAX)
    return -p if neg else p


def test_mul_equals_the_exact_rounded_product():
    rng = random.Random(10)
    edges = [0, 1, 2, 0x7FFE, 0x7FFF, 0x8000, 0x8001, 0xFFFF, 1 << 20, 0x1FFFFFFF, 0x20000000,
             0x3FFFFFFE, fx.SMALL_MAX]
    for n in range(31):
        for a in edges:
            for b in edges:
                for sa, sb in ((1, 1), (-1, 1), (1, -1), (-1, -1)):
                    assert fx.mul(sa * a, sb * b, n) == ref_mul(sa * a, sb * b, n), (sa * a, sb * b, n)
        for _ in range(1500):
            a = rng.randint(-fx.SMALL_MAX, fx.SMALL_MAX) >> rng.randint(0, 29)
            b = rng.randint(-0x7FFF, 0x7FFF) if rng.random() < 0.6 else \
                rng.randint(-fx.SMALL_MAX, fx.SMALL_MAX) >> rng.randint(0, 29)
            if rng.random() < 0.5:
                a, b = b, a
            assert fx.mul(a, b, n) == ref_mul(a, b, n), (a, b, n)


def test_mul_ties_and_intermediates():
    from tests.test_fx_bounds import Checked
    rng = random.Random(11)
    for n in range(1, 31):
        for _ in range(200):          # exact ties a*b = (2k + 1) 2^(n-1): rounded away from zero
            a = rng.randrange(1, 0x8000, 2)
            k = rng.randint(0, (fx.SMALL_MAX // a >> n) if n < 30 else 0)
            b = (2 * k + 1) << (n - 1)
            if b > fx.SMALL_MAX:
                continue
            for x, y in ((a, b), (-a, b), (b, -a), (-b, -a)):
                assert fx.mul(x, y, n) == ref_mul(x, y, n), (x, y, n)
        # every intermediate inside the small-int range (Checked raises otherwise)
        for a, b in ((0x7FFF, fx.SMALL_MAX), (0x7FFF, 0x3FFF8000), (0x7FFF, 0x40007FFF >> 1),
                     (1, fx.SMALL_MAX), (0x4000, 0x3FFFFFFF), (0x7FFF, 0x8000)):
            for x, y in ((a, b), (-a, b), (b, a), (-b, -a)):
                assert fx.mul(Checked(x), Checked(y), n) == ref_mul(x, y, n)


def test_isqrt_is_the_exact_floor_root():
    import math
    for x in range(0, 1 << 17):
        assert fx.isqrt(x) == math.isqrt(x), x
    rng = random.Random(12)
    xs = [fx.SMALL_MAX, fx.SMALL_MAX - 1, 1 << 28, (1 << 28) - 1, (1 << 28) + 1]
    for r in (rng.randint(1, 32767) for _ in range(3000)):
        xs += [r * r - 1, r * r, r * r + 1, r * r + 2 * r]
    xs += [rng.randint(0, fx.SMALL_MAX) for _ in range(20000)]
    for x in xs:
        if 0 <= x <= fx.SMALL_MAX:
            assert fx.isqrt(x) == math.isqrt(x), x
    assert fx.isqrt(-5) == 0


def ref_div(a, b, n):
    """round(a * 2^n / b), ties away from zero, saturated; exact in CPython's ints."""
    if b == 0:
        return 0 if a == 0 else (fx.SMALL_MAX if a > 0 else fx.SMALL_MIN)
    neg = (a < 0) != (b < 0)
    num = abs(a) << n
    q, r = divmod(num, abs(b))
    if 2 * r >= abs(b):
        q += 1
    q = min(q, fx.SMALL_MAX)
    return -q if neg else q


def test_div_equals_the_exact_rounded_quotient():
    rng = random.Random(13)
    edges = [1, 2, 3, 0x7FFF, 0x8000, 0xFFFFF, 0x100000, 0xFFFFFF, 0x1000000, 0x3FFFFFF,
             0x4000000, 0xFFFFFFF, 0x10000000, fx.SMALL_MAX]
    for n in range(31):
        for a in edges + [0]:
            for b in edges:
                for x, y in ((a, b), (-a, b), (a, -b), (-a, -b)):
                    assert fx.div(x, y, n) == ref_div(x, y, n), (x, y, n)
        for _ in range(1500):
            b = rng.randint(1, fx.SMALL_MAX) >> rng.randint(0, 29)
            a = rng.randint(0, fx.SMALL_MAX) >> rng.randint(0, 29)
            if rng.random() < 0.3:
                a = rng.randint(0, b)          # |a| <= |b|: a unit-vector component
            if rng.random() < 0.2:             # exact ties a 2^n = (k + 1/2) b
                b = 2 * rng.randint(1, 0x7FFFFFF)
                a = ((2 * rng.randint(0, 3) + 1) * (b // 2)) >> n if n < 30 else 0
                if (a << n) % b != b // 2:
                    continue
            a *= rng.choice((1, -1))
            assert fx.div(a, b, n) == ref_div(a, b, n), (a, b, n)


def test_div_intermediates_stay_small():
    from tests.test_fx_bounds import Checked
    for b in (0x7FFF, 0x8000, 0xFFFFF, 0x100000, 0xFFFFFF, 0x1000000, 0x3FFFFFF, 0x4000000,
              0xFFFFFFF, 0x10000000, fx.SMALL_MAX):
        for a in (b - 1, b // 2 + 1, 3):      # the remainder near b at every step
            for n in (8, 16, 29, 30):
                for x, y in ((a, b), (-a, b)):
                    assert fx.div(Checked(x), Checked(y), n) == ref_div(x, y, n)


def test_orientation_gyro_rate_inline_equals_fx_mul():
    from shared.aslac import orientation as o
    assert (o._GYR_HI, o._GYR_LO) == (o._GYR_Q30 >> 15, o._GYR_Q30 & 0x7FFF)
    for g in range(-32768, 32768):       # every int16 gyro count
        p = (g * o._GYR_HI << 5) + ((g * o._GYR_LO >> 9) + 1 >> 1) if g >= 0 else \
            -((-g * o._GYR_HI << 5) + ((-g * o._GYR_LO >> 9) + 1 >> 1))
        assert p == fx.mul(g, o._GYR_Q30, 10), g


def test_orientation_rate_is_the_fx_mul_form():
    # the bias-corrected rate Orientation.update computes (inlined) equals the primitive form
    from shared.aslac import orientation as o
    from shared.aslac.settings import Gains, Settings
    s = Settings()
    gn = Gains()
    gn.update(s, 10000)
    ori = o.Orientation(s)
    rng = random.Random(14)
    raw = [2049, 0, 0, 0, 0, 0, 0, 0, 0]
    for k in range(400):
        raw[1] = k & 1
        for i in range(3, 6):
            raw[i] = rng.choice((rng.randint(-300, 300), rng.randint(-32768, 32767)))
        b = list(ori.bias)
        rest = ori.rest_us
        ori.update(raw, 0, False, gn, False)
        if ori.rest_us == 0 and rest == 0:        # no rest update of the bias before the rate
            want = [fx.mul(raw[3 + i], o._GYR_Q30, 10) - rshift(b[i], 6) for i in range(3)]
            assert ori.w == want, (raw, b)
