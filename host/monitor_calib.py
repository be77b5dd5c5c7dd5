"""Guided calibration in the monitor: "stand still" (3 s countdown), "walk ten steps", result, write.

    flow = CalibrationFlow(channel)      # host.monitor.Channel; the monitor calls flow.step()
    flow.text()                          # what the calibration panel shows now

Steps and the commands of shared.protocol (schema.OP_TABLE) each one sends:
  layout  config_get(CONFIG_KEY_FILTER_LAYOUT) first: a board whose filter values are laid out
          otherwise than this host's (shared.aslac.config_layout.LAYOUT_HASH: another version's
          FIELDS), or that cannot say (older firmware), fails the flow before the wearer stands,
          so nothing is written into the wrong fields
  stand   raw_on, calibrate_static(3): countdown on the device clock while the wearer stands;
          the board ends it with the event calibration_done(1), or calibration_failed when a
          gyro moved: the stand is asked again (at most STAND_TRIES times)
  walk    calibrate_walk(5): the board counts right-foot steps (`state.steps`) and ends it with
          calibration_done(2); progress shown = steps taken (2 per right-foot step)
  compute on the host, from the raw packets of both phases (host.session.recording_from_frames
          with the session's body/mount sidecar): host.reference orientation (gyro biases),
          calibration (mount corrections in degrees, loose-strap / upside-down warnings) and
          contact (FSR thresholds learnt)
  write   the board's filter: config_set of every filter setting (keys 100.., the float
          reference's defaults at the board's rate, host.engines.params.settings_values) and
          every calibration value (keys 210.., host.engines.params.calibration_values of the
          calibration recording: mounts, lengths, gravity, heading offsets, hard iron), at most
          WRITE_WINDOW outstanding; then set_mount(sensor, roll, pitch, yaw mrad) per IMU and
          set_body(mm) (kept in the config for people and tools; the filter runs on the values
          above), config_save. Every command must be acked, a nack fails the flow with its
          reason. (Until session 8 only set_mount / set_body were sent: the board's filter never
          saw the calibration, and a board without filter values kept running none.)
  starting `start`: the board's filter begins on the new values with its static start (the
          wearer is asked to stand still); the monitor reads the values again if it estimates
          for a board that runs none (Channel.refetch).
The FSR thresholds are shown, not written: the board's contact detector learns each sensor's
range itself (its on/off levels are fractions of that range), and the firmware has no threshold
keys (config keys 20..28 are the mounts: writing thresholds there overwrote them).
The stand-in device (host.demo_source) acks these; the firmware stores them in config.json.
"""
import time

import numpy as np

from shared.aslac.config_layout import LAYOUT_HASH
from shared.protocol import EVENT, NACK, OP
from shared.protocol.schema import CONFIG_KEY_CALIBRATION0, CONFIG_KEY_FILTER_LAYOUT, CONFIG_KEY_SETTINGS0

STILL_S = 3
WALK_STEPS = 10
ANKLE_HEIGHT_MM = 80
ACK_TIMEOUT_S = 3.0
STAND_TRIES = 3          # a wearer who moves during the still window is asked again, this often
EVENT_TIMEOUT_S = 3.0    # the board's calibration_done may come this long after the countdown
WALK_TIMEOUT_S = 120.0   # device seconds to take the steps before the flow gives up
WRITE_WINDOW = 8         # commands outstanding while writing (the firmware's small receive buffer)
SEGMENTS = ("pelvis", "thigh", "shank")


class CalibrationFlow:
    def __init__(self, channel, sidecar=None, still_s=STILL_S, steps=WALK_STEPS):
        self.ch = channel
        self.w = channel.wearer
        self.sidecar = sidecar or channel.sidecar
        self.still_s, self.steps = still_s, steps
        self.stage = "start"
        self.message = "starting"
        self.frames = []
        self.result = None
        self.warnings = []
        self.finished = False
        self._pending = {}           # seq -> (op name, sent at)
        self._t0 = None
        self._steps0 = 0
        self._tries = 0
        self._queue = []             # (op, args) still to send while writing
        self._n_write = 0
        self.board_values = None     # {"settings": [...], "calibration": [...]} written
        self._board = {}             # the board's calibration events: phase -> "done" / "failed"
        self._layout_ok = False      # the board's filter-value layout is this host's
        channel.listeners.append(self._on_frame)

    def _on_frame(self, f):
        if self.stage in ("stand", "walk") and f.name in ("raw", "hello"):
            self.frames.append(f)
        if f.name == "event" and f.values is not None:
            code = f.get("code")
            if code == EVENT.calibration_done and f.get("value") in (1, 2):
                self._board[f.get("value")] = "done"
            elif code == EVENT.calibration_failed and self.stage == "stand":
                self._board[1] = "failed"
        if f.name in ("ack", "nack") and f.values is not None:
            seq = f.get("cmd_seq")
            if seq in self._pending:
                name = self._pending.pop(seq)[0]
                if name == "config_get":
                    self._on_layout(f)
                elif f.name == "nack":
                    self._fail("%s refused: %s" % (name, NACK.name_of(f.get("reason"))))

    def _on_layout(self, f):
        if f.name == "nack":
            return self._fail("the board does not report its filter-value layout (a firmware older "
                              "than this host): flash this checkout's firmware, nothing written")
        theirs = f.get("result") & 0xFFFF
        if theirs != LAYOUT_HASH:
            return self._fail("the board lays out its filter values otherwise than this host "
                              "(layout 0x%04X, host 0x%04X): update firmware or host, nothing "
                              "written" % (theirs, LAYOUT_HASH))
        self._layout_ok = True

    def detach(self):
        """Stop listening to the channel (a finished flow replaced by a new one)."""
        if self._on_frame in self.ch.listeners:
            self.ch.listeners.remove(self._on_frame)

    def _send(self, op, *args):
        seq = self.ch.send(op, *args)
        if seq is None:
            self._fail("link down: %s not sent" % op)
        else:
            self._pending[seq] = (op, time.monotonic())

    def _stand(self):
        """(Again) ask the board for a still window; the raw packets start over with it."""
        self._tries += 1
        self.frames = []
        self._send("calibrate_static", self.still_s)
        self.stage, self._t0 = "stand", self.w.t_now

    def _fail(self, why):
        self.stage, self.message, self.finished = "failed", why, True

    def step(self):
        """Advance the flow; called by the monitor loop after every poll."""
        if self.finished:
            return
        for seq, (op, sent) in list(self._pending.items()):
            if time.monotonic() - sent > ACK_TIMEOUT_S:
                return self._fail("no ack for %s" % op)
        w = self.w
        if self.stage == "start":
            if w.link_state != "up" or w.t_now is None:
                self.message = "waiting for the device"
                return
            self._send("config_get", CONFIG_KEY_FILTER_LAYOUT)
            self.stage, self.message = "layout", "checking the device's filter layout"
            return
        if self.stage == "layout":
            if not self._layout_ok:
                return                  # its ack is due (ACK_TIMEOUT_S fails the flow above)
            self._send("raw_on")
            self._stand()
        if self.stage == "stand":
            left = self.still_s - (w.t_now - self._t0)
            self.message = "STAND STILL  %d" % max(1, int(np.ceil(left)))
            if self._tries > 1:
                self.message += "  (moved: again, %d of %d)" % (self._tries, STAND_TRIES)
            board = self._board.pop(1, None)
            if board == "failed":
                if self._tries >= STAND_TRIES:
                    return self._fail("the wearer moved during the still window %d times"
                                      % self._tries)
                self._stand()
                return
            if board == "done":
                # the board counts right-foot steps: half the steps asked for, 4..40
                self._send("calibrate_walk", max(4, min(40, (self.steps + 1) // 2)))
                self.stage, self._steps0, self._t0 = "walk", w.steps, w.t_now
            elif left < -EVENT_TIMEOUT_S:
                return self._fail("no calibration_done from the device after the still window")
        if self.stage == "walk":
            taken = 2 * ((w.steps - self._steps0) & 0xFFFF)
            self.message = "WALK TEN STEPS  %d / %d" % (min(taken, self.steps), self.steps)
            if self._board.pop(2, None) == "done":
                self.stage = "compute"
            elif w.t_now - self._t0 > WALK_TIMEOUT_S:
                return self._fail("%d steps not seen in %d s" % (self.steps, WALK_TIMEOUT_S))
        if self.stage == "compute":
            self.message = "computing"
            try:
                self._compute()
            except Exception as e:  # any failure of the fit is shown, the monitor keeps running
                return self._fail("calibration failed: %s" % e)
            self._write()
            self.stage = "write"
        if self.stage == "write":
            while self._queue and len(self._pending) < WRITE_WINDOW and not self.finished:
                self._send(*self._queue.pop(0))
            done = self._n_write - len(self._queue) - len(self._pending)
            self.message = "writing the filter to the board  %d / %d" % (done, self._n_write)
            if not self._queue and not self._pending and not self.finished:
                self._send("start")
                self.stage = "starting"
        if self.stage == "starting" and not self._pending and not self.finished:
            self.ch.refetch()
            self.stage, self.finished = "done", True
            self.message = "written to the board: STAND STILL 3 s, the filter starts"

    def _compute(self):
        from host.engines import params
        from host.reference import calibration, contact
        from host.session import recording_from_frames
        if not self.sidecar:
            raise ValueError("no body dimensions and mounts (monitor --sidecar JSON)")
        side = dict(self.sidecar, static_s=float(self.still_s))
        rec = recording_from_frames(self.frames, side, name="calibration")
        static = rec.static_mask
        # the orientation and calibration the board's filter values are made from (as the
        # float pipeline runs them): what is shown and written as mounts is what it runs on
        hard = {s: params.hard_iron_fit_ut(rec, s) for s in SEGMENTS}
        orient = params.float_orientation(rec, hard)
        cal = calibration.calibrate(rec, orient)
        con = contact.detect_contact(rec.fsr, rec.rate_hz, static_mask=static, t=rec.t,
                                     gyr_shank=rec.imu["shank"]["gyr"])
        k = int(np.sum(static)) - 1
        self.result = {
            "gyro_bias_deg_s": {s: np.degrees(orient[s].gyro_bias[max(k, 0)]).tolist() for s in SEGMENTS},
            "mount_correction_deg": dict(cal.diagnostics.get("mount_correction_deg", {})),
            "mount": {s: np.asarray(cal.mount[s]).tolist() for s in SEGMENTS},
            "fsr_threshold": np.asarray(con.thresholds[-1]).tolist(),
            "lengths": {"thigh_length_m": cal.lengths["thigh_length_m"],
                        "shank_length_m": cal.lengths["shank_length_m"],
                        "pelvis_to_hip_m": np.asarray(cal.lengths["pelvis_to_hip_m"]).tolist()}}
        self.warnings = list(cal.warnings)
        self.board_values = {"settings": params.settings_values(float(rec.rate_hz)),
                             "calibration": params.calibration_values(rec, orient, cal)}

    def _write(self):
        from scipy.spatial.transform import Rotation
        r = self.result
        bv = self.board_values
        q = [("config_set", CONFIG_KEY_SETTINGS0 + i, int(x)) for i, x in enumerate(bv["settings"])]
        q += [("config_set", CONFIG_KEY_CALIBRATION0 + i, int(x))
              for i, x in enumerate(bv["calibration"])]
        for k, s in enumerate(SEGMENTS):
            rpy = Rotation.from_matrix(np.asarray(r["mount"][s])).as_euler("xyz")
            mrad = [int(np.clip(round(a * 1000), -3142, 3142)) for a in rpy]
            q.append(("set_mount", k, *mrad))
        L = r["lengths"]
        hip = int(np.clip(round(1000 * abs(L["pelvis_to_hip_m"][1])), 0, 400))
        q.append(("set_body", int(round(1000 * L["thigh_length_m"])),
                  int(round(1000 * L["shank_length_m"])), ANKLE_HEIGHT_MM, hip))
        q.append(("config_save",))
        self._queue, self._n_write = q, len(q)

    def text(self):
        lines = ["calibration: %s" % self.stage, self.message]
        r = self.result
        if r:
            for s in SEGMENTS:
                b = r["gyro_bias_deg_s"][s]
                lines.append("%-6s bias %+.2f %+.2f %+.2f deg/s" % (s, b[0], b[1], b[2]))
            lines.append("mount corr " + "  ".join("%s %.1f" % (s[:2], r["mount_correction_deg"].get(s, 0.0))
                                                  for s in SEGMENTS) + " deg")
            lines.append("FSR on " + " ".join("%.3f" % x for x in r["fsr_threshold"])
                         + " (learnt; the board learns its own)")
        for wtext in self.warnings[:3]:
            lines.append("WARNING " + wtext[:60])
        return "\n".join(lines)


_OPS_USED = (OP.raw_on, OP.calibrate_static, OP.calibrate_walk, OP.config_get, OP.config_set,
             OP.set_mount, OP.set_body, OP.config_save, OP.start)   # all in schema.OP_TABLE (import fails loudly if one is renamed)
