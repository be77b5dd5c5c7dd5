"""Golden fixed-point vectors: CPython and MicroPython must reproduce them bit for bit.

fx_vectors.json (beside this file) is written by tests/make_fx_vectors.py; each case
is [function, args, expected]. For an `_into` function expected is [out, return]."""
import json

from shared import fx, fx_quat, fx_quat28, fx_trig, fx_vec

SCALAR = {"mul": fx.mul, "mul_q14": fx.mul_q14, "div": fx.div, "recip": fx.recip,
          "rshift": fx.rshift, "lshift": fx.lshift, "sat16": fx.sat16, "wrap_add": fx.wrap_add,
          "wrap_diff": fx.wrap_diff, "isqrt": fx.isqrt,
          "isqrt_round": fx.isqrt_round, "sqrt_q14": fx.sqrt_q14, "sin14": fx_trig.sin14,
          "cos14": fx_trig.cos14, "atan2_turn16": fx_trig.atan2_turn16,
          "rad_q30_to_turn16": fx_trig.rad_q30_to_turn16, "norm3": fx_vec.norm3}
INTO = {"normalize3_into": fx_vec.normalize3_into, "qnormalize_into": fx_quat.qnormalize_into,
        "qrenorm_into": fx_quat.qrenorm_into, "qmul_into": fx_quat.qmul_into,
        "qconj_into": fx_quat.qconj_into, "qmatrix_into": fx_quat.qmatrix_into,
        "mrotate_into": fx_vec.mrotate_into, "mrotate_t_into": fx_vec.mrotate_t_into,
        "mrotate_wide_into": fx_vec.mrotate_wide_into, "qrotate_into": fx_quat.qrotate_into,
        "qrotate_inv_into": fx_quat.qrotate_inv_into, "qdelta_into": fx_quat.qdelta_into,
        "q28_mul_into": fx_quat28.q28_mul_into, "q28_integrate_into": fx_quat28.q28_integrate_into,
        "q28_renorm_into": fx_quat28.q28_renorm_into, "q28_normalize_into": fx_quat28.q28_normalize_into,
        "q28_to_q14_into": fx_quat28.q28_to_q14_into, "q28_from_q14_into": fx_quat28.q28_from_q14_into}


def _load():
    here = __file__.rsplit("/", 1)[0] if "/" in __file__ else "."
    with open(here + "/fx_vectors.json") as f:
        return json.load(f)


def test_every_golden_vector_is_reproduced():
    cases = _load()
    assert len(cases) > 300
    bad = []
    seen = {}
    for name, args, want in cases:
        seen[name] = 1
        if name in SCALAR:
            got = SCALAR[name](*args)
        else:
            out = [0] * len(want[0])
            got = [out, INTO[name](out, *args)]
        if got != want:
            bad.append((name, args, want, got))
    assert not bad, "%d of %d differ, first: %r" % (len(bad), len(cases), bad[0])
    for name in SCALAR:
        assert name in seen, name
    for name in INTO:
        assert name in seen, name


def test_vectors_cover_the_extremes():
    lim = fx.SMALL_MAX
    found = 0
    for name, args, want in _load():
        if name == "mul" and lim in args:
            found += 1
    assert found >= 4
