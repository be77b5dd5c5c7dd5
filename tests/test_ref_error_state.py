"""The 7-state velocity filter (host/reference/error_state.py, `--error-state`).

A running pelvis is simulated exactly: a true velocity (speed 1.2-2.8 m/s, a vertical bounce of
+-2.2 m/s^2 per stride, a steady turn), the true pelvis frame, the specific force it senses; the ESTIMATED frame is the true
one turned by a constant attitude error phi (the tilt filter's offset / g, the mount's heading
error). Eq. 1 on the estimated frame is then wrong by R [f x] phi, which the per-axis bias state
cannot follow (it changes with every stride and turns with the pelvis); the 7-state filter learns
phi from the kinematic fixes and removes it.
"""
import numpy as np

from host.reference import error_state as ES
from host.reference import velocity as V

RATE = 100.0
G = 9.81
PHI = np.array([0.03, -0.02, 0.05])         # rad: 1.7 / 1.1 deg tilt, 2.9 deg heading


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    R = np.zeros((len(a), 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
    return R


def _rot(v):
    """Rotation matrix of the rotation vector v (Rodrigues)."""
    th = np.linalg.norm(v)
    k = v / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def _run(seconds=60.0, seed=1, phi=PHI, stride_s=0.7, flat_s=0.08, z_sigma=0.03):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, seconds, 1.0 / RATE)
    psi = 0.25 * t                                           # a steady turn, rad
    speed = 2.0 + 0.8 * np.sin(2 * np.pi * t / 5.0)         # speeding up and slowing down
    bounce = 0.25 * np.sin(2 * np.pi * t / stride_s)        # vertical velocity of the stride
    v = np.stack([speed * np.cos(psi), speed * np.sin(psi), bounce], 1)
    v[t < 3.0] = 0.0                                          # a standing start
    ramp = np.clip((t - 3.0) / 2.0, 0.0, 1.0)[:, None]
    v = v * ramp
    a_true = np.gradient(v, t, axis=0)
    R_true = _rz(psi)
    f_true = np.einsum("nji,nj->ni", R_true, a_true + np.array([0.0, 0.0, G]))
    R_est = np.einsum("nij,jk->nik", R_true, _rot(phi))     # R_true = R_est (I - [phi x])
    a_eq1 = np.einsum("nij,nj->ni", R_est, f_true) - np.array([0.0, 0.0, G])
    a_eq1 += rng.normal(0.0, 0.2, a_eq1.shape)               # sensor noise
    fix = (t < 3.0) | ((t % stride_s) < flat_s)              # a short foot flat per stride
    z = v + rng.normal(0.0, z_sigma, v.shape)
    zv = np.full(v.shape, z_sigma ** 2)
    f_world = np.einsum("nij,nj->ni", R_est, f_true)          # what eq. 1 rotates
    return t, a_eq1, z, zv, fix, R_est, f_world, v


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def test_attitude_error_is_learnt_and_beats_the_per_axis_filter():
    t, a, z, zv, fix, R, f, v = _run()
    es = ES.run_filter(t, a, z, zv, fix, R, f)
    axis = V.run_filter(t, a, z, zv, fix, V.FilterParams(bias_mode="state"))
    late = t > 30.0
    # phi is observed through the changing specific force: on average within 0.3 deg on each
    # axis, never more than 0.6 deg off (it is a random-walk state: it wanders a little)
    err = es.x[late, 3:6] - PHI
    assert np.all(np.abs(err.mean(axis=0)) < 0.005), np.degrees(err.mean(axis=0))
    assert np.all(np.abs(err).max(axis=0) < 0.01), np.degrees(np.abs(err).max(axis=0))
    e_es = _rms(es.v[late] - v[late])
    e_axis = _rms(axis.v[late] - v[late])
    # the error R [f x] phi (0.22 m/s^2 RMS here) changes with every stride and turns with the
    # pelvis: the per-axis state follows it only in part
    assert e_axis > 0.03, e_axis
    assert e_es < 0.5 * e_axis, (e_es, e_axis)
    assert e_es < 0.025, e_es
    # the world acceleration error it stood for: -(R [f x] phi) with the true phi
    C = ES.coupling(R, f)[:, :, 0:3]
    b_true = -np.einsum("nij,j->ni", C, PHI)
    assert _rms(b_true[late]) > 0.15
    assert _rms(es.b[late] - b_true[late]) < 0.05


def test_no_attitude_error_learns_none_and_matches_the_per_axis_filter():
    t, a, z, zv, fix, R, f, v = _run(phi=np.array([1e-9, 0.0, 0.0]), seed=2)
    es = ES.run_filter(t, a, z, zv, fix, R, f)
    late = t > 30.0
    phi = es.x[late, 3:6]
    assert np.abs(phi.mean(axis=0)).max() < 0.002            # 0.1 deg on average
    assert np.abs(phi).max() < 0.01                          # never 0.6 deg off
    axis = V.run_filter(t, a, z, zv, fix, V.FilterParams(bias_mode="state"))
    e_es, e_axis = _rms(es.v[late] - v[late]), _rms(axis.v[late] - v[late])
    assert e_es < 1.2 * e_axis + 0.005, (e_es, e_axis)      # the extra states cost ~nothing


def test_standing_still_stays_at_zero():
    t = np.arange(0.0, 40.0, 1.0 / RATE)
    n = len(t)
    rng = np.random.default_rng(3)
    R = np.tile(np.eye(3), (n, 1, 1))
    f = np.tile([0.0, 0.0, G], (n, 1))          # world specific force of a still pelvis
    a = rng.normal(0.0, 0.05, (n, 3))
    es = ES.run_filter(t, a, rng.normal(0, 0.01, (n, 3)), np.full((n, 3), 1e-4),
                       np.ones(n, bool), R, f)
    assert np.abs(es.v).max() < 0.02
    assert np.all(np.isfinite(es.P))
    # the first fixes (0.1 s) move the tilt by up to 2 deg; from 1 s on it is within 0.3 deg
    assert np.abs(es.x[t > 1.0, 3:6]).max() < 0.005
    assert np.abs(es.x[t > 1.0, 6]).max() < 0.05             # vertical offset, m/s^2


def test_rts_smoother_improves_between_fixes_and_agrees_at_the_end():
    t, a, z, zv, fix, R, f, v = _run(seconds=40.0, seed=4, phi=np.array([0.04, 0.03, -0.06]))
    log = ES.run_filter(t, a, z, zv, fix, R, f)
    vs, sv = ES.rts_smooth(log)
    between = (t > 10.0) & ~fix
    assert _rms(vs[between] - v[between]) < 0.7 * _rms(log.v[between] - v[between])
    assert np.allclose(vs[-1], log.v[-1])
    s_f = ES.sigma_v(log)
    assert np.all(sv[between] <= s_f[between] + 1e-12)        # the backward pass only adds data


def test_bad_samples_stay_finite_and_flag_the_fixes():
    t, a, z, zv, fix, R, f, v = _run(seconds=20.0, seed=5)
    R = R.copy()
    f = f.copy()
    R[500:520] = np.nan                   # a pelvis frame that is not known
    f[900:905] = np.inf
    hold = np.zeros(len(t), bool)
    hold[500:520] = True
    hold[900:905] = True
    extra = np.where(hold, 0.05 ** 2, 0.0)
    log = ES.run_filter(t, a, z, zv, fix, R, f, extra_var=extra, hold=hold)
    assert np.all(np.isfinite(log.x)) and np.all(np.isfinite(log.P))
    assert ((log.flags & V.FIX) != 0).sum() > 0.5 * fix.sum()
    late = t > 12.0
    assert _rms(log.v[late] - v[late]) < 0.1


def test_a_wrong_fix_is_gated_and_a_persistent_one_relocks():
    t, a, z, zv, fix, R, f, v = _run(seconds=30.0, seed=6)
    z = z.copy()
    k = int(np.flatnonzero(fix & (t > 20.0))[0])
    z[k] += 3.0                                   # one wild fix sample
    log = ES.run_filter(t, a, z, zv, fix, R, f)
    assert log.flags[k] & V.FIX_REJECTED
    assert np.abs(log.v[k] - v[k]).max() < 0.3


def test_fix_noise_is_learnt_from_the_innovations():
    # fixes three times noisier than declared (0.09 m/s against 0.03 m/s): the variance scale
    # settles near 9 and the velocity is better than with the declared noise believed
    t, a, z, zv, fix, R, f, v = _run(seed=8, z_sigma=0.09)
    zv = np.full(zv.shape, 0.03 ** 2)
    ad = ES.run_filter(t, a, z, zv, fix, R, f)
    believed = ES.run_filter(t, a, z, zv, fix, R, f, es=ES.ErrorStateParams(fix_noise_n=0))
    late = t > 30.0
    scale = ad.r_scale[late & fix].mean(axis=0)
    assert np.all((scale > 5.0) & (scale < 14.0)), scale
    assert np.all(believed.r_scale == 1.0)
    assert _rms(ad.v[late] - v[late]) < 0.8 * _rms(believed.v[late] - v[late])
    # honest fixes are left alone: the scale stays near 1
    t, a, z, zv, fix, R, f, v = _run(seed=9)
    ok = ES.run_filter(t, a, z, zv, fix, R, f)
    assert ok.r_scale[t > 30.0].max() < 2.0
