"""Contact / gait phase from four FSRs (host/reference/contact.py) on synthetic insole loads.

Loads (N) are built here stride by stride with a known phase sequence: heel strike (heel only),
foot flat (heel + forefoot), heel rise (forefoot only), swing (none); the FSR outputs are a
saturating response L / (L + L0) with unequal gains, baseline offsets and noise, as real
uncalibrated insoles. Truth phase = which regions carry more than 20 N.
"""
import numpy as np

from host.reference.contact import (FOOT_FLAT, FSR_BAD_INPUT, HEEL_RISE, HEEL_STRIKE, NO_FLAT,
                                    SWING, detect_contact)

RATE = 100.0


def _ramp(t, t0, t1, up=True):
    u = np.clip((t - t0) / (t1 - t0), 0, 1)
    return u if up else 1 - u


def synthetic_insole(seed=0, static_s=3.0, strides=20, stride_s=1.1, tail_s=0.0):
    rng = np.random.default_rng(seed)
    n = int((static_s + strides * stride_s + tail_s) * RATE)
    t = np.arange(n) / RATE
    load = np.zeros((n, 4))
    load[t < static_s] = [150, 60, 120, 30]           # standing on both feet
    for s in range(strides):
        t0 = static_s + s * stride_s                   # heel strike
        ts = t - t0
        m = (ts >= 0) & (ts < 0.62)                   # stance 62 % of the stride
        heel = np.where(ts < 0.05, ts / 0.05, 1.0) * _ramp(ts, 0.30, 0.36, up=False)
        fore = _ramp(ts, 0.08, 0.12) * _ramp(ts, 0.55, 0.62, up=False)
        load[m, 0] = (600 * heel)[m]
        load[m, 1] = (200 * fore)[m]
        load[m, 2] = (500 * fore)[m]
        load[m, 3] = (250 * _ramp(ts, 0.3, 0.4) * _ramp(ts, 0.55, 0.62, up=False))[m]
    truth = np.where(load[:, 0] > 20, np.where(load[:, 1:].max(1) > 20, FOOT_FLAT, HEEL_STRIKE),
                     np.where(load[:, 1:].max(1) > 20, HEEL_RISE, SWING))
    truth[t < static_s] = FOOT_FLAT
    gain = np.array([0.9, 0.5, 0.7, 0.35])
    offset = np.array([0.01, 0.02, 0.005, 0.015])
    x = offset + gain * load / (load + 300.0) + rng.normal(scale=0.004, size=load.shape)
    return t, np.clip(x, 0, 1), truth, t < static_s


def _edges(mask):
    d = np.diff(mask.astype(int))
    return np.flatnonzero(d == 1) + 1, np.flatnonzero(d == -1) + 1


def test_phases_match_truth():
    t, x, truth, static = synthetic_insole()
    res = detect_contact(x, RATE, static_mask=static)
    agree = np.mean(res.phase == truth)
    assert agree > 0.93, agree
    # every stride shows the full heel-strike -> flat -> heel-rise -> swing sequence
    walk = ~static
    for code in (SWING, HEEL_STRIKE, FOOT_FLAT, HEEL_RISE):
        assert np.sum((res.phase == code) & walk) > 20 * 3, code


def test_flat_timing_within_tens_of_ms():
    t, x, truth, static = synthetic_insole(seed=1)
    res = detect_contact(x, RATE, static_mask=static)
    # from the second stride on: the unloaded baselines are learnt in the first swing
    late = t > 3.0 + 1.1
    on_t, off_t = _edges((truth == FOOT_FLAT) & late)
    on_e, off_e = _edges(res.flat & late)
    assert len(on_e) == len(on_t) == 19 and len(off_e) == len(off_t)
    # flat starts late by design (flat_min_s = 30 ms skips the foot slap) and never early
    d_on = (on_e - on_t) / RATE
    d_off = (off_e - off_t) / RATE
    assert np.all(d_on >= 0) and np.all(d_on <= 0.08), d_on
    assert np.all(np.abs(d_off) <= 0.04), d_off
    # the flat samples are a subset of true foot flat (no false stillness for eq. 5)
    assert np.mean(truth[res.flat & late] == FOOT_FLAT) > 0.95


def test_thresholds_adapt_to_unequal_gains():
    t, x, truth, static = synthetic_insole(seed=2)
    res = detect_contact(x, RATE, static_mask=static)
    end = res.thresholds[-1]
    # the weak toe sensor gets a lower threshold than the strong heel sensor
    assert end[3] < end[0]
    assert np.all(res.thresholds_off[-1] < end)       # hysteresis
    assert np.all(res.baseline[-1] < 0.03)            # offsets learnt (0.005..0.02)


def test_long_standing_stays_flat_and_hanging_foot_is_flagged():
    # 3 s static, 2 strides, 40 s standing, then the foot lifted (other leg carrying) for 10 s
    t, x, truth, static = synthetic_insole(seed=3, strides=2)
    stand = np.tile(x[10], (4000, 1)) + np.random.default_rng(0).normal(scale=0.004, size=(4000, 4))
    hang = np.tile([0.01, 0.02, 0.005, 0.015], (1000, 1))
    x2 = np.vstack([x, stand, hang])
    st2 = np.concatenate([static, np.zeros(5000, bool)])
    res = detect_contact(x2, RATE, static_mask=st2)
    n0 = len(x)
    assert np.all(res.flat[n0 + 10:n0 + 4000])
    assert not np.any(res.flat[n0 + 4010:])
    assert np.all(res.flags[n0 + 4000 + 400:] & NO_FLAT)
    assert not np.any(res.flags[:n0 + 4000] & NO_FLAT)


def test_bad_samples_keep_running():
    t, x, truth, static = synthetic_insole(seed=4)
    x = x.copy()
    x[800:805, 2] = np.nan
    res = detect_contact(x, RATE, static_mask=static)
    assert np.all(res.flags[800:805] & FSR_BAD_INPUT)
    assert np.all(np.isfinite(res.thresholds))
    assert np.mean(res.phase == truth) > 0.9


def test_offset_sensor_learns_its_baseline():
    # the midfoot FSR reads 0.06 of full scale unloaded (an offset well above the initial 0):
    # stuck "loaded" at first, it must learn the offset within a couple of strides
    t, x, truth, static = synthetic_insole(seed=5)
    x = x.copy()
    x[:, 1] += 0.06
    res = detect_contact(x, RATE, static_mask=static)
    assert abs(res.baseline[-1, 1] - 0.08) < 0.02
    late = t > 3.0 + 3 * 1.1
    assert np.mean(res.phase[late] == truth[late]) > 0.9


def test_frozen_insole_flagged_but_silent_swing_is_not():
    from host.reference.contact import FSR_FROZEN
    t, x, truth, static = synthetic_insole(seed=6)
    x = x.copy()
    x[(truth == SWING) & ~static] = 0.0              # an ADC that reads exactly 0 unloaded
    k = int(10.0 * RATE)
    while truth[k] != FOOT_FLAT:
        k += 1
    x[k:k + 300] = x[k]                                # stuck while loaded, for 3 s
    res = detect_contact(x, RATE, static_mask=static)
    assert np.all(res.flags[k + 110:k + 300] & FSR_FROZEN)
    assert not np.any(res.flags[:k] & FSR_FROZEN) and not np.any(res.flags[k + 301:] & FSR_FROZEN)
    assert not np.any(res.flat[k + 110:k + 300])      # no kinematic update from a stuck insole
    late = t > t[k] + 4.0
    assert np.mean(res.phase[late] == truth[late]) > 0.9


def _shank_gyro(truth, static, swing_rad_s=4.0, seed=0):
    """(N,3) rad/s: the shank turns at swing_rad_s about its flexion axis in swing, slower
    (0.8 rad/s) in stance, and sways by a few hundredths of a rad/s while standing."""
    rng = np.random.default_rng(seed)
    g = rng.normal(scale=0.02, size=(len(truth), 3))
    g[:, 2] += np.where(truth == SWING, swing_rad_s, 0.8)
    g[static, 2] = rng.normal(scale=0.03, size=static.sum())
    return g


def test_preloaded_insole_learns_every_baseline_in_swing():
    # every FSR reads 0.10 (0.30) of full scale unloaded, a shoe laced tight on the insole: no
    # sensor ever drops below `off`, so none shows the others the gait. Without the shank gyro
    # the foot stays "flat" in every swing; with it each baseline is learnt in the first swing
    t, x, truth, static = synthetic_insole(seed=7)
    g = _shank_gyro(truth, static)
    late = t > 3.0 + 2 * 1.1
    clean = detect_contact(x, RATE, static_mask=static, gyr_shank=g)
    for offset, gain in ((0.10, 0.8), (0.30, 0.6)):
        xp = np.clip(offset + gain * x, 0.0, 1.0)
        blind = detect_contact(xp, RATE, static_mask=static)
        assert np.mean(blind.flat[late & (truth == SWING)]) > 0.9     # the failure it fixes
        res = detect_contact(xp, RATE, static_mask=static, gyr_shank=g)
        np.testing.assert_allclose(res.baseline[-1], offset + gain * clean.baseline[-1],
                                   atol=0.01)
        assert np.mean(res.phase[late] == truth[late]) > 0.93
        assert np.array_equal(res.flat[late], clean.flat[late])
        assert not np.any(res.flat[late & (truth == SWING)])


def test_swing_rule_leaves_standing_after_walking_flat():
    # 40 s standing after two strides loads mid / met 1 less than half as much as a stride;
    # with the shank still that is standing, not an offset: the foot stays flat throughout
    t, x, truth, static = synthetic_insole(seed=3, strides=2)
    stand = np.tile(x[10], (4000, 1)) + np.random.default_rng(0).normal(scale=0.004,
                                                                          size=(4000, 4))
    x2 = np.vstack([x, stand])
    st2 = np.concatenate([static, np.zeros(4000, bool)])
    tr2 = np.concatenate([truth, np.full(4000, FOOT_FLAT)])
    g = _shank_gyro(tr2, st2 | (np.arange(len(x2)) >= len(x)))
    res = detect_contact(x2, RATE, static_mask=st2, gyr_shank=g)
    assert np.all(res.flat[len(x) + 10:])
