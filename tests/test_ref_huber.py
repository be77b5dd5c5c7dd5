"""The Huber-weighted kinematic fixes (FilterParams.huber_sigma, settings huber_q8): a fix sample
far off (soft tissue ringing after an impact: on the simulated jog the samples the weight
discounts are 0.17-0.23 m/s off against 0.02 for the rest) pulls the velocity far less, Gaussian
fixes are treated as before, and the board's integer filter weighs them as the float reference.

Input: the walker of tests/test_fixed_velocity.py (1.2 m/s with a stride ripple, 2 cm/s fix
noise, a 0.25 m/s^2 acceleration error along x) with a running stride's short foot flat, 60 ms
once a second, whose third sample is 0.2 m/s off along x and y (random signs: 3-5 sigma, inside
the 6-sigma gate, which rejects larger ones outright); the 7-state filter on the running pelvis
of tests/test_ref_error_state.py with the same flats. Once the filter has settled within a flat
an outlier moves it most: the innovation spread is small and the plain update takes it in full.
"""
import numpy as np

from host.reference import velocity as fvel
from tests.test_fixed_velocity import _inputs, _run_fixed


def _inputs_short_flats(flat_s=0.06):
    t, a, z, zvar, fix, v = _inputs()
    fix = (t < 2.0) | ((t % 1.0) < flat_s - 1e-9)
    return t, a, z, zvar, fix, v


def _outliers(z, fix, t, size=0.2, seed=5):
    """z with the third sample of every foot flat after the standing start `size` m/s off
    along x and y (random signs)."""
    rng = np.random.default_rng(seed)
    z = z.copy()
    onset = np.flatnonzero(fix[1:] & ~fix[:-1]) + 1
    bad = onset[t[onset] > 2.5] + 2
    z[bad, 0] += size * rng.choice([-1.0, 1.0], len(bad))
    z[bad, 1] += size * rng.choice([-1.0, 1.0], len(bad))
    return z, bad


def _rms(v, truth, t):
    m = t > 2.5
    return float(np.sqrt(np.mean((v[m] - truth[m])[:, :2] ** 2)))


def _damage(run, z, zo, v, t):
    """(RMS error on the clean fixes, extra RMS error the outliers add), m/s."""
    clean = _rms(run(z), v, t)
    return clean, _rms(run(zo), v, t) - clean


def test_outlying_fixes_pull_less_and_gaussian_ones_as_before():
    t, a, z, zvar, fix, v = _inputs_short_flats()
    zo, bad = _outliers(z, fix, t)
    out = {}
    for c in (0.0, 2.0):
        p = fvel.FilterParams(bias_mode="state", huber_sigma=c)
        out[c] = _damage(lambda zz: fvel.run_filter(t, a, zz, zvar, fix, p).v, z, zo, v, t)
    # Gaussian fixes: the same error (measured 0.01105 / 0.01106 m/s)
    assert abs(out[2.0][0] - out[0.0][0]) < 0.02 * out[0.0][0], out
    # the outliers' damage: measured 0.026 -> 0.007 m/s
    assert out[0.0][1] > out[0.0][0] and out[2.0][1] < 0.4 * out[0.0][1], out
    # at an outlier the Huber step is bounded by 2 sigma of the innovation spread
    log = fvel.run_filter(t, a, zo, zvar, fix, fvel.FilterParams(bias_mode="state",
                                                                 huber_sigma=2.0))
    for k in bad[:20]:
        S = log.Pp[k, 0, 0] + zvar[k, 0]
        assert abs(log.v[k, 0] - log.vp[k, 0]) <= 2.0 * np.sqrt(S) + 1e-9


def test_7_state_filter_discounts_outlying_fixes():
    from host.reference import error_state as ES
    from tests.test_ref_error_state import _run
    t, a, z, zv, fix, R, f, v = _run(seconds=40.0, seed=7, z_sigma=0.03, flat_s=0.06)
    zo, _ = _outliers(z, fix, t)
    out = {}
    for c in (0.0, 2.0):
        p = fvel.FilterParams(bias_mode="state", huber_sigma=c)
        out[c] = _damage(lambda zz: ES.run_filter(t, a, zz, zv, fix, R, f, p).v, z, zo, v, t)
    assert abs(out[2.0][0] - out[0.0][0]) < 0.02 * out[0.0][0], out
    assert out[2.0][1] < 0.7 * out[0.0][1], out               # measured 0.019 -> 0.011 m/s


def test_board_weighs_outliers_as_the_float_filter():
    t, a, z, zvar, fix, _ = _inputs_short_flats()
    zo, _ = _outliers(z, fix, t)
    from host.reference.pipeline import PipelineOptions
    log = fvel.run_filter(t, a, zo, zvar, fix,
                          fvel.FilterParams(bias_mode="state",
                                            huber_sigma=PipelineOptions().huber_sigma))
    v, b, _ = _run_fixed("state", t, a, zo, zvar, fix)
    assert np.sqrt(np.mean((v - log.v) ** 2)) < 5e-5          # 50 um/s RMS
    assert np.abs(b - log.b).max() < 5e-4                      # 0.5 mm/s^2
