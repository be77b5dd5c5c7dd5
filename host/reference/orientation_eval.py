"""Scoring orientation estimates against optical truth, and the reference filters to compare with.

    trial = load_broad(path)                         # a BROAD HDF5 trial (dlaidig/broad)
    trial = load_repoimu(path)                       # a RepoIMU CSV trial (T-stick, pendulum)
    est = run_filter("ours" | "vqf" | "imufusion", acc, gyr, mag, rate_hz, static_mask)
    score = orientation_errors(R_est, R_true, mask)  # after fitting the constant rotations

Alignment as in the BROAD paper: the estimate and the truth may differ by a constant
world-to-optical rotation (on the left) and a constant sensor-to-marker rotation (on the right);
both are fitted (alternating least-squares rotation fits over the scored samples) before the
errors are split into inclination and heading (frames.inclination_heading_error_deg).
vqf and imufusion are test/benchmark-only references (PyPI packages), never used by the filter.
"""
import numpy as np
from scipy.spatial.transform import Rotation

from .frames import inclination_heading_error_deg, quat_to_matrix
from .orientation import estimate_orientation


def load_broad(path):
    """A BROAD trial: dict t, acc, gyr, mag, R_true (NaN rows where optical data is missing),
    movement mask, rate_hz, static_mask (the first still seconds before movement starts)."""
    import h5py
    with h5py.File(path, "r") as f:
        rate = float(f.attrs["sampling_rate"])
        acc = np.array(f["imu_acc"], dtype=float)
        gyr = np.array(f["imu_gyr"], dtype=float)
        mag = np.array(f["imu_mag"], dtype=float)
        quat = np.array(f["opt_quat"], dtype=float)
        movement = np.array(f["movement"], dtype=bool)
    n = acc.shape[0]
    ok = np.all(np.isfinite(quat), axis=1)
    R_true = np.full((n, 3, 3), np.nan)
    R_true[ok] = quat_to_matrix(quat[ok])
    first_move = int(np.argmax(movement)) if movement.any() else n
    static = np.zeros(n, dtype=bool)
    static[:max(0, first_move - int(0.5 * rate))] = True   # still start, minus a safety margin
    return {"t": np.arange(n) / rate, "acc": acc, "gyr": gyr, "mag": mag, "R_true": R_true,
            "movement": movement & ok, "rate_hz": rate, "static_mask": static}


def load_repoimu(path, still_rad_s=0.1, margin_s=0.5):
    """A RepoIMU trial (Szczesna et al. 2016; agnieszkaszczesna/RepoIMU): the same dict as
    load_broad. The CSV is ';'-separated with two header lines: t (s), the Vicon quaternion
    w, x, y, z (sensor -> optical world: the inverse convention scores 100 deg off on the
    T-stick), acc (m/s^2), gyro (rad/s), mag (normalised, |m| ~ 1; only its direction matters
    here). The pendulum files are logged at ~167 Hz with two rows in three repeating the IMU
    sample before (the IMU updates slower than the log): kept as logged, as a device would
    deliver them; the filters get the median rate (ours also the time stamps). Static = the
    still start (|gyro| < still_rad_s) minus margin_s; scored = every later sample with a
    reference."""
    a = np.genfromtxt(path, delimiter=";", skip_header=2)
    if a.ndim != 2 or a.shape[1] < 14:
        raise ValueError("%s: not a RepoIMU trial (expected 14 ';'-separated columns: t, "
                         "quaternion w x y z, acc, gyro, mag)" % (path,))
    t = a[:, 0]
    quat = a[:, 1:5]
    acc, gyr, mag = a[:, 5:8], a[:, 8:11], a[:, 11:14]
    dt = np.diff(t)
    if len(t) < 2 or not np.all(dt > 0):
        raise ValueError("%s: time stamps are not increasing" % (path,))
    rate = float(1.0 / np.median(dt))
    ok = np.all(np.isfinite(quat), axis=1) & (np.linalg.norm(np.nan_to_num(quat), axis=1) > 0.5)
    R_true = np.full((len(t), 3, 3), np.nan)
    R_true[ok] = quat_to_matrix(quat[ok] / np.linalg.norm(quat[ok], axis=1)[:, None])
    moving = np.linalg.norm(gyr, axis=1) > still_rad_s
    first_move = int(np.argmax(moving)) if moving.any() else len(t)
    static = np.zeros(len(t), dtype=bool)
    static[:max(0, first_move - int(margin_s * rate))] = True
    return {"t": t - t[0], "acc": acc, "gyr": gyr, "mag": mag, "R_true": R_true,
            "movement": ~static & ok, "rate_hz": rate, "static_mask": static}


def run_filter(name, acc, gyr, mag, rate_hz, static_mask=None, t=None):
    """(N,3,3) sensor->world estimate of filter `name` ('ours', 'vqf', 'imufusion')."""
    if name == "ours":
        return estimate_orientation(acc, gyr, mag, rate_hz, static_mask=static_mask, t=t).R
    if name == "vqf":
        from vqf import VQF
        v = VQF(1.0 / rate_hz)
        out = v.updateBatch(np.ascontiguousarray(gyr), np.ascontiguousarray(acc),
                            None if mag is None else np.ascontiguousarray(mag))
        q = out["quat9D"] if mag is not None else out["quat6D"]
        return quat_to_matrix(q)
    if name == "imufusion":
        import imufusion
        ahrs = imufusion.Ahrs()
        # gain 0.5 (Fusion's default); acceleration rejection off (90 deg): on BROAD trial 16
        # (fast translation) 10 deg gives 21.7 deg RMS, off 6.9 deg; magnetic rejection 10 deg,
        # recovery after 5 s (Fusion counts it in samples)
        ahrs.set_settings(imufusion.AhrsSettings(sample_rate=rate_hz,
                                                 convention=imufusion.CONVENTION_ENU, gain=0.5,
                                                 gyroscope_range=2000.0,
                                                 acceleration_rejection=90.0,
                                                 magnetic_rejection=10.0,
                                                 rejection_timeout=int(5 * rate_hz)))
        ahrs.set_sample_period(1.0 / rate_hz)
        bias = imufusion.Bias()
        bias.set_settings(imufusion.BiasSettings(sample_rate=rate_hz))
        gyr_dps = np.ascontiguousarray(np.degrees(gyr))
        acc_g = np.ascontiguousarray(acc / 9.81)
        mag_c = None if mag is None else np.ascontiguousarray(mag)
        q = np.empty((len(acc), 4))
        for k in range(len(acc)):
            g = bias.update(gyr_dps[k])
            if mag_c is None:
                ahrs.update_no_magnetometer(g, acc_g[k])
            else:
                ahrs.update(g, acc_g[k], mag_c[k])
            q[k] = ahrs.get_quaternion()
        return quat_to_matrix(q)
    raise ValueError("run_filter: unknown filter %r (ours, vqf, imufusion)" % (name,))


def _fit_rotation(A, B):
    """Rotation X minimising sum ||X A_k - B_k|| over (K,3,3) stacks (orthogonal Procrustes)."""
    M = np.einsum("kij,klj->il", B, A)
    U, _, Vt = np.linalg.svd(M)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


def align(R_est, R_true, mask, heading_only_world=False, iterations=5):
    """Fit constant world (left) and sensor (right) rotations: R_true ~ W R_est S; returns
    (aligned estimate (N,3,3), W, S). heading_only_world restricts W to a rotation about z."""
    Re, Rt = R_est[mask], R_true[mask]
    W = np.eye(3)
    S = np.eye(3)
    for _ in range(iterations):
        # W: R_true S^T ~ W R_est
        W = _fit_rotation(Re, Rt @ S.T)
        if heading_only_world:
            yaw = np.arctan2(W[1, 0] - W[0, 1], W[0, 0] + W[1, 1])
            W = Rotation.from_euler("z", yaw).as_matrix()
        # S: (W R_est)^T R_true ~ S  -> fit in the sensor frame
        L = np.einsum("ij,kjl->kil", W, Re)
        Mk = np.einsum("kji,kjl->kil", L, Rt)
        S = _fit_rotation(np.broadcast_to(np.eye(3), Mk.shape), Mk)
    return np.einsum("ij,kjl,lm->kim", W, R_est, S), W, S


def orientation_errors(R_est, R_true, mask, heading_only_world=False):
    """RMS total / inclination / heading error in degrees over `mask` after alignment."""
    mask = np.asarray(mask, dtype=bool) & np.all(np.isfinite(R_true), axis=(1, 2))
    aligned, W, S = align(R_est, R_true, mask, heading_only_world)
    tot, inc, head = inclination_heading_error_deg(aligned[mask], R_true[mask])
    rms = lambda e: float(np.sqrt(np.mean(e ** 2)))  # noqa: E731
    return {"total_deg": rms(tot), "incl_deg": rms(inc), "heading_deg": rms(head),
            "sensor_fit_deg": float(np.degrees(Rotation.from_matrix(S).magnitude())),
            "world_fit_deg": float(np.degrees(Rotation.from_matrix(W).magnitude()))}


def sim_sensor_truth(motion, rec, setup):
    """{seg: (N,3,3) true sensor->world} at the recording's samples (bone frames times the true
    mount; soft-tissue wobble excluded) for a host.sim.record.simulate run."""
    t_sim = np.asarray(motion.t, float)
    idx = np.clip(np.round((np.asarray(rec.t) - t_sim[0]) * motion.rate_hz).astype(int), 0,
                  len(t_sim) - 1)
    return {seg: np.einsum("kij,jl->kil", np.asarray(motion.R[seg])[idx], setup["mount_true"][seg])
            for seg in ("pelvis", "thigh", "shank")}
