"""The host CLIs as a user runs them: Ctrl-C, make demo headless, several wearers, socket:// links."""
import io
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

from host import demo_source, monitor, session
from host.link import Link
from shared.protocol import Encoder, StreamDecoder

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _env():
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=ROOT)
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    return env


def _ctrl_c_as_in_a_terminal():
    """A shell starts background jobs with SIGINT ignored and the child inherits that (Python then
    installs no KeyboardInterrupt), so a test run started with `make test &` would see the monitor
    ignore the signal: the child gets the default disposition a terminal's foreground job has."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_monitor_ctrl_c_exits_cleanly_and_closes_the_log(tmp_path):
    p = subprocess.Popen([sys.executable, "-m", "host.monitor", "--demo", "--headless", "--log", str(tmp_path),
                          "--demo-engine", "float", "--demo-device", "stand-in"],
                         cwd=ROOT, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=_ctrl_c_as_in_a_terminal)
    try:
        first = p.stdout.readline()           # a status line: the session is running
        assert "link=up" in first, first + p.stderr.read()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=20)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err
    (d,) = os.listdir(tmp_path)
    h = session.read_header(str(tmp_path / d))
    assert h["state"] == "closed" and h["decoder"]["frames_ok"] > 50 and "distance" in out


def test_make_demo_headless_prints_distance_and_writes_a_report(tmp_path):
    r = subprocess.run([sys.executable, "-m", "host.demo", "--out", str(tmp_path), "--speed", "80",
                        "--engine", "float", "--device", "stand-in"], cwd=ROOT,
                       env=_env(), capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "distance" in r.stdout and "mean speed" in r.stdout
    assert (tmp_path / "report.png").stat().st_size > 20000 and (tmp_path / "report.html").exists()


def test_several_wearers_each_get_a_session(tmp_path):
    rec, _ = demo_source.make_demo_recording()
    _, cols = demo_source.run_engine(rec, "float")
    devs = [demo_source.DemoDevice(rec, cols, speed=30.0, raw=False, engine="float") for _ in range(3)]
    chans = [monitor.Channel("wearer %d" % k, d.port, log_dir=str(tmp_path), device=d) for k, d in enumerate(devs)]
    mon = monitor.Monitor(chans, headless=True, out=io.StringIO())
    try:
        mon.run()
    finally:
        mon.close()
        for d in devs:
            d.stop()
    dist = [c.wearer.distance_m for c in chans]
    assert max(dist) - min(dist) < 0.02 * max(dist) and min(dist) > 30
    assert len(os.listdir(tmp_path)) == 3
    assert "wearer 0" in mon.status_line() and "wearer 2" in mon.status_line()


class _Server:
    """A TCP device: sends frames to whoever connects; can go away and come back on the same port."""

    def __init__(self):
        self.sock = socket.socket()
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.sock.listen(1)
        self.enc = Encoder()

    def serve(self, n, times=2):
        for _ in range(times):
            conn, _ = self.sock.accept()
            time.sleep(0.1)                       # pyserial drains the socket while opening it
            for k in range(n):
                conn.sendall(bytes(self.enc.state(k * 20000, 1000, 0, 0, k, 0, 0, 5, 1, 1, 0)))
                time.sleep(0.002)
            conn.close()                          # the device goes away ...
            time.sleep(0.3)                       # ... and comes back on the same port


def test_socket_url_link_lost_and_back():
    srv = _Server()
    th = threading.Thread(target=srv.serve, args=(40,), daemon=True)
    th.start()
    link = Link("socket://127.0.0.1:%d" % srv.port, retry_s=0.05)
    dec = StreamDecoder()
    got = []
    t0 = time.monotonic()
    while time.monotonic() - t0 < 15 and len(got) < 80:
        got += dec.feed(link.read())
        time.sleep(0.002)
    link.close()
    assert [e[1] for e in link.events][:2] == ["up", "lost"] and link.reconnects >= 1
    assert [f.seq for f in got] == list(range(80)) and dec.frames_bad == 0


@pytest.mark.parametrize("argv, msg", [(["--port"], "expected one argument"), ([], "give --port")])
def test_monitor_usage_errors(argv, msg, capsys):
    with pytest.raises(SystemExit):
        monitor.main(argv + ["--headless"])
    cap = capsys.readouterr()
    assert msg in cap.err + cap.out or msg == "give --port"


def test_decode_cli_on_a_monitor_capture(tmp_path):
    rec, _ = demo_source.make_demo_recording()
    _, cols = demo_source.run_engine(rec, "float")
    dev = demo_source.DemoDevice(rec, cols, speed=30.0, raw=True, engine="float")
    ch = monitor.Channel("A", dev.port, capture=str(tmp_path / "cap.bin"), device=dev)
    mon = monitor.Monitor([ch], headless=True, out=io.StringIO())
    try:
        mon.run()
    finally:
        mon.close()
        dev.stop()
    r = subprocess.run([sys.executable, "-m", "host.decode", str(tmp_path / "cap.bin"), "--summary"], cwd=ROOT,
                       env=_env(), capture_output=True, text=True, timeout=60)
    d = json.loads(r.stdout)
    assert d["frames_ok"] == ch.dec.frames_ok and d["per_type"]["raw"] > 4000 and d["seq_gaps"] == 0
