"""Accuracy and speed of the float reference A-SLAC on the simulator's scenario library.

Each scenario of host.sim.scenarios is simulated (host.sim.motion + host.sim sensor chain, as
`python -m host.sim` does) for seeds 1-3 (--quick: seed 1, and the loop walked once instead of
four times), processed by host.reference.pipeline and scored by host.evaluate. Velocity RMS
keys give the worst of the along/lateral/vertical axes, averaged over seeds.

Variant suffixes show each option's effect on the same recordings:
  (none)       defaults: the 7-state filter with the pelvis attitude error (every scenario opens
               with a 3 s standing start; error_state "auto"), magnetometer hard iron fitted over
               the recording (magcal.py), thigh/shank heading kept on the pelvis's by the leg
               chain, pelvis inclination low-pass 10 s (docs/float-reference-changes.md)
  _paper       the paper's method exactly (eq. 12 window estimate, no chain, no hard-iron fit)
  _nofinetune  no acceleration fine tuning at all
  _nochain     defaults without the chain heading (independent leg headings)
  _nomagcal    defaults without the hard-iron fit (raw magnetometer)
  _pelvis5s    defaults with the pelvis inclination low-pass at 5 s like the legs (not 10 s)
  _delay       defaults + 9 ms sensor group delay compensated (LSM6DSOX LPF2 at ODR/4)
  _smooth      defaults + offline RTS smoother (--smooth)
  _pelvisbias  defaults with the acceleration-error state in the pelvis heading frame
               (--bias-frame pelvis: turned with the pelvis yaw, survives shuttle turns)
  _noerrorstate defaults with the per-axis acceleration-error state instead of the 7-state
               filter (--no-error-state; the default runs host/reference/error_state.py after a
               standing start)
  _fixwindow   defaults + windowed kinematic fixes (fix_window_n 3: eq. 5 from Hann-averaged
               rates, the filter 3 samples behind, predicted forward; float reference only)
  _trueframes  defaults on the simulator's TRUE segment frames and TRUE contact (the recording's
               real gyro/accelerometer signals): what velocity/position (REF-B) reach when
               orientation, calibration and contact (REF-A) are perfect.
"""
import time

import numpy as np

from host.reference.options import PAPER

SCENARIO_OF = {"walk": "loop", "jog": "jog", "jump": "jumpwalk", "stand": "stand",
               "stopgo": "stopgo"}
VARIANTS = {
    "default": {},
    "paper": dict(PAPER),       # what `host.process --paper` runs (it had no still_fix_s: None)
    "nofinetune": {"bias_mode": "none", "error_state": False},
    "nochain": {"chain_heading": False},
    "nomagcal": {"mag_hard_iron": False},
    "pelvis5s": {"pelvis_tau_acc_s": None},
    "delay": {"sensor_delay_s": 0.009},
    "smooth": {"smooth": True},
    "pelvisbias": {"bias_frame": "pelvis", "error_state": False},
    "noerrorstate": {"error_state": False},
    "fixwindow": {"fix_window_n": 3},
}
# the jog again over seeds 1-9 (default and fixwindow only): three seeds scatter by +-0.03 m/s
JOG_SEEDS_WIDE = tuple(range(1, 10))
_CACHE = {}


def simulate(scenario, seed, quick=False):
    """(Recording, Truth, setup) of one scenario and seed; setup holds the true mounts."""
    from host.sim import scenarios
    from host.sim.motion import simulate as motion_of
    from host.sim.record import simulate as record_of
    if quick and scenario == "loop":
        plan = scenarios.plan_loop(np.random.default_rng([int(seed), 7]), laps=1)
        motion = motion_of(plan, seed, rate_hz=400.0, scenario="loop",
                           static_s=scenarios.STATIC_S)
    else:
        motion = scenarios.make_motion(scenario, seed)
    rec, truth, setup = record_of(motion, seed)
    return motion, rec, truth, setup


def true_frames_run(motion, rec, truth, setup):
    """Pipeline core on the true segment frames and true contact (see module docstring)."""
    from host.reference import kinematics as K
    from host.reference import contact, pipeline, quality
    t = rec.t
    idx = np.clip(np.round((t - motion.t[0]) * motion.rate_hz).astype(int), 0, len(motion.t) - 1)
    R = {s: np.asarray(motion.R[s])[idx] for s in K.LEG_SEGMENTS}
    R_ws = {s: np.einsum("nij,jk->nik", R[s], setup["mount_true"][s]) for s in R}
    W = {s: K.world_rate(R_ws[s], rec.imu[s]["gyr"]) for s in R}
    f = np.einsum("nij,nj->ni", R_ws["pelvis"], rec.imu["pelvis"]["acc"])
    L = {k: rec.meta["body"][k] for k in ("thigh_length_m", "shank_length_m", "pelvis_to_hip_m")}
    static = (t - t[0]) < rec.meta["static_s"]
    still = contact.all_still(W, 0.3)
    fix = truth.contact.astype(bool) | (static & still)
    g = float(np.mean(np.linalg.norm(rec.imu["pelvis"]["acc"][static], axis=1)))
    flags, bad = quality.assess(t, rec.imu, rec.meta["rate_hz"])
    return pipeline.estimate(t, R, W, f, fix, L, rec.meta["imu_offset_m"]["pelvis"],
                             pipeline.PipelineOptions(), bad=bad, flags_in=flags, g_m_s2=g,
                             R_pelvis_sensor=R_ws["pelvis"], static_s=rec.meta["static_s"])


def score_run(motion, rec, truth, setup, variants=VARIANTS):
    """{variant: (evaluate figures, pipeline seconds, recording seconds)} for one recording."""
    from host import evaluate
    from host.reference import pipeline
    out = {}
    dur = float(rec.t[-1] - rec.t[0])
    for name, kw in variants.items():
        t0 = time.perf_counter()
        cols = pipeline.run(rec, pipeline.PipelineOptions(**kw))
        el = time.perf_counter() - t0
        out[name] = (evaluate.evaluate(cols, truth)[0], el, dur)
    out["trueframes"] = (evaluate.evaluate(true_frames_run(motion, rec, truth, setup),
                                           truth)[0], None, dur)
    return out


def results(quick):
    """All runs, cached per quick flag: {kind: [per-seed score_run dicts]}."""
    if quick in _CACHE:
        return _CACHE[quick]
    seeds = (1,) if quick else (1, 2, 3)
    res = {kind: [score_run(*simulate(scen, s, quick)) for s in seeds]
           for kind, scen in SCENARIO_OF.items()}
    _CACHE[quick] = res
    return res


def _mean(xs):
    xs = [x for x in xs if x is not None]
    return round(sum(xs) / len(xs), 4) if xs else None


def _vel_worst(r):
    return max(r["vel_rms_along_mps"], r["vel_rms_lateral_mps"], r["vel_rms_vertical_mps"])


def _figure(kind, variant, fn):
    def measure(quick):
        return _mean([fn(run[variant][0]) for run in results(quick)[kind]])
    return measure


def _jog_wide(quick):
    """{variant: [evaluate figures per seed 1-9]} of the jog (None with --quick)."""
    if quick:
        return None
    if "jog_wide" not in _CACHE:
        from host import evaluate
        from host.reference import pipeline
        done = _CACHE.get(quick, {}).get("jog", [])    # seeds 1-3 when results() scored them
        out = {name: [run[name][0] for run in done] for name in ("default", "fixwindow")}
        for seed in JOG_SEEDS_WIDE[len(done):]:
            _motion, rec, truth, _setup = simulate("jog", seed)
            for name in out:
                cols = pipeline.run(rec, pipeline.PipelineOptions(**VARIANTS[name]))
                out[name].append(evaluate.evaluate(cols, truth)[0])
        _CACHE["jog_wide"] = out
    return _CACHE["jog_wide"]


def _jog_wide_figure(variant, fn):
    def measure(quick):
        res = _jog_wide(quick)
        return None if res is None else _mean([fn(r) for r in res[variant]])
    return measure


def float_x_realtime(quick):
    runs = [run["default"] for kind in results(quick).values() for run in kind]
    return round(sum(r[2] for r in runs) / sum(r[1] for r in runs), 1)


MEASURES = [("float_x_realtime", float_x_realtime)]
REFERENCE = {"float_x_realtime": "must >= 20, aim >= 100"}
_PAPER_VEL = {"walk": "0.051", "jog": "0.13", "jump": "0.029"}
for _v in list(VARIANTS) + ["trueframes"]:
    _s = "" if _v == "default" else "_" + _v
    for _kind in ("walk", "jog", "jump"):
        MEASURES.append(("vel_rms_mps_%s%s" % (_kind, _s), _figure(_kind, _v, _vel_worst)))
        REFERENCE["vel_rms_mps_%s%s" % (_kind, _s)] = (
            "must < 0.10, aim <= 0.05 (paper %s m/s)" % _PAPER_VEL[_kind])
    MEASURES.append(("loop_end_point_pct%s" % _s,
                     _figure("walk", _v, lambda r: r["end_point_error_pct"])))
    REFERENCE["loop_end_point_pct%s" % _s] = "must < 2, aim <= 1 (paper < 2 % over 170 m)"
    MEASURES.append(("jog_distance_err_pct%s" % _s,
                     _figure("jog", _v, lambda r: abs(r["distance_error_pct"]))))
    REFERENCE["jog_distance_err_pct%s" % _s] = "must < 3, aim <= 1 (paper ~10 cm per 15 m)"
    MEASURES.append(("stand_drift_m%s" % _s,
                     _figure("stand", _v, lambda r: r["end_point_error_m"])))
    REFERENCE["stand_drift_m%s" % _s] = "must < 0.05, aim < 0.01"
    MEASURES.append(("stopgo_end_point_pct%s" % _s,
                     _figure("stopgo", _v, lambda r: r["end_point_error_pct"])))
    MEASURES.append(("jump_pos_rms_m%s" % _s, _figure("jump", _v, lambda r: max(
        r["pos_rms_along_m"], r["pos_rms_lateral_m"], r["pos_rms_vertical_m"]))))
    REFERENCE["jump_pos_rms_m%s" % _s] = "paper 3.8 / 5.7 / 3.2 cm over 3.6 m"
for _v in ("default", "fixwindow"):
    _s = "" if _v == "default" else "_" + _v
    MEASURES.append(("vel_rms_mps_jog_9seeds%s" % _s, _jog_wide_figure(_v, _vel_worst)))
    REFERENCE["vel_rms_mps_jog_9seeds%s" % _s] = "must < 0.10, aim <= 0.05 (seeds 1-9)"
    MEASURES.append(("jog_distance_err_pct_9seeds%s" % _s, _jog_wide_figure(
        _v, lambda r: abs(r["distance_error_pct"]))))
    REFERENCE["jog_distance_err_pct_9seeds%s" % _s] = "must < 3, aim <= 1 (seeds 1-9)"
