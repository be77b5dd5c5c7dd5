"""Process a recording into a velocity/position estimate CSV.

    python -m host.process REC.csv --out OUT.csv --engine float [--smooth] [--paper]
                           [--bias-mode state|window|none] [--[no-]chain-heading]
                           [--sensor-delay-ms MS] [--bias-frame world|pelvis]
                           [--[no-]error-state] [--fix-window N] [--static-s S]

Reads an aslac-recording/1 (REC.csv with its REC.json sidecar beside it) and writes one row per
input sample: t, vx, vy, vz, px, py, pz (root point, world frame, z up, m/s and m), contact,
speed (horizontal, m/s), the 1-sigma columns sigma_vx..sigma_pz, flags (bits in
host.reference.pipeline), and the naive integration columns *_naive (figs. 15-16).
Engines (the ENGINES registry): `float` (host.reference, numpy float64); `fixed` and
`micropython` (issue 5, host/engines); an engine that is not ready says so clearly.
Static start: the sidecar's static_s; when it declares none (0), an opening stand found in the
IMUs (every one still and upright for >= 1 s, host/static_start.py) is taken instead and a note
says so; --static-s S sets it for this run (0: none), for every engine alike.
Progress goes to stderr; Ctrl-C stops cleanly with exit status 130.
"""
import argparse
import sys
import time


class EngineUnavailable(RuntimeError):
    pass


def options_kwargs(args):
    """PipelineOptions keyword arguments from this command's options (--paper: pipeline.PAPER,
    then --bias-mode, --[no-]chain-heading, --smooth, ...); the float engine and the board
    engines (host/engines/fixed.py) build their options from this one place."""
    from host.reference import pipeline
    kw = dict(pipeline.PAPER) if getattr(args, "paper", False) else {}
    for name in ("bias_mode", "chain_heading", "bias_frame", "error_state"):
        if getattr(args, name, None) is not None:
            kw[name] = getattr(args, name)
    kw["smooth"] = bool(getattr(args, "smooth", False))
    kw["sensor_delay_s"] = (getattr(args, "sensor_delay_ms", 0.0) or 0.0) * 1e-3
    kw["fix_window_n"] = getattr(args, "fix_window", 0) or 0
    return kw


def _float_engine(rec, args, progress):
    from host.reference import pipeline
    return pipeline.run(rec, pipeline.PipelineOptions(progress=progress, **options_kwargs(args)))


def _not_yet(name):
    def engine(rec, args, progress):
        raise EngineUnavailable("engine '%s' is not available yet (it arrives with issue 5); "
                                "use --engine float" % name)
    return engine


def _board_engine(name):
    def engine(rec, args, progress):     # host/engines (issue 5): shared/aslac, integer filter
        import importlib
        mod = importlib.import_module("host.engines." + name)
        try:
            mod.check_options(args)
        except ValueError as e:
            raise EngineUnavailable(str(e))
        return mod.engine(rec, args, progress)
    return engine


# name -> callable(rec, args, progress) -> columns dict. Later engines register here.
ENGINES = {
    "float": _float_engine,
    "fixed": _board_engine("fixed"),
    "micropython": _board_engine("micropython"),
}


def _progress_printer(stream, min_interval_s=0.5):
    state = {"t": 0.0}

    def progress(stage, frac):
        now = time.time()
        if now - state["t"] >= min_interval_s or frac >= 1.0:
            state["t"] = now
            print("process: %3.0f%% %s" % (100.0 * frac, stage), file=stream, flush=True)
    return progress


def input_warnings(rec):
    """Lines saying which IMUs moved in the declared static start (quality.static_start_motion:
    the filters take their first inclination and gyro bias there) and which are an importer's
    placeholders; the estimate still runs."""
    from host.reference.quality import STATIC_TILT_MAX_DEG, static_start_motion
    static_s = float(rec.meta.get("static_s", 0.0))
    out = []
    for seg in sorted(rec.imu):
        ang = static_start_motion(rec.imu[seg]["acc"], static_s, rec.rate_hz)
        if ang is not None:
            out.append("the %s IMU tilted by %.1f deg during the declared static start "
                       "(static_s %.2f s; a still body moves < %.0f deg): the filters take their "
                       "starting inclination there, and their gyro bias from what of it reads as "
                       "rest, so the estimate may drift; "
                       "record the static start standing still, or declare a shorter static_s"
                       % (seg, ang, static_s, STATIC_TILT_MAX_DEG))
    partial = rec.meta.get("partial")
    held = partial.get("placeholder") if isinstance(partial, dict) else None
    segs = [x for x in held if x in rec.imu] if isinstance(held, list) else []
    if segs:        # an importer's stand-in for a sensor the dataset lacks (docs/importers.md)
        out.append("the sidecar marks the %s IMU%s as placeholders (partial.placeholder): not "
                   "measurements, so the kinematic fixes through %s are meaningless and so is "
                   "the estimate's velocity" % (" and ".join(segs), "s" if len(segs) > 1 else "",
                                                "them" if len(segs) > 1 else "it"))
    return out


def static_start(rec, static_s=None, stream=sys.stderr):
    """Set rec.meta["static_s"] for this run: static_s if given (s >= 0, within the recording),
    else the sidecar's, or an undeclared opening stand (host/static_start.py) with a note."""
    from host.recording import RecordingError
    dur = float(rec.t[-1] - rec.t[0]) if len(rec.t) > 1 else 0.0
    if static_s is not None:
        if not (0.0 <= static_s <= dur):
            raise RecordingError("--static-s %g: outside 0..%.2f s (the recording's duration)"
                                 % (static_s, dur))
        rec.meta["static_s"] = float(static_s)
        return
    from host.static_start import undeclared_standing_s
    s, why = undeclared_standing_s(rec)
    if s is not None:
        rec.meta["static_s"] = s
        print("process: note: the sidecar declares no static start, but %s: taking static_s = "
              "%.2f s (--static-s 0 to run without one)" % (why, s), file=stream)


def process(rec_path, out_path, engine="float", smooth=False, bias_mode=None,
            chain_heading=None, quiet=False, stream=sys.stderr, paper=False,
            sensor_delay_ms=0.0, bias_frame=None, error_state=None, fix_window=0, static_s=None):
    """Read rec_path, run the engine, write out_path; returns the column dict."""
    from host.recording import read_recording, write_estimate
    if engine not in ENGINES:
        raise EngineUnavailable("unknown engine '%s' (known: %s)"
                                % (engine, ", ".join(sorted(ENGINES))))
    args = argparse.Namespace(smooth=smooth, bias_mode=bias_mode, chain_heading=chain_heading,
                              paper=paper, sensor_delay_ms=sensor_delay_ms,
                              bias_frame=bias_frame, error_state=error_state,
                              fix_window=fix_window)
    rec = read_recording(rec_path)
    static_start(rec, static_s, stream)
    for line in input_warnings(rec):
        print("process: warning: " + line, file=stream)
    progress = None if quiet else _progress_printer(stream)
    n = len(rec.t)
    t0 = time.time()
    cols = ENGINES[engine](rec, args, progress)
    write_estimate(out_path, cols)
    if not quiet:
        dur = float(rec.t[-1] - rec.t[0]) if n > 1 else 0.0
        el = time.time() - t0
        print("process: %d samples (%.1f s) in %.1f s = %.0fx real time -> %s"
              % (n, dur, el, dur / el if el > 0 else float("inf"), out_path), file=stream)
    return cols


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recording", help="REC.csv (aslac-recording/1, REC.json beside it)")
    ap.add_argument("--out", required=True, help="estimate CSV to write")
    ap.add_argument("--engine", default="float",
                    help="float (default), fixed or micropython (the board's filter in CPython "
                         "or in the MicroPython VM)")
    ap.add_argument("--smooth", action="store_true", help="offline RTS smoother (logged data)")
    ap.add_argument("--paper", action="store_true",
                    help="the paper's method exactly (eq. 12 window, no chain heading)")
    ap.add_argument("--bias-mode", default=None, choices=("state", "window", "none"),
                    help="acceleration error: filter state (default), paper eq. 12 window, none")
    ap.add_argument("--chain-heading", dest="chain_heading", action="store_true",
                    default=None, help="keep thigh/shank heading on the pelvis's (leg chain; "
                    "the float default)")
    ap.add_argument("--no-chain-heading", dest="chain_heading", action="store_false",
                    help="independent thigh/shank headings (before: loop end point 0.68 -> 1.9 %%)")
    ap.add_argument("--sensor-delay-ms", type=float, default=0.0, metavar="MS",
                    help="IMU anti-alias group delay to compensate (datasheet), default 0")
    ap.add_argument("--bias-frame", default=None, choices=("world", "pelvis"),
                    help="acceleration-error state in the world frame (default) or in the pelvis "
                    "heading frame, turned with the pelvis yaw (survives shuttle turns)")
    ap.add_argument("--error-state", dest="error_state", action="store_true", default=None,
                    help="velocity filter with the pelvis attitude error as a state (7 states, "
                    "host/reference/error_state.py); default: on after a standing start of "
                    ">= 1 s with the default bias settings")
    ap.add_argument("--no-error-state", dest="error_state", action="store_false",
                    help="the per-axis acceleration-error state instead")
    ap.add_argument("--fix-window", type=int, default=0, metavar="N", choices=range(0, 11),
                    help="windowed kinematic fixes: eq. 5 from rates averaged over +-N samples, "
                    "the filter N samples behind and predicted forward (beyond the paper, float "
                    "engine only; 0 = off, default)")
    ap.add_argument("--static-s", type=float, default=None, metavar="S",
                    help="the static start (s) for this run, instead of the sidecar's; 0: none "
                    "(default: the sidecar's, or when it declares none an opening stand found "
                    "in the IMUs)")
    ap.add_argument("--quiet", action="store_true", help="no progress on stderr")
    args = ap.parse_args(argv)
    from host.recording import RecordingError
    try:
        process(args.recording, args.out, args.engine, args.smooth, args.bias_mode,
                args.chain_heading, args.quiet, paper=args.paper,
                sensor_delay_ms=args.sensor_delay_ms, bias_frame=args.bias_frame,
                error_state=args.error_state, fix_window=args.fix_window,
                static_s=args.static_s)
    except KeyboardInterrupt:
        print("process: interrupted, %s not written completely" % args.out, file=sys.stderr)
        return 130
    except (EngineUnavailable, RecordingError, OSError) as e:
        print("process: error: %s" % e, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
