"""Beyond the paper: the velocity filter with the pelvis attitude error as a state
(a 7-state linear Kalman filter; `PipelineOptions(error_state=True)`, `--error-state`).

Why: eq. 8-12 (and the per-axis bias state of velocity.run_filter) treat the acceleration error
as one world-frame vector that changes slowly. On a pelvis IMU most of it is the orientation
filter's attitude error phi (pelvis frame): the tilt filter settles where the accelerometer's
zero-g offset makes gravity look (phi ~ offset / g across gravity), and the pelvis frame's
heading differs from the leg chain's by the declared mount's heading error. At rest phi and the
offset cancel, so the per-axis state sees nothing; under the 0-3 g of a running stride, a
braking step or a landing they do not, and the error they make turns with the pelvis and scales
with the specific force. Eq. 1 with the attitude error written out (R = R_true (I + [phi x])):
  a_true = R (I - [phi x]) (f_m - b) + g  ~=  a_eq1 + R [f_m x] phi - R b              (1')
Across gravity the offset b is already in phi (the tilt filter put it there), so only its
component along gravity is a state of its own, b_z, taken along the world vertical (the pelvis
leans by less than ~15 deg). phi is held in the pelvis SENSOR frame, where it is constant (its
prior and random walk are the same on every axis, so which body frame does not matter; the
sensor frame is the one the board has). With R the pelvis sensor -> world and f_m its specific
force, R [f_m x] = [f_w x] R (f_w = R f_m, what eq. 1 rotates anyway). State x = (v world m/s,
phi sensor-frame rad, b_z m/s^2):
  v_k = v_{k-1} + (a_eq1 + [f_w x] R phi - e_z b_z) dt        (eq. 2 with eq. 1')
  phi, b_z: random walks;  z = v + noise while the foot is flat (eq. 13)
The coefficients R [f x] change with every stride, so the kinematic fixes (eq. 5) observe phi
through the drift between them. The fixes' variance (eq. 6-7) is scaled by what their innovations
show (ErrorStateParams.fix_noise_n): while running, the gyro rates ring after each impact and the
fixes are off by twice the declared sigma; a filter that believes eq. 6-7 there reads that as
phi. The filter is linear in its state (no linearisation point), so the RTS pass of rts_smooth
is exact for it. Gate and re-lock as velocity.run_filter.
"""
import numpy as np

from host.reference.kinematics import skew
from host.reference.velocity import FIX, FIX_REJECTED, FilterParams

N_STATE = 7


class ErrorStateParams:
    """Settings beyond FilterParams (which still gives the acceleration noise, v0, the offset
    prior bias_init_m_s2 and the gate).

    att_init_rad: 1-sigma of the pelvis attitude error at the start, each axis: the tilt after
      the static start (LSM6DSOX zero-g offset +-20 mg typical -> ~1 deg) and the declared pelvis
      mount's heading against the leg chain (a strap-on mount is good to a few degrees).
    att_rw_rad_sqrt_s: random walk of that error (the orientation filter's own corrections and
      the gyro drift between them).
    offset_rw_m_s2_sqrt_s: random walk of the accelerometer offset along gravity.
    att_max_rad: clamp on the attitude estimate (a larger one means the fixes and the
      integration disagree for another reason), as FilterParams.bias_max_m_s2 for the offset.
    fix_noise_n: the kinematic fixes' variance (eq. 6-7) is scaled per axis by the running mean,
      over this many applied fixes, of (innovation^2 - P_vv) / R, clipped to 1..fix_noise_max
      (innovation-based adaptive estimation: the fixes' own errors, wobble after impacts, are
      larger than eq. 6-7 declares while running); 0: off."""

    def __init__(self, att_init_rad=0.05, att_rw_rad_sqrt_s=0.003, offset_rw_m_s2_sqrt_s=0.005,
                 att_max_rad=0.2, fix_noise_n=50, fix_noise_max=16.0):
        self.fix_noise_n = fix_noise_n
        self.fix_noise_max = fix_noise_max
        self.att_init_rad = att_init_rad
        self.att_rw_rad_sqrt_s = att_rw_rad_sqrt_s
        self.offset_rw_m_s2_sqrt_s = offset_rw_m_s2_sqrt_s
        self.att_max_rad = att_max_rad


class ErrorStateLog:
    """Per sample: filtered and predicted state and covariance, the transition into the sample,
    and the world acceleration error the state stood for (`b`, as velocity.FilterLog.b)."""

    def __init__(self, n):
        self.x = np.zeros((n, N_STATE))
        self.xp = np.zeros((n, N_STATE))
        self.P = np.zeros((n, N_STATE, N_STATE))
        self.Pp = np.zeros((n, N_STATE, N_STATE))
        self.F = np.zeros((n, N_STATE, N_STATE))
        self.b = np.zeros((n, 3))
        self.r_scale = np.ones((n, 3))     # the scale applied to the fixes' variance (fix_noise_n)
        self.dt = np.zeros(n)
        self.flags = np.zeros(n, dtype=np.int64)

    @property
    def v(self):
        return self.x[:, 0:3]


def coupling(R_ws, f_world):
    """(N,3,4) d(acceleration error)/d(phi, b_z) of eq. 1': [[f_w x] R, -e_z]; zero where the
    frame or the specific force is not finite (a bad sample is held by the caller anyway)."""
    R = np.asarray(R_ws, float)
    n = len(R)
    C = np.zeros((n, 3, 4))
    C[:, :, 0:3] = np.einsum("nij,njk->nik", skew(f_world), R)
    C[:, 2, 3] = -1.0
    ok = np.all(np.isfinite(C.reshape(n, -1)), axis=1)
    C[~ok] = 0.0
    return C


def run_filter(t, a, z, z_var, fix, R_ws, f_world, params=None, es=None, extra_var=None,
               hold=None, step_dt=None):
    """The 7-state filter over a recording.

    t (N,) s; a (N,3) eq. 1 root acceleration (world); z, z_var (N,3) kinematic velocity (eq. 5)
    and its per-axis variance (eq. 6-7); fix (N,) bool; R_ws (N,3,3) pelvis sensor -> world;
    f_world (N,3) its specific force rotated to the world, m/s^2; extra_var (N,) and hold (N,)
    bool and step_dt (N,) as velocity.run_filter (the trapezoid and the attitude coupling over
    a gap integrated for step_dt). Returns an ErrorStateLog."""
    p = params or FilterParams(bias_mode="state")
    es = es or ErrorStateParams()
    n = len(t)
    log = ErrorStateLog(n)
    t = np.asarray(t, float)
    a = np.asarray(a, float)
    z = np.asarray(z, float)
    z_var = np.asarray(z_var, float)
    fix = np.asarray(fix, bool)
    C_all = coupling(R_ws, f_world)
    q_a = p.accel_noise_m_s2 ** 2 * 0.01          # (m/s^2)^2 s: PSD of the 100 Hz 1-sigma
    q_diag = np.array([q_a] * 3 + [es.att_rw_rad_sqrt_s ** 2] * 3 + [es.offset_rw_m_s2_sqrt_s ** 2])
    x = np.zeros(N_STATE)
    P = np.diag([p.v0_sigma_m_s ** 2] * 3 + [es.att_init_rad ** 2] * 3 + [p.bias_init_m_s2 ** 2])
    gate2 = p.gate_sigma ** 2
    amax = es.att_max_rad
    bmax = p.bias_max_m_s2
    t_last_fix = t[0] if n else 0.0
    rejected_run = 0
    F = np.eye(N_STATE)
    r_scale = np.ones(3)
    nis = np.ones(3)                # running mean of (innov^2 - P_vv) / R, per axis
    for k in range(n):
        dt = t[k] - t[k - 1] if k else 0.0
        C = C_all[k]
        log.b[k] = -(C @ x[3:7])
        step = 0.0 if (hold is not None and hold[k]) else (dt if step_dt is None else step_dt[k])
        F[0:3, 3:7] = C * step                      # eq. 2 with eq. 1'
        ak = 0.5 * (a[k] + a[k - 1]) if k else a[k]
        x = F @ x
        x[0:3] += ak * step
        P = F @ P @ F.T
        P[np.diag_indices(N_STATE)] += q_diag * dt
        if extra_var is not None:
            P[0, 0] += extra_var[k]
            P[1, 1] += extra_var[k]
            P[2, 2] += extra_var[k]
        log.xp[k] = x
        log.Pp[k] = P
        log.F[k] = F
        log.dt[k] = dt
        flag = 0
        if fix[k]:
            rk = z_var[k] * r_scale
            innov = z[k] - x[0:3]
            pvv = P[[0, 1, 2], [0, 1, 2]]
            chi2 = float(np.sum(innov * innov / (pvv + rk))) / 3.0
            if p.rejects(chi2, t[k] - t_last_fix, rejected_run):
                flag |= FIX_REJECTED
                rejected_run += 1
            else:
                if chi2 > gate2:           # re-lock: the filter, not the fix, has gone wrong
                    P[[0, 1, 2], [0, 1, 2]] += innov * innov
                rejected_run = 0
                if es.fix_noise_n:
                    pvv = P[[0, 1, 2], [0, 1, 2]]
                    ratio = np.clip((innov * innov - pvv) / z_var[k], 0.0, es.fix_noise_max)
                    nis += (ratio - nis) / es.fix_noise_n
                    r_scale = np.clip(nis, 1.0, es.fix_noise_max)
                    rk = z_var[k] * r_scale
                for i in range(3):          # eq. 13, one axis at a time (R is diagonal)
                    s = P[i, i] + p.huber_var(rk[i], z[k, i] - x[i], P[i, i] + rk[i])
                    K = P[:, i] / s
                    x = x + K * (z[k, i] - x[i])
                    P = P - np.outer(K, P[i, :])
                P = 0.5 * (P + P.T)
                np.clip(x[3:6], -amax, amax, out=x[3:6])
                x[6] = min(bmax, max(-bmax, x[6]))
                flag |= FIX
                t_last_fix = t[k]
        log.x[k] = x
        log.P[k] = P
        log.r_scale[k] = r_scale
        log.flags[k] = flag
    return log


def sigma_v(log):
    """(N,3) m/s 1-sigma of the filtered velocity."""
    return np.sqrt(np.maximum(np.einsum("nii->ni", log.P[:, 0:3, 0:3]), 0.0))


def rts_smooth(log):
    """(v_s (N,3) m/s, sigma_v_s (N,3) m/s): the Rauch-Tung-Striebel backward pass over an
    ErrorStateLog (`--smooth`)."""
    n = len(log.dt)
    xs = log.x.copy()
    Ps = log.P.copy()
    for k in range(n - 2, -1, -1):
        F = log.F[k + 1]
        Pp = log.Pp[k + 1]
        try:
            G = np.linalg.solve(Pp.T, (log.P[k] @ F.T).T).T     # P_k F^T Pp^-1
        except np.linalg.LinAlgError:
            G = log.P[k] @ F.T @ np.linalg.pinv(Pp)
        xs[k] = log.x[k] + G @ (xs[k + 1] - log.xp[k + 1])
        Ps[k] = log.P[k] + G @ (Ps[k + 1] - Pp) @ G.T
    return xs[:, 0:3], np.sqrt(np.maximum(np.einsum("nii->ni", Ps[:, 0:3, 0:3]), 0.0))
