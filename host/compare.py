"""Run the engines on one recording and show how far apart they are: float vs fixed vs smoothed.

    python -m host.compare REC.csv [--out PREFIX] [--engines float,fixed,smoothed]

Variants: `float` (host.process engine float), `fixed` (engine fixed: the on-board filter,
when host.process registers it), `smoothed` (float with the offline RTS smoother). Variants
an engine cannot run yet are listed as unavailable with the engine's own reason; the rest are
compared. The first available variant is the reference: per other variant, RMS and max of the
velocity difference per world axis (m/s), of the position difference (m), the end-point
difference (m) and the path-length difference (%). Writes PREFIX.png (the differences against
time per axis) and PREFIX.csv (the table); prints the table. Progress on stderr; Ctrl-C exits 130.
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

VARIANTS = {"float": ("float", False), "fixed": ("fixed", False), "smoothed": ("float", True)}
TABLE = ("variant", "vs", "rms_vx_m_s", "rms_vy_m_s", "rms_vz_m_s", "max_v_m_s", "rms_px_m", "rms_py_m",
         "rms_pz_m", "end_point_m", "distance_pct")


def run_variants(rec, names, progress=None):
    """({name: columns}, {name: reason unavailable})."""
    from host import process
    done, missing = {}, {}
    for name in names:
        if name not in VARIANTS:
            raise ValueError("unknown variant %r (one of %s)" % (name, ", ".join(VARIANTS)))
        engine, smooth = VARIANTS[name]
        if progress:
            progress("running %s" % name)
        fn = process.ENGINES.get(engine)
        if fn is None:
            missing[name] = "engine %r is not registered in host.process.ENGINES" % engine
            continue
        try:
            done[name] = fn(rec, argparse.Namespace(smooth=smooth, bias_mode="window", chain_heading=False), None)
        except process.EngineUnavailable as e:
            missing[name] = str(e)
    return done, missing


def _vp(c):
    return (np.column_stack([c["vx"], c["vy"], c["vz"]]), np.column_stack([c["px"], c["py"], c["pz"]]))


def _length(p):
    return float(np.sum(np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))))


def differences(ref, other):
    """Table row numbers for `other` minus `ref` (both on ref's t; other interpolated)."""
    t = ref["t"]
    o = {k: np.interp(t, other["t"], np.asarray(other[k], float)) for k in ("vx", "vy", "vz", "px", "py", "pz")}
    v0, p0 = _vp(ref)
    v1, p1 = _vp(o)
    dv, dp = v1 - v0, p1 - p0
    L0 = _length(p0)
    return {"rms_vx_m_s": float(np.sqrt(np.mean(dv[:, 0] ** 2))), "rms_vy_m_s": float(np.sqrt(np.mean(dv[:, 1] ** 2))),
            "rms_vz_m_s": float(np.sqrt(np.mean(dv[:, 2] ** 2))), "max_v_m_s": float(np.abs(dv).max()),
            "rms_px_m": float(np.sqrt(np.mean(dp[:, 0] ** 2))), "rms_py_m": float(np.sqrt(np.mean(dp[:, 1] ** 2))),
            "rms_pz_m": float(np.sqrt(np.mean(dp[:, 2] ** 2))), "end_point_m": float(np.linalg.norm(dp[-1])),
            "distance_pct": 100.0 * (_length(p1) - L0) / L0 if L0 > 0 else 0.0, "_dv": dv, "_dp": dp}


def compare(rec, names=("float", "fixed", "smoothed"), progress=None):
    """(rows, runs, missing): rows of TABLE for each variant against the first available one."""
    runs, missing = run_variants(rec, names, progress)
    if not runs:
        raise RuntimeError("no variant could run: %s" % "; ".join("%s: %s" % kv for kv in missing.items()))
    order = [n for n in names if n in runs]
    ref = order[0]
    rows = [dict(variant=n, vs=ref, **differences(runs[ref], runs[n])) for n in order[1:]]
    return rows, runs, missing


def plot(rows, runs, missing, path):
    fig, axs = plt.subplots(3, 2, figsize=(11, 7), sharex=True)
    ref = rows[0]["vs"] if rows else next(iter(runs))
    t = runs[ref]["t"]
    for r in rows:
        for k, axis in enumerate("xyz"):
            axs[k, 0].plot(t, r["_dv"][:, k], lw=0.8, label="%s - %s" % (r["variant"], r["vs"]))
            axs[k, 1].plot(t, r["_dp"][:, k], lw=0.8)
    for k, axis in enumerate("xyz"):
        axs[k, 0].set_ylabel("d v%s (m/s)" % axis)
        axs[k, 1].set_ylabel("d p%s (m)" % axis)
        for a in axs[k]:
            a.grid(alpha=0.3)
    axs[0, 0].set_title("velocity difference per axis", loc="left", fontsize=10)
    axs[0, 1].set_title("position difference per axis", loc="left", fontsize=10)
    axs[-1, 0].set_xlabel("t (s)")
    axs[-1, 1].set_xlabel("t (s)")
    if rows:
        axs[0, 0].legend(fontsize=8)
    note = "; ".join("%s unavailable" % n for n in missing) or "all variants ran"
    fig.suptitle("host.compare: reference %s (%s)" % (ref, note), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def format_table(rows, missing):
    lines = ["%-9s %-6s %8s %8s %8s %8s %8s %8s %8s %8s %8s" % (
        "variant", "vs", "rms vx", "rms vy", "rms vz", "max |dv|", "rms px", "rms py", "rms pz", "end pt", "dist %")]
    for r in rows:
        lines.append("%-9s %-6s" % (r["variant"], r["vs"]) + "".join(" %8.4f" % r[k] for k in TABLE[2:]))
    for n, why in missing.items():
        lines.append("%-9s unavailable: %s" % (n, why))
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recording", help="REC.csv (aslac-recording/1)")
    ap.add_argument("--out", help="output prefix (default: beside REC: REC.compare)")
    ap.add_argument("--engines", default="float,fixed,smoothed", help="comma-separated variants")
    args = ap.parse_args(argv)
    from host.recording import RecordingError, read_recording
    out = args.out or (args.recording[:-4] if args.recording.endswith(".csv") else args.recording) + ".compare"
    try:
        rec = read_recording(args.recording)
        from host import process
        process.static_start(rec)          # an undeclared opening stand, as host.process takes it
        rows, runs, missing = compare(rec, [n.strip() for n in args.engines.split(",") if n.strip()],
                                      lambda s: print("compare: %s" % s, file=sys.stderr, flush=True))
        plot(rows, runs, missing, out + ".png")
        with open(out + ".csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(TABLE)
            for r in rows:
                w.writerow([r[k] if isinstance(r[k], str) else "%.6g" % r[k] for k in TABLE])
            for n, why in missing.items():
                w.writerow([n, "unavailable: " + why] + [""] * (len(TABLE) - 2))
    except KeyboardInterrupt:
        print("compare: interrupted", file=sys.stderr)
        return 130
    except (RecordingError, OSError, ValueError, RuntimeError) as e:
        print("compare: error: %s" % e, file=sys.stderr)
        return 2
    print(format_table(rows, missing))
    print("compare: wrote %s.png and %s.csv" % (out, out), file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
