"""The fixed-point hot path allocates nothing in the real MicroPython VM.

Each function runs many times under micropython.heap_lock() (via the prelude's
locked_call) with inputs at their documented extremes: any allocation, including a
big int from an intermediate past 2^30, raises MemoryError there. A whole mixed loop
then runs unlocked with gc disabled and gc.mem_alloc() must not move."""
import pytest

CODE = r"""
import gc
from shared import fx, fx_quat28 as Q, fx_trig as T, fx_vec as V, fx_quat as QV
L = fx.SMALL_MAX
q = [16384, 0, 0, 0]
p = [11585, 11585, 0, 0]
o4 = [0, 0, 0, 0]
o3 = [0, 0, 0]
m = [0] * 9
v = [32767, -32767, 32767]
vw = [1 << 28, -(1 << 28), 1 << 28]
big = [L, -L, L, 5]
q28 = [1 << 28, 0, 0, 0]
p28 = [1 << 27, -(1 << 27), 1 << 27, 1 << 27]
QV.qmatrix_into(m, p)

CASES = [
    ('mul', lambda: fx.mul(L, -L, 30) ^ fx.mul(L, L, 15) ^ fx.mul(12345, 678, 0)),
    ('mul_q14', lambda: fx.mul_q14(32767, -32767)),
    ('div', lambda: fx.div(L, 3, 30) ^ fx.div(-L, 1 << 20, 14) ^ fx.div(1234, 77, 14) ^ fx.div(5, 0, 3)),
    ('recip', lambda: fx.recip(3, 28)),
    ('rshift', lambda: fx.rshift(L, 1) ^ fx.rshift(-L, 30)),
    ('lshift', lambda: fx.lshift(L, 5) ^ fx.lshift(-3, 7)),
    ('sat', lambda: fx.sat(L, -5, 5) ^ fx.sat16(-L)),
    ('wrap', lambda: fx.wrap_add(L, 1 << 29) ^ fx.wrap_add(0, -(1 << 29)) ^ fx.wrap_diff(0, L) ^ fx.wrap_diff(L, 0)),
    ('isqrt', lambda: fx.isqrt(L) ^ fx.isqrt_round(L - 7) ^ fx.sqrt_q14(65535)),
    ('sin14', lambda: T.sin14(L) ^ T.sin14(-12345)),
    ('cos14', lambda: T.cos14(-L)),
    ('atan2_turn16', lambda: T.atan2_turn16(L, -L) ^ T.atan2_turn16(-1, L) ^ T.atan2_turn16(0, 0)),
    ('rad_q30_to_turn16', lambda: T.rad_q30_to_turn16(-L)),
    ('norm3', lambda: V.norm3(L, L, -L) ^ V.norm3(3, 4, 0)),
    ('normalize3_into', lambda: V.normalize3_into(o3, big) ^ V.normalize3_into(o3, v)),
    ('qnormalize_into', lambda: QV.qnormalize_into(o4, big)),
    ('qrenorm_into', lambda: QV.qrenorm_into(o4, p)),
    ('qmul_into', lambda: QV.qmul_into(o4, p, p)),
    ('qconj_into', lambda: QV.qconj_into(o4, p)),
    ('qmatrix_into', lambda: QV.qmatrix_into(m, p)),
    ('mrotate_into', lambda: V.mrotate_into(o3, m, v)),
    ('mrotate_t_into', lambda: V.mrotate_t_into(o3, m, v)),
    ('mrotate_wide_into', lambda: V.mrotate_wide_into(o3, m, vw)),
    ('qrotate_into', lambda: QV.qrotate_into(o3, p, v)),
    ('qrotate_inv_into', lambda: QV.qrotate_inv_into(o3, p, v)),
    ('qdelta_into', lambda: QV.qdelta_into(o4, L, -L, L)),
    ('q28_mul_into', lambda: Q.q28_mul_into(o4, p28, p28)),
    ('q28_integrate_into', lambda: Q.q28_integrate_into(o4, p28, L, -L, 12345)),
    ('q28_renorm_into', lambda: Q.q28_renorm_into(o4, p28)),
    ('q28_normalize_into', lambda: Q.q28_normalize_into(o4, big)),
    ('q28_to_q14_into', lambda: Q.q28_to_q14_into(o4, p28)),
    ('q28_from_q14_into', lambda: Q.q28_from_q14_into(o4, p)),
]


def loop(f, n):
    for i in range(n):
        f()
    return 0


def mixed(n):
    acc = 0
    for i in range(n):
        acc ^= fx.mul(L, i, 30) ^ fx.div(i + 1, 7, 14) ^ T.sin14(i * 997) ^ T.atan2_turn16(i, 3 - i)
        QV.qdelta_into(o4, i << 16, -i << 12, 12345)
        QV.qmul_into(q, q, o4)
        QV.qrenorm_into(q, q)
        Q.q28_integrate_into(q28, q28, i << 10, 77, -i)
        Q.q28_renorm_into(q28, q28)
        QV.qmatrix_into(m, q)
        V.mrotate_into(o3, m, v)
        acc ^= V.normalize3_into(o3, o3)
    return acc


for name, f in CASES:
    f()
    r, e = locked_call(loop, f, 100)
    print('@@', name, e)
mixed(3)
r, e = locked_call(mixed, 300)
print('@@ mixed', e)
gc.collect()
gc.disable()
a0 = gc.mem_alloc()
mixed(300)
a1 = gc.mem_alloc()
gc.enable()
print('@@delta', a1 - a0)
"""

NAMES = ["mul", "mul_q14", "div", "recip", "rshift", "lshift", "sat", "wrap", "isqrt", "sin14", "cos14",
         "atan2_turn16", "rad_q30_to_turn16", "norm3", "normalize3_into", "qnormalize_into",
         "qrenorm_into", "qmul_into", "qconj_into", "qmatrix_into", "mrotate_into", "mrotate_t_into",
         "mrotate_wide_into", "qrotate_into", "qrotate_inv_into", "qdelta_into", "q28_mul_into", "q28_integrate_into",
         "q28_renorm_into", "q28_normalize_into", "q28_to_q14_into", "q28_from_q14_into", "mixed"]

_result = {}


def _run(vm):
    if "res" not in _result:
        _result["res"] = vm.run(CODE).check()
    return _result["res"]


@pytest.mark.parametrize("name", NAMES)
def test_runs_under_heap_lock(vm, name):
    res = _run(vm)
    lines = dict(line.split()[1:3] for line in res.stdout.splitlines()
                 if line.startswith("@@ ") and len(line.split()) == 3)
    assert name in lines, "no result for %s:\n%s" % (name, res.stdout[-2000:])
    assert lines[name] == "None", "%s allocated under heap_lock (%s)" % (name, lines[name])


def test_mixed_loop_moves_no_heap(vm):
    res = _run(vm)
    delta = [int(line.split()[1]) for line in res.stdout.splitlines() if line.startswith("@@delta")]
    assert delta == [0], res.stdout[-2000:]
