"""Device: the firmware main loop, given everything it touches (drivers, links, clock, config).

    dev = Device(plan, [UsbCdc()], clock, cfg, health, board=board_hooks)
    dev.boot()                    # hello, boot event, config fallback event, autostart
    while not dev.reboot_requested:
        dev.poll()                # one pass: FIFOs -> samples -> filter -> frames; commands; 1 Hz
        clock.idle()              # board: machine.idle() / wait for the IMU's INT1; virtual: advance

The pace comes from the IMUs: poll() emits as many samples as the FIFOs hold (the watermark
raises INT1 every few samples), so a late pass loses nothing and the loop never sleeps a
fixed time. `clock` gives ticks_us() (30-bit wrap, like time.ticks_us) and idle().
Per sample (`_on_sample`) nothing is allocated: raw values live in the sampler's list, frames
in the encoder's buffer (checked under heap_lock in the MicroPython VM by
tests/test_firmware_vm.py). Commands are read only when bytes arrive.
"""
import gc

from shared.compat import const
from shared.protocol import EVENT, RESET, SCHEMA_HASH, Encoder, StreamDecoder, layout
from shared.protocol import schema
from firmware.runtime import commands as device_commands
from firmware.runtime.estimator import Estimator
from firmware.runtime.sensors import SensorSet
from firmware.sampler import wrap_diff

FW_VERSION = (0, 2, 0)
TS_WRAP_BITS = const(30)
_RAW_ID = layout.BY_NAME["raw"].type_id
_HELLO_ID = layout.BY_NAME["hello"].type_id
_STATUS_ID = layout.BY_NAME["status"].type_id
_TS_MASK = const(0x3FFFFFFF)
_SECOND_US = const(1000000)
_STILL_GYRO_C = const(200)   # counts (0.24 rad/s): above it on any IMU a static calibration fails


class Board:
    """What a board adds around the loop; the defaults do nothing (virtual device, tests)."""

    reset_cause = RESET.power_on
    device_id = 0

    def reboot(self):
        pass

    def make_tcp(self):
        """A firmware.transport.TcpServer, or None where there is no Wi-Fi."""
        return None


class Device:
    def __init__(self, plan, transports, clock, cfg, health, board=None):
        self.clock = clock
        self.cfg = cfg
        self.health = health
        self.board = board if board is not None else Board()
        self.transports = list(transports)
        self.decoders = [StreamDecoder(max_pending=256) for _ in self.transports]
        self.enc = Encoder()
        self.sensors = SensorSet(plan, health, cfg.sample_hz)
        self.estimator = Estimator(cfg, self.enc, clock.ticks_us)
        self._shed_seen = False           # the estimator's load guard switched the filter off
        self.running = False
        self.reboot_requested = False
        self.calibrating = 0              # 0 none, 1 static, 2 walking
        self._cal_until = 0
        self._cal_steps = 0
        self._cal_ok = True
        self._cal_prev_ms = 0
        self._reported = health.sensor_health   # HEALTH bits last reported by events
        self._hello = [SCHEMA_HASH, schema.PROTOCOL_VERSION, FW_VERSION[0], FW_VERSION[1], FW_VERSION[2],
                       self.board.device_id & 0xFFFFFFFF, cfg.sample_hz, cfg.state_hz, TS_WRAP_BITS]
        self._rx = bytearray(64)
        self._rx_mv = memoryview(self._rx)
        self._on_sample_cb = self._on_sample      # bound once: no allocation per sample
        self._next_status = 0
        self._boot_us = clock.ticks_us()
        self._secs = 0
        self._tcp = None
        self.samples = 0
        self.frames_sent = 0

    # ---- output ------------------------------------------------------------------------------
    def send(self, frame):
        for t in self.transports:
            t.write(frame)
        self.frames_sent = (self.frames_sent + 1) & _TS_MASK      # stays a small int

    def send_hello(self):
        h = self._hello
        h[6] = self.cfg.sample_hz
        h[7] = self.cfg.state_hz
        self.send(self.enc.encode(_HELLO_ID, self.clock.ticks_us(), h))

    def event(self, code, source=0, value=0):
        self.send(self.enc.event(self.clock.ticks_us(), code, source, value))

    def send_status(self, now):
        h = self.health
        h.uptime_s = self._secs
        h.i2c_errors = self.sensors.i2c_errors() & 0xFFFF
        h.fifo_overruns = self.sensors.fifo_overruns & 0xFFFF
        v = h.status_values(SCHEMA_HASH, self.cfg.fallback, self.board.reset_cause)
        self.send(self.enc.encode(_STATUS_ID, now, v))

    # ---- life cycle --------------------------------------------------------------------------
    def boot(self):
        self.send_hello()
        self.event(EVENT.boot, 0, self.board.reset_cause)
        if self.cfg.fallback:
            self.event(EVENT.config_fallback, 0, 0)
        elif self.cfg.dropped:             # filter values of another layout (firmware/config.py)
            self.event(EVENT.config_fallback, 0, 1)
        if self.cfg.values["wifi"]:
            self.set_wifi(1)
        if self.cfg.values["autostart"]:
            self.start()
        self._next_status = (self.clock.ticks_us() + _SECOND_US) & _TS_MASK

    def start(self):
        self.estimator.reset()
        self._shed_seen = False
        self.running = True
        self.event(EVENT.started, 0, 1 if self.estimator.filter is not None else 0)

    def stop(self):
        self.running = False
        self.calibrating = 0
        self.event(EVENT.stopped, 0, 0)

    def config_changed(self, key):
        """A config value changed: rates re-set the sensors; filter values restart the filter."""
        cfg = self.cfg
        if key in (-1, 1) and cfg.sample_hz != self.sensors.rate_hz:
            self.sensors.configure(cfg.sample_hz)
        if self.running and (key < 0 or key <= 2 or key >= 100):
            self.estimator.reset()

    def set_wifi(self, on):
        if on:
            if self._tcp is None:
                tcp = self.board.make_tcp()
                if tcp is None:
                    return False
                try:
                    tcp.start()
                except OSError:
                    return False
                self._tcp = tcp
                self.transports.append(tcp)
                self.decoders.append(StreamDecoder(max_pending=256))
        elif self._tcp is not None:
            i = self.transports.index(self._tcp)
            self._tcp.stop()
            del self.transports[i]
            del self.decoders[i]
            self._tcp = None
        self.cfg.values["wifi"] = 1 if on else 0
        return True

    # ---- calibration (data collection; the host fits) ----------------------------------------
    def calibrate_static(self, seconds):
        """Stand still for `seconds`: the filter restarts with that long a static start (gyro
        biases, tilt); if anything moves meanwhile the old static start is put back."""
        self.calibrating = 1
        self._cal_ok = True
        self._cal_until = (self.clock.ticks_us() + seconds * _SECOND_US) & _TS_MASK
        self._cal_prev_ms = self.cfg.values["static_ms"]
        self._set_static_ms(seconds * 1000)

    def _set_static_ms(self, ms, restart=True):
        self.cfg.values["static_ms"] = ms
        self.estimator.set_static_us(ms * 1000)
        if restart:
            self.estimator.reset()

    def calibrate_walk(self, steps):
        self.calibrating = 2
        self._cal_steps = self.estimator.steps + steps

    def _calibration_tick(self, t_us):
        raw = self.sensors.raw
        if self.calibrating == 1:
            for k in range(3):
                b = 9 * k + 3
                for j in range(3):
                    g = raw[b + j]
                    if g > _STILL_GYRO_C or g < -_STILL_GYRO_C:
                        self._cal_ok = False
            if wrap_diff(t_us, self._cal_until) >= 0:
                self.calibrating = 0
                if self._cal_ok:
                    self.event(EVENT.calibration_done, 0, 1)
                else:
                    self._set_static_ms(self._cal_prev_ms, restart=False)   # config back; redo it
                    self.event(EVENT.calibration_failed, 0, layout.NACK.bad_state)
        elif self.calibrating == 2 and self.estimator.steps >= self._cal_steps:
            self.calibrating = 0
            self.event(EVENT.calibration_done, 0, 2)

    # ---- the loop ----------------------------------------------------------------------------
    def _on_sample(self):
        s = self.sensors
        t = s.t_us
        raw = s.raw
        self.samples = (self.samples + 1) & _TS_MASK
        est = self.estimator
        if self.cfg.values["raw"] or est.shed:     # no on-board filter: the host estimates
            self.send(self.enc.encode(_RAW_ID, t, raw))
        if self.running:
            f = est.step(raw, t)
            if f is not None:
                self.send(f)                        # (f is the encoder's buffer: send it first)
            if est.shed and not self._shed_seen:    # too slow for the rate (estimator.py)
                self._shed_seen = True
                self.event(EVENT.loop_overrun, 0, est.step_us - est.budget_us)
                if not self.cfg.values["raw"]:      # raw from this very sample on
                    self.send(self.enc.encode(_RAW_ID, t, raw))
            if self.calibrating:
                self._calibration_tick(t)

    def poll(self):
        """One pass of the main loop. Returns the number of samples processed."""
        clock = self.clock
        h = self.health
        now = clock.ticks_us()
        h.begin(now)
        n = self.sensors.poll(now, self._on_sample_cb)
        self._receive()
        now = clock.ticks_us()
        if wrap_diff(now, self._next_status) >= 0:
            self._once_a_second(now)
        h.end(clock.ticks_us(), self.sensors.period_us if n == 0 else n * self.sensors.period_us)
        return n

    def _once_a_second(self, now):
        self._secs += 1
        self._next_status = (self._next_status + _SECOND_US) & _TS_MASK
        if wrap_diff(now, self._next_status) >= 0:     # far behind (a long stall): catch up once
            self._next_status = (now + _SECOND_US) & _TS_MASK
        h = self.health
        h.feed_watchdog()
        h.read_battery()
        self.sensors.retry(now)
        self._report_health(self._reported, h.sensor_health)
        self._reported = h.sensor_health
        self.send_status(now)
        for t in self.transports:
            t.poll()

    def _report_health(self, before, after):
        changed = (before ^ after) & 0x3F
        for bit in range(6):
            if changed & (1 << bit):
                self.event(EVENT.sensor_back if after & (1 << bit) else EVENT.sensor_lost, bit, 0)

    def _receive(self):
        i = 0
        while i < len(self.transports):       # a command may add or remove a link (wifi)
            t = self.transports[i]
            dec = self.decoders[i]
            i += 1
            n = t.read_into(self._rx)
            if not n:
                continue
            bad = dec.frames_bad
            for f in dec.feed(self._rx_mv[:n]):
                self._command(f, t)
            h = self.health
            h.rx_frames_bad = (h.rx_frames_bad + dec.frames_bad - bad) & 0xFFFF

    def _command(self, f, t):
        try:
            reason, result = device_commands.execute(self, f, t)
        except Exception:                          # a bug in one op must not stop the loop
            reason, result = layout.NACK.unsupported, 0
        op = f.values[1] if (f.values is not None and f.name == "command") else 0
        if not 0 <= op <= 255:
            op = 0
        now = self.clock.ticks_us()
        if reason:                                 # answers go to every link: one seq stream
            self.health.cmds_rejected = (self.health.cmds_rejected + 1) & 0xFFFF
            self.send(self.enc.nack(now, f.seq, op, reason))
        else:
            self.send(self.enc.ack(now, f.seq, op, result))


def free_heap():
    return gc.mem_free() if hasattr(gc, "mem_free") else 0
