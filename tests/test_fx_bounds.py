"""No intermediate of shared.fx* leaves MicroPython's small-int range (-2^30 .. 2^30-1).

Inputs are `Checked` ints: every arithmetic result derived from them is checked and
stays `Checked`, so the sweep below sees every intermediate the code computes from its
inputs (constants alone cannot overflow). Inputs are driven to the documented limits
of each function, plus random values inside them. The VM test (test_fx_vm.py) checks
the same extremes under heap_lock(), where a big int would raise MemoryError."""
import itertools
import random

from shared import fx, fx_quat28 as Q, fx_trig as T, fx_vec as V, fx_quat as QV

LO, HI = -(1 << 30), (1 << 30) - 1
LIM = fx.SMALL_MAX
PEAK = [0]


class Overflow(AssertionError):
    pass


def _ck(v):
    if type(v) is bool:
        return v
    if not LO <= v <= HI:
        raise Overflow("intermediate %d outside the small-int range" % v)
    if abs(v) > PEAK[0]:
        PEAK[0] = abs(v)
    return Checked(v)


class Checked(int):
    def __neg__(self):
        return _ck(-int(self))

    def __pos__(self):
        return self

    def __abs__(self):
        return _ck(abs(int(self)))

    def __invert__(self):
        return _ck(~int(self))


def _binop(name):
    op = getattr(int, "__%s__" % name)
    rop = getattr(int, "__r%s__" % name)
    setattr(Checked, "__%s__" % name, lambda a, b: _ck(op(int(a), int(b))) if isinstance(b, int) else NotImplemented)
    setattr(Checked, "__r%s__" % name, lambda a, b: _ck(rop(int(a), int(b))) if isinstance(b, int) else NotImplemented)


for _name in ("add", "sub", "mul", "floordiv", "mod", "lshift", "rshift", "and", "or", "xor"):
    _binop(_name)


def C(*vals):
    return [Checked(v) for v in vals]


EDGE = [0, 1, -1, 0x7FFF, -0x7FFF, 0x8000, -0x8000, 0xFFFF, 1 << 29, -(1 << 29), LIM - 1, LIM, -LIM]


def test_checked_ints_catch_an_overflow():
    try:
        Checked(1 << 20) * 1024
    except Overflow:
        pass
    else:
        raise AssertionError("overflow not caught")
    assert 5 - Checked(3) == 2 and isinstance(5 - Checked(3), Checked)


def test_scalar_functions_at_the_extremes():
    for a, b in itertools.product(EDGE, EDGE):
        for n in (0, 1, 14, 15, 16, 29, 30):
            fx.mul(*C(a, b), n)
            fx.rshift(Checked(a), n)
            fx.lshift(Checked(a), n)
            fx.div(*C(a, b), n)
        fx.recip(Checked(a), 30)
        T.atan2_turn16(*C(a, b))
    for x in EDGE + [32767 ** 2, 32767 ** 2 + 1, 16384 ** 2 - 1]:
        if x >= 0:
            fx.isqrt(Checked(x))
            fx.isqrt_round(Checked(x))
        T.sin14(Checked(x))
        T.cos14(Checked(x))
        T.rad_q30_to_turn16(Checked(x))
    for x in (0, 1, 16384, 65535, 65536, LIM):
        fx.sqrt_q14(Checked(x))
    for a in (0, 1, 1 << 29, LIM - 1, LIM):
        for d in (0, 1, -1, 1 << 29, -(1 << 29), (1 << 29) - 1):
            fx.wrap_add(*C(a, d))
        for b in (0, 1, 1 << 29, LIM):
            fx.wrap_diff(*C(a, b))
    for a, b in itertools.product((32767, -32767, 16384, -16384), (32767, -32767, 65535, -65535)):
        if abs(a * b) <= LIM:
            fx.mul_q14(*C(a, b))


def test_scalar_functions_random():
    rnd = random.Random(5)
    for _ in range(3000):
        a = rnd.randint(-LIM, LIM) >> rnd.randint(0, 30)
        b = rnd.randint(-LIM, LIM) >> rnd.randint(0, 30)
        n = rnd.randint(0, 30)
        fx.mul(*C(a, b), n)
        fx.div(*C(a, b), n)
        T.atan2_turn16(*C(a, b))
    for a in range(0, 65536, 7):
        T.sin14(Checked(a))


def test_vector_functions_at_their_limits():
    out3, out4, m = [0] * 3, [0] * 4, [0] * 9
    ext = [LIM, -LIM, 0x8000, 0x7FFF, 1, 0]
    for v in itertools.product(ext, repeat=3):
        V.normalize3_into(out3, C(*v))
        V.norm3(*C(*v))
    for q in itertools.product(ext, repeat=4):
        QV.qnormalize_into(out4, C(*q))
    # Q14 quaternions of norm up to the documented limits, int16 vectors at full scale
    h = 16384
    quats = [[h, 0, 0, 0], [-h, 0, 0, 0], [8192, 8192, 8192, 8192], [11585, 11585, 0, 0],
             [16548, 0, 0, 0], [8275, -8275, 8275, -8275]]  # the last two are |q| = 1.01
    vecs = [list(v) for v in itertools.product((32767, -32767), repeat=3)]
    wide = [list(v) for v in itertools.product((1 << 28, -(1 << 28)), repeat=3)]
    for q in quats:
        QV.qmatrix_into(m, C(*q))
        mc = C(*m)
        for v in vecs:
            V.mrotate_into(out3, mc, C(*v))
            V.mrotate_t_into(out3, mc, C(*v))
            QV.qrotate_into(out3, C(*q), C(*v))
            QV.qrotate_inv_into(out3, C(*q), C(*v))
        for v in wide:
            V.mrotate_wide_into(out3, mc, C(*v))
    # qmul and qrenorm at |q| = 1.99 and 1.4 (their limits)
    big = [16303 * 2, 0, 0, 0]
    QV.qmul_into(out4, C(*big), C(*big))
    QV.qmul_into(out4, C(16303, 16303, 16303, 16303), C(16303, -16303, 16303, -16303))
    for q in ([22937, 0, 0, 0], [11468, 11468, 11468, 11468], [0, 0, 0, 0], [16384, 100, -100, 5]):
        QV.qrenorm_into(out4, C(*q))
    for t in itertools.product((LIM, -LIM, 1 << 29, 0, 12345), repeat=3):
        QV.qdelta_into(out4, *C(*t))


def test_vector_functions_random():
    rnd = random.Random(9)
    out3, out4, m = [0] * 3, [0] * 4, [0] * 9
    for _ in range(1500):
        v = [rnd.randint(-LIM, LIM) >> rnd.randint(0, 30) for _ in range(4)]
        V.normalize3_into(out3, C(*v[:3]))
        QV.qnormalize_into(out4, C(*v))
        q = list(out4)
        QV.qmatrix_into(m, C(*q))
        QV.qrotate_into(out3, C(*q), C(*[rnd.randint(-32767, 32767) for _ in range(3)]))
        V.mrotate_wide_into(out3, C(*m), C(*[rnd.randint(-(1 << 28), 1 << 28) for _ in range(3)]))
        QV.qmul_into(out4, C(*q), C(*q))
        QV.qrenorm_into(out4, C(*out4))
        QV.qdelta_into(out4, *C(*[rnd.randint(-LIM, LIM) >> rnd.randint(0, 30) for _ in range(3)]))


def test_q28_functions_at_their_limits():
    out = [0] * 4
    one = 1 << 28
    lim19 = one * 19 // 10  # |q| = 1.9, the documented limit
    half = lim19 // 2
    quats = [[one, 0, 0, 0], [-one, 0, 0, 0], [lim19, 0, 0, 0], [half, half, half, half],
             [half, -half, half, -half], [0, 0, 0, -lim19]]
    for p in quats:
        for q in quats:
            Q.q28_mul_into(out, C(*p), C(*q))
        Q.q28_renorm_into(out, C(*p))
        Q.q28_to_q14_into(out, C(*p))
    unit = [[one, 0, 0, 0], [one // 2] * 4, [0, 0, -one, 0]]
    for q in unit:
        for t in itertools.product((LIM, -LIM, 1 << 29, 0), repeat=3):
            Q.q28_integrate_into(out, C(*q), *C(*t))
    ext = [LIM, -LIM, 1 << 27, (1 << 27) - 1, 1, 0]
    for q in itertools.product(ext, repeat=4):
        Q.q28_normalize_into(out, C(*q))
    Q.q28_from_q14_into(out, C(32767, -32768, 16384, 0))
    rnd = random.Random(28)
    for _ in range(500):
        q = [rnd.randint(-LIM, LIM) >> rnd.randint(0, 30) for _ in range(4)]
        Q.q28_normalize_into(out, C(*q))
        Q.q28_integrate_into(out, C(*out), *C(*[rnd.randint(-LIM, LIM) >> rnd.randint(0, 30) for _ in range(3)]))
        Q.q28_renorm_into(out, C(*out))


def test_the_sweep_reaches_near_the_limit():
    # The sweep is only meaningful if it drives intermediates close to 2^30.
    test_vector_functions_at_their_limits()
    test_scalar_functions_at_the_extremes()
    assert PEAK[0] > (1 << 29), PEAK[0]
