"""The legs still on a loaded foot are a kinematic fix whatever the trunk does
(PipelineOptions.still_leg_rad_s / still_leg_sigma_m_s; board settings still_leg_q20,
still_leg_var_q8): docs/float-reference-changes.md section 19.

A wearer on a loaded foot whose legs have (nearly) stopped but who is not "standing still" (a
segment turns faster than still_rad_s, 0.3 rad/s: the trunk turns, the thigh settles) has no
foot flat, so the estimate used to dead-reckon: at the end of marpino-walk's 5 m walk (real
sensors) the wearer pivots on the forefoot (6.6-7.2 s, the whole leg turning with the trunk)
and then settles with the thigh still turning at 0.3-0.5 rad/s, and the first fix came at
7.75 s. The thigh and the shank slower than 0.5 rad/s for 0.25 s on a loaded foot make a
still column: the hip is still and eq. 5's pelvis term carries any turn of the trunk; the fix's
variance is widened by (0.075 m/s)^2 per axis, as the foot may roll on its loaded part.

Here: a simulated stand on the forefoot (heel sensor unloaded) whose pelvis turns about the
vertical at up to 0.6 rad/s for 2 s (its gyro and magnetometer edited; the legs keep their
sway), float and fixed engines, and (with ../shared beside the repository) the marpino-walk
recording."""
import functools

import numpy as np
import pytest

from host.reference import pipeline
from tests.estimate_common import edited, horizontal_error, run_engine, simulated

TURN = (5.0, 7.0)           # s from the start: the pelvis turns on still legs
PEAK_RAD_S = 0.6


def _yaw_rate(t):
    u = np.clip((t - TURN[0]) / (TURN[1] - TURN[0]), 0.0, 1.0)
    return PEAK_RAD_S * 0.5 * (1.0 - np.cos(2.0 * np.pi * u)) * ((t > TURN[0]) & (t < TURN[1]))


@functools.lru_cache(maxsize=1)
def _turning_stand():
    from host.sim import gait_plan
    rec, truth = simulated([gait_plan.Segment("stand", 9.0)], 2, 4)

    def edit(cols, t):
        # the declared pelvis mount has the sensor x axis up: a turn about the vertical is one
        # about x; the field in the sensor frame turns the other way
        w = _yaw_rate(t)
        cols["pelvis_gx"] = cols["pelvis_gx"] + w
        th = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
        my, mz = cols["pelvis_my"].copy(), cols["pelvis_mz"].copy()
        cols["pelvis_my"] = np.cos(th) * my + np.sin(th) * mz
        cols["pelvis_mz"] = -np.sin(th) * my + np.cos(th) * mz
        # on the forefoot: the heel unloaded from 1 s before the turn to 1 s after (no foot flat)
        cols["fsr_heel"][(t > TURN[0] - 1.0) & (t < TURN[1] + 1.0)] = 0.0
    return edited(rec, "turning-stand", edit), truth


def _fixed(cols):
    return (np.asarray(cols["flags"]).astype(int) & 1) != 0


@pytest.fixture(scope="module")
def runs():
    rec, truth = _turning_stand()
    return {"float": run_engine(rec, "float"), "fixed": run_engine(rec, "fixed"),
            "off": run_engine(rec, "float", pipeline.PipelineOptions(still_leg_rad_s=None))}


def test_a_trunk_turning_on_still_legs_is_fixed_in_both_engines(runs):
    rec, truth = _turning_stand()
    t = rec.t - rec.t[0]
    fast = _yaw_rate(t) > 0.35          # the pelvis too fast for "standing still"
    assert fast.sum() > 60
    assert _fixed(runs["float"])[fast].all()
    assert not _fixed(runs["off"])[fast].any()
    inside = (t > 3.0) & (t < 9.0)
    assert np.array_equal(_fixed(runs["fixed"])[inside], _fixed(runs["float"])[inside])
    # the fixes' variance is the wider one while the pelvis turns
    s = np.asarray(runs["float"]["sigma_vx"])
    assert s[fast].mean() > 1.5 * s[(t > 4.0) & (t < 4.9)].mean()


def test_the_estimate_holds_the_stand(runs):
    rec, truth = _turning_stand()
    for engine in ("float", "fixed"):
        tt, e = horizontal_error(runs[engine], truth)
        k = (tt > TURN[0]) & (tt < TURN[1] + 1.0)
        # eq. 5 puts the root on a circle about the hip (0.6 rad/s x ~0.09 m): what is left
        assert np.sqrt(np.mean(e[k] ** 2)) < 0.08, engine


def test_marpino_forefoot_turn_is_fixed(datasets_dir, tmp_path):
    """marpino-walk's straight walk ends with a pivot on the forefoot and a settling stand: the
    fixes start at 7.54 s (7.75 s without the legs' rule), and the path is within 12 % of its
    5 m (measured 5.32 m, +6.5 %; 5.79 m without it)."""
    from host.importers.__main__ import main as imp
    from host.recording import read_recording, read_truth
    from host.evaluate_path import read_path, score_path
    pre = str(tmp_path / "m")
    assert imp(["marpino-walk", "--src", datasets_dir + "/marpino-walk", "--out", pre]) == 0
    rec = read_recording(pre + "_straight5m.csv")
    cols = pipeline.run(rec)
    t = np.asarray(cols["t"])
    assert _fixed(cols)[(t > 7.55) & (t < 7.75)].all()
    off = pipeline.run(rec, pipeline.PipelineOptions(still_leg_rad_s=None))
    assert not _fixed(off)[(t > 6.3) & (t < 7.7)].any()
    r = score_path(cols, read_truth(pre + "_straight5m.truth.csv"),
                   read_path(pre + "_straight5m.truth.csv"))
    assert abs(r["path_distance_error_pct"]) < 12.0, r["path_distance_error_pct"]
