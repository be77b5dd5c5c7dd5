"""Live monitor: one wearer (or a squad of up to 20) over serial, with logging and guided calibration.

    python -m host.monitor --port /dev/ttyACM0 [--port socket://10.0.0.7:5000 ...] [--baud 921600]
    python -m host.monitor --demo [--headless] [--seconds N] [--capture FILE] [--log DIR]

--port      serial device or any pyserial URL; repeat for several wearers (sized for 20).
--demo      no hardware: a simulated walk-jog-jump session over a pty, from the firmware loop
            over fake chips (tools.virtual_device, issue 6) or, with --demo-device stand-in, the
            host.demo_source stand-in (replays the host engine's estimate).
--headless  no window: one status line per second on stdout (also when there is no display).
--seconds N stop after N seconds of device time (default: until Ctrl-C, or the demo's end).
--capture F save the raw byte stream (F, F-2, ... for several ports); `host.decode F --summary`.
--log DIR   record each wearer's session (host.session: raw bytes, CSV, JSON header).
--calibrate run the guided calibration at the start (in the window: press c at any time).
When a board runs no filter (its load guard switched it off: too slow for its rate, one
`loop_overrun` event; or a build without it) the monitor steps the same filter on the raw packets
(host.monitor_estimate) and shows that estimate; it reads the filter's settings and calibration
from the device (config_get, host.monitor_fetch) unless given them:
--filter-config CONFIG.json  the device config holding them (aslac_settings, aslac_calibration).
The window (matplotlib, redrawn >= 10 Hz) shows speed large, the speed trace with its 1-sigma
band, vertical velocity, distance, cadence, stride length, contact time, the 2-D track, the
contact indicator and link / battery / sensor health; "LINK LOST" when a port vanishes, while
the log is kept and the port retried until it returns. Ctrl-C stops cleanly (exit 130).
"""
import argparse
import os
import sys
import time

from host.link import Link
from host.monitor_state import Wearer
from host.session import SessionLog, SIDECAR_KEYS
from shared.protocol import Encoder, StreamDecoder
from shared.protocol import commands

DRAW_PERIOD_S = 0.1          # >= 10 Hz redraw
STATUS_PERIOD_S = 1.0


class Channel:
    """One port: link, decoder, wearer state, optional session log and capture file."""

    def __init__(self, name, port, baud=921600, log_dir=None, capture=None, sidecar=None, device=None):
        self.port = port
        self.link = Link(port, baud)
        self.dec = StreamDecoder()
        self.wearer = Wearer(name)
        self.device = device                      # a host.demo_source.DemoDevice (latency probe)
        self.sidecar = sidecar                    # body, mount, imu_offset_m (calibration, export)
        self.listeners = []                       # callables(frame), e.g. the calibration flow
        self.enc = Encoder()
        self.log = SessionLog(log_dir, port, {"sidecar": sidecar} if sidecar else None) if log_dir else None
        self.capture = open(capture, "wb") if capture else None
        self._n_events = 0
        self.last_data = time.monotonic()
        self.fetch = None                         # host.monitor_fetch.ConfigFetch, when needed
        self._fetch_restarts = 0

    def poll(self):
        """Read, log, decode; returns the number of bytes read."""
        data = self.link.read()
        for when, state, detail in self.link.events[self._n_events:]:
            self.wearer.link_state = state
            if self.log is not None:
                self.log.note_link(when, state, detail)
            if state == "up":
                self.send("hello")              # who is there (again), after a (re)connect
        self._n_events = len(self.link.events)
        if not data:
            self._fetch_filter()                # resends fall due without new data too
            return 0
        self.last_data = time.monotonic()
        if self.capture is not None:
            self.capture.write(data)
            self.capture.flush()
        frames = self.dec.feed(data)
        if self.log is not None:
            self.log.write(data, frames)
        for f in frames:
            self.wearer.update(f)
            for fn in self.listeners:
                fn(f)
        self._fetch_filter()
        return len(data)

    def refetch(self):
        """New filter values were written to the device (guided calibration): a host filter
        built from the ones read before is dropped, and they are read again when needed."""
        w = self.wearer
        if self.fetch is not None:
            if w.host_filter is not None and w.host_filter is self.fetch.attached:
                w.host_filter = None
            if self.fetch.on_frame in self.listeners:
                self.listeners.remove(self.fetch.on_frame)
            self.fetch = None
        w.filter_note = ""

    def _fetch_filter(self):
        """The board runs no filter and none was given: read its settings from the device."""
        w = self.wearer
        if self.fetch is not None and w.restarts != self._fetch_restarts:
            self.refetch()      # the device rebooted (a new config may have been deployed)
        if self.fetch is None:
            if not w.needs_host_filter or w.link_state != "up":
                return
            from host.monitor_fetch import ConfigFetch
            self.fetch = ConfigFetch(self.send)
            self._fetch_restarts = w.restarts
            self.listeners.append(self.fetch.on_frame)
        f = self.fetch
        if f.error is not None or not w.needs_host_filter:
            return
        f.step()
        if f.error is not None:
            w.filter_note = "filter config not read from the device: " + f.error
        elif f.done:
            try:
                f.attached = f.host_filter("device %s" % self.port)
                w.attach_host_filter(f.attached)
            except ValueError as e:
                f.error = str(e)
                w.filter_note = str(e)
        else:
            w.filter_note = "reading the filter config from the device, %d/%d" % f.progress

    def send(self, op, *args):
        """Send a command (bounds checked by shared.protocol.commands); returns its seq or None."""
        seq = self.enc.seq
        frame = commands.build(self.enc, int(time.monotonic() * 1e6) & 0x3FFFFFFF, op, *args)
        return seq if self.link.write(frame) else None

    def latency_s(self):
        """Now minus the time the device sent the newest state shown (simulated devices only)."""
        d = self.device
        if d is None or self.wearer.t_now is None or getattr(d, "t0_wall", None) is None:
            return None
        if hasattr(d, "wall_time_device"):                      # host.demo_source stand-in
            return time.monotonic() - d.wall_time_device(self.wearer.t_now)
        # tools.virtual_device: its firmware clock read sim0_us at t0_wall, paced at `speed`
        return time.monotonic() - (d.t0_wall + (self.wearer.t_now * 1e6 - d.sim0_us) / 1e6 / d.speed)

    def close(self):
        tail = self.dec.finish()
        for f in tail:
            self.wearer.update(f)
        if self.log is not None:
            self.log.write(b"", tail)
            self.log.close(self.dec.stats())
        if self.capture is not None:
            self.capture.close()
        self.link.close()


class Monitor:
    def __init__(self, channels, headless=True, seconds=None, out=sys.stdout, calibrate=False):
        self.ch = channels
        self.headless = headless
        self.seconds = seconds
        self.out = out
        self.view = None
        self.calib = None
        self.draws = 0
        self.latencies = []
        self.cpu_s = 0.0
        self.wall_s = 0.0
        self._interactive = False
        if calibrate:
            self.start_calibration()

    def start_calibration(self):
        """A new guided calibration on the first channel (`c`); one that is still running is
        kept (the board would refuse a second still window as busy)."""
        from host.monitor_calib import CalibrationFlow
        if self.calib is not None:
            if not self.calib.finished:
                return self.calib
            self.calib.detach()
        self.calib = CalibrationFlow(self.ch[0])
        if self.view is not None and hasattr(self.view, "calib"):
            self.view.calib = self.calib
        return self.calib

    def open_view(self, interactive):
        from host.monitor_view import make_view
        self.view = make_view([c.wearer for c in self.ch], self.calib)
        if interactive:
            import matplotlib.pyplot as plt
            self.view.fig.canvas.mpl_connect("key_press_event",
                                             lambda e: self.start_calibration() if e.key == "c" else None)
            plt.show(block=False)
        return self.view

    def draw(self, interactive=False):
        self.view.render(gui=interactive)
        self.draws += 1

    def _done(self):
        if self._interactive:
            import matplotlib.pyplot as plt
            if not plt.fignum_exists(self.view.fig.number):
                return True                     # the window was closed
        ws = [c.wearer for c in self.ch]
        if self.seconds is not None and all(w.elapsed_s >= self.seconds for w in ws):
            return True
        devs = [c.device for c in self.ch if c.device is not None]
        quiet = all(time.monotonic() - c.last_data > 0.3 for c in self.ch)
        return bool(devs) and len(devs) == len(self.ch) and all(d.done.is_set() for d in devs) and quiet

    def status_line(self):
        if len(self.ch) == 1:
            line = self.ch[0].wearer.status_line()
        else:
            line = " | ".join("%s %.2fm/s %.0fm %s" % (c.wearer.name, c.wearer.speed_m_s, c.wearer.distance_m,
                                                       c.wearer.link_state) for c in self.ch)
        if self.calib is not None and not self.calib.finished:
            line += " | calibration: " + self.calib.text().replace("\n", "; ")
        return line

    def run(self, interactive=False):
        """Poll every channel until done; returns 0 (KeyboardInterrupt propagates to main)."""
        self._interactive = interactive and self.view is not None
        t_wall, t_cpu = time.monotonic(), time.thread_time()
        last_status = last_draw = time.monotonic()
        try:
            while not self._done():
                n = 0
                for c in self.ch:
                    n += c.poll()
                if self.calib is not None:
                    self.calib.step()
                now = time.monotonic()
                if self.view is not None and (now - last_draw >= DRAW_PERIOD_S):
                    last_draw = now
                    self.draw(interactive)
                    lat = [c.latency_s() for c in self.ch]
                    self.latencies += [x for x in lat if x is not None]
                if self.headless and now - last_status >= STATUS_PERIOD_S:
                    last_status = now
                    print(self.status_line(), file=self.out, flush=True)
                if n == 0:
                    time.sleep(0.002)
        finally:
            self.wall_s = time.monotonic() - t_wall
            self.cpu_s = time.thread_time() - t_cpu
        return 0

    def close(self):
        for c in self.ch:
            c.close()


def _has_display():
    import matplotlib
    backend = matplotlib.get_backend().lower()
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and backend != "agg"


def build(args, out=sys.stdout):
    """Channels (and stand-in devices for --demo) from parsed arguments; returns the Monitor."""
    from host import demo_source
    ports = list(args.port or [])
    devices = {}
    sidecar = None
    kind = args.demo_device
    if args.demo and kind == "auto":
        try:
            import tools.virtual_device  # noqa: F401
            kind = "virtual"
        except ImportError as e:
            print("monitor: tools.virtual_device unavailable (%s); using the stand-in device" % e, file=sys.stderr)
            kind = "stand-in"
    if args.demo:
        for _ in range(max(1, args.demo_wearers)):
            if kind == "virtual":
                from tools import virtual_device
                rec = demo_source.make_demo_recording()[0] if not args.demo_recording else args.demo_recording
                p, _stop = virtual_device.start(rec, "pty", speed=args.demo_speed, wait_for_host=True)
                devices[p] = virtual_device.DEVICES[p]
            else:
                p = demo_source.start_demo_device(args.demo_recording, speed=args.demo_speed,
                                                  engine=args.demo_engine)
                devices[p] = demo_source.DEVICES[p]
            ports.append(p)
        rec = next(iter(devices.values())).rec
        sidecar = {k: rec.meta[k] for k in SIDECAR_KEYS if k in rec.meta}
    if args.sidecar:
        import json
        with open(args.sidecar) as f:
            sidecar = {k: v for k, v in json.load(f).items() if k in SIDECAR_KEYS}
    if not ports:
        raise SystemExit("monitor: give --port PORT (or --demo)")
    if len(ports) > 20:
        print("monitor: %d wearers; the squad view is sized for 20" % len(ports), file=sys.stderr)
    hf = None
    if args.filter_config:          # refused now, with the reason, not when a board sheds
        from host.monitor_estimate import HostFilter
        try:
            hf = HostFilter.from_config(args.filter_config)
        except (OSError, ValueError) as e:
            raise SystemExit("monitor: --filter-config: %s" % (e,))
    chans = []
    for k, p in enumerate(ports):
        cap = None
        if args.capture:
            cap = args.capture if k == 0 else "%s-%d" % (args.capture, k + 1)
        name = "wearer %d" % (k + 1) if len(ports) > 1 else os.path.basename(p)
        chans.append(Channel(name, p, args.baud, args.log, cap, sidecar, devices.get(p)))
        if hf is not None:          # each wearer its own filter, from the one config read
            chans[-1].wearer.host_filter = HostFilter(hf.sv, hf.cv, source=args.filter_config)
    return Monitor(chans, headless=args.headless, seconds=args.seconds, out=out, calibrate=args.calibrate)


def parser():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--port", action="append", help="serial device or pyserial URL (repeat for several)")
    ap.add_argument("--baud", type=int, default=921600)
    ap.add_argument("--demo", action="store_true", help="simulated wearer over a pty (no hardware)")
    ap.add_argument("--demo-wearers", type=int, default=1, help="--demo: how many simulated wearers")
    ap.add_argument("--demo-speed", type=float, default=1.0, help="--demo: playback speed (1 = real time)")
    ap.add_argument("--demo-device", choices=("auto", "virtual", "stand-in"), default="auto",
                    help="--demo: tools.virtual_device (the firmware loop; auto = when it imports) or the "
                         "host.demo_source stand-in")
    ap.add_argument("--demo-engine", help="--demo: host.process engine (default fixed if available, else float)")
    ap.add_argument("--demo-recording", help="--demo: play this aslac-recording/1 instead of the simulation")
    ap.add_argument("--headless", action="store_true", help="no window: a status line per second")
    ap.add_argument("--seconds", type=float, help="stop after N seconds of device time")
    ap.add_argument("--capture", help="save the raw byte stream to this file")
    ap.add_argument("--log", metavar="DIR", help="record each session under DIR")
    ap.add_argument("--sidecar", help="JSON with body, mount, imu_offset_m for the session header")
    ap.add_argument("--calibrate", action="store_true", help="guided calibration at the start")
    ap.add_argument("--screenshot", help="save the window as PNG at the end")
    ap.add_argument("--filter-config", metavar="CONFIG.json",
                    help="the device config (aslac_settings, aslac_calibration) for the host's run of "
                         "the board's filter when the board runs none (default: read from the device)")
    return ap


def main(argv=None, out=sys.stdout):
    args = parser().parse_args(argv)
    interactive = not args.headless and _has_display()
    if not interactive:
        import matplotlib
        matplotlib.use("Agg")
        args.headless = True
    mon = build(args, out)
    rc = 0
    try:
        if interactive:
            mon.open_view(True)
        mon.run(interactive)
    except KeyboardInterrupt:
        print("monitor: interrupted; logs closed", file=sys.stderr)
        rc = 130
    finally:
        mon.close()
        from host import demo_source
        for c in mon.ch:
            if c.device is not None and c.port in demo_source.DEVICES:
                demo_source.stop_demo_device(c.port)
            elif c.device is not None:
                c.device.stop()
    if args.screenshot:
        if mon.view is None:
            mon.open_view(False)
        mon.view.save(args.screenshot, dpi=80)
    for c in mon.ch:
        w = c.wearer
        print("monitor: %s: distance %.1f m, mean speed %.2f m/s over %.1f s; %s"
              % (w.name, w.distance_m, w.mean_speed_m_s, w.elapsed_s,
                 "log " + c.log.path if c.log is not None else "not logged"), file=out)
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
