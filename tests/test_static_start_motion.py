"""host.process names doubtful input on stderr and still writes the estimate: a declared static
start in which a sensor moved (quality.static_start_motion: the filters take the gyro bias and
the first inclination there), and IMUs an importer marked as placeholders."""
import io

import numpy as np
import pytest

from host import process
from host.recording import write_recording
from host.reference.quality import static_start_motion

sim_motion = pytest.importorskip("host.sim.motion")
gait_plan = pytest.importorskip("host.sim.gait_plan")
sim_sensors = pytest.importorskip("host.sim.sensors")

RATE = 100.0


def _tilting(t, static_s, deg):
    """Gravity in a sensor frame that pitches at a constant rate through the static start by
    `deg` and then stays: (acc (N,3) m/s^2, extra gyro (N,3) rad/s)."""
    rate = np.radians(deg) / static_s
    th = rate * np.clip(t, 0.0, static_s)
    acc = 9.81 * np.column_stack([-np.sin(th), np.zeros_like(th), np.cos(th)])
    gyr = np.zeros((len(t), 3))
    gyr[t < static_s, 1] = rate
    return acc, gyr


def test_a_tilt_in_the_static_start_is_measured_and_a_still_one_is_not():
    t = np.arange(0.0, 5.0, 1 / RATE)
    acc, _ = _tilting(t, 3.0, 2.0)
    # the two end means sit 0.05 s inside the window: 2 deg x 2.9 / 3
    assert static_start_motion(acc, 3.0, RATE) == pytest.approx(2.0 * 2.9 / 3.0, abs=0.01)
    rng = np.random.default_rng(1)
    still = np.tile([0.0, 0.0, 9.81], (len(t), 1)) + rng.normal(0.0, 0.02, (len(t), 3))
    assert static_start_motion(still, 3.0, RATE) is None              # noise is not motion
    acc, _ = _tilting(t, 3.0, 0.8)
    assert static_start_motion(acc, 3.0, RATE) is None                # sway below the limit
    acc, _ = _tilting(t, 3.0, 2.0)
    assert static_start_motion(acc, 0.15, RATE) is None               # too short to tell
    acc[5] = np.nan
    assert static_start_motion(acc, 3.0, RATE) is None                # a bad sample: no verdict


def test_process_names_the_sensor_that_moved(tmp_path):
    Seg = gait_plan.Segment
    m = sim_motion.simulate([Seg("stand", 3.0), Seg("walk", 4.0, speed_m_s=1.2),
                             Seg("stand", 1.0)], seed=5, rate_hz=400.0)
    rec, _ = sim_sensors.make_recording(m, seed=5)
    static_s = float(rec.meta["static_s"])
    clean, _ = write_recording(str(tmp_path / "still"), rec)
    buf = io.StringIO()
    process.process(clean, str(tmp_path / "still.est.csv"), stream=buf, quiet=True)
    assert "warning" not in buf.getvalue()          # the simulator's wearer stands still
    # the pelvis sensor pitches by 3 deg through the static start (about its y axis, the
    # gyro seeing it too) and keeps that tilt: a wearer who leans while told to stand
    d = rec.imu["pelvis"]
    acc, gyr = _tilting(rec.t - rec.t[0], static_s, 3.0)
    th = np.arctan2(-acc[:, 0], acc[:, 2])
    c, s = np.cos(th), np.sin(th)
    for k in ("acc", "mag"):
        x = np.asarray(d[k], float).copy()
        d[k] = np.column_stack([c * x[:, 0] - s * x[:, 2], x[:, 1], s * x[:, 0] + c * x[:, 2]])
    d["gyr"] = np.asarray(d["gyr"], float) + gyr
    moved, _ = write_recording(str(tmp_path / "moved"), rec)
    buf = io.StringIO()
    process.process(moved, str(tmp_path / "moved.est.csv"), stream=buf, quiet=True)
    lines = [ln for ln in buf.getvalue().splitlines() if "warning" in ln]
    assert len(lines) == 1, buf.getvalue()
    assert "pelvis IMU tilted by 2.9 deg" in lines[0] and "static_s %.2f" % static_s in lines[0]


def test_process_names_placeholder_sensors(tmp_path):
    """ipol-gait has no leg sensors: its importer writes sensors at rest and says so in the
    sidecar (partial.placeholder); the estimate through them is meaningless, and says so."""
    Seg = gait_plan.Segment
    m = sim_motion.simulate([Seg("stand", 3.0), Seg("walk", 2.0, speed_m_s=1.2)], seed=6,
                            rate_hz=400.0)
    rec, _ = sim_sensors.make_recording(m, seed=6)
    for partial, expect in (({"absent": ["fsr_mid"]}, None),
                            ({"placeholder": ["shank"]}, "the shank IMU as placeholders"),
                            ({"placeholder": ["thigh", "shank"]},
                             "the thigh and shank IMUs as placeholders")):
        rec.meta["partial"] = partial
        path, _ = write_recording(str(tmp_path / "p"), rec)
        buf = io.StringIO()
        process.process(path, str(tmp_path / "p.est.csv"), stream=buf, quiet=True)
        lines = [ln for ln in buf.getvalue().splitlines() if "warning" in ln]
        if expect is None:
            assert not lines, lines
        else:
            assert len(lines) == 1 and expect in lines[0], lines
