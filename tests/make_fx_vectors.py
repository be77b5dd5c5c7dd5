"""Generate the fixed-point golden files: tests/portable/fx_vectors.json and fx_sweeps.json.

    .venv/bin/python -m tests.make_fx_vectors          # rewrite the file
    .venv/bin/python -m tests.make_fx_vectors --check  # exit 1 if it is stale

Inputs are edge values and seeded random draws inside each function's documented
range; expected outputs are what shared.fx* computes under CPython. The portable test
tests/portable/test_fx_vectors.py replays every case in CPython and in the MicroPython
VM, so both must agree bit for bit. tests/test_fx_vectors_fresh.py keeps the file in
step with this script; the exact-reference tests (tests/test_fx*.py) keep the values
right. Each line of the file is one case: [function, args, expected], where for an
`_into` function args omit the output list and expected is [out, return value].
fx_sweeps.json holds the checksums of the dense sweeps in tests/portable/test_fx_sweeps.py.
"""
import argparse
import json
import os
import random
import sys

from shared import fx, fx_quat, fx_quat28, fx_trig, fx_vec
from tests.portable import test_fx_sweeps

PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "portable", "fx_vectors.json")
SWEEPS_PATH = os.path.join(os.path.dirname(PATH), "fx_sweeps.json")
LIM = fx.SMALL_MAX
EDGE = [0, 1, -1, 0x7FFF, -0x8000, 0x8000, 46341, 1 << 29, -(1 << 29), LIM, -LIM]

SCALAR = {"mul": fx.mul, "mul_q14": fx.mul_q14, "div": fx.div, "recip": fx.recip,
          "rshift": fx.rshift, "lshift": fx.lshift, "sat16": fx.sat16, "wrap_add": fx.wrap_add,
          "wrap_diff": fx.wrap_diff, "isqrt": fx.isqrt,
          "isqrt_round": fx.isqrt_round, "sqrt_q14": fx.sqrt_q14, "sin14": fx_trig.sin14,
          "cos14": fx_trig.cos14, "atan2_turn16": fx_trig.atan2_turn16,
          "rad_q30_to_turn16": fx_trig.rad_q30_to_turn16, "norm3": fx_vec.norm3}
INTO = {"normalize3_into": (fx_vec.normalize3_into, 3), "qnormalize_into": (fx_quat.qnormalize_into, 4),
        "qrenorm_into": (fx_quat.qrenorm_into, 4), "qmul_into": (fx_quat.qmul_into, 4),
        "qconj_into": (fx_quat.qconj_into, 4), "qmatrix_into": (fx_quat.qmatrix_into, 9),
        "mrotate_into": (fx_vec.mrotate_into, 3), "mrotate_t_into": (fx_vec.mrotate_t_into, 3),
        "mrotate_wide_into": (fx_vec.mrotate_wide_into, 3), "qrotate_into": (fx_quat.qrotate_into, 3),
        "qrotate_inv_into": (fx_quat.qrotate_inv_into, 3), "qdelta_into": (fx_quat.qdelta_into, 4),
        "q28_mul_into": (fx_quat28.q28_mul_into, 4), "q28_integrate_into": (fx_quat28.q28_integrate_into, 4),
        "q28_renorm_into": (fx_quat28.q28_renorm_into, 4), "q28_normalize_into": (fx_quat28.q28_normalize_into, 4),
        "q28_to_q14_into": (fx_quat28.q28_to_q14_into, 4), "q28_from_q14_into": (fx_quat28.q28_from_q14_into, 4)}


def _unit_q(rnd):
    while True:
        q = [rnd.gauss(0, 1) for _ in range(4)]
        n = sum(c * c for c in q) ** 0.5
        if n > 1e-3:
            return [int(round(c / n * 16384)) for c in q]


def _wide(rnd):
    return rnd.randint(-LIM, LIM) >> rnd.randint(0, 30)


def build():
    rnd = random.Random(20261213)
    cases = []

    def scalar(name, *args):
        cases.append([name, list(args), SCALAR[name](*args)])

    def into(name, *args):
        fn, size = INTO[name]
        out = [0] * size
        ret = fn(out, *args)
        cases.append([name, list(args), [out, ret]])

    for a in EDGE:
        for b in (1, -0x7FFF, 0x8000, LIM):
            scalar("mul", a, b, 14)
    for _ in range(40):
        scalar("mul", _wide(rnd), _wide(rnd), rnd.randint(0, 30))
    for _ in range(10):
        scalar("mul_q14", rnd.randint(-32767, 32767), rnd.randint(-32767, 32767))
    for a in EDGE:
        scalar("div", a, 3, 14)
        scalar("div", a, -LIM, 30)
    scalar("div", 5, 0, 14)
    for _ in range(30):
        scalar("div", _wide(rnd), _wide(rnd) or 1, rnd.randint(0, 30))
    for x in (1, -3, 16384, 12345, -1 << 20, LIM, 0):
        scalar("recip", x, 28)
    for x in EDGE:
        scalar("rshift", x, 1)
        scalar("rshift", x, 14)
        scalar("lshift", x, 3)
    for x in (40000, -40000, 123):
        scalar("sat16", x)
    for a, d in ((LIM, 1), (LIM, 1 << 29), (0, -1), (0, -(1 << 29)), (12345, 678)):
        scalar("wrap_add", a, d)
        scalar("wrap_diff", a, d & LIM)
    for x in [0, 1, 2, 3, 15, 16, 17, 32767 ** 2, LIM] + [rnd.randint(0, LIM) for _ in range(10)]:
        scalar("isqrt", x)
        scalar("isqrt_round", x)
    for x in (0, 1, 4096, 16384, 40000, 65535):
        scalar("sqrt_q14", x)
    for a in [0, 16384, -16384, 32768, 8192, 65535, LIM, -LIM] + [rnd.randint(-LIM, LIM) for _ in range(22)]:
        scalar("sin14", a)
        scalar("cos14", a)
    for y, x in [(0, 0), (0, -5), (7, 7), (LIM, -LIM), (-1, LIM)] + [(_wide(rnd), _wide(rnd)) for _ in range(35)]:
        scalar("atan2_turn16", y, x)
    for r in (0, 1 << 29, -LIM, LIM, 987654321):
        scalar("rad_q30_to_turn16", r)
    for v in ([3, 4, 0], [LIM, LIM, LIM], [0, 0, 0]) + tuple([_wide(rnd) for _ in range(3)] for _ in range(12)):
        scalar("norm3", *v)
        into("normalize3_into", v)
    for q in ([0, 0, 0, 0], [1, 0, 0, 0], [LIM, -LIM, 5, 0]) + tuple([_wide(rnd) for _ in range(4)] for _ in range(12)):
        into("qnormalize_into", q)
    for _ in range(10):
        q = [c + rnd.randint(-8, 8) for c in _unit_q(rnd)]
        into("qrenorm_into", q)
    for _ in range(15):
        into("qmul_into", _unit_q(rnd), _unit_q(rnd))
    into("qconj_into", [1, -2, 3, -4])
    for _ in range(10):
        q = _unit_q(rnd)
        into("qmatrix_into", q)
        m = [0] * 9
        fx_quat.qmatrix_into(m, q)
        v = [rnd.randint(-32767, 32767) for _ in range(3)]
        into("mrotate_into", m, v)
        into("mrotate_t_into", m, v)
        into("mrotate_wide_into", m, [rnd.randint(-(1 << 28), 1 << 28) for _ in range(3)])
        into("qrotate_into", q, v)
        into("qrotate_inv_into", q, v)
    for t in [(0, 0, 0), (LIM, -LIM, LIM), (1 << 29, 0, 0)] + [
            tuple(rnd.randint(-(1 << 29), 1 << 29) >> rnd.randint(0, 20) for _ in range(3)) for _ in range(12)]:
        into("qdelta_into", *t)
    for _ in range(8):
        p = [c << 14 for c in _unit_q(rnd)]
        q = [c << 14 for c in _unit_q(rnd)]
        into("q28_mul_into", p, q)
        into("q28_renorm_into", [c + rnd.randint(-9999, 9999) for c in p])
        into("q28_to_q14_into", q)
        into("q28_from_q14_into", _unit_q(rnd))
        into("q28_integrate_into", p, *[rnd.randint(-(1 << 29), 1 << 29) >> rnd.randint(0, 20) for _ in range(3)])
    for q in ([0, 0, 0, 0], [3, 4, 0, 0], [LIM, -LIM, LIM, 1]) + tuple([_wide(rnd) for _ in range(4)] for _ in range(7)):
        into("q28_normalize_into", q)
    into("q28_integrate_into", [1 << 28, 0, 0, 0], LIM, -LIM, LIM)
    return cases


def dumps(cases):
    return "[\n" + ",\n".join(json.dumps(c, separators=(",", ":")) for c in cases) + "\n]\n"


def sweeps_text():
    sums = {name: fn() for name, fn in sorted(test_fx_sweeps.SWEEPS.items())}
    return json.dumps(sums, indent=1, sort_keys=True) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true", help="exit 1 when the file differs from a fresh build")
    args = ap.parse_args(argv)
    text = dumps(build())
    sweeps = sweeps_text()
    if args.check:
        with open(PATH) as f:
            same = f.read() == text
        with open(SWEEPS_PATH) as f:
            same = same and f.read() == sweeps
        print("fx golden files are %s" % ("up to date" if same else "STALE: rerun tests/make_fx_vectors.py"))
        return 0 if same else 1
    with open(PATH, "w") as f:
        f.write(text)
    with open(SWEEPS_PATH, "w") as f:
        f.write(sweeps)
    print("wrote %d cases to %s and %d sweep checksums to %s"
          % (text.count("\n") - 2, PATH, len(test_fx_sweeps.SWEEPS), SWEEPS_PATH))
    return 0


if __name__ == "__main__":
    sys.exit(main())
