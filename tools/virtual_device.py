"""A virtual wearable: the real firmware main loop over register-level fake chips fed by a recording.

    python -m tools.virtual_device REC.csv [--pty | --tcp PORT] [--engine cpython|micropython]
                                   [--speed 1.0] [--raw] [--seconds S]

prints the port to open (a pseudo-terminal path, or socket://127.0.0.1:PORT) and serves until
Ctrl-C. Anything that opens a board opens it: `host.monitor --port /dev/pts/7`, pyserial
`serial.serial_for_url("socket://127.0.0.1:8765")`. From Python:

    port, stop = start("rec.csv", transport="pty", speed=10.0)
    ...; stop()

Engines:
- cpython (default): firmware.runtime.loop.Device runs in a thread of this process over
  host/fakechips (firmware.runtime.virtual_board), paced to `speed` x real time (0: as fast as
  possible); commands from the host are executed live (start/stop, raw on/off, config, reboot...).
- micropython (tools.virtual_device_mp): the same firmware modules run in the MicroPython VM over the whole
  recording (or --seconds) first, with commands given by --command OP[,ARG...] executed by the
  VM's loop at --command-at seconds; the captured stream is then played out at `speed`. Live
  commands cannot reach the VM (it has finished); they get no answer.

The device's config (config.json in a temporary folder) holds the filter's settings and the
recording's calibration as integers (host.engines.params), as a guided calibration would leave
them, so `state` carries the estimate from the first sample.
"""
import argparse
import json
import os
import select
import sys
import tempfile
import threading
import time

from host.ptyport import PtyPort
from tools.virtual_device_mp import (STEP_US, TAIL_US, Replay,  # noqa: F401
                                     command_frames, run_micropython)


T0_US = 10000          # the recording's first row on the fake chips' clock (after 2 loop steps)


class VirtualDeviceError(RuntimeError):
    pass


def device_config(rec, raw=False, autostart=True, with_filter=True):
    """The config.json dict of a virtual device for a Recording."""
    from firmware.config import defaults
    c = defaults()
    c["raw"] = 1 if raw else 0
    c["autostart"] = 1 if autostart else 0
    c["sample_hz"] = int(round(float(rec.meta["rate_hz"])))
    if not 50 <= c["sample_hz"] <= 200:
        raise VirtualDeviceError("recording %s is at %s Hz; the firmware samples at 50..200 Hz"
                                 % (rec.name, rec.meta["rate_hz"]))
    c["state_hz"] = min(50, c["sample_hz"])
    c["static_ms"] = int(round(float(rec.meta.get("static_s", 0.0)) * 1000))
    if with_filter:
        from host.engines import params
        c["aslac_settings"] = params.settings_values(float(rec.meta["rate_hz"]))
        c["aslac_calibration"] = params.calibration_values(rec)
        from shared.aslac.config_layout import LAYOUT_HASH
        c["aslac_layout"] = LAYOUT_HASH          # the lists' layout (firmware/config.py checks it)
    return c


def load(rec_csv):
    """(right-leg Recording, fakechips Source) from a REC.csv path or a Recording."""
    from host.fakechips.feed import source_from_recording
    from host.recording import mirror_left_to_right, read_recording
    rec = read_recording(rec_csv) if isinstance(rec_csv, (str, os.PathLike)) else rec_csv
    if rec.meta.get("leg", "right") == "left":
        rec = mirror_left_to_right(rec)
    return rec, source_from_recording(rec, t0_us=T0_US)


# ---- links (host side of the virtual USB cable) ---------------------------------------------------
class PtyLink(PtyPort):
    """The device end of a pseudo-terminal. `port` is a stable name (a symlink to the pty, like
    /dev/serial/by-id/...) so vanish() (unplug: pty closed, name gone) and restore() (a new pty
    behind the same name) look to the host like a USB device going away and coming back."""

    needs_token = False
    name = "pty"

    def __init__(self, port=None, block_s=0.05):
        self._dir = None
        if port is None:
            self._dir = tempfile.mkdtemp(prefix="aslac-vdev-")
            port = os.path.join(self._dir, "ttyASLAC0")
        self.port = port
        self.block_s = block_s          # USB CDC back-pressure: wait this long, then drop
        self.master = self.slave = None
        self.dropped = 0
        self._lock = threading.Lock()
        self.restore()

    def write(self, data):
        if not self.write_all(bytes(data), self.block_s, 0.005):
            self.dropped += 1

    def read_into(self, buf):
        with self._lock:
            if self.master is None:
                return 0
            try:
                data = os.read(self.master, len(buf))
            except (BlockingIOError, OSError):
                return 0
        buf[:len(data)] = data
        return len(data)

    def host_waiting(self):
        """True when the host has sent something (not consumed)."""
        with self._lock:
            if self.master is None:
                return False
            return bool(select.select([self.master], [], [], 0)[0])

    def poll(self):
        pass

    def close(self):
        self.vanish()
        if self._dir:
            try:
                os.rmdir(self._dir)
            except OSError:
                pass


class TcpLink:
    """A virtual USB cable over TCP (one client; no token: it stands for the USB port)."""

    needs_token = False
    name = "tcp"

    def __init__(self, port=0, host="127.0.0.1"):
        from firmware.transport import TcpServer
        self.server = TcpServer(port=port, host=host)
        self.server.start()
        self.port = "socket://%s:%d" % (host, self.server.server.getsockname()[1])

    def write(self, data):
        self.server.write(data)

    def read_into(self, buf):
        self.server.poll()
        return self.server.read_into(buf)

    def poll(self):
        self.server.poll()

    def host_waiting(self):
        self.server.poll()
        c = self.server.client
        return c is not None and bool(select.select([c], [], [], 0)[0])

    def close(self):
        self.server.stop()


def make_link(transport, tcp_port=0):
    if transport == "pty":
        return PtyLink()
    if transport == "tcp":
        return TcpLink(tcp_port)
    raise VirtualDeviceError("transport %r: use 'pty' or 'tcp'" % (transport,))


# ---- CPython engine ---------------------------------------------------------------------------------
class VirtualDevice:
    """The firmware loop in a thread, paced to `speed` x real time (0: as fast as possible).

    A drop-in for host.demo_source.DemoDevice: `rec`, `port`, vanish()/restore()/plugged (pty),
    wall_time(t_s) (when the sample at recording time t_s went out, for latency probes), `done`
    (set when the recording has been played), frames_sent / frames_dropped, stop().
    wait_for_host: the simulated clock starts when the host first sends something (so a monitor
    that opens the port late still sees the session from its start)."""

    def __init__(self, rec, transport="pty", tcp_port=0, speed=1.0, raw=False, seconds=None,
                 step_us=STEP_US, port=None, wait_for_host=False, config=None):
        from firmware.runtime import virtual_board as vb
        self.vb = vb
        self.rec, self.source = load(rec)
        self.speed = float(speed)
        self.step_us = step_us
        self.wait_for_host = wait_for_host
        self.tmp = tempfile.mkdtemp(prefix="aslac-vdev")
        self.cfg_path = os.path.join(self.tmp, "config.json")
        with open(self.cfg_path, "w") as f:
            json.dump(config if config is not None else device_config(self.rec, raw=raw), f)
        self.link = PtyLink(port) if transport == "pty" else make_link(transport, tcp_port)
        self.port = self.link.port
        end = self.source.t_us[-1] + TAIL_US
        self.end_us = end if seconds is None else min(end, self.source.t_us[0] + int(seconds * 1e6))
        self.board = vb.VirtualBoard()
        self.dev, self.rig, self.clock = vb.build(self.source, self.cfg_path, [self.link], board=self.board,
                                                  step_us=step_us)
        self.t0_wall = None
        self.sim0_us = self.clock.c.now_us
        self.done = threading.Event()
        self._stop = threading.Event()
        self.error = None
        self.thread = threading.Thread(target=self._run, name="virtual-device", daemon=True)

    # ---- demo_source.DemoDevice compatible surface ----------------------------------------------
    @property
    def plugged(self):
        return getattr(self.link, "plugged", True)

    def vanish(self):
        self.link.vanish()

    def restore(self):
        self.link.restore()

    @property
    def frames_sent(self):
        return self.dev.frames_sent

    @property
    def frames_dropped(self):
        return getattr(self.link, "dropped", 0)

    def wall_time(self, t_s):
        """time.monotonic() when the sample at recording time t_s was due (sent within one
        sample period plus one loop step of it)."""
        row_us = self.source.t_us[0] + (t_s - float(self.rec.t[0])) * 1e6
        return self.t0_wall + (row_us - self.sim0_us) / 1e6 / self.speed

    # ---- running ----------------------------------------------------------------------------
    def start(self):
        self.thread.start()
        return self.port

    def _reboot(self):
        self.board.reset_cause = 3                       # RESET.soft
        self.dev, _, _ = self.vb.build(self.source, self.cfg_path, [self.link], board=self.board,
                                       rig=self.rig)
        self.dev.boot()

    def _run(self):
        try:
            while self.wait_for_host and not self._stop.is_set() and not self.link.host_waiting():
                time.sleep(0.005)
            self.dev.boot()
            self.t0_wall = time.monotonic()
            self.sim0_us = self.clock.c.now_us
            while not self._stop.is_set():
                if self.speed > 0:
                    target = self.sim0_us + int((time.monotonic() - self.t0_wall) * 1e6 * self.speed)
                else:
                    target = self.clock.c.now_us + 100 * self.step_us
                while self.clock.c.now_us < target and not self._stop.is_set():
                    self.clock.advance(self.step_us)
                    if self.clock.c.now_us <= self.end_us:
                        self.dev.poll()
                    else:
                        self.done.set()
                        self.dev._receive()                  # past the recording: commands only
                    if self.dev.reboot_requested:
                        self._reboot()
                time.sleep(0.002)
        except Exception as e:                                # reported by stop()
            self.error = e
        finally:
            self.done.set()

    def stop(self):
        self._stop.set()
        if self.thread.is_alive():
            self.thread.join(5.0)
        self.link.close()
        if self.error is not None:
            raise VirtualDeviceError("virtual device loop failed: %r" % (self.error,))


DEVICES = {}     # port -> running VirtualDevice (as host.demo_source.DEVICES)


def start(rec_csv, transport="pty", **kw):
    """(port name, stop()) of a running virtual device; rec_csv: REC.csv or a Recording
    (see VirtualDevice for keywords). The device is also in DEVICES[port] until stopped."""
    vd = VirtualDevice(rec_csv, transport, **kw)
    DEVICES[vd.port] = vd

    def stop():
        DEVICES.pop(vd.port, None)
        vd.stop()
    return vd.start(), stop


def _parse_command(text):
    name, _, rest = text.partition(",")
    args = tuple(int(a) for a in rest.split(",")) if rest else ()
    return name, args


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recording", help="REC.csv (aslac-recording/1 with REC.json beside it)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--pty", action="store_true", help="serve on a pseudo-terminal (default)")
    g.add_argument("--tcp", type=int, metavar="PORT", help="serve on TCP PORT (0: any free port)")
    ap.add_argument("--engine", default="cpython", choices=("cpython", "micropython"))
    ap.add_argument("--speed", type=float, default=1.0, help="x real time (0: as fast as possible)")
    ap.add_argument("--raw", action="store_true", help="start with raw packets on")
    ap.add_argument("--seconds", type=float, default=None, help="only the first S seconds")
    ap.add_argument("--command", action="append", default=[], metavar="OP[,ARG...]",
                    help="micropython engine: a command for the VM's loop (repeatable)")
    ap.add_argument("--command-at", type=float, default=1.0, help="micropython engine: when, s")
    args = ap.parse_args(argv)
    transport = "tcp" if args.tcp is not None else "pty"
    try:
        if args.engine == "cpython":
            vd = VirtualDevice(args.recording, transport, tcp_port=args.tcp or 0, speed=args.speed,
                               raw=args.raw, seconds=args.seconds)
            port, stop = vd.start(), vd.stop
        else:
            rec, src = load(args.recording)
            cmds = [(args.command_at, *_parse_command(c)) for c in args.command]
            print("virtual_device: running the firmware in the MicroPython VM ...", file=sys.stderr)
            stream, _ = run_micropython(rec, src, args.seconds, args.raw, cmds)
            rp = Replay(stream, PtyLink() if transport == "pty" else make_link(transport, args.tcp or 0),
                        args.speed)
            port, stop = rp.start(), rp.stop
    except (VirtualDeviceError, ValueError, OSError) as e:
        print("virtual_device: error: %s" % e, file=sys.stderr)
        return 2
    print(port, flush=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
