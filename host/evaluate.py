"""Score an estimate against truth the way the paper does, and draw its figures.

    python -m host.evaluate OUT.csv TRUTH.csv [--json] [--figures DIR]

Truth rows with NaN (unavailable, e.g. before the optical system starts) are left out.
1. Alignment: heading and origin are free in an estimate, so a yaw rotation and a 3-D
   translation are fitted over the whole trial (least squares on the horizontal trajectory,
   mean offset vertically) and applied to the estimate's positions and velocities.
2. Travel frame: along = direction of the truth's horizontal velocity (1 s moving average,
   held while the wearer stands), lateral = z x along, vertical = z. Per-axis RMS of the
   velocity error (m/s) and position error (m) in that frame.
3. End-point error: the estimated net displacement start -> end minus the truth's, in m and in %
   of the distance walked (truth horizontal path length); for a standing trial it is the drift.
4. Distance error: estimated horizontal path length vs truth, %.
5. Per-stride speed: strides from the truth's contact onsets; mean horizontal speed of each
   stride, estimate minus truth, RMS and mean in m/s.
6. Known path (host/evaluate_path.py): when TRUTH.json (format aslac-truth-extra/1, written by
   the importers) lies beside TRUTH.csv, its known distance, legs and return to the start are
   scored too (path_* keys) and the speed where the truth stands (still_*); a truth without
   positions (a real walk on floor marks) is scored by the known path alone. --figures then also
   writes path_known.png (the trajectory in its own frame and the distance walked).
Prints a table; --json prints one JSON line with every figure. --figures DIR writes the paper's
figures (host.figures): fig11_velocity.png (velocity per axis vs truth), fig12_trajectory.png
(horizontal trajectory), fig14_position.png (position per axis vs time), fig15_naive_velocity.png
and fig16_naive_trajectory.png (naive integration of the pelvis acceleration beside A-SLAC).
"""
import argparse
import json
import math
import sys

import numpy as np


def resample(est, t):
    """Estimate columns linearly interpolated onto times t (within the estimate's span)."""
    te = est["t"]
    return {k: np.interp(t, te, np.asarray(v, float)) for k, v in est.items()}


def fit_yaw_translation(p_est, p_true):
    """(yaw_rad, translation (3,)) minimising |Rz(yaw) p_est + T - p_true| horizontally, with
    the vertical offset the mean difference."""
    a = p_est[:, :2] - p_est[:, :2].mean(0)
    b = p_true[:, :2] - p_true[:, :2].mean(0)
    s = np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
    c = np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])
    yaw = math.atan2(s, c)
    R = rot_z(yaw)
    T = np.zeros(3)
    T[:2] = p_true[:, :2].mean(0) - (R[:2, :2] @ p_est[:, :2].mean(0))
    T[2] = float(np.mean(p_true[:, 2] - p_est[:, 2]))
    return yaw, T


def rot_z(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def travel_frame(t, v_true, window_s=1.0, min_speed=0.2):
    """(N,2) unit along-track direction from the truth's horizontal velocity."""
    n = len(t)
    dt = float(np.median(np.diff(t))) if n > 1 else 0.01
    w = max(1, int(round(window_s / dt)))
    ker = np.ones(w) / w
    vx = np.convolve(v_true[:, 0], ker, mode="same")
    vy = np.convolve(v_true[:, 1], ker, mode="same")
    sp = np.hypot(vx, vy)
    u = np.zeros((n, 2))
    ok = np.flatnonzero(sp >= min_speed)
    last = np.array([1.0, 0.0]) if not len(ok) else np.array([vx[ok[0]], vy[ok[0]]]) / sp[ok[0]]
    for k in range(n):
        if sp[k] >= min_speed:
            last = np.array([vx[k], vy[k]]) / sp[k]
        u[k] = last
    return u


def to_travel(e, u):
    """(N,3) world errors -> (N,3) along, lateral, vertical."""
    along = e[:, 0] * u[:, 0] + e[:, 1] * u[:, 1]
    lat = -e[:, 0] * u[:, 1] + e[:, 1] * u[:, 0]
    return np.stack([along, lat, e[:, 2]], 1)


def path_length(t, v):
    sp = np.hypot(v[:, 0], v[:, 1])
    return float(np.sum(0.5 * (sp[1:] + sp[:-1]) * np.diff(t)))


def position_rows(truth):
    """Rows of the truth with a position and a velocity (NaN rows are unavailable)."""
    return np.all(np.isfinite(truth.p), axis=1) & np.all(np.isfinite(truth.v), axis=1)


def aligned(est, truth):
    """Estimate resampled on the truth's times and aligned: dict with t, p, v, (p_naive, v_naive)
    and the truth arrays, plus yaw_deg and the translation."""
    t = truth.t
    finite = position_rows(truth)
    keep = (t >= est["t"][0]) & (t <= est["t"][-1]) & finite      # NaN truth = unavailable
    if finite.sum() < 2:
        raise ValueError("the truth has no position and velocity (px..vz NaN in %d of %d rows)"
                         % (int((~finite).sum()), len(t)))
    if keep.sum() < 2:
        raise ValueError("estimate and truth do not overlap in time (estimate %.2f..%.2f s, "
                         "truth with position %.2f..%.2f s)"
                         % (est["t"][0], est["t"][-1], t[finite][0], t[finite][-1]))
    t = t[keep]
    e = resample(est, t)
    p_e = np.stack([e["px"], e["py"], e["pz"]], 1)
    v_e = np.stack([e["vx"], e["vy"], e["vz"]], 1)
    p_t = np.asarray(truth.p, float)[keep]
    v_t = np.asarray(truth.v, float)[keep]
    yaw, T = fit_yaw_translation(p_e, p_t)
    R = rot_z(yaw)
    out = {"t": t, "p": p_e @ R.T + T, "v": v_e @ R.T, "p_true": p_t, "v_true": v_t,
           "contact_true": np.asarray(truth.contact)[keep], "yaw_deg": math.degrees(yaw),
           "translation_m": T, "est": e}
    if all(k in e for k in ("px_naive", "py_naive", "pz_naive", "vx_naive")):
        pn = np.stack([e["px_naive"], e["py_naive"], e["pz_naive"]], 1)
        vn = np.stack([e["vx_naive"], e["vy_naive"], e["vz_naive"]], 1)
        out["p_naive"] = pn @ R.T + T
        out["v_naive"] = vn @ R.T
    return out


def stride_speed_errors(t, p_est, p_true, contact):
    """Per stride (contact onset to next onset): est - truth mean horizontal speed, m/s."""
    c = np.asarray(contact).astype(bool)
    on = np.flatnonzero(c[1:] & ~c[:-1]) + 1
    errs = []
    for a, b in zip(on[:-1], on[1:]):
        T = t[b] - t[a]
        if T <= 0:
            continue
        se = np.hypot(*(p_est[b, :2] - p_est[a, :2])) / T
        st = np.hypot(*(p_true[b, :2] - p_true[a, :2])) / T
        errs.append(se - st)
    return np.array(errs)


def evaluate(est, truth):
    """Score: dict of plain floats (None where a figure does not apply)."""
    A = aligned(est, truth)
    t = A["t"]
    u = travel_frame(t, A["v_true"])
    ev = to_travel(A["v"] - A["v_true"], u)
    ep = to_travel(A["p"] - A["p_true"], u)
    dist = path_length(t, A["v_true"])
    d_est = path_length(t, A["v"])
    net_e = A["p"][-1] - A["p"][0]
    net_t = A["p_true"][-1] - A["p_true"][0]
    end_m = float(np.hypot(*(net_e[:2] - net_t[:2])))
    se = stride_speed_errors(t, A["p"], A["p_true"], A["contact_true"])
    r = {"duration_s": float(t[-1] - t[0]), "distance_m": dist,
         "yaw_fit_deg": A["yaw_deg"]}
    for i, ax in enumerate(("along", "lateral", "vertical")):
        r["vel_rms_%s_mps" % ax] = float(np.sqrt(np.mean(ev[:, i] ** 2)))
    for i, ax in enumerate(("along", "lateral", "vertical")):
        r["pos_rms_%s_m" % ax] = float(np.sqrt(np.mean(ep[:, i] ** 2)))
    r["end_point_error_m"] = end_m
    r["end_point_error_pct"] = 100.0 * end_m / dist if dist > 1.0 else None
    r["distance_error_pct"] = 100.0 * (d_est - dist) / dist if dist > 1.0 else None
    r["strides"] = int(len(se))
    r["stride_speed_rms_mps"] = float(np.sqrt(np.mean(se ** 2))) if len(se) else None
    r["stride_speed_mean_mps"] = float(np.mean(se)) if len(se) else None
    if "v_naive" in A:
        en = to_travel(A["v_naive"] - A["v_true"], u)
        r["naive_vel_rms_mps"] = float(np.sqrt(np.mean(en ** 2)))
    return r, A


def format_table(r):
    lines = ["%-26s %s" % ("figure", "value")]
    for k, v in r.items():
        lines.append("%-26s %s" % (k, "-" if v is None else
                                   ("%.4f" % v if isinstance(v, float) else v)))
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("estimate", help="OUT.csv from host.process")
    ap.add_argument("truth", help="TRUTH.csv (t,px,py,pz,vx,vy,vz,contact)")
    ap.add_argument("--json", action="store_true", help="print one JSON line with every figure")
    ap.add_argument("--figures", metavar="DIR", help="write figs 11, 12, 14, 15, 16 as PNG")
    args = ap.parse_args(argv)
    from host.evaluate_path import NotAPathFile, path_file, read_path, score_path
    from host.recording import RecordingError, read_estimate, read_truth
    A = None
    try:
        est = read_estimate(args.estimate)
        truth = read_truth(args.truth)
        try:
            known = read_path(args.truth)
        except NotAPathFile as e:
            print("evaluate: note: no known path read: %s" % e, file=sys.stderr)
            known = None
        positions = position_rows(truth).sum() >= 2
        if positions or known is None:
            try:
                r, A = evaluate(est, truth)
            except ValueError as e:
                if positions:
                    raise
                raise ValueError("%s; and no known path beside it (%s)"
                                 % (e, path_file(args.truth))) from None
        else:
            r = {}
        if known is not None:
            r.update(score_path(est, truth, known))
    except (RecordingError, ValueError, OSError) as e:
        print("evaluate: error: %s" % e, file=sys.stderr)
        return 2
    print(format_table(r))
    if args.figures:
        from host import figures
        paths = figures.draw_all(A, args.figures) if A is not None else []
        if known is not None:
            paths += figures.draw_path(est, known, args.figures)
        for path in paths:
            print("figure: %s" % path, file=sys.stderr)
    if args.json:
        print(json.dumps(r))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
