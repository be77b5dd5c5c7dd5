"""Root velocity: pelvis acceleration (eq. 1), integration (eq. 2), acceleration fine tuning
(eq. 8-12) and the velocity Kalman filter fusing it with the kinematic velocity (eq. 4, 9, 13).

The paper's text was not available to this implementation; the structure follows its outline:
  eq. 1   a_root = R_ws f + g_w - alpha x r - w x (w x r)     (r: pelvis sensor from the root)
  eq. 2   v_k = v_{k-1} + (a_root - e) dt                       (e: acceleration error estimate)
  eq. 4/9 prediction of v and its variance between kinematic fixes
  eq. 13  Kalman update with the kinematic root velocity (eq. 5) while the foot is flat
  eq. 8-12 fine tuning: the drift the prediction shows against the next kinematic fix, divided
          by the time since the previous fix, is the acceleration error of that swing; eq. 12
          averages the last `window` such estimates and subtracts the result in the next swing.
Beyond the paper (FilterParams.bias_mode = "state"): the acceleration error is a random-walk
state of a 2-state (v, b) filter per axis instead of eq. 12's window estimate.

The filter runs per world axis (x, y, z) with the diagonal of the kinematic covariance; plain
Python floats keep it fast (about 10 us per sample) and close to the fixed-point port to come.
"""
import math

import numpy as np

G_M_S2 = 9.81


def root_acceleration(t, f_sensor, R_ws, omega_world, r_sensor_world, g_m_s2=G_M_S2):
    """Eq. 1: (N,3) m/s^2 world acceleration of the root point from the pelvis IMU.

    f_sensor: (N,3) specific force, sensor frame; R_ws: (N,3,3) sensor->world; omega_world:
    (N,3) rad/s; r_sensor_world: (N,3) m, pelvis sensor position relative to the root, world
    frame (R_pelvis @ imu_offset_m["pelvis"]). Angular acceleration by central differences."""
    t = np.asarray(t, dtype=float)
    a = np.einsum("nij,nj->ni", R_ws, f_sensor)
    a[:, 2] -= g_m_s2
    if len(t) > 2:
        alpha = np.gradient(omega_world, t, axis=0)
    else:
        alpha = np.zeros_like(omega_world)
    a -= np.cross(alpha, r_sensor_world)
    a -= np.cross(omega_world, np.cross(omega_world, r_sensor_world))
    return a


def integrate_velocity(t, a, v0=None):
    """Eq. 2 alone (the naive integration of figs. 15-16): trapezoidal, (N,3) m/s."""
    t = np.asarray(t, dtype=float)
    v = np.zeros_like(a)
    if v0 is not None:
        v[0] = v0
    dt = np.diff(t)[:, None]
    v[1:] = v[0] + np.cumsum(0.5 * (a[1:] + a[:-1]) * dt, axis=0)
    return v


class FilterParams:
    """Settings of the velocity filter, with defaults a user would keep.

    accel_noise_m_s2: white acceleration error of eq. 1 (sensor noise, orientation error leaking
      gravity, soft tissue), as a 1-sigma per sample at 100 Hz; it sets the prediction growth.
    bias_mode: "window" (paper eq. 8-12) | "state" (bias as a filter state) | "none".
    window: number of past swings averaged by eq. 12.
    swing_min_s / swing_max_s: swings outside this range give no eq. 10 estimate (too short is
      noise, too long is dominated by orientation drift).
    bias_rw_m_s2_sqrt_s: random walk of the bias state ("state" mode).
    bias_window_sigma_m_s2: 1-sigma of the eq. 12 window estimate; in "window" and "none"
      modes the bias is not a state but this uncertainty is still carried ("considered") in the
      velocity variance, so sigma_v grows honestly with the time since the last fix ("none"
      uses bias_init_m_s2).
    bias_max_m_s2: clamp on any bias estimate.
    gate_sigma: kinematic fixes whose innovation exceeds this many sigma are rejected, unless
      the filter has been without a fix for longer than regate_s, or regate_count fix samples
      in a row were rejected (the measurement agrees with itself, so the filter is the one
      that is wrong): then it re-locks.
    huber_sigma: beyond the paper (0 = off, the paper's plain update): a fix axis whose
      innovation is beyond this many sigma of its innovation spread sqrt(S) has its variance
      widened by |innovation| / (huber_sigma sqrt(S)) (the Huber M-estimator's weight), so it
      pulls by huber_sigma sigma at most rather than in full. The fixes' errors are heavy-tailed:
      the soft tissue rings for some 40 ms after each impact and the first sample of a running
      foot flat can be 0.3-1.0 m/s off while most are within 0.1 (float-reference-changes.md
      section 12)."""

    def __init__(self, accel_noise_m_s2=0.3, bias_mode="window", window=4, swing_min_s=0.15,
                 swing_max_s=3.0, bias_rw_m_s2_sqrt_s=0.02, bias_init_m_s2=0.2,
                 bias_window_sigma_m_s2=0.05, bias_max_m_s2=1.0, gate_sigma=6.0, regate_s=1.0, regate_count=5,
                 v0_sigma_m_s=0.05, huber_sigma=0.0):
        if bias_mode not in ("window", "state", "none"):
            raise ValueError("bias_mode must be 'window', 'state' or 'none', not %r" % (bias_mode,))
        self.accel_noise_m_s2 = accel_noise_m_s2
        self.bias_mode = bias_mode
        self.window = int(window)
        self.swing_min_s = swing_min_s
        self.swing_max_s = swing_max_s
        self.bias_rw_m_s2_sqrt_s = bias_rw_m_s2_sqrt_s
        self.bias_init_m_s2 = bias_init_m_s2
        self.bias_window_sigma_m_s2 = bias_window_sigma_m_s2
        self.bias_max_m_s2 = bias_max_m_s2
        self.gate_sigma = gate_sigma
        self.regate_s = regate_s
        self.regate_count = int(regate_count)
        self.v0_sigma_m_s = v0_sigma_m_s
        self.huber_sigma = huber_sigma

    def huber_var(self, r_var, innov, s):
        """The fix variance r_var of one axis after the Huber weight (huber_sigma): widened by
        |innov| / (huber_sigma sqrt(s)) where that exceeds 1 (at most 256 times, as the board),
        s = P_vv + r_var."""
        c = self.huber_sigma
        if c and s > 0 and innov * innov > c * c * s:
            return r_var * min(256.0, abs(innov) / (c * math.sqrt(s)))
        return r_var

    def rejects(self, chi2, since_fix_s, rejected_run):
        """The innovation gate: chi2 (mean over the axes) is beyond gate_sigma^2, and the filter
        has had a fix within regate_s and fewer than regate_count rejections in a row."""
        return (chi2 > self.gate_sigma ** 2 and since_fix_s < self.regate_s
                and rejected_run < self.regate_count)


# flag bits written by run_filter
FIX = 1             # a kinematic fix was applied at this sample
FIX_REJECTED = 64   # a kinematic fix was offered but failed the innovation gate


class FilterLog:
    """Everything the RTS smoother needs, per sample and axis (numpy arrays)."""

    def __init__(self, n):
        self.v = np.zeros((n, 3))          # filtered velocity
        self.b = np.zeros((n, 3))          # acceleration error estimate in use
        self.P = np.zeros((n, 3, 3))       # per axis [p_vv, p_vb, p_bb] after update
        self.Pp = np.zeros((n, 3, 3))      # same, after prediction (before update)
        self.vp = np.zeros((n, 3))         # predicted velocity
        self.bp = np.zeros((n, 3))
        self.dt = np.zeros(n)
        self.flags = np.zeros(n, dtype=np.int64)


def run_filter(t, a, z, z_var, fix, params=None, q_scale=None, extra_var=None, hold=None,
               yaw=None, step_dt=None):
    """Eq. 2, 4, 8-13: the causal velocity filter over a whole recording.

    t (N,) s; a (N,3) root acceleration (eq. 1); z (N,3) kinematic velocity (eq. 5) and z_var
    (N,3) its per-axis variance (diagonal of eq. 6-7); fix (N,) bool: the foot is flat and the
    kinematic velocity may be used; q_scale (N,) optional factor >= 1 on the prediction noise and
    extra_var (N,) optional (m/s)^2 added to the velocity variance at that sample (bad input
    widens the uncertainty, so the next fix resets the velocity instead of the bias); hold (N,)
    optional bool: the acceleration into sample k is unknown (a gap, a saturated or frozen
    pelvis sensor), so the step keeps the velocity instead of integrating it. yaw (N,) optional
    pelvis heading in rad (unwrapped or not): the horizontal acceleration error is then held
    fixed in the PELVIS heading frame (a pelvis tilt error d gives g*d along a pelvis axis), i.e.
    the world-frame bias state (x, y) is rotated by each yaw increment, and its variance with it
    (diagonal of R P R^T), so it survives turns instead of being re-learnt after each one.
    step_dt (N,) optional: the time the acceleration into sample k is integrated for (a gap's
    trapezoid held to PipelineOptions.gap_trapezoid_s; the covariance grows over the whole dt).
    Returns a FilterLog."""
    p = params or FilterParams()
    n = len(t)
    log = FilterLog(n)
    t = np.asarray(t, dtype=float).tolist()
    a_l = np.asarray(a, dtype=float).tolist()
    z_l = np.asarray(z, dtype=float).tolist()
    zv_l = np.asarray(z_var, dtype=float).tolist()
    fix_l = np.asarray(fix, dtype=bool).tolist()
    qs_l = None if q_scale is None else np.asarray(q_scale, dtype=float).tolist()
    ev_l = None if extra_var is None else np.asarray(extra_var, dtype=float).tolist()
    hold_l = None if hold is None else np.asarray(hold, dtype=bool).tolist()
    sd_l = None if step_dt is None else np.asarray(step_dt, dtype=float).tolist()
    dyaw_l = None
    if yaw is not None:
        dyaw = np.diff(np.asarray(yaw, dtype=float), prepend=float(yaw[0]))
        dyaw = (dyaw + np.pi) % (2.0 * np.pi) - np.pi
        dyaw_l = np.where(np.isfinite(dyaw), dyaw, 0.0).tolist()
    q_a = p.accel_noise_m_s2 ** 2 * 0.01          # (m/s^2)^2 * s: PSD of the 100 Hz 1-sigma
    q_b = p.bias_rw_m_s2_sqrt_s ** 2 if p.bias_mode == "state" else 0.0
    v = [0.0, 0.0, 0.0]
    b = [0.0, 0.0, 0.0]
    pvv = [p.v0_sigma_m_s ** 2] * 3
    pvb = [0.0, 0.0, 0.0]
    state = p.bias_mode == "state"
    if p.bias_mode == "window":
        pbb = [p.bias_window_sigma_m_s2 ** 2] * 3
    else:
        pbb = [p.bias_init_m_s2 ** 2] * 3
    history = []                # eq. 12 window: total acceleration error of recent swings
    t_last_fix = t[0]
    was_fix = True
    bmax = p.bias_max_m_s2
    gate2 = p.gate_sigma ** 2
    rejected_run = 0
    out_v, out_b, out_P, out_Pp = log.v, log.b, log.P, log.Pp
    out_vp, out_bp, out_dt, out_f = log.vp, log.bp, log.dt, log.flags
    for k in range(n):
        dt = t[k] - t[k - 1] if k else 0.0
        ak = a_l[k]
        ak1 = a_l[k - 1] if k else ak
        qk = q_a * dt * (qs_l[k] if qs_l is not None else 1.0)
        if ev_l is not None:
            qk += ev_l[k]
        step = 0.0 if (hold_l is not None and hold_l[k]) else (dt if sd_l is None else sd_l[k])
        if dyaw_l is not None and dyaw_l[k] != 0.0:   # bias fixed in the pelvis heading frame
            c = math.cos(dyaw_l[k])
            sn = math.sin(dyaw_l[k])
            b[0], b[1] = c * b[0] - sn * b[1], sn * b[0] + c * b[1]
            pvb[0], pvb[1] = c * pvb[0], c * pvb[1]   # cross terms v_i b_j (i != j) not kept
            c2 = c * c
            s2 = sn * sn
            pbb[0], pbb[1] = c2 * pbb[0] + s2 * pbb[1], s2 * pbb[0] + c2 * pbb[1]
        for i in range(3):              # prediction, eq. 2 / 4 / 9
            v[i] += (0.5 * (ak[i] + ak1[i]) - b[i]) * step
            pvv[i] += -2.0 * dt * pvb[i] + dt * dt * pbb[i] + qk
            pvb[i] -= dt * pbb[i]
            pbb[i] += q_b * dt
        out_vp[k] = v
        out_bp[k] = b
        out_Pp[k, :, 0] = pvv
        out_Pp[k, :, 1] = pvb
        out_Pp[k, :, 2] = pbb
        out_dt[k] = dt
        flag = 0
        if fix_l[k]:
            zk = z_l[k]
            rk = zv_l[k]
            innov = [zk[i] - v[i] for i in range(3)]
            chi2 = sum(innov[i] * innov[i] / (pvv[i] + rk[i]) for i in range(3)) / 3.0
            if p.rejects(chi2, t[k] - t_last_fix, rejected_run):
                flag |= FIX_REJECTED
                rejected_run += 1
            else:
                if chi2 > gate2:          # re-lock: the filter, not the fix, has gone wrong
                    for i in range(3):
                        pvv[i] += innov[i] * innov[i]
                rejected_run = 0
                if not was_fix and p.bias_mode == "window":   # eq. 10-12 at the fix onset
                    T = t[k] - t_last_fix
                    e = [b[i] - innov[i] / T for i in range(3)]
                    if (p.swing_min_s <= T <= p.swing_max_s
                            and max(abs(e[0]), abs(e[1]), abs(e[2])) < bmax):
                        history.append(e)
                        if len(history) > p.window:
                            history.pop(0)
                        for i in range(3):
                            m = sum(h[i] for h in history) / len(history)
                            b[i] = max(-bmax, min(bmax, m))
                for i in range(3):          # eq. 13 update (Huber-weighted: huber_sigma)
                    S = pvv[i] + p.huber_var(rk[i], innov[i], pvv[i] + rk[i])
                    kv = pvv[i] / S
                    kb = pvb[i] / S
                    v[i] += kv * innov[i]
                    if state:
                        b[i] = max(-bmax, min(bmax, b[i] + kb * innov[i]))
                        pbb[i] -= kb * pvb[i]       # (a considered bias keeps its variance)
                    pvb[i] *= (1.0 - kv)
                    pvv[i] *= (1.0 - kv)
                flag |= FIX
                t_last_fix = t[k]
        was_fix = bool(flag & FIX)
        out_v[k] = v
        out_b[k] = b
        out_P[k, :, 0] = pvv
        out_P[k, :, 1] = pvb
        out_P[k, :, 2] = pbb
        out_f[k] = flag
    return log


def sigma_v(log):
    """(N,3) m/s 1-sigma of the filtered velocity."""
    return np.sqrt(np.maximum(log.P[:, :, 0], 0.0))


def finite_or(x, fallback):
    """x with non-finite entries replaced by fallback (bad input must never give NaN out)."""
    x = np.asarray(x, dtype=float)
    bad = ~np.isfinite(x)
    if bad.any():
        x = x.copy()
        x[bad] = fallback
    return x


def rms(x):
    return math.sqrt(float(np.mean(np.square(x))))
