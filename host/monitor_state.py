"""What the monitor knows about one wearer, from the decoded frames (no drawing, no I/O).

    w = Wearer("A")
    for frame in decoder.feed(link.read()):
        w.update(frame)
    w.speed_m_s, w.distance_m, w.cadence_spm, w.stride_m, w.contact_s, w.health_text()

Speed is the horizontal root speed of the last `state` packet; distance the horizontal path
length of the state positions (the same sum host.monitor compares with host.process's
estimate); steps are right-foot heel strikes (state.steps), so a stride (right to right) is two
steps: cadence (steps/min) = 120 / mean duration and stride length = mean distance of the last
STRIDES_SHOWN strides (each < MAX_STRIDE_S; 0 when standing), ground-contact time = mean
right-foot contact duration of the last few contacts. Traces keep the last TRACE_S of device time.
When the board runs no filter, a host.monitor_estimate.HostFilter (given, or read from the device
later: attach_host_filter) steps the raw packets instead, from the board filter's start on.
"""
import collections
import math

from shared.protocol import CONTACT, EVENT, HEALTH, QUALITY
from shared.protocol.timebase import Unwrapper

TRACE_S = 20.0
MAX_STRIDE_S = 2.5           # a longer gap between right heel strikes is standing, not a stride
STRIDES_SHOWN = 4
MAX_TRACK_POINTS = 20000
BACKLOG_SAMPLES = 12000      # 60 s of raw frames at 200 Hz (a host filter read from the device)
_HEALTH_NAMES = [m for m in ("pelvis_imu", "pelvis_mag", "thigh_imu", "thigh_mag", "shank_imu", "shank_mag",
                             "fsr_adc", "fsr_heel", "fsr_lat_mid", "fsr_met1", "fsr_hallux", "battery")]


class Wearer:
    def __init__(self, name="wearer", state_hz=50):
        self.name = name
        n = int(TRACE_S * 100) + 10
        self.t = collections.deque(maxlen=n)          # device time, s
        self.speed = collections.deque(maxlen=n)      # horizontal m/s
        self.sigma = collections.deque(maxlen=n)      # 1-sigma m/s
        self.vz = collections.deque(maxlen=n)         # m/s
        self.track = collections.deque(maxlen=MAX_TRACK_POINTS)   # (x, y) m
        self.clock = Unwrapper(30)
        self.t_now = None
        self.t_first = None
        self.speed_m_s = 0.0
        self.sigma_m_s = 0.0
        self.vz_m_s = 0.0
        self.distance_m = 0.0
        self.speed_sum = 0.0            # integral of speed dt (for the mean speed)
        self._last_p = None
        self.steps = 0
        self._steps_at_backlog = 0
        self._steps_raw = None
        self.step_times = collections.deque(maxlen=64)
        self.step_dist = collections.deque(maxlen=64)
        self.contacts = collections.deque(maxlen=8)   # durations of right-foot contacts, s
        self._contact_on = None
        self.contact = 0
        self.quality = 0
        self.status = None
        self.firmware = None
        self.device_id = None
        self.link_state = "connecting"
        self.events = collections.deque(maxlen=20)
        self.acks = collections.deque(maxlen=50)      # (seq, op, result or None, nack reason or None)
        self.frames = 0
        self.restarts = 0               # device reboots seen (hello seq 0 mid-session)
        self._t_offset = None           # after a reboot: device time continues from here
        self._t_zero = None
        self.host_filter = None         # host.monitor_estimate.HostFilter (--filter-config)
        self.board_filter = True        # False: the board runs no filter (states are zeros)
        self.filter_note = ""           # why there is no host estimate yet (host.monitor)
        self._t_started_us = None       # device time of the last `started` event
        # raw frames since the board's filter start while neither filter runs: replayed into a
        # host filter that arrives later (read from the device), so it starts where the board's did
        self._backlog = collections.deque(maxlen=BACKLOG_SAMPLES)

    # -- input ---------------------------------------------------------------------------------
    def update(self, f):
        if f.values is None:
            return
        self.frames += 1
        if f.name == "hello":
            bits = f.get("ts_wrap_bits")
            if bits != self.clock.bits:
                self.clock.set_bits(bits)
            if f.seq == 0 and self.t_now is not None:
                self._rebooted()
            self.firmware = "%d.%d.%d" % (f.get("fw_major"), f.get("fw_minor"), f.get("fw_patch"))
            self.device_id = f.get("device_id")
        t = self.clock.update(f.t_us) * 1e-6
        if self._t_offset is not None:
            if self._t_zero is None:
                self._t_zero = t
            t = self._t_offset + (t - self._t_zero) + 1e-3
        if f.name == "state":
            if self.board_filter or self.host_filter is None:
                self._state(t, f.physical())
        elif f.name == "raw":
            if not self.board_filter and self.host_filter is not None:
                self._host_step(t, f)
            elif not self.board_filter:
                if not self._backlog:
                    self._steps_at_backlog = self.steps
                self._backlog.append((t, f))
        elif f.name == "status":
            self.status = f.physical()
        elif f.name == "event":
            code = f.get("code")
            if code == EVENT.started:       # value 0: a build without the on-board filter
                self.board_filter = f.get("value") != 0
                self._t_started_us = f.t_us
                self._backlog.clear()
                if self.host_filter is not None:
                    self.host_filter.stop()         # restarts on the next raw packet
            elif code == EVENT.loop_overrun:        # the board's load guard: filter off, raw on
                self.board_filter = False
            self._event(t, code, f.get("value"))
        elif f.name == "ack":
            self.acks.append((f.get("cmd_seq"), f.get("op"), f.get("result"), None))
        elif f.name == "nack":
            self.acks.append((f.get("cmd_seq"), f.get("op"), None, f.get("reason")))

    @property
    def needs_host_filter(self):
        """The board runs no filter and the monitor has none either."""
        return not self.board_filter and self.host_filter is None

    def attach_host_filter(self, hf):
        """Use `hf` from now on; the raw frames since the board's filter start are stepped through
        it first, and the zero states shown meanwhile are replaced by its estimate."""
        self.host_filter = hf
        backlog = list(self._backlog)
        self._backlog.clear()
        if not backlog or self.board_filter:
            return
        t0 = backlog[0][0]
        while self.t and self.t[-1] > t0:        # the zero states since the shed sample
            for d in (self.t, self.speed, self.sigma, self.vz, self.track):
                d.pop()
        while self.step_times and self.step_times[-1] > t0:    # and the heel-FSR steps they
            self.step_times.pop()                              # carried: the filter counts
            self.step_dist.pop()                               # its own from t0 on
        self.steps = self._steps_at_backlog
        self._steps_raw = None
        self.t_now = self.t[-1] if self.t else None
        self._last_p = self.track[-1] if self.track else None
        if self.t_now is None:
            self.t_first = None
        for t, f in backlog:
            self._host_step(t, f)

    def _host_step(self, t, f):
        hf = self.host_filter
        if not hf.running:
            hf.start(self._t_started_us, f.t_us)
        p = hf.feed(f)
        if p is not None:
            self._state(t, p)

    def _rebooted(self):
        """The device restarted (hello with seq 0): its clock, position and step count start again;
        distance and time carry on from where they were (the reboot is a gap, not a jump)."""
        self.restarts += 1
        self.clock.reset()
        self._t_offset, self._t_zero = self.t_now, None
        self._last_p = None
        self._steps_raw = None
        self._contact_on = None

    def _state(self, t, p):
        vx, vy, vz = p["root_vel_x"], p["root_vel_y"], p["root_vel_z"]
        sp = math.hypot(vx, vy)
        if self.t_now is not None and t > self.t_now:
            self.speed_sum += sp * (t - self.t_now)
        if self.t_first is None:
            self.t_first = t
        self.t_now = t
        self.speed_m_s, self.vz_m_s, self.sigma_m_s = sp, vz, p["vel_sigma"]
        self.t.append(t)
        self.speed.append(sp)
        self.sigma.append(p["vel_sigma"])
        self.vz.append(vz)
        xy = (p["pos_x"], p["pos_y"])
        if self._last_p is not None:
            self.distance_m += math.hypot(xy[0] - self._last_p[0], xy[1] - self._last_p[1])
        self._last_p = xy
        self.track.append(xy)
        self.contact, self.quality = p["contact"], p["quality"]
        s = p["steps"]
        if self._steps_raw is not None and s != self._steps_raw:
            d = (s - self._steps_raw) & 0xFFFF
            if d < 0x8000:
                self.steps += d
                for _ in range(d):
                    self.step_times.append(t)
                    self.step_dist.append(self.distance_m)
        self._steps_raw = s
        foot = bool(p["contact"] & CONTACT.foot)
        if foot and self._contact_on is None:
            self._contact_on = t
        elif not foot and self._contact_on is not None:
            self.contacts.append(t - self._contact_on)
            self._contact_on = None

    def _event(self, t, code, value):
        self.events.append((t, EVENT.name_of(code) if code else "?", value))

    # -- derived -------------------------------------------------------------------------------
    @property
    def elapsed_s(self):
        return 0.0 if self.t_first is None else self.t_now - self.t_first

    @property
    def mean_speed_m_s(self):
        e = self.elapsed_s
        return self.speed_sum / e if e > 0 else 0.0

    def _recent_strides(self):
        """(duration s, length m) of the last STRIDES_SHOWN strides, each shorter than MAX_STRIDE_S;
        none when the last right heel strike is older than that (standing)."""
        if self.t_now is None or not self.step_times or self.t_now - self.step_times[-1] > MAX_STRIDE_S:
            return []
        ts, ds = list(self.step_times)[-STRIDES_SHOWN - 1:], list(self.step_dist)[-STRIDES_SHOWN - 1:]
        out = [(t1 - t0, d1 - d0) for t0, t1, d0, d1 in zip(ts[:-1], ts[1:], ds[:-1], ds[1:])
               if 0 < t1 - t0 < MAX_STRIDE_S]
        return out

    @property
    def cadence_spm(self):
        """Steps per minute, both feet: 120 / mean stride duration of the last strides."""
        r = self._recent_strides()
        return 120.0 * len(r) / sum(d for d, _ in r) if r else 0.0

    @property
    def stride_m(self):
        """Mean stride length (right heel strike to right heel strike), m, of the last strides."""
        r = self._recent_strides()
        return sum(x for _, x in r) / len(r) if r else 0.0

    @property
    def contact_s(self):
        """Mean right-foot ground-contact time of the last few contacts (< 2 s: no standing), s."""
        c = [x for x in self.contacts if x < 2.0][-4:]
        return sum(c) / len(c) if c else 0.0

    @property
    def battery_v(self):
        return None if self.status is None else self.status["battery_mv"]

    def health_problems(self):
        """Names of sensors the last status reports missing (HEALTH bits clear)."""
        if self.status is None:
            return []
        h = self.status["sensor_health"]
        return [n for n in _HEALTH_NAMES if not h & getattr(HEALTH, n)]

    def health_text(self):
        if self.link_state != "up":
            return "LINK LOST" if self.link_state == "lost" else self.link_state
        bad = self.health_problems()
        s = "sensors ok" if self.status is not None and not bad else ("no status yet" if not bad else
                                                                      "missing: " + ", ".join(bad))
        if self.quality & QUALITY.degraded:
            s += "; degraded"
        if not self.board_filter:
            s += ("; host estimate (board filter off)" if self.host_filter is not None
                  else "; board filter off: no estimate (%s)" % (self.filter_note or
                                                                 "--filter-config"))
        return s

    def status_line(self):
        return ("%s t=%.1fs link=%s speed=%.2fm/s +-%.2f vz=%+.2f dist=%.1fm cadence=%.0f/min stride=%.2fm "
                "contact=%.2fs batt=%s %s" % (
                    self.name, self.elapsed_s, self.link_state, self.speed_m_s, self.sigma_m_s, self.vz_m_s,
                    self.distance_m, self.cadence_spm, self.stride_m, self.contact_s,
                    "-" if self.battery_v is None else "%.2fV" % self.battery_v, self.health_text()))
