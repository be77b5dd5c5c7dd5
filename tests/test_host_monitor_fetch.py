"""The monitor reads the filter's settings and calibration from a board that runs no filter
(host/monitor_fetch.py, config_get of keys 100.. and 210..) and shows the host estimate without a
config file: the same estimate, sample for sample, as with --filter-config, though the values
arrive after the board shed its filter (the raw frames since the start are replayed)."""
import numpy as np
import pytest

from host import monitor
from host.monitor_estimate import HostFilter
from host.monitor_fetch import LAYOUT_KEY, RETRIES, TIMEOUT_S, WINDOW, ConfigFetch
from shared.aslac.config_layout import LAYOUT_HASH
from shared.protocol import NACK, OP, Encoder, layout, parse_frame
from tests.firmware_common import make_device, run_for
from tests.test_firmware_load_guard import _slow
from tests.test_host_monitor_estimate import RUN_S, _wearer


class BoardLink:
    """host.link.Link's interface onto a virtual board's capture link (no serial port)."""

    def __init__(self, link):
        self.vlink, self.sent, self.events, self.writes = link, 0, [(0.0, "up", "")], 0

    def read(self, max_bytes=65536):
        out = bytes(self.vlink.out[self.sent:])
        self.sent += len(out)
        return out

    def write(self, data):
        self.vlink.inbox += bytes(data)
        self.writes += 1
        return True

    def close(self):
        pass


def _monitored(tmp_path, slow=True):
    """(device, Channel, speed trace) of the walk watched by a monitor channel without a config."""
    dev, rig, clock, link, _ = make_device(tmp_path, raw=False)
    if slow:
        _slow(dev, clock)
    ch = monitor.Channel("A", "virtual")
    ch.link = BoardLink(link)
    trace = []
    t_end = clock.c.now_us + int(RUN_S * 1e6)
    while clock.c.now_us < t_end:
        run_for(dev, clock, 0.02)
        ch.poll()
        w = ch.wearer
        if w.t_now is not None and (not trace or trace[-1][0] != w.t_now):
            trace.append((w.t_now, w.speed_m_s))
    return dev, ch, np.array(trace)


def test_the_monitor_reads_the_filter_from_the_board_and_shows_the_same_estimate(tmp_path):
    dev, ch, tr = _monitored(tmp_path)
    w, f = ch.wearer, ch.fetch
    assert dev.estimator.shed and not w.board_filter
    assert f is not None and f.done and f.error is None
    # exactly the device's values, and the filter built from them
    v = dev.cfg.values
    assert [f.values[100 + i] for i in range(f.n_settings)] == v["aslac_settings"]
    assert [f.values[210 + i] for i in range(f.n_calibration)] == v["aslac_calibration"]
    assert w.host_filter.source == "device virtual" and "host estimate" in w.health_text()
    # the same run watched with the config file: the host estimate from the same start
    _, link, cfg = _run_again(tmp_path)
    w2, tr2 = _wearer(link, HostFilter.from_config(cfg))
    walking = tr2[:, 0] > tr2[0, 0] + 4.0
    assert np.percentile(tr2[walking, 1], 90) > 1.1
    # the zero states shown while the values were read are replaced: the wearer's whole trace
    n = len(w2.t)                               # (the monitored run polls a little longer)
    assert n > 300 and len(w.t) - n in (0, 1, 2)
    assert list(w.t)[:n] == list(w2.t) and list(w.speed)[:n] == list(w2.speed)
    assert list(w.track)[:n] == list(w2.track)
    assert w.distance_m == pytest.approx(w2.distance_m, abs=0.01) and w2.distance_m > 3.0
    # the heel-FSR steps the zero states carried are the filter's to count: not twice
    assert w.steps == w2.steps > 0
    assert w.host_filter.skipped_us == w2.host_filter.skipped_us > 0


def _run_again(tmp_path):
    (tmp_path / "again").mkdir()
    dev, rig, clock, link, _ = make_device(tmp_path / "again", raw=False)
    _slow(dev, clock)
    run_for(dev, clock, RUN_S)
    return dev, link, str(tmp_path / "again" / "config.json")


def test_a_board_with_its_filter_is_not_asked(tmp_path):
    dev, ch, tr = _monitored(tmp_path, slow=False)
    assert ch.wearer.board_filter and ch.fetch is None
    assert ch.link.writes == 1                  # the hello sent when the link came up
    assert np.percentile(tr[tr[:, 0] > tr[0, 0] + 4.0, 1], 90) > 1.1     # the board's estimate


class _Sent:
    def __init__(self):
        self.enc, self.cmds = Encoder(), []

    def __call__(self, op, key):
        seq = self.enc.seq
        self.enc.seq = (seq + 1) & 0xFFFF
        self.cmds.append((seq, op, key))
        return seq


def _reply(name, seq, value):
    type_id = layout.BY_NAME[name].type_id
    return parse_frame(bytes(Encoder().encode(type_id, 0, [seq, OP.config_get, value])))


def _layout_answered(f, sent, value=LAYOUT_HASH, name="ack"):
    """Step once: only the layout key goes out first; answer it."""
    f.step()
    assert [c[2] for c in sent.cmds] == [LAYOUT_KEY]
    f.on_frame(_reply(name, sent.cmds.pop()[0], value))


def test_the_fetch_keeps_a_window_resends_and_gives_up_with_the_reason():
    now = [0.0]
    sent = _Sent()
    f = ConfigFetch(sent, now=lambda: now[0], n_settings=3, n_calibration=2)
    _layout_answered(f, sent)
    f.step()
    assert [c[2] for c in sent.cmds] == [100, 101, 102, 210, 211][:WINDOW]
    for seq, _, key in list(sent.cmds):
        if key != 101:
            f.on_frame(_reply("ack", seq, key * 10))
    f.step()
    assert not f.done and f.progress == (4, 5)
    for k in range(RETRIES - 1):            # key 101 is not answered: sent again after timeouts
        now[0] += TIMEOUT_S + 0.01
        f.step()
        assert sent.cmds[-1][2] == 101 and f.error is None
    now[0] += TIMEOUT_S + 0.01
    f.step()
    assert "no answer to config_get 101 after %d tries" % RETRIES in f.error
    with pytest.raises(ValueError, match="not read"):
        f.host_filter("device X")


def test_a_nack_or_a_device_without_filter_values_is_named():
    sent = _Sent()
    f = ConfigFetch(sent, n_settings=2, n_calibration=1)
    _layout_answered(f, sent)
    f.step()
    f.on_frame(_reply("nack", sent.cmds[1][0], NACK.bad_arg))
    assert "refused config_get 101 (bad_arg)" in f.error
    sent = _Sent()
    f = ConfigFetch(sent, n_settings=2, n_calibration=1)
    _layout_answered(f, sent)
    f.step()
    for seq, _, key in sent.cmds:           # a board never configured reads 0 for every value
        f.on_frame(_reply("ack", seq, 0))
    assert f.done
    with pytest.raises(ValueError, match="device X holds no filter settings"):
        f.host_filter("device X")


def test_a_device_of_another_layout_is_not_read_and_the_reason_names_both():
    """The layout key goes out alone and first: another version's FIELDS order (same count), a
    firmware older than the key (nack) and a build without the filter (0) stop the fetch before
    any value is asked, so none lands in the wrong field."""
    for value, name, why in ((LAYOUT_HASH ^ 0x1234, "ack", "layout 0x%04X, host 0x%04X"
                              % (LAYOUT_HASH ^ 0x1234, LAYOUT_HASH)),
                             (NACK.bad_arg, "nack", "does not report its filter-value layout"),
                             (0, "ack", "or a build without the filter")):
        sent = _Sent()
        f = ConfigFetch(sent, n_settings=2, n_calibration=1)
        _layout_answered(f, sent, value, name)
        f.step()
        assert why in f.error and sent.cmds == [] and not f.done
        with pytest.raises(ValueError, match="not read"):
            f.host_filter("device X")
