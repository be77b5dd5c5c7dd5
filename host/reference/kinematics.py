"""Kinematic root velocity from the leg chain while the instrumented foot is flat (paper eq. 5-7).

While the right foot is flat on the ground its ankle joint centre is still, so the root point
(pelvis centre) moves only because the shank, thigh and pelvis rotate about the planted ankle:

    r_ak = R_shank  @ [0, 0, shank_length_m]     ankle -> knee  (shank z runs distal -> proximal)
    r_kh = R_thigh  @ [0, 0, thigh_length_m]     knee  -> hip
    r_hr = -R_pelvis @ pelvis_to_hip_m           hip   -> root
    v_root = w_shank x r_ak + w_thigh x r_kh + w_pelvis x r_hr          (eq. 5)

with every vector and angular rate in the world frame. (The paper writes the chain from the root
down to the ankle, hence its minus sign; this is the same equation with the vectors pointing up.)
Its covariance (eq. 6-7 as implemented here; the paper's text was not available, so the terms are
derived from eq. 5 by first-order propagation) sums, per segment term w x r:
  gyro noise      sigma_w^2     * [r]x [r]x^T
  orientation     sigma_th^2    * ([w]x [r]x)([w]x [r]x)^T
  length (+-2 cm) sigma_L^2     * (w x e)(w x e)^T        e = unit segment axis
plus an isotropic model term sigma_model^2 * I for what the rigid two-link model leaves out (the
ankle is not perfectly still, soft tissue moves the sensors).

All functions take (N,3,3) segment->world rotations and (N,3) world angular rates in rad/s, and
are vectorised over samples (numpy float64).
"""
import numpy as np

LEG_SEGMENTS = ("pelvis", "thigh", "shank")


def skew(v):
    """(N,3) -> (N,3,3) cross-product matrices: skew(a) @ b == cross(a, b)."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1] = -v[..., 2]
    out[..., 0, 2] = v[..., 1]
    out[..., 1, 0] = v[..., 2]
    out[..., 1, 2] = -v[..., 0]
    out[..., 2, 0] = -v[..., 1]
    out[..., 2, 1] = v[..., 0]
    return out


def world_rate(R_ws, gyr_rad_s, gyro_bias_rad_s=None):
    """Angular rate in the world frame, (N,3) rad/s, from a sensor's gyro and sensor->world R.

    The rate vector is the same physical vector in any frame attached to the rigid segment, so
    w_world = R_ws @ (gyr - bias) whatever the mount."""
    g = np.asarray(gyr_rad_s, dtype=float)
    if gyro_bias_rad_s is not None:
        g = g - gyro_bias_rad_s
    return np.einsum("nij,nj->ni", R_ws, g)


def chain_vectors(R_seg, lengths):
    """World-frame chain vectors {"ak", "kh", "hr"} (N,3) m: ankle->knee, knee->hip, hip->root.

    R_seg: {seg: (N,3,3) segment->world}; lengths: {thigh_length_m, shank_length_m,
    pelvis_to_hip_m [x,y,z] in the pelvis frame, root -> instrumented hip}."""
    Ls = float(lengths["shank_length_m"])
    Lt = float(lengths["thigh_length_m"])
    p2h = np.asarray(lengths["pelvis_to_hip_m"], dtype=float).reshape(3)
    return {
        "ak": R_seg["shank"][:, :, 2] * Ls,
        "kh": R_seg["thigh"][:, :, 2] * Lt,
        "hr": -np.einsum("nij,j->ni", R_seg["pelvis"], p2h),
    }


def root_from_ankle(R_seg, lengths):
    """(N,3) m: root position relative to the ankle joint centre, r_ak + r_kh + r_hr."""
    c = chain_vectors(R_seg, lengths)
    return c["ak"] + c["kh"] + c["hr"]


ANKLE_CLAMP_M_S2 = 16.383     # each component, before the norm (the board's mm/s^2 range)
ANKLE_TAU_S = 0.03            # its low-pass: 3 samples at 100 Hz, shorter than a heel rise


def ankle_acceleration(t, mode, R_ws_shank, acc_shank, omega_shank, r_sensor_world, g_m_s2,
                       tau_s=ANKLE_TAU_S):
    """(N,) m/s^2: how fast the instrumented ankle accelerates, from the shank IMU alone, where
    `mode` (N,) bool is set (inf elsewhere). Eq. 1 with the ankle as the reference point: the
    shank sensor's world acceleration less what a rotation about a still ankle gives it there,
    alpha x r + omega x (omega x r), r_sensor_world (N,3) m = the sensor from the ankle. While
    the foot is really flat the ankle is still and this stays near zero (simulated stop-go:
    median 0.14, 90 % below 0.5 m/s^2; the real Xsens shank of neura-sparse-sample at its fixes
    0.18 / 0.72); in heel strike and heel rise the ankle moves (medians 7.8 and 5.4 m/s^2).
    As the board computes it (shared/aslac/step.py): alpha by the backward difference, 0 at the
    first sample of each run of `mode`; each component clamped to ANKLE_CLAMP_M_S2; the norm
    low-passed (first order, tau_s, gain dt / (tau_s + dt)), restarted at each run."""
    t = np.asarray(t, dtype=float)
    mode = np.asarray(mode, dtype=bool)
    n = len(t)
    w = np.asarray(omega_shank, float)
    r = np.asarray(r_sensor_world, float)
    first = mode & ~np.concatenate([[False], mode[:-1]])
    dt = np.diff(t, prepend=t[0])
    alpha = np.zeros((n, 3))
    ok = mode & ~first & (dt > 0)
    alpha[ok] = (w[ok] - w[np.flatnonzero(ok) - 1]) / dt[ok, None]
    a = np.einsum("nij,nj->ni", R_ws_shank, np.asarray(acc_shank, float))       # eq. 1's terms
    a[:, 2] -= g_m_s2
    a -= np.cross(alpha, r) + np.cross(w, np.cross(w, r))
    a = np.clip(np.nan_to_num(a, nan=ANKLE_CLAMP_M_S2), -ANKLE_CLAMP_M_S2, ANKLE_CLAMP_M_S2)
    x = np.linalg.norm(a, axis=1).tolist()
    out = np.full(n, np.inf)
    y = 0.0
    for k in np.flatnonzero(mode).tolist():
        y = x[k] if first[k] else y + dt[k] / (tau_s + dt[k]) * (x[k] - y)
        out[k] = y
    return out


def windowed_rates(omega_world, n_half):
    """{seg: (N,3)} world rates averaged over a Hann window of +-n_half samples centred on each
    sample (weights hanning(2 n + 3) without its zero ends, summing to 1), the first and last
    samples repeated beyond the ends. Sample k needs the rates up to k + n_half."""
    if n_half <= 0:
        return omega_world
    w = np.hanning(2 * n_half + 3)[1:-1]
    w = w / w.sum()
    out = {}
    for seg, om in omega_world.items():
        om = np.asarray(om, float)
        pad = np.concatenate([np.repeat(om[:1], n_half, 0), om, np.repeat(om[-1:], n_half, 0)])
        out[seg] = sum(w[j] * pad[j:j + len(om)] for j in range(2 * n_half + 1))
    return out


def kinematic_root_velocity(R_seg, omega_world, lengths):
    """Eq. 5: (N,3) m/s root velocity assuming the instrumented ankle is still."""
    c = chain_vectors(R_seg, lengths)
    return (np.cross(omega_world["shank"], c["ak"])
            + np.cross(omega_world["thigh"], c["kh"])
            + np.cross(omega_world["pelvis"], c["hr"]))


class KinematicNoise:
    """Settings for eq. 6-7: 1-sigma inputs of the kinematic velocity covariance.

    gyro_rad_s: rate error per axis after bias removal (noise over the filter bandwidth plus
    residual bias), orientation_rad: segment orientation error per axis, length_m: tape
    uncertainty of each length (the recording format says +-2 cm), model_m_s: what the rigid
    model leaves out (ankle roll within "flat", soft tissue)."""

    def __init__(self, gyro_rad_s=0.02, orientation_rad=0.02, length_m=0.02, model_m_s=0.03):
        self.gyro_rad_s = gyro_rad_s
        self.orientation_rad = orientation_rad
        self.length_m = length_m
        self.model_m_s = model_m_s


def _term_cov(omega, r, axis_unit, noise, sigma_len):
    """Covariance (N,3,3) of one chain term w x r (eq. 6)."""
    Sr = skew(r)
    Sw = skew(omega)
    cov = noise.gyro_rad_s ** 2 * np.einsum("nij,nkj->nik", Sr, Sr)
    A = np.einsum("nij,njk->nik", Sw, Sr)
    cov += noise.orientation_rad ** 2 * np.einsum("nij,nkj->nik", A, A)
    if axis_unit is None:        # pelvis_to_hip: 3 independent components in the pelvis frame
        cov += sigma_len ** 2 * np.einsum("nij,nkj->nik", Sw, Sw)
    else:
        d = np.cross(omega, axis_unit)
        cov += sigma_len ** 2 * d[:, :, None] * d[:, None, :]
    return cov


def rate_roughness(omega_world, window=5):
    """(N,) rad/s: causal estimate of the high-frequency rate a segment's sensor shows.

    Soft tissue rings at 10-30 Hz after an impact; the leg's own rotation while the foot is
    flat is slow. The second difference w_k - 2 w_(k-1) + w_(k-2) removes any linear trend (the
    real motion) and keeps such ringing (at 15 Hz and 100 Hz it passes ~0.8 of the amplitude);
    its RMS over the last `window` samples is the roughness. Uses only past samples."""
    w = np.asarray(omega_world, dtype=float)
    d2 = np.zeros(len(w))
    if len(w) > 2:
        d2[2:] = np.sum((w[2:] - 2.0 * w[1:-1] + w[:-2]) ** 2, axis=1)
    return np.sqrt(trailing_mean(d2, window)) / 0.8


def trailing_mean(x, window):
    """Causal moving mean along axis 0: each sample's mean over itself and the window - 1 before
    it (fewer at the start). x (N,) or (N, k)."""
    x = np.asarray(x, dtype=float)
    c = np.cumsum(x, axis=0)
    out = c.copy()
    out[window:] = c[window:] - c[:-window]
    n = np.minimum(np.arange(1, len(x) + 1), window)
    return out / n.reshape((-1,) + (1,) * (x.ndim - 1))


def kinematic_velocity_cov(R_seg, omega_world, lengths, noise=None, length_sigma_m=None,
                           roughness=None):
    """Eq. 6-7: (N,3,3) covariance of kinematic_root_velocity in (m/s)^2.

    length_sigma_m: optional {name: sigma} overriding noise.length_m per length (e.g. a
    calibration's refined sigmas). roughness: optional {seg: (N,) rad/s} from rate_roughness;
    beyond the paper, it adds the soft-tissue rate error as gyro noise of that segment, so a
    fix taken while the sensors still ring after an impact is trusted less."""
    noise = noise or KinematicNoise()
    sig = {"shank_length_m": noise.length_m, "thigh_length_m": noise.length_m,
           "pelvis_to_hip_m": noise.length_m}
    if length_sigma_m:
        sig.update({k: float(np.mean(v)) for k, v in length_sigma_m.items() if k in sig})
    c = chain_vectors(R_seg, lengths)
    cov = _term_cov(omega_world["shank"], c["ak"], R_seg["shank"][:, :, 2], noise,
                    sig["shank_length_m"])
    cov += _term_cov(omega_world["thigh"], c["kh"], R_seg["thigh"][:, :, 2], noise,
                     sig["thigh_length_m"])
    cov += _term_cov(omega_world["pelvis"], c["hr"], None, noise, sig["pelvis_to_hip_m"])
    cov += noise.model_m_s ** 2 * np.eye(3)
    if roughness is not None:
        for seg, key in (("shank", "ak"), ("thigh", "kh"), ("pelvis", "hr")):
            if seg in roughness:
                Sr = skew(c[key])
                cov += (np.asarray(roughness[seg]) ** 2)[:, None, None] * \
                    np.einsum("nij,nkj->nik", Sr, Sr)
    return cov
