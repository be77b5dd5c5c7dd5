"""The monitor's own estimate when the board runs no filter (host/monitor_estimate.py): a board
too slow for its rate sheds its filter (tests/test_firmware_load_guard.py) and streams raw; the
monitor, given the device config, steps the same filter on the raw packets and shows what a fast
board would have shown."""
import json
import os

import numpy as np
import pytest

from host.monitor_estimate import HostFilter
from host.monitor_state import Wearer
from tests.firmware_common import frames_of, make_device, run_for
from tests.test_firmware_load_guard import _slow

RUN_S = 7.0      # 3 s standing, 4 s walking at 1.3 m/s


def _wearer(link, host_filter=None):
    w = Wearer("A")
    w.link_state = "up"
    w.host_filter = host_filter
    trace = []
    for f in frames_of(link):
        w.update(f)
        if w.t_now is not None and (not trace or trace[-1][0] != w.t_now):
            trace.append((w.t_now, w.speed_m_s))
    return w, np.array(trace)


def _run(tmp_path, slow):
    dev, rig, clock, link, _ = make_device(tmp_path, raw=False)
    if slow:
        _slow(dev, clock)
    run_for(dev, clock, RUN_S)
    return dev, link, os.path.join(str(tmp_path), "config.json")


@pytest.fixture(scope="module")
def fast(tmp_path_factory):
    _, link, _ = _run(tmp_path_factory.mktemp("fast"), slow=False)
    return _wearer(link)


def test_the_monitor_estimates_from_raw_when_the_board_sheds_its_filter(tmp_path, fast):
    dev, link, cfg = _run(tmp_path, slow=True)
    assert dev.estimator.shed
    w, tr = _wearer(link, HostFilter.from_config(cfg))
    assert not w.board_filter and "host estimate" in w.health_text()
    hf = w.host_filter
    assert 0 < hf.skipped_us < 1000000          # it began ~32 samples after the board's start
    _, tr_fast = fast
    walking = tr[:, 0] > tr[0, 0] + 4.0
    assert np.percentile(tr[walking, 1], 90) > 1.1                # walking (1.3 m/s, with ramps)
    # what the fast board showed at the same device times, once walking (measured 0.02 m/s RMS)
    d = tr[walking, 1] - np.interp(tr[walking, 0], tr_fast[:, 0], tr_fast[:, 1])
    assert len(d) > 100 and np.sqrt(np.mean(d ** 2)) < 0.05, np.sqrt(np.mean(d ** 2))
    assert w.distance_m > 3.0


def test_without_a_filter_config_the_monitor_says_there_is_no_estimate(tmp_path):
    dev, link, _ = _run(tmp_path, slow=True)
    w, tr = _wearer(link)
    assert not w.board_filter and "no estimate" in w.health_text()
    assert np.all(tr[tr[:, 0] > tr[0, 0] + 4.0, 1] == 0.0)     # the board's zero states


def test_a_shed_board_counts_heel_steps_and_a_late_host_filter_does_not_count_them_again(
        tmp_path):
    dev, link, cfg = _run(tmp_path, slow=True)
    frames = frames_of(link)
    w = Wearer("A")                      # no filter values yet: the board's zero states
    w.link_state = "up"
    half = len(frames) * 4 // 5
    for f in frames[:half]:
        w.update(f)
    # the zero states carry the heel FSR's steps (firmware/runtime/heel_steps.py): the walk of
    # the last seconds is counted without any filter (four seconds at 1.3 m/s: ~3 right steps)
    assert w.steps >= 2 and w.speed[-1] == 0.0
    w.attach_host_filter(HostFilter.from_config(cfg))
    for f in frames[half:]:
        w.update(f)
    w2, _ = _wearer(link, HostFilter.from_config(cfg))     # the host filter from the start
    assert w.steps == w2.steps and w.distance_m == pytest.approx(w2.distance_m, abs=0.01)


def test_a_board_with_its_filter_is_not_second_guessed(tmp_path, fast):
    dev, link, cfg = _run(tmp_path, slow=False)
    hf = HostFilter.from_config(cfg)
    w, tr = _wearer(link, hf)
    assert w.board_filter and not hf.running and "host estimate" not in w.health_text()
    assert np.array_equal(tr, fast[1])


def test_bad_filter_configs_are_refused_with_the_reason(tmp_path):
    from host import monitor
    p = tmp_path / "c.json"
    p.write_text(json.dumps({"raw": 1}))
    with pytest.raises(ValueError, match="no aslac_settings or aslac_calibration"):
        HostFilter.from_config(str(p))
    with pytest.raises(SystemExit, match="--filter-config: .*c.json: no aslac_settings"):
        monitor.build(monitor.parser().parse_args(["--port", "loop://", "--headless",
                                                   "--filter-config", str(p)]))
    p.write_text("{not json")
    with pytest.raises(ValueError, match="not JSON"):
        HostFilter.from_config(str(p))
    from shared.aslac.config_layout import LAYOUT_HASH
    c = {"aslac_settings": [1], "aslac_calibration": [2]}
    p.write_text(json.dumps(c))                   # an older firmware's file: no layout
    with pytest.raises(ValueError, match="laid out by no layout .* this host's are 0x%04X" % LAYOUT_HASH):
        HostFilter.from_config(str(p))
    p.write_text(json.dumps(dict(c, aslac_layout=LAYOUT_HASH ^ 1)))
    with pytest.raises(ValueError, match="laid out as 0x%04X" % (LAYOUT_HASH ^ 1)):
        HostFilter.from_config(str(p))
    with pytest.raises(ValueError, match="settings and .* calibration values"):
        HostFilter([1, 2, 3], [4])
