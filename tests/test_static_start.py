"""host.process takes an undeclared standing start (host/static_start.py): a recording whose
sidecar says static_s = 0 although the wearer stands at its start gets the estimate of the
declared one; a wearer sitting still, a start in motion and a declared static_s are left alone."""
import copy

import numpy as np
import pytest

from host import evaluate, process
from host.recording import RecordingError, write_recording
from host.static_start import UPRIGHT_MAX_DEG, undeclared_standing_s
from host.reference import pipeline


@pytest.fixture(scope="module")
def stand_walk():
    """(Recording, Truth) of 3 s standing, then 8 s walking (host.sim; declares static_s 3)."""
    from host.sim import gait_plan, motion
    from host.sim.record import simulate
    seg = gait_plan.Segment
    m = motion.simulate([seg("stand", 3.0), seg("walk", 8.0, speed_m_s=1.3)], 4)
    rec, truth, _ = simulate(m, 4)
    assert rec.meta["static_s"] == 3.0
    return rec, truth


def _undeclared(rec):
    r = copy.copy(rec)
    r.meta = copy.deepcopy(rec.meta)
    r.meta["static_s"] = 0.0
    return r


def _worst(cols, truth):
    r = evaluate.evaluate(cols, truth)[0]
    return max(r["vel_rms_along_mps"], r["vel_rms_lateral_mps"], r["vel_rms_vertical_mps"])


def test_an_undeclared_stand_is_found_and_gives_the_declared_estimate(stand_walk, tmp_path):
    rec, truth = stand_walk
    s, why = undeclared_standing_s(_undeclared(rec))
    assert 2.5 <= s <= 3.6, (s, why)          # the stand, less the margin; the walk starts after
    assert "still and upright" in why
    declared = _worst(pipeline.run(rec), truth)
    none = _worst(pipeline.run(_undeclared(rec)), truth)
    path = write_recording(str(tmp_path / "r"), _undeclared(rec))[0]
    err = tmp_path / "err.txt"
    with open(err, "w") as f:
        cols = process.process(path, str(tmp_path / "e.csv"), quiet=True, stream=f)
    found = _worst(cols, truth)
    assert "declares no static start" in err.read_text()
    assert found == pytest.approx(declared, abs=0.01) and found < none - 0.005, (declared, found, none)
    with open(err, "w") as f:                 # --static-s 0: without one, as the sidecar says
        cols0 = process.process(path, str(tmp_path / "e0.csv"), quiet=True, stream=f, static_s=0.0)
    assert _worst(cols0, truth) == pytest.approx(none, abs=1e-9) and err.read_text() == ""


def test_sitting_still_a_start_in_motion_and_a_declared_static_s_are_not_taken(stand_walk):
    rec, _ = stand_walk
    assert undeclared_standing_s(rec) == (None, "the sidecar declares static_s")
    sit = _undeclared(rec)              # the thigh sensor horizontal: its data turned 90 deg
    sit.imu = {k: dict(v) for k, v in rec.imu.items()}
    R = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    M = np.asarray(rec.meta["mount"]["thigh"], float)
    g = np.asarray(rec.imu["thigh"]["acc"][:100], float).mean(axis=0)
    z = M[2]
    axis = np.cross(g, z)
    from scipy.spatial.transform import Rotation
    R = Rotation.from_rotvec(axis / np.linalg.norm(axis) * np.radians(90.0)).as_matrix()
    for k in ("acc", "gyr"):
        sit.imu["thigh"][k] = np.asarray(rec.imu["thigh"][k], float) @ R.T
    s, why = undeclared_standing_s(sit)
    assert s is None and "not upright (thigh" in why
    assert float(why.split("thigh ")[1].split(" deg")[0]) > UPRIGHT_MAX_DEG
    moving = _undeclared(rec)           # the recording cut to start in the walk
    keep = rec.t >= rec.t[0] + 4.0
    moving.t = rec.t[keep]
    moving.imu = {k: {q: np.asarray(a)[keep] if a is not None else None for q, a in v.items()}
                  for k, v in rec.imu.items()}
    moving.fsr = np.asarray(rec.fsr)[keep]
    s, why = undeclared_standing_s(moving)
    assert s is None and "still for less than" in why


def test_static_s_outside_the_recording_is_refused(stand_walk, tmp_path):
    rec, _ = stand_walk
    path = write_recording(str(tmp_path / "r"), rec)[0]
    with pytest.raises(RecordingError, match="--static-s 20: outside 0..11.00 s"):
        process.process(path, str(tmp_path / "e.csv"), quiet=True, static_s=20.0)
