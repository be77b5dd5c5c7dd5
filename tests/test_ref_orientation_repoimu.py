"""Orientation filter on the real RepoIMU trials (Vicon truth) beside VQF, and the trial reader.

RepoIMU (Szczesna et al. 2016) is a second real-IMU orientation set besides BROAD: a hand-held
T-stick (100 Hz, 90 s) and a three-segment pendulum (one IMU per segment, ~167 Hz log with the IMU
sample repeated in two rows of three). Scored as BROAD (constant world and sensor rotations
fitted). Measured (9D, total RMS deg): T-stick ours 1.05 / VQF 1.08; pendulum segments 1-3 ours
4.85 / 5.70 / 3.64, VQF 4.95 / 5.50 / 4.44 (their heading carries most of it for every filter).
"""
import os

import numpy as np
import pytest

from host.reference.orientation_eval import load_repoimu, orientation_errors, run_filter

TRIALS = ("TStick_Test02_Trial2", "Pendulum_Test05_Trial1_Segment_1",
          "Pendulum_Test05_Trial1_Segment_2", "Pendulum_Test05_Trial1_Segment_3")


def _trial(datasets_dir, name):
    path = os.path.join(datasets_dir, "repoimu", name + ".csv")
    if not os.path.exists(path):
        pytest.skip("RepoIMU trial %s missing from ../shared/datasets/repoimu" % name)
    return load_repoimu(path)


@pytest.mark.parametrize("name", TRIALS)
def test_ours_within_1deg_of_vqf(datasets_dir, name):
    d = _trial(datasets_dir, name)
    scores = {}
    for filt in ("ours", "vqf"):
        R = run_filter(filt, d["acc"], d["gyr"], d["mag"], d["rate_hz"], d["static_mask"],
                       t=d["t"])
        scores[filt] = orientation_errors(R, d["R_true"], d["movement"])
    ours, vqf = scores["ours"], scores["vqf"]
    assert ours["total_deg"] < vqf["total_deg"] + 1.0, scores
    assert ours["incl_deg"] < vqf["incl_deg"] + 0.5, scores
    # the still hand-held stick is the clean case: about a degree
    assert ours["total_deg"] < (1.5 if name.startswith("TStick") else 7.0), scores


def test_the_reader_takes_the_quaternion_as_sensor_to_world(datasets_dir):
    d = _trial(datasets_dir, TRIALS[0])
    assert d["rate_hz"] == pytest.approx(100.0, abs=0.01)
    assert 3.0 < d["static_mask"].sum() / d["rate_hz"] < 4.5          # the stick lies still first
    R = run_filter("ours", d["acc"], d["gyr"], d["mag"], d["rate_hz"], d["static_mask"], t=d["t"])
    inverse = np.transpose(d["R_true"], (0, 2, 1))
    # read the other way round the same estimate is 100 deg off: no fitted constant hides that
    assert orientation_errors(R, inverse, d["movement"])["total_deg"] > 20.0
    assert orientation_errors(R, d["R_true"], d["movement"])["total_deg"] < 1.5


def test_the_reader_refuses_a_file_that_is_not_a_trial(tmp_path):
    bad = tmp_path / "other.csv"
    bad.write_text("a;b\n;x\n1;2\n2;3\n")
    with pytest.raises(ValueError, match="other.csv: not a RepoIMU trial"):
        load_repoimu(str(bad))
    back = tmp_path / "back.csv"
    rows = ["0.02;1;0;0;0;0;0;9.8;0;0;0;0;1;0", "0.01;1;0;0;0;0;0;9.8;0;0;0;0;1;0"]
    back.write_text("h\nh\n" + "\n".join(rows) + "\n")
    with pytest.raises(ValueError, match="back.csv: time stamps are not increasing"):
        load_repoimu(str(back))
