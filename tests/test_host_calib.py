"""Guided calibration against the stand-in device: stand 3 s, walk ten steps, result, written with acks."""
import io

import numpy as np
import pytest

from host import demo_source, monitor, session


@pytest.fixture(scope="module")
def demo_session():
    rec, _ = demo_source.make_demo_recording()
    engine, cols = demo_source.run_engine(rec, "float")
    return rec, cols


def _run(rec, cols, side):
    dev = demo_source.DemoDevice(rec, cols, speed=8.0, raw=False, engine="float")
    ch = monitor.Channel("A", dev.port, sidecar=side, device=dev)
    mon = monitor.Monitor([ch], headless=True, out=io.StringIO(), calibrate=True)
    shown = []
    step = mon.calib.step

    def spy():
        step()
        if not shown or shown[-1] != mon.calib.message:
            shown.append(mon.calib.message)
    mon.calib.step = spy
    mon.seconds = 16.0
    try:
        mon.run()
    finally:
        mon.close()
        dev.stop()
    return mon.calib, shown, dev


def test_flow_shows_countdown_progress_result_and_writes_config(demo_session):
    rec, cols = demo_session
    side = {k: rec.meta[k] for k in session.SIDECAR_KEYS}
    flow, shown, dev = _run(rec, cols, side)
    assert flow.stage == "done", flow.message
    assert [m for m in shown if m.startswith("STAND")][:3] == ["STAND STILL  3", "STAND STILL  2", "STAND STILL  1"]
    walk = [m for m in shown if m.startswith("WALK")]
    done = [int(m.split()[3]) for m in walk]
    assert walk[0] == "WALK TEN STEPS  0 / 10" and done == sorted(done) and done[-1] >= 8   # 2 per right strike
    r = flow.result
    # the simulator's gyro biases are a few tenths of a deg/s; mounts are off by 2-6 deg (+ fit scatter)
    for s in ("pelvis", "thigh", "shank"):
        assert np.all(np.abs(r["gyro_bias_deg_s"][s]) < 3.0)
        assert r["mount_correction_deg"][s] < 15.0
    assert all(0.0 < x < 1.0 for x in r["fsr_threshold"])
    assert not [w for w in flow.warnings if "upside" in w]
    ops = [c[0] for c in dev.commands]
    # config_set only of the filter's values (keys 100.. settings, 210.. calibration, in order),
    # never onto the firmware's keys 20..28 (the mounts); it has no FSR threshold keys (its
    # contact detector learns each sensor's range)
    bv = flow.board_values
    n_set = len(bv["settings"]) + len(bv["calibration"])
    assert ops[ops.index("raw_on"):] == (["raw_on", "calibrate_static", "calibrate_walk"]
                                         + ["config_set"] * n_set
                                         + ["set_mount"] * 3 + ["set_body", "config_save", "start"])
    keys = [c[2][0] for c in dev.commands if c[0] == "config_set"]
    assert keys == ([100 + i for i in range(len(bv["settings"]))]
                    + [210 + i for i in range(len(bv["calibration"]))])
    assert [dev.config[k] for k in keys] == list(bv["settings"]) + list(bv["calibration"])
    assert dev.commands[ops.index("calibrate_static")][2][0] == 3
    assert dev.commands[ops.index("set_body")][2][:2] == [round(1000 * rec.meta["body"]["thigh_length_m"]),
                                                          round(1000 * rec.meta["body"]["shank_length_m"])]
    assert "mount corr" in flow.text() and "bias" in flow.text()


def test_upside_down_sensor_is_warned(demo_session):
    rec, cols = demo_session
    side = {k: rec.meta[k] for k in session.SIDECAR_KEYS}
    m = np.asarray(side["mount"]["shank"])
    side["mount"] = dict(side["mount"], shank=(np.diag([1.0, -1.0, -1.0]) @ m).tolist())  # declared flipped
    flow, _, _ = _run(rec, cols, side)
    assert flow.finished
    assert any("shank" in w and "upside down" in w for w in flow.warnings), flow.warnings
    assert "WARNING" in flow.text()
