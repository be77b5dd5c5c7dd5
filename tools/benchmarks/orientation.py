"""Orientation, calibration and contact figures of the float reference (host/reference).

Orientation: RMS total / inclination / heading error (deg) of our filter, VQF and imufusion on
  - the BROAD trials in ../shared/datasets/broad (optical truth; constant world and sensor
    rotations fitted as in the BROAD paper; mean over trials; 9D = with magnetometer), and
  - the RepoIMU trials in ../shared/datasets/repoimu (T-stick and a 3-segment pendulum, Vicon
    truth, scored the same way, 9D), and
  - simulator recordings (host.sim: walk 1.3 m/s and jog 2.8 m/s, all three IMUs; truth = bone
    frames times the true mount; world heading fitted, since magnetic north is not sim x), and
  - the scenarios loop, jumpwalk, jog, stopgo (seed 1; minutes long, turns, magnetic disturbers).
Calibration: angle between refined and true mount (deg), thigh and shank, sim walks.
Contact: foot-flat precision / recall against the simulator's truth contact, and the mean
absolute onset / offset error of any-load contact (ms).
"""
import os
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BROAD = os.path.join(os.path.dirname(ROOT), "shared", "datasets", "broad")
TRIALS = ("09_undisturbed_fast_rotation_with_breaks_B", "16_undisturbed_fast_translation_B")
REPOIMU = os.path.join(os.path.dirname(ROOT), "shared", "datasets", "repoimu")
REPOIMU_TRIALS = ("TStick_Test02_Trial2", "Pendulum_Test05_Trial1_Segment_1",
                  "Pendulum_Test05_Trial1_Segment_2", "Pendulum_Test05_Trial1_Segment_3")
FILTERS = ("ours", "vqf", "imufusion")
SEGS = ("pelvis", "thigh", "shank")
_CACHE = {}


def _real_set(name, folder, trials, ext, loader, with_t):
    """{filter: [score per trial]} of a real-IMU set with optical truth, 9D, cached."""
    if name not in _CACHE:
        from host.reference import orientation_eval as oe
        out = {f: [] for f in FILTERS}
        for trial in trials:
            path = os.path.join(folder, trial + ext)
            if not os.path.exists(path):
                raise RuntimeError("%s trial missing: %s" % (name, path))
            d = getattr(oe, loader)(path)
            for f in FILTERS:
                R = oe.run_filter(f, d["acc"], d["gyr"], d["mag"], d["rate_hz"], d["static_mask"],
                                  t=d["t"] if with_t else None)
                out[f].append(oe.orientation_errors(R, d["R_true"], d["movement"]))
        _CACHE[name] = out
    return _CACHE[name]


def _broad(quick):
    return _real_set("BROAD", BROAD, TRIALS, ".hdf5", "load_broad", False)


def _repoimu(quick):
    """The RepoIMU trials (a hand-held T-stick and the three segments of a pendulum; Vicon
    truth), scored over every sample after the still start; ours gets the time stamps."""
    return _real_set("RepoIMU", REPOIMU, REPOIMU_TRIALS, ".csv", "load_repoimu", True)


def _sim_runs(quick):
    key = ("sim", quick)
    if key not in _CACHE:
        from host.sim import gait_plan, motion
        from host.sim.record import simulate
        runs = []
        seeds = (1,) if quick else (1, 2, 3)
        dur = 20.0 if quick else 40.0
        for kind, speed in (("walk", 1.3), ("jog", 2.8)):
            for seed in seeds:
                m = motion.simulate([gait_plan.Segment("stand", 3.0),
                                     gait_plan.Segment(kind, dur, speed_m_s=speed)], seed)
                rec, truth, setup = simulate(m, seed)
                runs.append((kind, m, rec, truth, setup))
        _CACHE[key] = runs
    return _CACHE[key]


def _score_trial(m, rec, setup, out):
    """Append each filter's orientation errors on every segment of one simulated trial to out."""
    from host.reference.orientation_eval import orientation_errors, run_filter, sim_sensor_truth
    Rt = sim_sensor_truth(m, rec, setup)
    for seg in SEGS:
        d = rec.imu[seg]
        for f in FILTERS:
            R = run_filter(f, d["acc"], d["gyr"], d["mag"], rec.rate_hz, rec.static_mask, t=rec.t)
            out[f].append(orientation_errors(R, Rt[seg], ~rec.static_mask, heading_only_world=True))


def _sim_orient(quick):
    key = ("sim_orient", quick)
    if key not in _CACHE:
        out = {f: [] for f in FILTERS}
        for kind, m, rec, truth, setup in _sim_runs(quick):
            _score_trial(m, rec, setup, out)
        _CACHE[key] = out
    return _CACHE[key]


def _scenario_orient(quick):
    """Heading / inclination RMS over the project's scenarios (seed 1; --quick: stopgo only):
    minutes of walking, turning, jumping with the simulator's magnetic disturbers."""
    key = ("scen", quick)
    if key not in _CACHE:
        from host.sim.record import simulate
        from host.sim.scenarios import make_motion
        out = {f: [] for f in FILTERS}
        for name in (("stopgo",) if quick else ("loop", "jumpwalk", "jog", "stopgo")):
            m = make_motion(name, 1)
            rec, truth, setup = simulate(m, 1)
            _score_trial(m, rec, setup, out)
        _CACHE[key] = out
    return _CACHE[key]


def _mean(rows, k):
    return round(float(np.mean([r[k] for r in rows])), 2)


def _calib(quick):
    key = ("calib", quick)
    if key not in _CACHE:
        from host.reference.calibration import calibrate
        from host.reference.frames import rotation_angle_deg
        from host.reference.orientation import estimate_orientation
        err = {s: [] for s in SEGS}
        for kind, m, rec, truth, setup in _sim_runs(quick):
            if kind != "walk":
                continue
            orient = {s: estimate_orientation(rec.imu[s]["acc"], rec.imu[s]["gyr"], rec.imu[s]["mag"],
                                              rec.rate_hz, rec.static_mask, t=rec.t) for s in SEGS}
            cal = calibrate(rec, orient)
            for s in SEGS:
                err[s].append(float(rotation_angle_deg(cal.mount[s] @ setup["mount_true"][s].T)))
        _CACHE[key] = {s: round(float(np.mean(v)), 2) for s, v in err.items()}
    return _CACHE[key]


def _edges(b):
    d = np.diff(b.astype(int))
    return np.flatnonzero(d == 1) + 1, np.flatnonzero(d == -1) + 1


def _nearest_ms(a, b, rate):
    if not len(a) or not len(b):
        return []
    return [abs(b[np.argmin(np.abs(b - x))] - x) * 1000.0 / rate for x in a]


def _contact(quick):
    key = ("contact", quick)
    if key not in _CACHE:
        from host.reference.contact import detect_contact
        prec, rec_, on, off = [], [], [], []
        for kind, m, rec, truth, setup in _sim_runs(quick):
            c = detect_contact(rec.fsr, rec.rate_hz, rec.static_mask, t=rec.t)
            late = rec.t > rec.t[0] + rec.meta["static_s"] + 1.0
            tb = np.asarray(truth.contact, bool)
            prec.append(np.mean(tb[c.flat & late]))
            rec_.append(np.mean(c.flat[tb & late]))
            idx = np.clip(np.round((rec.t - m.t[0]) * m.rate_hz).astype(int), 0, len(m.t) - 1)
            loaded = np.asarray(m.phase)[idx] > 0
            on_t, off_t = _edges(loaded & late)
            on_e, off_e = _edges((c.phase > 0) & late)
            on += _nearest_ms(on_t, on_e, rec.rate_hz)
            off += _nearest_ms(off_t, off_e, rec.rate_hz)
        _CACHE[key] = {"precision": round(float(np.mean(prec)), 3),
                       "recall": round(float(np.mean(rec_)), 3),
                       "onset_ms": round(float(np.mean(on)), 1), "offset_ms": round(float(np.mean(off)), 1)}
    return _CACHE[key]


def _us_per_sample(quick):
    from host.reference.orientation import estimate_orientation
    rng = np.random.default_rng(0)
    n = 2000 if quick else 20000
    acc = rng.normal(size=(n, 3)) * 0.5 + [0, 0, 9.81]
    gyr = rng.normal(size=(n, 3)) * 0.5
    mag = rng.normal(size=(n, 3)) + [0, 20, -40]
    t0 = time.perf_counter()
    estimate_orientation(acc, gyr, mag, 100.0)
    return round((time.perf_counter() - t0) / n * 1e6, 1)


def _m(fn, *path):
    def measure(quick):
        v = fn(quick)
        for p in path:
            v = v[p]
        return v
    return measure


MEASURES = []
for _f in FILTERS:
    MEASURES += [
        ("orient_rms_deg_broad_" + _f, lambda q, f=_f: _mean(_broad(q)[f], "total_deg")),
        ("orient_incl_rms_deg_broad_" + _f, lambda q, f=_f: _mean(_broad(q)[f], "incl_deg")),
        ("orient_heading_rms_deg_broad_" + _f, lambda q, f=_f: _mean(_broad(q)[f], "heading_deg")),
        ("orient_rms_deg_repoimu_" + _f, lambda q, f=_f: _mean(_repoimu(q)[f], "total_deg")),
        ("orient_incl_rms_deg_repoimu_" + _f,
         lambda q, f=_f: _mean(_repoimu(q)[f], "incl_deg")),
        ("orient_heading_rms_deg_repoimu_" + _f,
         lambda q, f=_f: _mean(_repoimu(q)[f], "heading_deg")),
        ("orient_incl_rms_deg_sim_" + _f, lambda q, f=_f: _mean(_sim_orient(q)[f], "incl_deg")),
        ("orient_heading_rms_deg_sim_" + _f, lambda q, f=_f: _mean(_sim_orient(q)[f], "heading_deg")),
        ("orient_incl_rms_deg_scenarios_" + _f,
         lambda q, f=_f: _mean(_scenario_orient(q)[f], "incl_deg")),
        ("orient_heading_rms_deg_scenarios_" + _f,
         lambda q, f=_f: _mean(_scenario_orient(q)[f], "heading_deg")),
    ]
MEASURES += [
    ("orient_us_per_sample_ours", _us_per_sample),
    ("calib_mount_err_deg_sim_pelvis", _m(_calib, "pelvis")),
    ("calib_mount_err_deg_sim_thigh", _m(_calib, "thigh")),
    ("calib_mount_err_deg_sim_shank", _m(_calib, "shank")),
    ("contact_flat_precision_sim", _m(_contact, "precision")),
    ("contact_flat_recall_sim", _m(_contact, "recall")),
    ("contact_onset_err_ms_sim", _m(_contact, "onset_ms")),
    ("contact_offset_err_ms_sim", _m(_contact, "offset_ms")),
]

REFERENCE = {
    "orient_rms_deg_broad_ours": "aim: within ~1 deg of VQF",
    "orient_rms_deg_repoimu_ours": "aim: within ~1 deg of VQF",
    "orient_incl_rms_deg_sim_ours": "aim: within ~1 deg of VQF",
    "calib_mount_err_deg_sim_thigh": "declared mounts are off by up to 10 deg",
    "contact_flat_precision_sim": "fraction of our flat samples that are truly flat",
}
