"""Windowed kinematic fixes (PipelineOptions.fix_window_n, beyond the paper, float reference
only): eq. 5 from Hann-averaged world rates, the filter a few samples behind and its state
predicted forward to each output sample (host/reference/ahead.py)."""
import numpy as np
import pytest

from host.reference import kinematics as K
from host.reference import pipeline, quality, velocity

RATE = 100.0


def test_the_window_removes_soft_tissue_ringing_and_keeps_the_bones_turning():
    t = np.arange(0.0, 4.0, 1.0 / RATE)
    slow = 2.0 * np.sin(2 * np.pi * 1.5 * t)            # a leg swinging (rad/s)
    ring = 0.8 * np.sin(2 * np.pi * 15.0 * t)           # sensor ringing on soft tissue
    om = {"thigh": np.stack([slow + ring, 0 * t, 0 * t], 1)}
    w = K.windowed_rates(om, 3)["thigh"][:, 0]
    mid = slice(20, -20)
    gain_slow = np.sum(w[mid] * slow[mid]) / np.sum(slow[mid] ** 2)
    left = w[mid] - gain_slow * slow[mid]
    # the 7-tap Hann window (-6 dB near 12 Hz): 1.5 Hz passes at 0.99, 15 Hz at 0.35
    assert 0.97 < gain_slow <= 1.0
    assert np.sqrt(np.mean(left ** 2)) < 0.4 * np.sqrt(np.mean(ring[mid] ** 2))
    const = {"s": np.tile([0.1, -0.2, 0.3], (50, 1))}
    assert np.allclose(K.windowed_rates(const, 3)["s"], const["s"])    # ends repeated
    assert K.windowed_rates(om, 0) is om


@pytest.fixture(scope="module")
def jog():
    from host.sim import gait_plan, motion
    from host.sim.record import simulate
    Seg = gait_plan.Segment
    m = motion.simulate([Seg("stand", 3.0), Seg("jog", 6.0, speed_m_s=2.7),
                         Seg("turn", 2.0, turn_rad=np.pi), Seg("jog", 4.0, speed_m_s=2.7)], 8)
    rec, truth, setup = simulate(m, 8)
    t = rec.t
    idx = np.clip(np.round((t - m.t[0]) * m.rate_hz).astype(int), 0, len(m.t) - 1)
    R = {s: np.asarray(m.R[s])[idx] for s in K.LEG_SEGMENTS}      # segment -> world
    R_ws = {s: np.einsum("nij,jk->nik", R[s], setup["mount_true"][s]) for s in R}
    W = {s: K.world_rate(R_ws[s], rec.imu[s]["gyr"]) for s in R}
    return m, rec, truth, idx, R, W, R_ws


def test_windowed_fixes_are_closer_to_the_true_root_velocity_while_running(jog):
    m, rec, truth, idx, R, W, R_ws = jog
    L = {k: rec.meta["body"][k] for k in ("thigh_length_m", "shank_length_m", "pelvis_to_hip_m")}
    v_true = np.asarray(m.root_v)[idx]
    run = truth.contact.astype(bool) & (np.hypot(v_true[:, 0], v_true[:, 1]) > 1.5)
    err = {}
    for n in (0, 3):
        z = K.kinematic_root_velocity(R, K.windowed_rates(W, n), L)
        err[n] = np.sqrt(np.mean(np.sum((z - v_true)[run] ** 2, axis=1)))
    # on the true frames and contact: the library's jogs 0.40 / 0.40 / 0.53 -> 0.26 / 0.24 /
    # 0.34 m/s (3D RMS at the running foot flats)
    assert run.sum() > 20 and err[3] < 0.8 * err[0], err


def _estimate(rec, R, W, n_samples, fix_window_n):
    t = rec.t[:n_samples]
    R = {s: R[s][:n_samples] for s in R}
    W = {s: W[s][:n_samples] for s in W}
    # the recording's quality flags, cut (quality.assess judges saturation by the whole
    # recording's range: an offline check, not the estimate's)
    flags, bad = quality.assess(rec.t, rec.imu, rec.meta["rate_hz"])
    flags = flags[:n_samples]
    bad = {s: {k: np.asarray(v)[:n_samples] for k, v in bad[s].items()} for s in bad}
    f = np.einsum("nij,nj->ni", R["pelvis"], np.asarray(rec.imu["pelvis"]["acc"])[:n_samples])
    L = {k: rec.meta["body"][k] for k in ("thigh_length_m", "shank_length_m", "pelvis_to_hip_m")}
    fsr = np.asarray(rec.fsr)[:n_samples]
    fix = (fsr[:, 0] > 0.3 * fsr[:, 0].max()) & (fsr[:, 2] > 0.3 * fsr[:, 2].max())
    fix |= (t - t[0]) < rec.meta["static_s"]
    return pipeline.estimate(t, R, W, f, fix, L, rec.meta["imu_offset_m"]["pelvis"],
                             pipeline.PipelineOptions(fix_window_n=fix_window_n), bad=bad,
                             flags_in=flags, R_pelvis_sensor=R["pelvis"],
                             static_s=rec.meta["static_s"])


@pytest.mark.parametrize("n", [0, 3])
def test_the_estimate_at_a_sample_uses_nothing_after_it(jog, n):
    """The recording cut short gives the same estimate up to the cut: the window's late fixes
    are predicted through, not looked ahead for."""
    m, rec, truth, idx, R, W, R_ws = jog
    full = _estimate(rec, R_ws, W, len(rec.t), n)
    fixed = (np.asarray(full["flags"]) & velocity.FIX) != 0
    cut = int(np.flatnonzero(fixed[int(len(rec.t) * 0.6):])[0] + len(rec.t) * 0.6) + 2   # in a flat
    part = _estimate(rec, R_ws, W, cut, n)
    # all but the last sample: eq. 1's angular acceleration is a central difference in the
    # float reference (the board's is backward), one-sided at a recording's end
    for k in ("vx", "vy", "vz", "px", "py", "pz", "sigma_vx"):
        assert np.allclose(part[k][:-1], full[k][:cut - 1], rtol=0, atol=1e-9), k
    # a fix is flagged at its own sample, known n samples later
    assert list(part["flags"][:cut - 1 - n]) == list(full["flags"][:cut - 1 - n])
    assert (np.asarray(full["flags"]) & velocity.FIX).sum() > 100


def test_the_board_refuses_windowed_fixes_by_name():
    from host.engines import params
    with pytest.raises(ValueError, match="fix_window_n"):
        params.pipeline_options(pipeline.PipelineOptions(fix_window_n=3))
    with pytest.raises(ValueError, match="fix_window_n must be an int"):
        pipeline.PipelineOptions(fix_window_n=-1)
