"""The estimate at the newest sample from a filter that runs n samples behind it
(`PipelineOptions.fix_window_n`: a windowed kinematic fix is known n samples late).

The filter's state at k - n (velocity and, for the 7-state filter, the attitude / offset error)
is carried forward through the eq. 1 accelerations of samples k - n + 1 .. k, with the
acceleration error that state stands for (eq. 2 with eq. 1', no measurement in between), and the
position with it by the trapezoid. That is what a real-time filter applying each fix n samples
late would hold at k; nothing after k is used. The 1-sigma columns are those of the state at
k - n (n samples of prediction add (accel noise)^2 n dt^2 to the variance: < 1e-6 (m/s)^2)."""
import numpy as np


def predict_ahead(n, t, a, v, p, e_state=None, coupling=None, b=None, hold=None):
    """(v_out, p_out) (N,3) m/s, m at every sample from the lagged v, p (N,3).

    t (N,) s; a (N,3) eq. 1 root acceleration (world); either e_state (N,4) the 7-state filter's
    (phi, b_z) with coupling (N,3,4) of error_state.coupling, or b (N,3) the per-axis filter's
    acceleration error (a - b is the corrected acceleration); hold (N,) bool: samples the filter
    does not integrate (an untrusted pelvis sample)."""
    t = np.asarray(t, float)
    a = np.asarray(a, float)
    m = len(t)
    if n <= 0 or m == 0:
        return v, p
    dt = np.diff(t, prepend=t[0])
    if hold is not None:
        dt = np.where(np.asarray(hold, bool), 0.0, dt)
    a_tr = a.copy()
    a_tr[1:] = 0.5 * (a[1:] + a[:-1])            # the trapezoid the filters integrate
    base = np.maximum(np.arange(m) - n, 0)        # the filter sample each output starts from
    u = np.asarray(v, float)[base].copy()
    q = np.asarray(p, float)[base].copy()
    e0 = np.asarray(e_state, float)[base] if e_state is not None else None
    corr = -np.asarray(b, float)[base] if e_state is None else None   # the per-axis error
    for d in range(1, n + 1):
        j = base + d
        ok = j <= np.arange(m)                    # the first n outputs have fewer steps
        jj = np.minimum(j, m - 1)
        if e0 is not None:                        # the 7-state error through this step's R [f x]
            corr = np.einsum("nij,nj->ni", coupling[jj], e0)
        u_next = u + (a_tr[jj] + corr) * dt[jj][:, None]
        q = np.where(ok[:, None], q + 0.5 * (u + u_next) * dt[jj][:, None], q)
        u = np.where(ok[:, None], u_next, u)
    return u, q
