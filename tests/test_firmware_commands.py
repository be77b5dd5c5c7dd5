"""Commands on the virtual board: each op does what OP_TABLE says; every bad frame gets a nack
with its reason (or is counted as a bad frame), never a crash; TCP needs the pairing token."""
import json
import os
import random

from firmware.runtime import virtual_board as vb
from shared.protocol import EVENT, NACK, OP, SCHEMA_HASH, Encoder, layout
from tests.firmware_common import frames_of, make_device, replies, run_for, send

_CMD = layout.BY_NAME["command"].type_id


def _cmd(enc, op, args=(0, 0, 0, 0), token=0, schema=SCHEMA_HASH):
    """A command frame built without the host-side checks (to send what a broken host would)."""
    return bytes(enc.encode(_CMD, 0, [schema, op, token] + list(args)))


def test_ping_config_body_and_save(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path)
    enc = Encoder()
    send(link, "ping", 4321, enc=enc)
    send(link, "config_get", 1, enc=enc)                    # sample_hz
    send(link, "set_body", 450, 440, 90, 100, enc=enc)
    send(link, "set_mount", 1, 100, -200, 3000, enc=enc)
    send(link, "config_set", 7, 2500, enc=enc)              # static_ms
    send(link, "config_save", enc=enc)
    run_for(dev, clock, 0.1)
    r = replies(link)
    assert [x[0] for x in r] == ["ack"] * 6, r
    assert [x[1]["cmd_seq"] for x in r] == list(range(6))
    assert r[0][1]["result"] == 4321 and r[1][1]["result"] == 100
    saved = json.load(open(os.path.join(str(tmp_path), "config.json")))
    assert saved["body"] == {"thigh_mm": 450, "shank_mm": 440, "ankle_height_mm": 90, "hip_offset_mm": 100}
    assert saved["mount"][1] == [100, -200, 3000] and saved["static_ms"] == 2500
    assert len(saved["aslac_settings"]) == dev.cfg.n_settings     # the filter's values kept


def test_raw_on_off_and_stop_start(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path, raw=False)
    run_for(dev, clock, 0.5)
    assert not frames_of(link, "raw")
    send(link, "raw_on")
    run_for(dev, clock, 0.5)
    n_on = len(frames_of(link, "raw"))
    assert 45 <= n_on <= 51
    send(link, "raw_off")
    send(link, "stop")
    run_for(dev, clock, 0.5)
    n_state = len(frames_of(link, "state"))
    assert len(frames_of(link, "raw")) - n_on <= 1
    run_for(dev, clock, 0.5)
    assert len(frames_of(link, "state")) == n_state              # stopped: no estimate
    send(link, "start")
    run_for(dev, clock, 0.5)
    assert len(frames_of(link, "state")) - n_state >= 24
    codes = [f.get("code") for f in frames_of(link, "event")]
    assert codes.count(EVENT.started) == 2 and codes.count(EVENT.stopped) == 1


def test_bad_commands_get_a_nack_with_the_reason(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path)
    enc = Encoder()
    bad = [
        (_cmd(enc, 99), NACK.unknown_op),                             # op not in OP_TABLE
        (_cmd(enc, OP.ping, (70000, 0, 0, 0)), NACK.bad_arg),         # nonce 0..65535
        (_cmd(enc, OP.start, (1, 0, 0, 0)), NACK.bad_arg),            # unused args must be 0
        (_cmd(enc, OP.set_rate, (50, 100, 0, 0)), NACK.bad_arg),      # more states than samples
        (_cmd(enc, OP.config_set, (1, 500, 0, 0)), NACK.bad_arg),     # sample_hz 50..200
        (_cmd(enc, OP.config_get, (77, 0, 0, 0)), NACK.bad_arg),      # no such key
        (_cmd(enc, OP.wifi, (1, 0, 0, 0)), NACK.unsupported),         # the virtual board has no Wi-Fi
        (_cmd(enc, OP.ping, (1, 0, 0, 0), schema=SCHEMA_HASH ^ 1), NACK.schema),
        (bytes(enc.state(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0)), NACK.unknown_op),   # not a command
    ]
    for wire, _ in bad:
        link.inbox += wire
    link.inbox += _cmd(enc, OP.ping, (5, 0, 0, 0))                      # our schema again: works
    run_for(dev, clock, 1.1)
    r = replies(link)
    assert [x[1].get("reason") for x in r[:-1]] == [reason for _, reason in bad]
    assert r[-1] == ("ack", {"cmd_seq": len(bad), "op": OP.ping, "result": 5})
    st = frames_of(link, "status")[-1]
    assert st.get("cmds_rejected") == len(bad)
    assert dev.cfg.sample_hz == 100


def test_garbage_is_counted_never_executed(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path)
    rnd = random.Random(7)
    junk = bytes(rnd.randrange(256) for _ in range(3000))
    link.inbox += b"\x00" + junk + b"\x00import machine; machine.reset()\x00"
    run_for(dev, clock, 2.05)
    assert not dev.reboot_requested
    st = frames_of(link, "status")[-1]
    assert st.get("rx_frames_bad") >= 3
    assert len(frames_of(link, "state")) == 102                   # kept its timing meanwhile


def test_pairing_token_over_tcp(tmp_path):
    tcp = vb.CaptureLink(keep=False, needs_token=True)
    dev, rig, clock, link, src = make_device(tmp_path, links=[tcp])
    enc = Encoder()
    tcp.inbox += _cmd(enc, OP.ping, (1, 0, 0, 0))                      # no token set yet: refused
    run_for(dev, clock, 0.05)
    tcp.inbox += _cmd(enc, OP.set_token, (0x1234, 0x5678, 0, 0))        # not over TCP
    run_for(dev, clock, 0.05)
    send(link, "set_token", 0x1234, 0x5678, enc=enc)                  # over USB: accepted
    run_for(dev, clock, 0.05)
    tcp.inbox += _cmd(enc, OP.ping, (2, 0, 0, 0), token=0x12345677)     # wrong token
    run_for(dev, clock, 0.05)
    tcp.inbox += _cmd(enc, OP.ping, (3, 0, 0, 0), token=0x12345678)
    run_for(dev, clock, 0.05)
    r = replies(link)          # answers go to every link
    assert [(x[0], x[1].get("reason", x[1].get("result"))) for x in r] == [
        ("nack", NACK.not_paired), ("nack", NACK.not_paired), ("ack", 0), ("nack", NACK.not_paired), ("ack", 3)]
    assert dev.cfg.values["token"] == 0x12345678


def test_calibration_static_then_walk(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path, stand_s=3.0, walk_s=8.0)
    send(link, "calibrate_static", 2)                                 # standing: succeeds
    send(link, "calibrate_static", 2)                                 # busy
    run_for(dev, clock, 3.5)
    send(link, "calibrate_static", 1)                                 # walking: fails
    run_for(dev, clock, 1.1)
    send(link, "calibrate_walk", 4)
    run_for(dev, clock, 6.0)
    r = replies(link)
    assert [x[0] for x in r] == ["ack", "nack", "ack", "ack"] and r[1][1]["reason"] == NACK.busy
    done = [(f.get("code"), f.get("value")) for f in frames_of(link, "event")
            if f.get("code") in (EVENT.calibration_done, EVENT.calibration_failed)]
    assert done == [(EVENT.calibration_done, 1), (EVENT.calibration_failed, NACK.bad_state),
                    (EVENT.calibration_done, 2)]
    assert dev.cfg.values["static_ms"] == 2000                        # the failed one undone
    from shared.aslac.calibration import FIELDS
    assert dev.cfg.values["aslac_calibration"][FIELDS.index("static_us")] == 2000000


def test_reboot_is_acked_then_requested(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path)
    send(link, "reboot")
    run_for(dev, clock, 0.2)
    assert replies(link) == [("ack", {"cmd_seq": 0, "op": OP.reboot, "result": 0})]
    assert dev.reboot_requested and dev.board.reboots == 0     # the board loop does the reset


def test_wifi_server_listens_only_when_enabled_and_needs_the_token(tmp_path):
    import socket
    import time

    from firmware.transport import TcpServer
    from shared.protocol import StreamDecoder
    servers = []

    def make_tcp():
        servers.append(TcpServer(port=0, host="127.0.0.1"))
        return servers[-1]

    board = vb.VirtualBoard(make_tcp=make_tcp)
    dev, rig, clock, link, src = make_device(tmp_path, board=board)
    assert not servers                                        # off by default: nothing listens
    send(link, "wifi", 1)
    run_for(dev, clock, 0.05)
    srv = servers[0]
    assert srv.listening and dev.cfg.values["wifi"] == 1
    c = socket.create_connection(("127.0.0.1", srv.server.getsockname()[1]), timeout=2)
    c.setblocking(False)
    enc, dec = Encoder(), StreamDecoder()
    got = []

    def pump(seconds):
        t_end = clock.c.now_us + int(seconds * 1e6)
        while clock.c.now_us < t_end:
            run_for(dev, clock, 0.02)
            srv.poll()
            try:
                got.extend(dec.feed(c.recv(65536)))
            except BlockingIOError:
                pass
            time.sleep(0.001)

    pump(1.1)                                                 # accepted at the next 1 Hz poll
    c.sendall(_cmd(enc, OP.ping, (11, 0, 0, 0)))              # no token set: refused
    pump(0.1)
    send(link, "set_token", 0, 4242, enc=enc)
    pump(0.1)
    c.sendall(_cmd(enc, OP.ping, (12, 0, 0, 0), token=4242))
    pump(0.1)
    c.setblocking(True)
    c.settimeout(0.2)
    try:
        while True:                                           # what is still on its way
            data = c.recv(65536)
            if not data:
                break
            got.extend(dec.feed(data))
    except socket.timeout:
        pass
    assert sum(f.name == "state" for f in got) > 10           # the stream reaches the TCP client
    answers = [(f.name, f.fields()) for f in got if f.name in ("ack", "nack")]
    assert ("nack", {"cmd_seq": 0, "op": OP.ping, "reason": NACK.not_paired}) in answers
    assert ("ack", {"cmd_seq": 2, "op": OP.ping, "result": 12}) in answers
    send(link, "wifi", 0)
    pump(0.05)
    c.close()
    assert not srv.listening and dev.cfg.values["wifi"] == 0


def test_set_rate_without_matching_filter_settings_runs_initialising(tmp_path):
    dev, rig, clock, link, src = make_device(tmp_path)
    send(link, "set_rate", 200, 40)
    send(link, "hello")
    run_for(dev, clock, 0.5)
    assert [x[0] for x in replies(link)] == ["ack", "ack"]
    hello = frames_of(link, "hello")[-1].fields()
    assert hello["sample_rate_hz"] == 200 and hello["state_rate_hz"] == 40
    assert "for 100 Hz" in dev.estimator.error
    assert frames_of(link, "state")[-1].get("quality") == 0x80    # initialising: no filter


def test_a_config_of_another_filter_layout_boots_without_the_filter_and_says_so(tmp_path):
    """config.json written by a firmware whose Settings / Calibration FIELDS differ (its layout
    hash is not ours): the board boots on the rest of the file, runs no filter on values that
    would land in other fields (state initialising, `started` value 0), sends config_fallback
    with value 1, and answers its own layout at key 9 for the host to see the mismatch."""
    from shared.aslac.config_layout import LAYOUT_HASH
    from tests.firmware_common import _config_json
    c = json.loads(_config_json(3.0, 4.0, True))
    assert c["aslac_layout"] == LAYOUT_HASH
    c["aslac_layout"] = LAYOUT_HASH ^ 0x00FF
    c["static_ms"] = 2500
    dev, rig, clock, link, src = make_device(tmp_path, config=json.dumps(c))
    send(link, "config_get", 9)
    run_for(dev, clock, 0.3)
    assert dev.cfg.fallback == 0 and dev.cfg.values["static_ms"] == 2500   # the rest kept
    assert "layout 0x%04X, this one 0x%04X" % (LAYOUT_HASH ^ 0x00FF, LAYOUT_HASH) in dev.cfg.dropped
    ev = [(f.get("code"), f.get("value")) for f in frames_of(link, "event")]
    assert (EVENT.config_fallback, 1) in ev and (EVENT.started, 0) in ev
    assert dev.estimator.filter is None and frames_of(link, "state")[-1].get("quality") == 0x80
    r = replies(link)
    assert r[-1][0] == "ack" and r[-1][1]["result"] == LAYOUT_HASH
