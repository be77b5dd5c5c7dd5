"""Dropped samples (issue 4 "Bad input: missing samples"): 5 % of the samples lost at random, as
a radio link drops packets, float and fixed.

A gap is flagged (GAP) and integrated through: the pelvis acceleration by the trapezoid between
its two ends, its error (up to half the change of a across the missing time) added to the
velocity variance; the orientation by the mean of both ends' rates. A gap up to short_gap_s
(0.1 s) no longer sends the orientation filter into its fast recovery (tau_acc 1 s for 4 s,
heading pulled onto the field for 10 s): at gait rates almost every dropped sample turned more
than its 2 deg, and that recovery, not the gap, moved the thigh by up to 40 deg from the
gapless run. Before this change the float reference also held the velocity over every gap.

Simulated jumps and walk (host.sim: 4 s standing, 3 jumps, a turn, 6 s walking back; 100 Hz),
5 % of the samples dropped at random. Measured at the commit (before in brackets): largest
rotation between the gapless and the dropped run's orientation pelvis 0.2 deg (5.8), thigh 3.4
(26.1), shank 1.4 (19.1); horizontal velocity error RMS gapless 0.083 m/s, dropped 0.078 both
engines (float 0.155, fixed 0.160). Scenario library, 5 % dropped, worst axis over 3 seeds:
jumpwalk float / fixed 0.068 / 0.068 (0.164 / 0.179; gapless 0.064), loop 0.059 / 0.059
(0.100 / 0.057; gapless 0.057).
"""
import functools

import numpy as np
import pytest

from host.reference import orientation
from host.reference.magcal import fit_hard_iron
from host.sim import gait_plan
from tests.estimate_common import edited, horizontal_error, run_engine, simulated

DROP = 0.05


@functools.lru_cache(maxsize=1)
def _recs():
    seg = gait_plan.Segment
    plan = [seg("stand", 4.0), seg("jump", 3 * 2.6, n=3, distance_m=0.9,
                                   extra={"flight_s": 0.38}),
            seg("stand", 0.6), seg("turn", 2.5, turn_rad=np.pi), seg("walk", 6.0, speed_m_s=1.2)]
    rec, truth = simulated(plan, 4, 6)
    keep = np.random.default_rng(0).random(len(rec.t)) > DROP
    keep[:5] = True
    return rec, edited(rec, "dropped", lambda cols, t: keep), keep, truth


@pytest.fixture(scope="module")
def runs():
    rec, dropped, _, _ = _recs()
    return {(name, eng): run_engine(r, eng)
            for name, r in (("clean", rec), ("dropped", dropped)) for eng in ("float", "fixed")}


def _err(cols, truth):
    """Horizontal velocity error RMS, m/s."""
    return float(np.sqrt(np.mean(horizontal_error(cols, truth)[1] ** 2)))


@pytest.mark.parametrize("seg,max_deg", [("pelvis", 1.0), ("thigh", 6.0), ("shank", 6.0)])
def test_orientation_is_not_thrown_by_single_dropped_samples(seg, max_deg):
    rec, _, keep, _ = _recs()
    d = rec.imu[seg]
    mag = np.asarray(d["mag"], float)
    mag = mag - fit_hard_iron(mag)[0]
    static = (rec.t - rec.t[0]) < rec.meta["static_s"]
    a = orientation.estimate_orientation(d["acc"], d["gyr"], mag, 100, static_mask=static, t=rec.t)
    b = orientation.estimate_orientation(np.asarray(d["acc"])[keep], np.asarray(d["gyr"])[keep],
                                         mag[keep], 100, static_mask=static[keep], t=rec.t[keep])
    e = np.einsum("nji,njk->nik", a.R[keep], b.R)
    ang = np.degrees(np.arccos(np.clip((np.trace(e, axis1=1, axis2=2) - 1) / 2, -1, 1)))
    assert np.max(ang) < max_deg, np.max(ang)
    assert np.sum((b.flags & orientation.GAP) != 0) > 0.8 * DROP * len(b.flags)


@pytest.mark.parametrize("engine", ("float", "fixed"))
def test_velocity_with_dropped_samples(runs, engine):
    _, _, _, truth = _recs()
    clean, got = _err(runs["clean", engine], truth), _err(runs["dropped", engine], truth)
    assert clean < 0.1
    assert got < clean + 0.03, (clean, got)
    flags = np.asarray(runs["dropped", engine]["flags"]).astype(int)
    assert np.sum((flags & 32) != 0) > 0.8 * DROP * len(flags)          # GAP flagged


def test_fixed_follows_float_over_gaps(runs):
    f, x = runs["dropped", "float"], runs["dropped", "fixed"]
    d = np.stack([np.asarray(f[k]) - np.asarray(x[k]) for k in ("vx", "vy", "vz")], 1)
    assert float(np.sqrt(np.mean(np.sum(d ** 2, axis=1)))) < 0.01
    assert np.array_equal(np.asarray(f["contact"]), np.asarray(x["contact"]))
