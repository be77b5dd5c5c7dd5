"""Foot contact that survives a dead or stuck FSR (issue 8, issue 4 "Bad input"), float and fixed.

A simulated walk (host.sim: 3 s standing, then 20 s at 1.3 m/s, 100 Hz) gets its heel FSR
zeroed (an open wire reads 0 V, as an unloaded FSR does) or held at full scale (a short) from
6 s on. Both detectors (host/reference/contact.py, shared/aslac/contact.py) leave a sensor out
after 3 gait cycles of the other sensors in which it never loaded (dead) or never unloaded
(stuck): the evidence time is 3 strides plus the part stride in which the fault starts, under
4.5 s at this stride (1.1 s). Then foot flat is lateral midfoot AND (met 1 or hallux), flag
2048 FSR_DEGRADED is set in both engines, and the fix resumes. "Without the fallback" is the
float reference with bad_stances too large to ever trigger (the behaviour before).

Measured (float / fixed the same to 0.003 m/s; horizontal velocity error vs truth after the
fault starts, aligned by host.evaluate): fault-free 0.064 m/s RMS; heel zeroed 0.058 RMS, max
0.094 from 11 s on, without the fallback 0.59 RMS (no fix at all, 1.0 m/s max); heel shorted
0.33 RMS (the heel-rise fixes before detection hurt), max 0.31 from 11 s, without 0.69 RMS.
"""
import functools

import numpy as np
import pytest

from host.reference import contact, pipeline
from tests.estimate_common import edited, horizontal_error, run_engine, simulated

FAULT_S = 6.0
EVIDENCE_S = 4.5        # 3 cycles of the others + the cycle the fault starts in, 1.1 s strides
FSR_DEGRADED = 2048     # pipeline / step flag
FIX = 1


@functools.lru_cache(maxsize=1)
def _walk():
    from host.sim import gait_plan
    seg = gait_plan.Segment
    return simulated([seg("stand", 3.0), seg("walk", 20.0, speed_m_s=1.3)], 3, 5)


def _faulty(rec, value, until_s=None):
    end = until_s if until_s is not None else np.inf

    def edit(cols, t):
        cols["fsr_heel"][(t >= FAULT_S) & (t < end)] = value
    return edited(rec, "heel_fault", edit)


def _no_fallback(monkeypatch):
    """The float reference as before: a dead sensor is never left out."""
    plain = contact.detect_contact
    monkeypatch.setattr(contact, "detect_contact", functools.partial(
        plain, params=contact.ContactParams(bad_stances=10 ** 9)))


@pytest.fixture(scope="module")
def runs():
    rec, truth = _walk()
    out = {}
    for name, r in (("clean", rec), ("dead", _faulty(rec, 0.0)), ("short", _faulty(rec, 1.0))):
        for engine in ("float", "fixed"):
            out[name, engine] = run_engine(r, engine)
    return out


def test_fault_free_walk_sees_no_bad_sensor():
    rec, _ = _walk()
    t = rec.t - rec.t[0]
    res = contact.detect_contact(rec.fsr, rec.rate_hz, static_mask=t < 3.0, t=rec.t)
    before = contact.detect_contact(rec.fsr, rec.rate_hz, static_mask=t < 3.0, t=rec.t,
                                    params=contact.ContactParams(bad_stances=10 ** 9))
    assert not res.bad.any()
    assert not np.any(res.flags & (contact.FSR_DEAD | contact.FSR_STUCK))
    assert np.array_equal(res.flat, before.flat) and np.array_equal(res.phase, before.phase)


@pytest.mark.parametrize("engine", ["float", "fixed"])
@pytest.mark.parametrize("fault", ["dead", "short"])
def test_heel_fault_is_flagged_and_fixes_resume(runs, engine, fault):
    rec, _ = _walk()
    t = rec.t - rec.t[0]
    flags = np.asarray(runs[fault, engine]["flags"]).astype(int)
    deg = np.flatnonzero(flags & FSR_DEGRADED)
    assert len(deg) and not np.any(flags[t < FAULT_S] & FSR_DEGRADED)
    t_deg = t[deg[0]]
    assert FAULT_S + 2.0 < t_deg < FAULT_S + EVIDENCE_S, t_deg    # >= 2 strides of evidence
    assert np.all(flags[t >= t_deg] & FSR_DEGRADED)               # held while the fault lasts
    fixes = (flags & FIX) != 0
    late = t > t_deg
    clean = (np.asarray(runs["clean", engine]["flags"]).astype(int) & FIX) != 0
    # one fix run per stride again, about as many fix samples as without the fault (measured
    # 0.93-1.2 x: the midfoot lets go later than the heel)
    assert 0.6 * clean[late].sum() < fixes[late].sum() < 1.6 * clean[late].sum()
    gaps = np.diff(t[late & fixes]).max()
    clean_gaps = np.diff(t[late & clean]).max()                   # 1.42 s: the last stride
    assert gaps < clean_gaps + 0.3, (gaps, clean_gaps)            # no stride without a fix
    assert not np.any(np.asarray(runs["clean", engine]["flags"]).astype(int) & FSR_DEGRADED)


# without the fallback: a dead heel gives no foot flat at all (no fix, > 0.45 m/s); a shorted one
# makes every forefoot load a "foot flat" with the ankle moving: measured 0.265 m/s against 0.255
# with the fallback. The filter itself discounts most of those wrong fixes (the innovation-scaled
# fix noise and the Huber weight; with the declared noise believed it was > 0.45, with the noise
# scaling alone 0.368), so the fallback's gain there is small but must not be a loss.
@pytest.mark.parametrize("fault,rms_max,late_max,without_min,factor",
                         [("dead", 0.10, 0.15, 0.45, 1.8), ("short", 0.45, 0.45, 0.25, 1.0)])
def test_velocity_stays_bounded_and_is_worse_without_the_fallback(runs, monkeypatch, fault,
                                                                  rms_max, late_max,
                                                                  without_min, factor):
    rec, truth = _walk()
    errs = {}
    for engine in ("float", "fixed"):
        tt, e = horizontal_error(runs[fault, engine], truth)
        after = tt > FAULT_S
        errs[engine] = float(np.sqrt(np.mean(e[after] ** 2)))
        assert errs[engine] < rms_max, (engine, errs[engine])
        assert e[tt > FAULT_S + 5.0].max() < late_max, (engine, e[tt > FAULT_S + 5.0].max())
    assert abs(errs["float"] - errs["fixed"]) < 0.01
    _no_fallback(monkeypatch)
    tt, e = horizontal_error(pipeline.run(_faulty(rec, 0.0 if fault == "dead" else 1.0)), truth)
    without = float(np.sqrt(np.mean(e[tt > FAULT_S] ** 2)))
    assert without > without_min and without > factor * errs["float"], (without, errs["float"])


def test_fixed_matches_float(runs):
    for name in ("clean", "dead", "short"):
        f, x = runs[name, "float"], runs[name, "fixed"]
        dv = np.stack([np.asarray(f[k]) - np.asarray(x[k]) for k in ("vx", "vy", "vz")], 1)
        assert np.sqrt(np.mean(np.sum(dv ** 2, axis=1))) < 0.01, name
        ff = np.asarray(f["flags"]).astype(int) & FSR_DEGRADED
        xf = np.asarray(x["flags"]).astype(int) & FSR_DEGRADED
        assert np.array_equal(ff, xf), name
        assert np.mean(np.asarray(f["contact"]) == np.asarray(x["contact"])) > 0.995, name


@pytest.mark.parametrize("engine", ["float", "fixed"])
def test_normal_definition_again_at_the_first_heel_load(engine):
    rec, _ = _walk()
    t = rec.t - rec.t[0]
    back_s = 14.0
    r = _faulty(rec, 0.0, until_s=back_s)
    flags = np.asarray(run_engine(r, engine)["flags"]).astype(int)
    res = contact.detect_contact(r.fsr, rec.rate_hz, static_mask=t < 3.0, t=rec.t)
    first_load = t[np.flatnonzero(res.loaded[:, 0] & (t >= back_s))[0]]
    assert first_load < back_s + 1.2                 # the heel loads within one stride
    deg = (flags & FSR_DEGRADED) != 0
    assert deg[(t > back_s - 1.0) & (t < first_load)].all()
    assert not deg[t >= first_load].any()
    # from then on the contact is the fault-free one (the heel's thresholds were kept)
    clean = contact.detect_contact(rec.fsr, rec.rate_hz, static_mask=t < 3.0, t=rec.t)
    after = t >= first_load + 0.1
    assert np.mean(res.flat[after] == clean.flat[after]) > 0.99
