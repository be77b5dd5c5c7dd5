"""Cost of the fixed-point primitives (shared.fx*) in the MicroPython VM on this machine.

Each figure is microseconds per call, measured with time.ticks_us over a loop of calls
in the WebAssembly VM (tools.mpvm), after a warm-up pass, minus the same loop calling
an empty function (5000 calls with --quick, 20000 otherwise; about 1 and 4 s).
They rank the primitives for the on-board filter's budget; board timings differ
(see docs/BENCHMARKS.md for the calibration against a board).
"""
from tools import mpvm

CODE = r"""
import time
from shared import fx, fx_quat28 as Q, fx_trig as T, fx_vec as V, fx_quat as QV
L = fx.SMALL_MAX
o3 = [0, 0, 0]
o4 = [0, 0, 0, 0]
m = [0] * 9
p = [11585, 11585, 0, 0]
p28 = [1 << 27, -(1 << 27), 1 << 27, 1 << 27]
v = [1234, -5678, 9000]
QV.qmatrix_into(m, p)
CASES = [
    ('empty', lambda: None),
    ('mul_small', lambda: fx.mul(1234, -5678, 14)),
    ('mul_split', lambda: fx.mul(L, -L, 30)),
    ('div', lambda: fx.div(12345, 678, 14)),
    ('isqrt', lambda: fx.isqrt(123456789)),
    ('sin14', lambda: T.sin14(12345)),
    ('atan2_turn16', lambda: T.atan2_turn16(-12345, 6789)),
    ('normalize3_into', lambda: V.normalize3_into(o3, v)),
    ('qmul_into', lambda: QV.qmul_into(o4, p, p)),
    ('qrenorm_into', lambda: QV.qrenorm_into(o4, p)),
    ('qdelta_into', lambda: QV.qdelta_into(o4, 1234567, -7654321, 3456789)),
    ('qrotate_into', lambda: QV.qrotate_into(o3, p, v)),
    ('mrotate_into', lambda: V.mrotate_into(o3, m, v)),
    ('q28_mul_into', lambda: Q.q28_mul_into(o4, p28, p28)),
    ('q28_integrate_into', lambda: Q.q28_integrate_into(o4, p28, 1234567, -7654321, 3456789)),
    ('q28_renorm_into', lambda: Q.q28_renorm_into(o4, p28)),
]
N = %d


def timed(f, n):
    t0 = time.ticks_us()
    for i in range(n):
        f()
    return time.ticks_diff(time.ticks_us(), t0) / n


for name, f in CASES:  # warm-up pass (the WebAssembly engine compiles hot code late)
    timed(f, N // 4)
base = 0
for name, f in CASES:
    dt = timed(f, N)
    if name == 'empty':
        base = dt
    else:
        print('@@', name, dt - base)
"""

_CACHE = {}
NAMES = ("mul_small", "mul_split", "div", "isqrt", "sin14", "atan2_turn16", "normalize3_into",
         "qmul_into", "qrenorm_into", "qdelta_into", "qrotate_into", "mrotate_into",
         "q28_mul_into", "q28_integrate_into", "q28_renorm_into")


def _measure(quick):
    if quick not in _CACHE:
        res = mpvm.run(CODE % (5000 if quick else 20000)).check()
        got = {}
        for line in res.stdout.splitlines():
            if line.startswith("@@ "):
                _, name, us = line.split()
                got[name] = round(float(us), 3)
        _CACHE[quick] = got
    return _CACHE[quick]


def _figure(name):
    return lambda quick: _measure(quick)[name]


MEASURES = [("fx_vm_us_" + n, _figure(n)) for n in NAMES]
