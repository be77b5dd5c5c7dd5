"""Bad-input detection (host.reference.quality) and the pipeline core staying finite on it."""
import numpy as np

from host.reference import quality as Q

RATE = 100.0


def _imu(n, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    acc = np.column_stack([2 * np.sin(2 * np.pi * t), np.zeros(n), 9.81 + 3 * np.sin(4 * t)])
    acc += rng.normal(0, 0.02, acc.shape)
    gyr = np.column_stack([np.zeros(n), 2.0 * np.sin(2 * np.pi * t), np.zeros(n)])
    gyr += rng.normal(0, 0.005, gyr.shape)
    return t, acc, gyr


def test_saturation_found_on_the_clipped_plateau_only():
    t, acc, gyr = _imu(1000)
    acc[:, 2] = np.clip(acc[:, 2] + 15 * (np.abs(t - 5) < 0.05), -78.4, 20.0)   # 2 g clip
    m = Q.clipped(acc, Q.ACC_RANGE_MIN_M_S2)
    assert m[500] and m.sum() >= 3
    assert not m[100]
    assert not Q.clipped(gyr, Q.GYRO_RANGE_MIN_RAD_S).any()   # peaks of 2 rad/s are not clipping


def test_single_sample_at_a_standard_full_scale_is_saturation():
    t, acc, gyr = _imu(1000)
    fs = 16 * 9.80665 * 32767 / 32768                  # int16 top code of a 16 g range
    acc[400, 0] = fs
    assert Q.clipped(acc, Q.ACC_RANGE_MIN_M_S2, Q.ACC_FULL_SCALES_M_S2)[400]
    acc[400, 0] = 120.0                                # a one-sample peak below any range
    assert not Q.clipped(acc, Q.ACC_RANGE_MIN_M_S2, Q.ACC_FULL_SCALES_M_S2).any()
    acc[400, 0] = 15.99 * 9.80665                      # LSM6DSOX top code (0.488 mg x 32767)
    assert Q.clipped(acc, Q.ACC_RANGE_MIN_M_S2, Q.ACC_FULL_SCALES_M_S2)[400]
    acc[400, 0] = 38.91                                # an impact of 3.97 g on a 16 g chip:
    assert not Q.clipped(acc, Q.ACC_RANGE_MIN_M_S2, Q.ACC_FULL_SCALES_M_S2).any()  # not 4 g


def test_frozen_sensor_and_gaps():
    t, acc, gyr = _imu(1000)
    acc[300:340] = acc[300]
    gyr[300:340] = gyr[300]
    acc[600:605] = acc[600]                   # 5 identical samples: too short to call
    gyr[600:605] = gyr[600]
    fr = Q.frozen(acc, gyr)
    assert fr[300:340].all() and fr.sum() == 40
    t2 = np.delete(t, np.arange(700, 720))
    g = Q.gaps(t2, RATE)
    assert g.sum() == 1 and g[700]


def test_assess_combines_flags_per_segment():
    t, acc, gyr = _imu(1000)
    accf = acc.copy()
    accf[100:150] = accf[100]
    gyrf = gyr.copy()
    gyrf[100:150] = gyrf[100]
    imu = {"pelvis": {"acc": acc, "gyr": gyr}, "thigh": {"acc": accf, "gyr": gyrf}}
    flags, bad = Q.assess(t, imu, RATE)
    assert (flags[100:150] & Q.FROZEN).all() and not (flags[:100] & Q.FROZEN).any()
    assert bad["thigh"]["gyr"][120] and not bad["pelvis"]["gyr"][120]
