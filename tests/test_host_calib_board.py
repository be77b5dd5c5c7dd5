"""Guided calibration (host.monitor_calib) against the real firmware on the virtual board: the
commands it sends are the firmware's (acks, busy refusals, calibration events), and what it
writes is what the board stores and saves. The stand-in device of test_host_calib acks anything,
so a key clash or a refused command shows only here."""
import json

import numpy as np
from scipy.spatial.transform import Rotation

from host import monitor, session
from host.monitor_calib import STAND_TRIES, CalibrationFlow
from shared.aslac.config_layout import LAYOUT_HASH
from tests.firmware_common import make_device, run_for, walk
from tests.test_host_monitor_fetch import BoardLink
from tools.virtual_device import device_config

STAND_S, WALK_S = 4.5, 8.0


def _bare_board(tmp_path, walk_s=WALK_S, slow=False):
    """(device, clock, channel): a board holding no filter values yet (as deployed) on the
    stand-then-walk, watched by a monitor channel; slow: every filter the board builds takes
    37 ms a step (its load guard sheds it)."""
    rec, _ = walk(STAND_S, walk_s)
    bare = json.dumps(device_config(rec, raw=False, with_filter=False))
    dev, rig, clock, link, _ = make_device(tmp_path, stand_s=STAND_S, walk_s=walk_s, raw=False,
                                           config=bare)
    assert not dev.cfg.aslac_ready() and dev.estimator.filter is None
    if slow:
        from tests.test_firmware_load_guard import _slow
        est = dev.estimator
        reset = est.reset

        def slow_reset():
            reset()
            if est.filter is not None:
                _slow(dev, clock)
        est.reset = slow_reset
    side = {k: rec.meta[k] for k in session.SIDECAR_KEYS if k in rec.meta}
    ch = monitor.Channel("A", "virtual", sidecar=side)
    ch.link = BoardLink(link)
    return dev, clock, ch


def _calibrate(tmp_path, start_s, walk_s=WALK_S, slow=False):
    """(device, clock, channel, flow, messages shown) of a flow started start_s into the
    stand-then-walk on a bare board."""
    dev, clock, ch = _bare_board(tmp_path, walk_s, slow)
    t0 = clock.c.now_us
    while clock.c.now_us < t0 + int(start_s * 1e6):
        run_for(dev, clock, 0.02)
        ch.poll()
    flow = CalibrationFlow(ch)
    shown = []
    while clock.c.now_us < t0 + int((STAND_S + walk_s) * 1e6) and not flow.finished:
        run_for(dev, clock, 0.02)
        ch.poll()
        flow.step()
        if not shown or shown[-1] != flow.message:
            shown.append(flow.message)
    return dev, clock, ch, flow, shown


def test_the_flow_calibrates_the_firmware_and_the_board_keeps_what_it_wrote(tmp_path):
    dev, _, _, flow, shown = _calibrate(tmp_path, 0.0)
    assert flow.stage == "done", flow.message
    k = shown.index("STAND STILL  3")          # after the board confirmed its filter layout
    assert "checking the device's filter layout" in shown[:k]
    assert shown[k:k + 3] == ["STAND STILL  3", "STAND STILL  2", "STAND STILL  1"]
    walked = [int(m.split()[3]) for m in shown if m.startswith("WALK")]
    assert walked[0] == 0 and walked == sorted(walked) and walked[-1] >= 8
    # the board's mounts and body are what the flow computed (mrad / mm), in RAM and on disk
    r = flow.result
    want = [[int(round(a * 1000)) for a in Rotation.from_matrix(np.asarray(r["mount"][s]))
             .as_euler("xyz")] for s in ("pelvis", "thigh", "shank")]
    assert dev.cfg.values["mount"] == want
    body = dev.cfg.values["body"]
    assert body["thigh_mm"] == round(1000 * r["lengths"]["thigh_length_m"])
    assert body["shank_mm"] == round(1000 * r["lengths"]["shank_length_m"])
    with open(str(tmp_path / "config.json")) as f:
        saved = json.load(f)
    assert saved["mount"] == want and saved["body"] == body
    # the filter's values: written, saved, and the board runs its filter on them
    bv = flow.board_values
    assert dev.cfg.values["aslac_settings"] == bv["settings"] == saved["aslac_settings"]
    assert dev.cfg.values["aslac_calibration"] == bv["calibration"] == saved["aslac_calibration"]
    assert saved["aslac_layout"] == LAYOUT_HASH          # the lists' layout, checked at boot
    assert dev.cfg.aslac_ready() and dev.estimator.error == ""
    assert dev.estimator.filter is not None or dev.estimator.shed
    assert flow.message.startswith("written to the board: STAND STILL")
    # the simulated mounts are off by a few degrees: the fit corrects by that much, not more
    assert all(0.0 < r["mount_correction_deg"][s] < 15.0 for s in ("pelvis", "thigh", "shank"))


def test_a_wearer_walking_through_the_still_window_is_asked_again_then_told(tmp_path):
    dev, _, _, flow, shown = _calibrate(tmp_path, STAND_S + 0.3, walk_s=11.0)   # walking
    assert flow.stage == "failed"
    assert flow.message == "the wearer moved during the still window %d times" % STAND_TRIES
    assert any("(moved: again, 2 of %d)" % STAND_TRIES in m for m in shown)
    # nothing was written: the mounts of the config the board booted with, no calibration on
    assert dev.cfg.values["mount"] == [[0, 0, 0]] * 3 and not dev.calibrating


def test_pressing_c_again_keeps_the_running_flow_and_replaces_a_finished_one(tmp_path):
    dev, clock, ch = _bare_board(tmp_path)
    mon = monitor.Monitor([ch], headless=True, calibrate=True)
    first = mon.calib
    for _ in range(20):
        run_for(dev, clock, 0.02)
        ch.poll()
        first.step()
    assert first.stage == "stand"
    assert mon.start_calibration() is first and ch.listeners.count(first._on_frame) == 1
    first._fail("test")                      # a finished flow is replaced, and stops listening
    second = mon.start_calibration()
    assert second is not first and first._on_frame not in ch.listeners
    assert second._on_frame in ch.listeners


def test_after_calibrating_a_slow_board_the_monitor_estimates_with_the_values_written(tmp_path):
    """A board too slow for its filter (the load guard sheds it): the monitor reads the values
    the flow just wrote back from the board and runs the filter itself."""
    dev, clock, ch, flow, _ = _calibrate(tmp_path, 0.0, slow=True)
    assert flow.stage == "done", flow.message
    for _ in range(100):                             # two more seconds: the board sheds, the
        run_for(dev, clock, 0.02)                    # monitor reads the values back
        ch.poll()
    assert dev.estimator.shed                        # the board's filter ran, and was too slow
    w = ch.wearer
    assert w.host_filter is not None and w.host_filter is ch.fetch.attached
    assert w.host_filter.cv == flow.board_values["calibration"]
    assert "host estimate" in w.health_text()


def test_a_board_of_another_filter_layout_gets_nothing_written(tmp_path):
    """A firmware whose Settings / Calibration FIELDS differ from this host's (simulated by its
    layout hash) answers the flow's first command with its own layout: the flow fails before
    the wearer is asked to stand, and the board keeps what it had."""
    dev, clock, ch = _bare_board(tmp_path)
    dev.cfg.layout = LAYOUT_HASH ^ 0x0101
    flow = CalibrationFlow(ch)
    for _ in range(50):
        run_for(dev, clock, 0.02)
        ch.poll()
        flow.step()
        if flow.finished:
            break
    assert flow.stage == "failed"
    assert flow.message.startswith("the board lays out its filter values otherwise than this host "
                                   "(layout 0x%04X, host 0x%04X)" % (LAYOUT_HASH ^ 0x0101, LAYOUT_HASH))
    assert not dev.cfg.aslac_ready() and dev.cfg.values["mount"] == [[0, 0, 0]] * 3
    assert not dev.calibrating
