"""Full-range bit identity: checksums of dense sweeps agree in CPython and MicroPython.

The golden vectors (test_fx_vectors.py) pin a few hundred cases; these sweeps run every
turn16 angle through sin/cos and dense grids through the other functions, folding the
results into a 24-bit checksum (small ints only). The expected sums live in
fx_sweeps.json, written by tests/make_fx_vectors.py from the CPython run."""
import json

from shared import fx, fx_quat, fx_quat28, fx_trig, fx_vec

LIM = fx.SMALL_MAX
GRID = (0, 1, 2, 3, 7, 100, 0x7FFF, 0x8000, 0x8001, 46340, 99991, 1 << 20, 12345678,
        1 << 29, (1 << 29) + 12345, LIM - 1, LIM)


def _fold(h, v):
    if v < 0:
        v = -v
        h ^= 0x5A5A5
    h = ((h << 5) + h + (v & 0x7FFF)) & 0xFFFFFF
    return ((h << 5) + h + (v >> 15)) & 0xFFFFFF


def sweep_sin_cos():
    h = 0
    for a in range(65536):
        h = _fold(h, fx_trig.sin14(a))
        h = _fold(h, fx_trig.cos14(a))
    return h


def sweep_atan2():
    h = 0
    for y in GRID:
        for x in GRID:
            for sy in (1, -1):
                for sx in (1, -1):
                    h = _fold(h, fx_trig.atan2_turn16(sy * y, sx * x))
    return h


def sweep_mul_div():
    h = 0
    for a in GRID:
        for b in GRID:
            for n in (0, 1, 14, 15, 16, 28, 30):
                h = _fold(h, fx.mul(a, -b, n))
                if b:
                    h = _fold(h, fx.div(-a, b, n))
    return h


def sweep_sqrt():
    h = 0
    for x in range(0, LIM, 1048573):  # 1024 values spread over the whole range
        h = _fold(h, fx.isqrt(x))
        h = _fold(h, fx.isqrt_round(x))
    for x in range(0, 65536, 61):
        h = _fold(h, fx.sqrt_q14(x))
    return h


def sweep_vectors():
    h = 0
    out3 = [0, 0, 0]
    out4 = [0, 0, 0, 0]
    q28 = [1 << 28, 0, 0, 0]
    for i in range(len(GRID)):
        for j in range(len(GRID)):
            v = [GRID[i], -GRID[j], GRID[(i + j) % len(GRID)]]
            h = _fold(h, fx_vec.normalize3_into(out3, v))
            for c in out3:
                h = _fold(h, c)
            fx_quat.qdelta_into(out4, v[0], v[1], v[2])
            for c in out4:
                h = _fold(h, c)
            fx_quat28.q28_integrate_into(q28, q28, v[0] >> 8, v[1] >> 8, v[2] >> 8)
            fx_quat28.q28_renorm_into(q28, q28)
    for c in q28:
        h = _fold(h, c)
    return h


SWEEPS = {"sin_cos": sweep_sin_cos, "atan2": sweep_atan2, "mul_div": sweep_mul_div,
          "sqrt": sweep_sqrt, "vectors": sweep_vectors}


def _expected():
    here = __file__.rsplit("/", 1)[0] if "/" in __file__ else "."
    with open(here + "/fx_sweeps.json") as f:
        return json.load(f)


def test_sweep_sin_cos():
    assert sweep_sin_cos() == _expected()["sin_cos"]


def test_sweep_atan2():
    assert sweep_atan2() == _expected()["atan2"]


def test_sweep_mul_div():
    assert sweep_mul_div() == _expected()["mul_div"]


def test_sweep_sqrt():
    assert sweep_sqrt() == _expected()["sqrt"]


def test_sweep_vectors():
    assert sweep_vectors() == _expected()["vectors"]


def test_fold_sees_sign_and_high_bits():
    assert _fold(0, 5) != _fold(0, -5)
    assert _fold(0, 1 << 20) != _fold(0, 1 << 21)
