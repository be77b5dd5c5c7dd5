"""Orientation filter (host/reference/orientation.py) against synthetic truth.

The truth is a smooth random rotation with translational shaking (up to ~4 m/s^2) after a 5 s
static start; signals are exact (host.sim.sensors.ideal_imu) plus a gyro bias of ~0.6 deg/s,
white noise, and the earth field (48 uT, dip 60 deg) seen in the sensor frame.
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from host.reference.frames import inclination_heading_error_deg
from host.reference.orientation import (GAP, MAG_REJECTED, REST, OrientationParams,
                                        estimate_orientation)
from host.sim.sensors import ideal_imu

RATE = 100.0
EARTH_UT = 48.0 * np.array([0.0, np.cos(np.radians(60)), -np.sin(np.radians(60))])  # ENU, dip 60


def truth_motion(seed=0, duration_s=90.0, static_s=5.0, rests=()):
    """t, R_ws (N,3,3) and p (N,3): static start, then smooth rotation; `rests` = [(t0, t1)]."""
    rng = np.random.default_rng(seed)
    t = np.arange(0, duration_s, 1 / RATE)
    moving = (t > static_s + 0.5).astype(float)
    for t0, t1 in rests:
        moving[(t > t0) & (t < t1)] = 0.0
    moving = np.convolve(moving, np.ones(50) / 50, mode="same")          # smooth starts/stops
    w = np.zeros((len(t), 3))
    for _ in range(4):
        f = rng.uniform(0.1, 1.2, 3)
        w += rng.uniform(0.3, 1.0, 3) * np.sin(2 * np.pi * f * t[:, None] + rng.uniform(0, 6, 3))
    w *= moving[:, None]
    R = np.empty((len(t), 3, 3))
    r = Rotation.from_euler("xyz", rng.uniform(-0.3, 0.3, 3))
    for k in range(len(t)):
        R[k] = r.as_matrix()
        r = r * Rotation.from_rotvec(w[k] / RATE)
    p = 0.1 * moving[:, None] * np.sin(2 * np.pi * np.array([1.0, 1.3, 0.8]) * t[:, None])
    return t, R, p


def sensors(t, R, p, seed=0, bias_rad_s=None):
    rng = np.random.default_rng(seed + 100)
    acc, gyr = ideal_imu(t, R, p)
    bias = rng.normal(scale=np.radians(0.6), size=3) if bias_rad_s is None else bias_rad_s
    gyr = gyr + bias + rng.normal(scale=np.radians(0.2), size=gyr.shape)
    acc = acc + rng.normal(scale=0.03, size=acc.shape)
    mag = np.einsum("kji,j->ki", R, EARTH_UT) + rng.normal(scale=0.3, size=acc.shape)
    return acc, gyr, mag, bias


def rms(x):
    return float(np.sqrt(np.mean(np.asarray(x) ** 2)))


@pytest.fixture(scope="module")
def run():
    t, R, p = truth_motion()
    acc, gyr, mag, bias = sensors(t, R, p)
    static = t < 5.0
    res = estimate_orientation(acc, gyr, mag, RATE, static_mask=static, t=t)
    return t, R, acc, gyr, mag, bias, static, res


def test_accuracy_against_truth(run):
    t, R, acc, gyr, mag, bias, static, res = run
    _, incl, head = inclination_heading_error_deg(res.R, R)
    late = t > 10.0
    assert rms(incl[late]) < 0.6, rms(incl[late])
    assert rms(head[late]) < 1.0, rms(head[late])          # heading from the magnetometer (ENU)


def test_static_start_gives_gyro_bias(run):
    t, R, acc, gyr, mag, bias, static, res = run
    k = int(5.0 * RATE) - 1
    assert np.all(res.flags[static] & REST)
    # 500 samples of 0.2 deg/s noise: the mean is good to ~0.01 deg/s
    assert np.degrees(np.max(np.abs(res.gyro_bias[k] - bias))) < 0.03
    # with the bias known the output is sensor->world: q and R agree, q unit
    assert np.allclose(np.linalg.norm(res.q, axis=1), 1.0)


def test_bias_reestimated_at_a_later_rest():
    t, R, p = truth_motion(seed=2, duration_s=80.0, rests=[(50.0, 62.0)])
    acc, gyr, mag, bias = sensors(t, R, p, seed=2)
    step = np.radians([0.4, -0.3, 0.5])                    # bias jumps while moving (t = 20 s)
    gyr = gyr + step * (t > 20.0)[:, None]
    res = estimate_orientation(acc, gyr, mag, RATE, static_mask=t < 5.0, t=t)
    rest = (t > 52.0) & (t < 61.0)
    assert np.mean(res.flags[rest] & REST > 0) > 0.7       # detected after rest_min_s
    k = int(61.5 * RATE)
    assert np.degrees(np.max(np.abs(res.gyro_bias[k] - (bias + step)))) < 0.05
    assert np.mean(res.flags[(t > 10) & (t < 45)] & REST > 0) < 0.05


def test_magnetic_disturbance_rejected():
    t, R, p = truth_motion(seed=3)
    acc, gyr, mag, bias = sensors(t, R, p, seed=3)
    dist = (t > 40.0) & (t < 55.0)                         # a magnet near the sensor: +25 uT
    mag_d = mag + np.einsum("kji,j->ki", R, [20.0, 10.0, 12.0]) * dist[:, None]
    res = estimate_orientation(acc, gyr, mag_d, RATE, static_mask=t < 5.0, t=t)
    naive = estimate_orientation(acc, gyr, mag_d, RATE, static_mask=t < 5.0, t=t,
                                 params=OrientationParams(mag_norm_tol=10.0, mag_dip_tol_deg=180.0,
                                                          heading_kf=False))
    # without the norm and dip checks, the heading Kalman filter alone: the disturbed field's
    # heading errors spread, so its variance grows and the gyro holds the heading
    kf_only = estimate_orientation(acc, gyr, mag_d, RATE, static_mask=t < 5.0, t=t,
                                   params=OrientationParams(mag_norm_tol=10.0, mag_dip_tol_deg=180.0))
    assert np.mean(res.flags[dist] & MAG_REJECTED > 0) > 0.95
    assert np.mean(res.flags[(t > 10) & (t < 40)] & MAG_REJECTED > 0) < 0.02
    win = (t > 45.0) & (t < 60.0)
    h_res = rms(inclination_heading_error_deg(res.R[win], R[win])[2])
    h_naive = rms(inclination_heading_error_deg(naive.R[win], R[win])[2])
    assert h_res < 1.5 and h_naive > 3 * h_res, (h_res, h_naive)
    assert rms(inclination_heading_error_deg(kf_only.R[win], R[win])[2]) < 1.5


def test_no_magnetometer_keeps_inclination(run):
    t, R, acc, gyr, mag, bias, static, res = run
    res6 = estimate_orientation(acc, gyr, None, RATE, static_mask=static, t=t)
    assert np.all(res6.flags & MAG_REJECTED)
    _, incl, _ = inclination_heading_error_deg(res6.R, R)
    assert rms(incl[t > 10]) < 0.6


def test_gap_in_time_is_flagged_and_recovers(run):
    t, R, acc, gyr, mag, bias, static, res = run
    keep = np.ones(len(t), bool)
    keep[3000:3030] = False                                # 0.3 s of samples dropped at 30 s
    r2 = estimate_orientation(acc[keep], gyr[keep], mag[keep], RATE, static_mask=static[keep],
                              t=t[keep])
    assert r2.flags[3000] & GAP and np.sum(r2.flags & GAP > 0) == 1
    _, incl, head = inclination_heading_error_deg(r2.R, R[keep])
    tk = t[keep]
    # the attitude moved ~30 deg during the gap; fast re-convergence for recover_s, then normal
    assert rms(incl[(tk > 31) & (tk < 35)]) < 5.0
    after = tk > 35.0
    assert rms(incl[after]) < 0.6 and rms(head[after]) < 0.8


def test_bad_input_flagged_finite_and_recovered(run):
    from host.reference.orientation import BAD_INPUT, FROZEN, SATURATED
    t, R, acc, gyr, mag, bias, static, res = run
    acc, gyr, mag = acc.copy(), gyr.copy(), mag.copy()
    sat = np.radians(200.0)                                  # a gyro set to a +-200 deg/s range
    gyr[2000:2100] = np.clip(gyr[2000:2100] * 2.0, -sat, sat)
    acc[4000:4200] = acc[4000]                               # frozen for 2 s
    gyr[4000:4200] = gyr[4000]
    acc[6000:6005, 1] = np.nan                               # invalid samples
    params = OrientationParams(gyr_range_rad_s=sat * 0.999)
    r = estimate_orientation(acc, gyr, mag, RATE, static_mask=static, t=t, params=params)
    assert np.all(np.isfinite(r.q))
    assert np.any(r.flags[2000:2100] & SATURATED)
    assert np.all(r.flags[4030:4200] & FROZEN) and not np.any(r.flags[4200:4300] & FROZEN)
    assert np.all(r.flags[6000:6005] & BAD_INPUT)
    _, incl, head = inclination_heading_error_deg(r.R, R)
    for k in (2100, 4200, 6005):                             # back to normal within ~8 s
        w = (t > t[k] + 8.0) & (t < t[k] + 18.0)
        assert rms(incl[w]) < 0.8 and rms(head[w]) < 1.0, (k, rms(incl[w]), rms(head[w]))


def test_new_steady_field_is_relearnt():
    # entering a building: the field norm drops to 40 uT and stays; after mag_relearn_s of a
    # steady new field the heading is magnetometer-aided again
    t, R, p = truth_motion(seed=5, duration_s=90.0)
    acc, gyr, mag, bias = sensors(t, R, p, seed=5)
    inside = t > 30.0
    field = np.where(inside[:, None], 40.0 / 48.0, 1.0) * np.einsum("kji,j->ki", R, EARTH_UT)
    mag2 = field + (mag - np.einsum("kji,j->ki", R, EARTH_UT))
    res = estimate_orientation(acc, gyr, mag2, RATE, static_mask=t < 5.0, t=t)
    rej = res.flags & MAG_REJECTED > 0
    assert np.mean(rej[(t > 31) & (t < 49)]) > 0.95          # rejected while new
    assert np.mean(rej[t > 55]) < 0.05                        # accepted after relearning
    _, _, head = inclination_heading_error_deg(res.R, R)
    assert rms(head[t > 55]) < 1.0


def test_without_static_start_learns_bias_at_first_rest():
    t, R, p = truth_motion(seed=6, duration_s=70.0, static_s=0.0, rests=[(20.0, 30.0)])
    acc, gyr, mag, bias = sensors(t, R, p, seed=6)
    res = estimate_orientation(acc, gyr, mag, RATE, static_mask=None, t=t)
    k = int(29.5 * RATE)
    assert np.degrees(np.max(np.abs(res.gyro_bias[k] - bias))) < 0.05
    _, incl, head = inclination_heading_error_deg(res.R, R)
    # the heading drifted while the bias was unknown; the magnetometer pulls it back (tau_mag_s)
    assert rms(incl[t > 30]) < 0.6 and rms(head[t > 40]) < 1.0


def test_hard_iron_estimate_converges_and_fixes_heading():
    from host.reference.orientation_filter import OrientationFilter
    t, R, p = truth_motion(seed=7, duration_s=60.0)
    acc, gyr, mag, bias = sensors(t, R, p, seed=7)
    b_true = np.array([8.0, -15.0, 5.0])                    # uT, as large as the horizontal field
    mag_hi = mag + b_true
    params = OrientationParams(hard_iron=True)
    f = OrientationFilter(params, RATE)
    for k in range(len(t)):
        f.update(t[k], acc[k].tolist(), gyr[k].tolist(), mag_hi[k].tolist(), bool(t[k] < 5.0))
    assert np.max(np.abs(np.array(f.hard_iron.b) - b_true)) < 1.0, f.hard_iron.b
    with_hi = estimate_orientation(acc, gyr, mag_hi, RATE, static_mask=t < 5.0, t=t, params=params)
    without = estimate_orientation(acc, gyr, mag_hi, RATE, static_mask=t < 5.0, t=t)
    late = t > 30.0
    h_with = rms(inclination_heading_error_deg(with_hi.R[late], R[late])[2])
    h_without = rms(inclination_heading_error_deg(without.R[late], R[late])[2])
    assert h_with < 1.5 and h_with < 0.5 * h_without, (h_with, h_without)


def swing_motion(duration_s=12.0):
    """A thigh-like swing from the first sample: +-29 deg about y at 1 Hz while the hip moves
    forward at 1.2 m/s and bobs; no standing start, the first sample is mid-swing (the specific
    force is then ~30 deg off gravity)."""
    t = np.arange(0, duration_s, 1 / RATE)
    R = Rotation.from_euler("y", 0.5 * np.cos(2 * np.pi * t)[:, None]).as_matrix()
    p = np.stack([1.2 * t + 0.05 * np.cos(2 * np.pi * t), 0 * t, 0.04 * np.cos(4 * np.pi * t)], 1)
    acc, gyr = ideal_imu(t, R, p)
    rng = np.random.default_rng(1)
    gyr = gyr + np.radians([0.3, -0.2, 0.4]) + rng.normal(scale=np.radians(0.2), size=gyr.shape)
    return t, R, acc, gyr


def test_moving_start_inclination_from_mean_gravity():
    # before (low-pass started from the first sample): 24 deg RMS over 1-3 s, 13 deg over 3-6 s
    t, R, acc, gyr = swing_motion()
    res = estimate_orientation(acc, gyr, None, RATE, t=t)
    _, incl, _ = inclination_heading_error_deg(res.R, R)
    assert rms(incl[(t >= 1.0) & (t < 3.0)]) < 2.0
    assert rms(incl[t >= 3.0]) < 3.0


def test_long_gap_in_swing_reinitialises_inclination_from_mean():
    t, R, acc, gyr = swing_motion()
    keep = ~((t > 6.0) & (t < 6.6))                 # 0.6 s lost mid-swing
    res = estimate_orientation(acc[keep], gyr[keep], None, RATE, t=t[keep])
    assert res.flags[np.flatnonzero(t[keep] > 6.0)[0]] & GAP
    _, incl, _ = inclination_heading_error_deg(res.R, R[keep])
    tk = t[keep]
    assert rms(incl[(tk > 7.8) & (tk < 12.0)]) < 3.0


def test_longer_acc_time_constant_halves_tilt_from_speeding_up():
    # the pelvis speeds up 0 -> 3 m/s over 3 s (jog start) without turning: the low-pass mean of
    # the specific force holds dv / T of horizontal acceleration, so the tilt error shrinks with
    # T (pipeline.PipelineOptions.pelvis_tau_acc_s 10 s vs the 5 s default)
    t = np.arange(0, 30.0, 1 / RATE)
    s = np.clip((t - 8.0) / 3.0, 0, 1)
    v = 3.0 * (3 * s ** 2 - 2 * s ** 3)                 # smooth speed ramp, m/s
    x = np.cumsum(v) / RATE
    p = np.stack([x, 0 * t, 0.03 * np.sin(2 * np.pi * 2.7 * t) * (v / 3.0)], 1)
    R = np.tile(Rotation.from_euler("xy", [0.05, -0.08]).as_matrix(), (len(t), 1, 1))
    acc, gyr = ideal_imu(t, R, p)
    rng = np.random.default_rng(2)
    acc = acc + rng.normal(scale=0.03, size=acc.shape)
    gyr = gyr + rng.normal(scale=np.radians(0.2), size=gyr.shape)
    err = {}
    for tau in (5.0, 10.0):
        res = estimate_orientation(acc, gyr, None, RATE, static_mask=t < 5.0, t=t,
                                   params=OrientationParams(tau_acc_s=tau))
        _, incl, _ = inclination_heading_error_deg(res.R, R)
        err[tau] = float(np.max(incl[t > 8.0]))
    assert err[5.0] > 1.5                              # dv / T through the 2nd-order low-pass
    assert err[10.0] < 0.65 * err[5.0], err
