"""firmware.config: defaults, the fallback flag and its reason, atomic save, key bounds;
firmware.health: loop load, battery, FSR plausibility; firmware.transport: TCP listens only when
started, USB CDC reads what is waiting without blocking."""
import json
import os
import socket

import pytest

from firmware import config as fc
from firmware.health import HEALTH_BATTERY, Health
from firmware.transport import CdcData, TcpServer, UsbCdc


@pytest.mark.parametrize("content, why", [
    (None, "missing"),
    ("{not json", "not JSON"),
    ('{"schema": 2}', "schema 2, this firmware reads 1"),
    ('[1, 2]', "not a JSON object"),
])
def test_missing_or_corrupt_file_gives_defaults_and_the_reason(tmp_path, content, why):
    p = tmp_path / "config.json"
    if content is not None:
        p.write_text(content)
    c = fc.Config(str(p), 60, 20)
    assert c.fallback == 1 and why in c.error
    assert c.values == fc.defaults()


def test_each_bad_value_is_named(tmp_path):
    p = tmp_path / "config.json"
    for path, value, why in ((("sample_hz",), 300, "sample_hz = 300 outside 50..200"),
                             (("body", "shank_mm"), 10, "body.shank_mm = 10 outside 150..800"),
                             (("mount",), [[0, 0, 0]], "mount is not 3 rows"),
                             (("token",), -1, "token -1"),
                             (("aslac_settings",), [1, "x"], "aslac_settings holds 'x'")):
        v = fc.defaults()
        d = v
        for k in path[:-1]:
            d = d[k]
        d[path[-1]] = value
        p.write_text(json.dumps(v))
        c = fc.Config(str(p))
        assert c.fallback == 1 and why in c.error, (path, c.error)


def test_save_round_trip_and_no_tmp_left(tmp_path):
    p = str(tmp_path / "config.json")
    c = fc.Config(p, 3, 2)
    assert c.set_key(1, 120) == 0 and c.set_key(11, 455) == 0 and c.set_key(22, -1500) == 0
    for i, x in enumerate((7, 8, 9)):
        assert c.set_key(fc.SETTINGS_KEY0 + i, x) == 0
    assert not c.aslac_ready()                                  # calibration still missing
    assert c.set_key(fc.CALIBRATION_KEY0 + 1, 5) == 0
    assert c.get_key(fc.CALIBRATION_KEY0) == (0, 0) and not c.aslac_ready()   # a hole reads 0
    assert c.set_key(fc.CALIBRATION_KEY0, 4) == 0 and c.aslac_ready()
    assert c.save() == 0 and os.listdir(str(tmp_path)) == ["config.json"]
    d = fc.Config(p, 3, 2)
    assert d.fallback == 0 and d.values == c.values
    assert d.get_key(1) == (0, 120) and d.get_key(22) == (0, -1500) and d.get_key(fc.SETTINGS_KEY0 + 2) == (0, 9)


def test_key_bounds_and_unknown_keys():
    c = fc.Config("/nonexistent/config.json", 2, 2)
    assert c.set_key(1, 49) == fc.NACK_BAD_ARG and c.set_key(1, 201) == fc.NACK_BAD_ARG
    assert c.set_key(20, 3143) == fc.NACK_BAD_ARG
    assert c.set_key(fc.SETTINGS_KEY0 + 2, 1) == fc.NACK_BAD_ARG      # only 2 settings exist
    assert c.get_key(99) == (fc.NACK_BAD_ARG, 0)
    assert c.sample_hz == 100


def test_the_filter_layout_is_read_only_saved_and_checked_at_load(tmp_path):
    """Key 9 answers the firmware's layout hash and cannot be set; save() stores it beside the
    two lists; a file whose lists carry another layout (or none: written before the hash) loads
    without them, every other value kept, and `dropped` names both layouts."""
    p = str(tmp_path / "config.json")
    c = fc.Config(p, 3, 2, layout=0x1234)
    assert c.get_key(fc.LAYOUT_KEY) == (0, 0x1234)
    assert c.set_key(fc.LAYOUT_KEY, 0x1234) == fc.NACK_BAD_ARG
    for i, x in enumerate((7, 8, 9, 4, 5)):
        key = fc.SETTINGS_KEY0 + i if i < 3 else fc.CALIBRATION_KEY0 + i - 3
        assert c.set_key(key, x) == 0
    assert c.set_key(1, 120) == 0 and c.save() == 0
    with open(p) as f:
        assert json.load(f)["aslac_layout"] == 0x1234
    same = fc.Config(p, 3, 2, layout=0x1234)
    assert same.aslac_ready() and same.dropped == "" and same.values == c.values
    other = fc.Config(p, 3, 2, layout=0x4321)
    assert other.fallback == 0 and not other.aslac_ready()
    assert other.values["aslac_settings"] == [] and other.values["aslac_calibration"] == []
    assert other.values["sample_hz"] == 120                         # the rest of the file kept
    assert "layout 0x1234, this one 0x4321" in other.dropped
    v = json.loads(open(p).read())
    del v["aslac_layout"]                                           # an older firmware's file
    with open(p, "w") as f:
        json.dump(v, f)
    old = fc.Config(p, 3, 2, layout=0x1234)
    assert not old.aslac_ready() and "layout none, this one 0x1234" in old.dropped
    assert fc.Config(p, 3, 2).aslac_ready()                         # layout=None: not checked
    v["aslac_layout"] = 70000
    with open(p, "w") as f:
        json.dump(v, f)
    bad = fc.Config(p, 3, 2, layout=0x1234)
    assert bad.fallback == 1 and "aslac_layout 70000 is not a 16-bit hash" in bad.error


def test_the_layout_hash_covers_every_field_name_in_order(monkeypatch):
    """Two FIELDS orders of the same count (what the wire's SCHEMA_HASH does not see) give two
    layouts; the text is the key bases and the names, in order."""
    from shared.aslac import config_layout, settings
    text = config_layout.canonical_text()
    assert text.startswith("aslac-config-layout/1|S%d:%s," % (fc.SETTINGS_KEY0, settings.FIELDS[0]))
    assert "|C%d:" % fc.CALIBRATION_KEY0 in text
    assert config_layout.layout_hash() == config_layout.LAYOUT_HASH
    swapped = (settings.FIELDS[1], settings.FIELDS[0]) + tuple(settings.FIELDS[2:])
    monkeypatch.setattr(settings, "FIELDS", swapped)
    assert config_layout.layout_hash() != config_layout.LAYOUT_HASH


def test_save_failure_is_a_storage_nack(tmp_path):
    c = fc.Config(str(tmp_path / "no_such_dir" / "config.json"))
    assert c.save() == fc.NACK_STORAGE and "saving" in c.error


def test_loop_load_and_battery():
    h = Health(battery=lambda: 3700)
    t = 0
    for _ in range(100):                     # 100 periods of 10 ms, 2.5 ms of work each
        h.begin(t)
        h.end(t + 2500, 10000)
        t += 10000
    assert h.loop_load_pm == 250 and h.loop_overruns == 0
    h.begin(t)
    h.end(t + 12000, 10000)
    assert h.loop_overruns == 1
    assert h.read_battery() == 3700 and h.has(HEALTH_BATTERY)
    low = Health(battery=lambda: 3100)
    low.read_battery()
    assert not low.has(HEALTH_BATTERY)
    assert not Health().has(HEALTH_BATTERY) and Health().read_battery() == 0


def test_tcp_server_listens_only_when_started():
    srv = TcpServer(port=0, host="127.0.0.1")
    assert not srv.listening and srv.read_into(bytearray(8)) == 0
    srv.start()
    try:
        port = srv.server.getsockname()[1]
        c = socket.create_connection(("127.0.0.1", port), timeout=2)
        for _ in range(100):
            srv.poll()
            if srv.client is not None:
                break
        c.sendall(b"abc")
        buf = bytearray(8)
        n = 0
        for _ in range(200):
            n = srv.read_into(buf)
            if n:
                break
        assert bytes(buf[:n]) == b"abc" and srv.needs_token
        srv.write(b"xyz")
        assert c.recv(3) == b"xyz"
        c.close()
    finally:
        srv.stop()
    assert not srv.listening
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", port), timeout=1)


def test_usb_cdc_reads_only_what_waits():
    r, w = os.pipe()
    rf = os.fdopen(r, "rb", buffering=0)
    out_r, out_w = os.pipe()
    wf = os.fdopen(out_w, "wb", buffering=0)
    usb = UsbCdc(stdin=rf, stdout=wf)
    buf = bytearray(64)
    assert usb.read_into(buf) == 0                 # nothing waiting: returns at once
    os.write(w, b"\x01\x02\x03")
    assert usb.read_into(buf) == 3 and bytes(buf[:3]) == b"\x01\x02\x03"
    usb.write(b"frame\x00")
    assert os.read(out_r, 16) == b"frame\x00"
    for f in (rf, wf):
        f.close()
    os.close(w)
    os.close(out_r)


def test_circuitpython_cdc_data_port():
    class Port:                          # usb_cdc.Serial: in_waiting, readinto, write
        def __init__(self):
            self.rx = bytearray(b"\x05\x06")
            self.tx = bytearray()

        @property
        def in_waiting(self):
            return len(self.rx)

        def readinto(self, buf):
            n = min(len(buf), len(self.rx))
            buf[:n] = self.rx[:n]
            del self.rx[:n]
            return n

        def write(self, data):
            self.tx += data

    p = Port()
    link = CdcData(p)
    buf = bytearray(64)
    assert link.read_into(buf) == 2 and bytes(buf[:2]) == b"\x05\x06"
    assert link.read_into(buf) == 0
    link.write(b"ok\x00")
    assert bytes(p.tx) == b"ok\x00" and not link.needs_token
