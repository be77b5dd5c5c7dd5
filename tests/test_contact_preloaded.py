"""A preloaded insole: every FSR reads an offset when unloaded (a shoe laced tight on it, an
ADC divider that does not reach 0), float and fixed (host/reference/contact.py,
shared/aslac/contact.py).

No sensor then drops below its `off` threshold in swing, so none shows the others the gait and
the old offset rule (a sensor stuck loaded while another cycles) never fired: the foot read
"flat" in every swing and the fixes came from a swinging leg. Now a sensor loaded for stuck_s
while the shank turns faster than swing_rad_s takes that reading as its unloaded level: every
baseline is learnt in the first swing after the static start.

Simulated walk (host.sim: 3 s standing, then 12 s at 1.3 m/s), the insole mapped to
offset + gain * x with (0.10, 0.8) and (0.30, 0.6). Measured at the commit: the contact of both
preloads is the clean insole's from the first swing on (float and fixed identical); the
horizontal velocity error RMS from 8 s on 0.037 float / 0.030 fixed (clean 0.032), over the whole
walk 0.43 / 0.20 (clean 0.029): the first stance after the static start still reads flat through
its heel rise (no swing yet to learn from), the filter follows those fixes and needs some 4 s to
recover. Before this rule: 1.75 m/s RMS, 1.95 from 8 s on, the foot flat in every swing.
"""
import functools

import numpy as np
import pytest

from host.recording import FSR_NAMES
from host.reference import contact
from tests.estimate_common import edited, horizontal_error, run_engine, simulated

PRELOADS = ((0.10, 0.8), (0.30, 0.6))
LEARNT_S = 5.0          # after the first swing and one more stride
RECOVERED_S = 8.0       # the velocity after that first stance's wrong fixes


@functools.lru_cache(maxsize=1)
def _walk():
    from host.sim import gait_plan
    seg = gait_plan.Segment
    return simulated([seg("stand", 3.0), seg("walk", 12.0, speed_m_s=1.3)], 3, 5)


def _preloaded(rec, offset, gain):
    def edit(cols, t):
        for name in FSR_NAMES:
            cols[name] = np.clip(offset + gain * cols[name], 0.0, 1.0)
    return edited(rec, "preloaded", edit)


@pytest.fixture(scope="module")
def runs():
    rec, _ = _walk()
    return {(key, engine): run_engine(r, engine)
            for key, r in [("clean", rec)] + [(p, _preloaded(rec, *p)) for p in PRELOADS]
            for engine in ("float", "fixed")}


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


@pytest.mark.parametrize("preload", PRELOADS)
@pytest.mark.parametrize("engine", ("float", "fixed"))
def test_preloaded_insole_contact_matches_the_clean_one_after_the_first_swing(runs, preload,
                                                                              engine):
    rec, _ = _walk()
    late = (rec.t - rec.t[0]) > LEARNT_S
    got = np.asarray(runs[preload, engine]["contact"])
    ref = np.asarray(runs["clean", engine]["contact"])
    assert np.array_equal(got[late], ref[late])
    assert np.array_equal(got, np.asarray(runs[preload, "float"]["contact"]))   # fixed = float


@pytest.mark.parametrize("preload", PRELOADS)
@pytest.mark.parametrize("engine", ("float", "fixed"))
def test_preloaded_insole_velocity(runs, preload, engine):
    _, truth = _walk()
    t, e = horizontal_error(runs[preload, engine], truth)
    t0, e0 = horizontal_error(runs["clean", engine], truth)
    assert _rms(e0) < 0.05
    # recovered once the first stance's fixes are integrated out: as the clean insole
    assert _rms(e[t > RECOVERED_S]) < _rms(e0[t0 > RECOVERED_S]) + 0.015
    assert _rms(e) < 0.6                # that first stance (1.75 m/s RMS without the rule)


def test_preloaded_insole_baselines(runs):
    rec, _ = _walk()
    static = (rec.t - rec.t[0]) < rec.meta["static_s"]
    gyr = rec.imu["shank"]["gyr"]
    clean = contact.detect_contact(rec.fsr, rec.meta["rate_hz"], static_mask=static, t=rec.t,
                                   gyr_shank=gyr)
    for offset, gain in PRELOADS:
        res = contact.detect_contact(_preloaded(rec, offset, gain).fsr, rec.meta["rate_hz"],
                                     static_mask=static, t=rec.t, gyr_shank=gyr)
        np.testing.assert_allclose(res.baseline[-1], offset + gain * clean.baseline[-1],
                                   atol=0.005)
