"""The board's fixed-point A-SLAC (shared/aslac): heap, speed in the VM, board estimates, and its
difference to the float reference on the simulator's scenario library.

  micropython_heap_bytes_per_sample  gc.mem_alloc() around 175+ steady-state steps in the VM
                                     (collector off); the next steps run under heap_lock()
  micropython_heap_locked_ok         1 when those steps ran under heap_lock() without MemoryError
  micropython_us_per_sample_locked   one Aslac.step in the VM, the heap_lock()ed run, one pass
                                     (the interleaved timing and the board estimates:
                                     tools/benchmarks/board.py)
  fixed_vs_float_vel_rms_mps         mean over recordings of the RMS |v_fixed - v_float| (3-D,
                                     after the constant yaw fit of host.engines.compare), both
                                     engines with the float reference's DEFAULT options (bias
                                     as a state, fitted hard iron, chain heading, pelvis tau)
  fixed_vs_float_vel_rms_mps_max     the worst recording
  fixed_vs_float_vel_rms_raw_mps     the same without the yaw fit
  fixed_vs_float_end_point_pct       end-point difference, % of distance (worst recording)
  fixed_vs_float_*_paper             the same with both engines on the paper's method
                                     (pipeline.PAPER: eq. 12 window, no chain, no hard-iron fit)
  fixed_micropython_identical        1 when the VM's records equal CPython's byte for byte
                                     (--quick: the first 600 samples of one recording)
  fixed_vel_rms_mps_walk/jog/jump, fixed_loop_end_point_pct, fixed_jog_distance_err_pct,
  fixed_stand_drift_m                the fixed engine alone against simulator truth (host.evaluate,
                                     worst axis), as the float reference's accuracy keys: the mean
                                     over seeds 1-3
Recordings: seeds 1-3 of loop, jog, jumpwalk, stopgo, stand, as tools/benchmarks/accuracy.py
(--quick: jog seed 1 only, the loop walked once). The VM runs every one of them whole.
"""
import numpy as np

_CACHE = {}
SCENARIOS = ("loop", "jog", "jumpwalk", "stopgo", "stand")
SEEDS = (1, 2, 3)


def _recordings(quick):
    from tools.benchmarks import accuracy
    names = ("jog",) if quick else SCENARIOS
    out = []
    for n in names:
        for seed in ((1,) if quick else SEEDS):
            m, rec, truth, setup = accuracy.simulate(n, seed, quick=quick)
            out.append((n, rec, truth))
    return out


def _compare(quick):
    key = ("cmp", quick)
    if key not in _CACHE:
        from host.engines import compare, fixed, micropython
        from host.reference import pipeline
        out = []
        ident = True
        from host import evaluate
        for name, rec, truth in _recordings(quick):
            po = pipeline.PipelineOptions()                   # the float default, both sides
            fl = pipeline.run(rec, po)
            r, sv, cv, raw, t_us = fixed.prepare(rec, po)
            blob = fixed.run_counts(sv, cv, raw, t_us)
            fx = fixed.decode(r.t, blob)
            c = compare.compare(fx, fl)
            pp = pipeline.PipelineOptions(**pipeline.PAPER)  # the paper's method, both sides
            c2 = compare.compare(fixed.run(rec, options=pp), pipeline.run(rec, pp))
            c["vel_rms_paper_mps"] = c2["vel_rms_mps"]
            c["end_point_paper_pct"] = c2["end_point_pct"]
            c["name"] = name
            c["truth"] = evaluate.evaluate(fx, truth)[0]      # the fixed engine alone vs truth
            out.append(c)
            n = 600 if quick else len(t_us)
            vm = micropython.run_counts(sv, cv, raw[:n], t_us[:n])
            ident = ident and vm == blob[:len(vm)] and len(vm) == n * (len(blob) // len(t_us))
        _CACHE[key] = (out, ident)
    return _CACHE[key]


def _vm(quick):
    key = ("vm", quick)
    if key not in _CACHE:
        from host.engines import vmcheck
        from tools.benchmarks import accuracy
        rec = accuracy.simulate("jog", 1, quick=True)[1]
        _CACHE[key] = vmcheck.heap_and_time(rec, n=500 if quick else 1500, warm=150)
    return _CACHE[key]


MEASURES = [
    ("micropython_heap_bytes_per_sample", lambda q: round(_vm(q)["bytes_per_sample"], 2)),
    ("micropython_heap_locked_ok", lambda q: 1 if _vm(q)["locked_error"] is None else 0),
    ("micropython_us_per_sample_locked", lambda q: round(_vm(q)["us_per_sample"], 0)),
    ("fixed_vs_float_vel_rms_mps",
     lambda q: round(float(np.mean([c["vel_rms_mps"] for c in _compare(q)[0]])), 4)),
    ("fixed_vs_float_vel_rms_mps_max",
     lambda q: round(max(c["vel_rms_mps"] for c in _compare(q)[0]), 4)),
    ("fixed_vs_float_vel_rms_raw_mps",
     lambda q: round(float(np.mean([c["vel_rms_raw_mps"] for c in _compare(q)[0]])), 4)),
    ("fixed_vs_float_end_point_pct",
     lambda q: round(max(c["end_point_pct"] for c in _compare(q)[0]), 3)),
    ("fixed_vs_float_vel_rms_mps_paper",
     lambda q: round(float(np.mean([c["vel_rms_paper_mps"] for c in _compare(q)[0]])), 4)),
    ("fixed_vs_float_vel_rms_mps_paper_max",
     lambda q: round(max(c["vel_rms_paper_mps"] for c in _compare(q)[0]), 4)),
    ("fixed_vs_float_end_point_pct_paper",
     lambda q: round(max(c["end_point_paper_pct"] for c in _compare(q)[0]), 3)),
    ("fixed_micropython_identical", lambda q: 1 if _compare(q)[1] else 0),
]


def _truth(kind, fn):
    def measure(quick):
        got = [fn(c["truth"]) for c in _compare(quick)[0] if c["name"] == kind]
        return round(float(np.mean(got)), 4) if got else None
    return measure


def _worst_axis(r):
    return max(r["vel_rms_along_mps"], r["vel_rms_lateral_mps"], r["vel_rms_vertical_mps"])


MEASURES += [
    ("fixed_vel_rms_mps_walk", _truth("loop", _worst_axis)),
    ("fixed_vel_rms_mps_jog", _truth("jog", _worst_axis)),
    ("fixed_vel_rms_mps_jump", _truth("jumpwalk", _worst_axis)),
    ("fixed_loop_end_point_pct", _truth("loop", lambda r: r["end_point_error_pct"])),
    ("fixed_jog_distance_err_pct", _truth("jog", lambda r: abs(r["distance_error_pct"]))),
    ("fixed_stand_drift_m", _truth("stand", lambda r: r["end_point_error_m"])),
]
REFERENCE = {"micropython_heap_bytes_per_sample": "must 0",
             "fixed_vel_rms_mps_walk": "must < 0.10, aim <= 0.05",
             "fixed_vel_rms_mps_jog": "must < 0.10, aim <= 0.05",
             "fixed_vel_rms_mps_jump": "must < 0.10, aim <= 0.05",
             "fixed_loop_end_point_pct": "must < 2, aim <= 1",
             "fixed_jog_distance_err_pct": "must < 3, aim <= 1",
             "fixed_stand_drift_m": "must < 0.05, aim < 0.01",
             "fixed_vs_float_vel_rms_mps": "must <= 0.01",
             "fixed_vs_float_end_point_pct": "must <= 0.5",
             "fixed_micropython_identical": "must 1"}
