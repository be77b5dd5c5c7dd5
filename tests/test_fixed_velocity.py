"""The integer velocity filter (shared/aslac/velocity.py) against the float reference's
run_filter on identical inputs, in both bias modes, and against the truth it should learn.

Input: a walker's horizontal velocity (1.2 m/s with a 0.3 m/s stride ripple, 1 s strides), the
root acceleration seen with a constant 0.25 m/s^2 error along x (a 1.5 deg tilt), and the
kinematic velocity (truth plus 2 cm/s noise) during a 0.35 s foot flat per stride."""
import math

import numpy as np
import pytest

from host.engines import params
from host.reference import velocity as fvel
from shared.aslac.settings import Gains, Settings
from shared.aslac.velocity import VelocityFilter

BIAS_X = 0.25


def _inputs(n=3000, dt=0.01, seed=3):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    v = np.zeros((n, 3))
    v[:, 0] = 1.2 + 0.3 * np.sin(2 * math.pi * t)
    v[:, 1] = 0.1 * np.sin(2 * math.pi * t + 0.3)
    v[:, 2] = 0.05 * np.sin(4 * math.pi * t)
    v[t < 2.0] = 0.0                                   # standing start
    a = np.gradient(v, t, axis=0)
    a[:, 0] += BIAS_X
    fix = (t < 2.0) | ((t % 1.0) < 0.35)
    z = v + rng.normal(0.0, 0.02, v.shape)
    zvar = np.full((n, 3), 0.03 ** 2)
    return t, a, z, zvar, fix, v


def _run_fixed(mode, t, a, z, zvar, fix):
    from host.reference.pipeline import PipelineOptions
    s = Settings(params.settings_values(100.0, PipelineOptions(bias_mode=mode)))
    vf = VelocityFilter(s)
    gn = Gains()
    out_v = np.zeros((len(t), 3))
    out_b = np.zeros((len(t), 3))
    au = [0, 0, 0]
    zu = [0, 0, 0]
    ru = [0, 0, 0]
    for k in range(len(t)):
        dt_us = int(round((t[k] - t[k - 1]) * 1e6)) if k else 0
        gn.update(s, dt_us)
        for i in range(3):
            au[i] = int(round(a[k, i] * 1e6))
            zu[i] = int(round(z[k, i] * 1e6))
            ru[i] = int(round(zvar[k, i] * 1e6 * 256))
        vf.predict(au, gn.dt_q30, 0)
        vf.update(bool(fix[k]), zu, ru, dt_us)
        out_v[k] = [x / 1e6 for x in vf.v]
        out_b[k] = [x / 1e6 for x in vf.b]
    return out_v, out_b, vf


@pytest.mark.parametrize("mode", ["state", "window"])
def test_integer_filter_equals_the_float_filter(mode):
    t, a, z, zvar, fix, _ = _inputs()
    from host.reference.pipeline import PipelineOptions
    huber = PipelineOptions().huber_sigma       # the default Huber weight, both sides
    log = fvel.run_filter(t, a, z, zvar, fix, fvel.FilterParams(bias_mode=mode, huber_sigma=huber))
    v, b, vf = _run_fixed(mode, t, a, z, zvar, fix)
    assert np.sqrt(np.mean((v - log.v) ** 2)) < 2e-5         # 20 um/s RMS (measured 2 um/s)
    assert np.abs(b - log.b).max() < 1e-4                     # 0.1 mm/s^2 (measured 0.015)
    if mode == "state":                                       # the covariances too
        pbb_float = log.P[-1, :, 2]
        pbb_fixed = np.array(vf.pbb) / 256.0 / 1e6
        assert np.allclose(pbb_fixed, pbb_float, rtol=1e-3), (pbb_fixed, pbb_float)
        pvv_fixed = np.array(vf.pvv) / 256.0 / 1e6
        assert np.allclose(pvv_fixed, log.P[-1, :, 0], rtol=1e-3)


def test_bias_state_learns_the_acceleration_error():
    t, a, z, zvar, fix, v_true = _inputs()
    v, b, vf = _run_fixed("state", t, a, z, zvar, fix)
    assert abs(b[-1, 0] - BIAS_X) < 0.03, b[-1]
    assert abs(b[-1, 1]) < 0.03 and abs(b[-1, 2]) < 0.03
    late = t > 15.0
    err = np.sqrt(np.mean((v[late] - v_true[late]) ** 2, axis=0))
    # an unlearnt 0.25 m/s^2 over a 0.65 s swing drifts by up to 0.16 m/s along x
    assert err[0] < 0.03, err
