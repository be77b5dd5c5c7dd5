"""Stand-in wearable for `--demo`, the tests and the bench: a pseudo-terminal fed with real frames.

    port = start_demo_device()            # simulated walk-jog-jump, fixed (else float) engine, real time
    port = start_demo_device("rec", speed=10.0)   # rec.csv + rec.json, ten times real time
    dev = DEVICES[port]; dev.vanish(); dev.restore(); stop_demo_device(port)

STAND-IN: until tools/virtual_device (issue 6) runs the real firmware loop in the MicroPython VM,
this device plays a recording already processed on the host: `raw` packets from the recording's
samples (sensor counts at the schema's full scales), `state` packets (50 Hz) from the engine's
estimate (the `fixed` engine once host.process registers it, else `float`), `status` at 1 Hz,
`event`s at contact changes, and `ack`/`nack` for commands checked by shared.protocol.commands.
Everything is encoded by shared.protocol.Encoder; only this module is swapped out later.

The session starts when the host's first command arrives (host.monitor sends `hello` when it
connects; wait_for_host=False streams from the start like a board that has just booted, and a
host opening the port late misses the beginning). The port is a symlink to the pty's slave
(like /dev/serial/by-id/...), so `vanish()` (unplug: the pty closes, the symlink goes) and
`restore()` (a new pty behind the same name) look to the host exactly like a USB device going
away and coming back. The device keeps counting seq while
unplugged, so the host sees the gap.
"""
import os
import tempfile
import threading
import time

import numpy as np

from host.ptyport import PtyPort
from shared.aslac.config_layout import LAYOUT_HASH
from shared.protocol import CONTACT, EVENT, QUALITY, SCHEMA_HASH, Encoder, StreamDecoder, layout
from shared.protocol.schema import CONFIG_KEY_FILTER_LAYOUT
from shared.protocol import commands, schema

FW_VERSION = (0, 1, 0)          # reported in hello by the stand-in
TS_WRAP_BITS = 30               # like MicroPython's ticks_us
STATE_HZ = 50
BOOT_US = 5_000_000             # device clock at the first frame (as if booted 5 s earlier)
FSR_LOADED = 0.08               # fraction of full scale: FSR bit set in `contact`
DEMO_SEED = 1
DEVICES = {}                    # port name -> DemoDevice
_SESSIONS = {}                  # (rec_prefix, seed, engine) -> (rec, engine name, estimate columns)

_RAW = layout.BY_NAME["raw"]
_ACC = float(schema.ACC_SCALE)
_GYR = float(schema.GYRO_SCALE)
_MAG_UT = float(schema.MAG_SCALE) * 1e6     # uT per LSB
_FSR_BITS = (CONTACT.heel, CONTACT.lat_mid, CONTACT.met1, CONTACT.hallux)
_ALL_HEALTH = 0x0FFF          # status.sensor_health: every HEALTH bit set


def demo_plan():
    """The walk-jog-jump session of `make demo` (host.sim.gait_plan segments), about 40 s."""
    from host.sim.gait_plan import Segment
    return [Segment("stand", 4.0), Segment("walk", 8.0, speed_m_s=1.3), Segment("jog", 7.0, speed_m_s=2.7),
            Segment("walk", 4.0, speed_m_s=1.2, turn_rad=1.2), Segment("stand", 1.5),
            Segment("jump", 3 * 2.6, n=3, distance_m=0.9, extra={"flight_s": 0.38}),
            Segment("stand", 1.0), Segment("walk", 5.0, speed_m_s=1.4), Segment("stand", 2.0)]


def make_demo_recording(seed=DEMO_SEED):
    """(Recording, Truth) of the simulated walk-jog-jump session."""
    from host.sim.motion import simulate
    from host.sim.sensors import make_recording
    motion = simulate(demo_plan(), seed, rate_hz=400.0, scenario="walkjogjump")
    return make_recording(motion, seed)


def run_engine(rec, engine=None):
    """(engine name, estimate columns) by host.process's registry: `fixed` when it exists, else `float`."""
    import argparse
    from host import process
    # the engines' defaults, as the device (tools/virtual_device.py) runs them
    args = argparse.Namespace(smooth=False, bias_mode=None, chain_heading=None)
    names = [engine] if engine else ["fixed", "float"]
    for name in names:
        try:
            return name, process.ENGINES[name](rec, args, None)
        except process.EngineUnavailable:
            if engine:
                raise
    raise process.EngineUnavailable("no engine available")


def _i16(x):
    return np.clip(np.round(x), -32768, 32767).astype(np.int64)


def raw_counts(rec):
    """(N, 31) int raw-packet values (table order, without `fresh`) from a Recording."""
    cols = []
    for seg in ("pelvis", "thigh", "shank"):
        cols += [_i16(rec.imu[seg]["acc"] / _ACC), _i16(rec.imu[seg]["gyr"] / _GYR),
                 _i16(rec.imu[seg]["mag"] / _MAG_UT)]
    cols.append(np.clip(np.round(rec.fsr * 65535.0), 0, 65535).astype(np.int64))
    return np.column_stack(cols)


def state_values(rec, cols):
    """Per estimate row: (t_s, [10 state values], foot 0/1, steps) for the `state` packet."""
    t = np.asarray(cols["t"], float)
    v = np.column_stack([cols["vx"], cols["vy"], cols["vz"]])
    p = np.column_stack([cols["px"], cols["py"], cols["pz"]])
    sig = np.sqrt(sum(np.asarray(cols[k], float) ** 2 for k in ("sigma_vx", "sigma_vy", "sigma_vz")))
    foot = np.asarray(cols["contact"]).astype(int) > 0
    fsr = np.array([np.interp(t, rec.t, rec.fsr[:, k]) for k in range(4)]).T
    flags = np.asarray(cols.get("flags", np.zeros(len(t))), int)
    steps = np.cumsum(np.r_[0, (foot[1:] & ~foot[:-1]).astype(int)])
    static_s = float(rec.meta.get("static_s", 0.0))
    out = []
    for i in range(len(t)):
        c = CONTACT.foot if foot[i] else 0
        for k in range(4):
            if fsr[i, k] > FSR_LOADED:
                c |= _FSR_BITS[k]
        q = QUALITY.calibrated if t[i] - t[0] >= static_s else QUALITY.initialising
        if flags[i] & 1:
            q |= QUALITY.kinematic
        out.append((float(t[i]), [int(x) for x in _i16(v[i] * 1000.0)]
                    + [int(round(p[i, 0] * 1000)), int(round(p[i, 1] * 1000)), int(_i16(p[i, 2] * 1000.0)),
                       int(min(255, round(sig[i] / 0.004))), c, q, int(steps[i]) & 0xFFFF],
                    int(foot[i]), int(steps[i])))
    return out


def session_frames(rec, cols, state_hz=STATE_HZ, raw=True):
    """Time-ordered list of (t_s, kind, values) the device sends: hello, raw, state, event, status."""
    t = rec.t
    items = [(float(t[0]) - 0.01, "hello", None)]
    if raw:
        counts = raw_counts(rec)
        for i in range(len(t)):
            items.append((float(t[i]), "raw", counts[i]))
    every = max(1, int(round(rec.rate_hz / state_hz)))
    last_foot, last_steps = 0, 0
    for k, (ts, vals, foot, steps) in enumerate(state_values(rec, cols)):
        if foot != last_foot:
            items.append((ts, "event", (EVENT.contact_on if foot else EVENT.contact_off, 0, steps)))
            if foot and steps != last_steps:
                items.append((ts, "event", (EVENT.heel_strike, 0, steps)))
            last_foot, last_steps = foot, steps
        if k % every == 0:
            items.append((ts, "state", vals))
    for s in range(int(t[-1] - t[0]) + 1):
        items.append((float(t[0]) + s + 0.5, "status", s))
    items.sort(key=lambda x: x[0])
    return items


class DemoDevice(PtyPort):
    """A thread writing the session's frames to a pty in (scaled) real time and answering commands."""

    def __init__(self, rec, cols, speed=1.0, raw=True, port=None, engine="float", loop=False, wait_for_host=True):
        self.rec, self.cols, self.engine = rec, cols, engine
        self.speed = float(speed)
        self.loop = loop
        self.wait_for_host = wait_for_host    # start the session at the host's first command
        self.items = session_frames(rec, cols, raw=True)   # raw sent only while raw_on
        self.raw_on = raw
        self._dir = None
        if port is None:
            self._dir = tempfile.mkdtemp(prefix="aslac-demo-")
            port = os.path.join(self._dir, "ttyASLAC0")
        self.port = port
        self.enc = Encoder()
        self.dec = StreamDecoder()
        self.commands = []          # (op name, args) received and accepted
        self.config = {}
        self.frames_sent = 0
        self.frames_dropped = 0     # written while unplugged or the host was not reading
        self.t0_wall = None         # wall clock (time.monotonic) of the first sample
        self.done = threading.Event()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self.master = self.slave = None
        self._pending_events = []
        self._cal = None            # calibration running, as the firmware's: (1, until_ts) or (2, steps)
        self._steps_now = 0         # the `steps` of the newest state sent
        self.restore()
        self._thread = threading.Thread(target=self._run, name="demo-device", daemon=True)
        self._thread.start()


    def wall_time(self, t_s):
        """time.monotonic() at which the sample at recording time t_s was sent."""
        return self.t0_wall + (t_s - self.items[0][0]) / self.speed

    def wall_time_device(self, t_dev_s):
        """time.monotonic() at which the frame stamped t_dev_s (device clock, s) was sent."""
        return self.wall_time(t_dev_s - BOOT_US * 1e-6 + self.items[0][0])

    # -- output ------------------------------------------------------------------------------
    def _t_us(self, t_s):
        return (BOOT_US + int(round((t_s - self.items[0][0]) * 1e6))) % (1 << TS_WRAP_BITS)

    def _frame(self, ts, kind, vals):
        t_us = self._t_us(ts)
        e = self.enc
        if kind == "hello":
            return e.encode(layout.BY_NAME["hello"].type_id, t_us, [SCHEMA_HASH, schema.PROTOCOL_VERSION]
                            + list(FW_VERSION) + [0x5EED0001, int(self.rec.rate_hz), STATE_HZ, TS_WRAP_BITS])
        if kind == "raw":
            return e.encode(_RAW.type_id, t_us, [int(x) for x in vals] + [0x7F]) if self.raw_on else None
        if kind == "state":
            return e.state(t_us, *vals)
        if kind == "event":
            return e.event(t_us, *vals)
        if kind == "status":
            return e.encode(layout.BY_NAME["status"].type_id, t_us, [
                SCHEMA_HASH, 3900 - vals, _ALL_HEALTH, 0, 0, 0, self.dec.frames_bad & 0xFFFF,
                len([c for c in self.commands if c[0] == "nack"]) & 0xFFFF, 420, 0, 1, vals, 180000])
        raise ValueError("unknown item kind %r" % (kind,))

    def _write(self, data, timeout_s=2.0):
        """Write a whole frame; a host that does not read blocks the device for up to timeout_s
        (USB CDC back-pressure), then the frame is dropped. Unplugged: dropped at once."""
        if self.write_all(data, timeout_s, 0.01):
            self.frames_sent += 1
        else:
            self.frames_dropped += 1

    def _run(self):
        try:
            while self.wait_for_host and not self.commands and not self._stop.is_set():
                self._serve_commands(self.items[0][0])
                time.sleep(0.005)
            while True:
                self.t0_wall = time.monotonic()
                for ts, kind, vals in self.items:
                    while not self._stop.is_set():
                        self._serve_commands(ts)
                        delay = self.wall_time(ts) - time.monotonic()
                        if delay <= 0:
                            break
                        time.sleep(min(delay, 0.005))
                    if self._stop.is_set():
                        return
                    frame = self._frame(ts, kind, vals)
                    if kind == "state":
                        self._steps_now = vals[-1]
                    if frame is not None:
                        self._write(bytes(frame))
                if not self.loop:
                    return
        finally:
            self.done.set()

    # -- commands ------------------------------------------------------------------------------
    def _serve_commands(self, ts):
        with self._lock:
            data = b""
            if self.master is not None:
                try:
                    data = os.read(self.master, 4096)
                except (BlockingIOError, OSError):
                    data = b""
        for f in self.dec.feed(data):
            if f.name != "command":
                continue
            if f.values is None:
                self._write(bytes(self.enc.nack(self._t_us(ts), f.seq, 0, layout.NACK.schema)))
                continue
            op, a = f.get("op"), [f.get("arg%d" % k) for k in range(4)]
            reason = commands.check(f)
            if reason:
                self.commands.append(("nack", op, a))
                self._write(bytes(self.enc.nack(self._t_us(ts), f.seq, op, reason)))
                continue
            if layout.OP.name_of(op) in ("calibrate_static", "calibrate_walk") and self._cal:
                self.commands.append(("nack", op, a))       # the firmware: one at a time
                self._write(bytes(self.enc.nack(self._t_us(ts), f.seq, op, layout.NACK.busy)))
                continue
            self.commands.append((layout.OP.name_of(op), op, a))
            result = self._execute(op, a, ts)
            self._write(bytes(self.enc.ack(self._t_us(ts), f.seq, op, result)))
        cal = self._cal
        if cal and ((cal[0] == 1 and ts >= cal[1]) or (cal[0] == 2 and self._steps_now >= cal[1])):
            self._cal = None
            self._pending_events.append((ts, (EVENT.calibration_done, 0, cal[0])))
        for ev in [e for e in self._pending_events if e[0] <= ts]:
            self._pending_events.remove(ev)
            frame = self._frame(ts, "hello", None) if ev[1] == "hello" else self.enc.event(self._t_us(ts), *ev[1])
            self._write(bytes(frame))

    def _execute(self, op, a, ts):
        name = layout.OP.name_of(op)
        if name == "ping":
            return a[0]
        if name == "hello":
            self._pending_events.append((ts, "hello"))
        if name == "raw_on" or name == "raw_off":
            self.raw_on = name == "raw_on"
        elif name == "config_set":
            self.config[a[0]] = a[1]
        elif name == "config_get":                  # key 9: this build's filter-value layout
            return LAYOUT_HASH if a[0] == CONFIG_KEY_FILTER_LAYOUT else self.config.get(a[0], 0)
        elif name == "calibrate_static":            # done after a[0] s (the wearer stands)
            self._cal = (1, ts + a[0])
        elif name == "calibrate_walk":              # done after a[0] more right-foot steps
            self._cal = (2, self._steps_now + a[0])
        elif name in ("set_mount", "set_body"):
            self.config[name + str(a[0] if name == "set_mount" else "")] = list(a)
        return 0

    def stop(self):
        self._stop.set()
        self._thread.join(2.0)
        self.vanish()
        if self._dir:
            try:
                os.rmdir(self._dir)
            except OSError:
                pass


def start_demo_device(rec_prefix=None, speed=1.0, raw=True, engine=None, seed=DEMO_SEED, port=None,
                      loop=False):
    """Start a stand-in device; returns its port name (a path pyserial opens). See DEVICES."""
    from host.recording import read_recording
    key = (rec_prefix, seed, engine)
    if key not in _SESSIONS:           # several wearers of one demo share the (slow) engine run
        if rec_prefix is None:
            rec, _ = make_demo_recording(seed)
        else:
            path = rec_prefix if rec_prefix.endswith(".csv") else rec_prefix + ".csv"
            rec = read_recording(path)
        _SESSIONS[key] = (rec,) + run_engine(rec, engine)
    rec, name, cols = _SESSIONS[key]
    dev = DemoDevice(rec, cols, speed=speed, raw=raw, port=port, engine=name, loop=loop)
    DEVICES[dev.port] = dev
    return dev.port


def stop_demo_device(port):
    dev = DEVICES.pop(port, None)
    if dev is not None:
        dev.stop()

