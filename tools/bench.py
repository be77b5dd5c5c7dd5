"""The one place every figure of the project is measured.

    python -m tools.bench [--quick] [--json] [--only KEY ...] [--markdown docs/BENCHMARKS.md] [--soak]

--soak adds the long soak figures (a simulated 60-minute session through the firmware loop in
the MicroPython VM, about 25 minutes of wall time; ASLAC_SOAK_MINUTES=N shortens it); they are not
part of a normal run.

Prints one line per figure and, with --json, one JSON object as the last line with every
key of KEYS (null where a figure is not measured yet). --quick finishes in under five
minutes on 2 cores; the full run is what docs/BENCHMARKS.md records.
"""
import argparse
import importlib
import json
import pkgutil
import sys
import time

KEYS = (
    "micropython_heap_bytes_per_sample",
    "micropython_us_per_sample",
    "fixed_vs_float_vel_rms_mps",
    "float_x_realtime",
    "decode_x_realtime",
    "encode_us_per_frame",
    "state_frame_bytes",
    "raw_frame_bytes",
)


# What the paper (Yuan & Chen, A-SLAC) or the issues ask, shown beside our figure in docs/BENCHMARKS.md.
REFERENCE = {
    "micropython_heap_bytes_per_sample": "must be 0",
    "micropython_us_per_sample": "VM on this machine; board estimate in the text",
    "fixed_vs_float_vel_rms_mps": "must be <= 0.01",
    "float_x_realtime": "must be >= 20, aim >= 100",
    "decode_x_realtime": "must be >= 100, aim 1000",
    "encode_us_per_frame": "",
    "state_frame_bytes": "must be <= 32",
    "raw_frame_bytes": "must be <= 80",
    "monitor_latency_ms": "sample-to-screen, must be < 100 ms (issue 7)",
    "monitor_latency_p95_ms": "sample-to-screen, must be < 100 ms (issue 7)",
    "monitor_latency_virtual_ms": "through the virtual device, must be < 100 ms (issue 7)",
    "monitor_cpu_pct_20_wearers": "one core, 20 wearers drawn at 10 Hz",
    "monitor_cpu_pct_20_wearers_headless": "one core, 20 wearers, no window",
    "vel_rms_mps_walk": "paper 0.051 / 0.13 / 0.029 (x / y / z); ours worst axis; must < 0.10, aim <= 0.05",
    "vel_rms_mps_jog": "worst axis; must < 0.10, aim <= 0.05",
    "vel_rms_mps_jump": "worst axis; paper positions 3.8 / 5.7 / 3.2 cm over 3.6 m; must < 0.10",
    "loop_end_point_pct": "paper < 2 % over 170 m; must < 2, aim <= 1",
    "jog_distance_err_pct": "paper ~10 cm per 15 m (0.7 %); must < 3, aim <= 1",
    "stand_drift_m": "must < 0.05, aim < 0.01",
    "rp2350_step_pct_of_10ms": "must be <= 30",
}


def collect():
    """{key: function(quick)} from every module in tools.benchmarks."""
    import tools.benchmarks as pkg
    found = {}
    for info in pkgutil.iter_modules(pkg.__path__):
        mod = importlib.import_module("tools.benchmarks." + info.name)
        for key, fn in getattr(mod, "MEASURES", ()):
            found[key] = fn
        REFERENCE.update(getattr(mod, "REFERENCE", {}))
    return found


def run(quick=False, only=None, out=sys.stderr):
    measures = collect()
    keys = list(KEYS) + sorted(k for k in measures if k not in KEYS)
    results = dict.fromkeys(keys)  # every key present; null = not measured in this run
    for key in keys:
        if only and key not in only:
            continue
        fn = measures.get(key)
        if fn is None:
            print("%-36s not measured yet" % key, file=out)
            continue
        t0 = time.time()
        try:
            results[key] = fn(quick)
        except KeyboardInterrupt:
            raise
        except Exception as e:  # a broken figure is reported, the rest still run
            results[key] = None
            print("%-36s FAILED: %s" % (key, e), file=out)
            continue
        print("%-36s %s   (%.1f s)" % (key, results[key], time.time() - t0), file=out)
    return results


def markdown(results, quick, seconds):
    """The results as a Markdown table with the paper's / the issues' figure beside each."""
    import platform
    lines = ["| figure | ours | paper / target |", "|---|---|---|"]
    for key, value in results.items():
        lines.append("| `%s` | %s | %s |" % (key, "not measured" if value is None else value,
                                           REFERENCE.get(key, "")))
    head = ("Run: `python -m tools.bench%s` on %s, Python %s, %d s.\n\n"
            % (" --quick" if quick else "", platform.machine(), platform.python_version(), seconds))
    return head + "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="shorter runs, under 5 minutes on 2 cores")
    ap.add_argument("--json", action="store_true", help="print one JSON line with every key last")
    ap.add_argument("--only", nargs="+", metavar="KEY", help="measure only these keys")
    ap.add_argument("--soak", action="store_true", help="also run the soak figures (about 25 minutes more)")
    ap.add_argument("--markdown", metavar="FILE", help="also write the results table (Markdown) to FILE")
    args = ap.parse_args(argv)
    if args.soak:
        import os
        os.environ["ASLAC_SOAK"] = "1"  # read by tools/benchmarks/soak.py when collected
    t0 = time.time()
    try:
        results = run(quick=args.quick, only=args.only)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(markdown(results, args.quick, time.time() - t0))
    if args.json:
        print(json.dumps(results, sort_keys=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
