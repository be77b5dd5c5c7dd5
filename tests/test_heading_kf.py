"""The heading as a 2-state Kalman filter (offset and the gyro's vertical rate bias; the field's
mean heading error once per second, its variance from the recent spread): the float reference
(OrientationFilter, OrientationParams.heading_kf) against truth and against the first-order
step it replaced, and the board's integer filter (shared.aslac.heading) against the float."""
import numpy as np
import pytest

from host.reference.frames import inclination_heading_error_deg
from host.reference.orientation import OrientationParams, estimate_orientation
from tests.test_ref_orientation import RATE, rms, sensors, truth_motion


@pytest.fixture(scope="module")
def motion():
    t, R, p = truth_motion(seed=5, duration_s=120.0)
    acc, gyr, mag, _ = sensors(t, R, p, seed=5)
    return t, R, acc, gyr, mag


def _heading_rms(t, R, acc, gyr, mag, kf):
    r = estimate_orientation(acc, gyr, mag, RATE, static_mask=t < 5.0, t=t,
                             params=OrientationParams(heading_kf=kf))
    h = inclination_heading_error_deg(r.R, R)[2]
    late = t > 10.0
    return rms(h[late] - np.mean(h[late]))      # a constant offset is the world's, not an error


@pytest.mark.parametrize("case", ["clean", "residual hard iron", "gyro bias drift"])
def test_the_kalman_heading_beats_the_first_order_step(motion, case):
    t, R, acc, gyr, mag = motion
    if case == "residual hard iron":       # 8 uT left after calibration: heading-dependent error
        mag = mag + np.array([6.0, -4.0, 3.0])
    elif case == "gyro bias drift":        # warm-up: 0.05 deg/s per axis over the first minute
        gyr = gyr + np.outer(np.clip((t - 5.0) / 60.0, 0.0, 1.0), np.radians([0.05] * 3))
    kf = _heading_rms(t, R, acc, gyr, mag, True)
    fo = _heading_rms(t, R, acc, gyr, mag, False)
    # measured (deg, Kalman / first order): clean 0.16 / 0.20, hard iron 0.69 / 1.15, drift
    # 0.18 / 0.25 (with the static start's bias sample by sample, before it was one measurement:
    # 0.16 / 0.25, 0.68 / 1.09, 0.18 / 0.25); in the clean case both are good
    assert kf < {"clean": 0.9}.get(case, 0.75) * fo and kf < 0.8, (kf, fo)


def _sim():
    from host.sim import gait_plan, motion
    from host.sim.record import simulate
    Seg = gait_plan.Segment
    m = motion.simulate([Seg("stand", 3.0), Seg("jog", 10.0, speed_m_s=2.6),
                         Seg("turn", 2.0, turn_rad=np.pi), Seg("jog", 10.0, speed_m_s=2.6)], 4)
    return simulate(m, 4)[0]


def _board_frames(rec, settings, hard_ut):
    from host.engines import counts as cnt
    from shared.aslac.orientation import Orientation
    from shared.aslac.settings import Gains, Settings
    from host.engines.params import MAG_SCALE_UT
    s = Settings(settings)
    raw, t_us = cnt.to_counts(rec)
    rows = raw.tolist()
    t = np.asarray(rec.t, float)
    static = ((t - t[0]) < float(rec.meta["static_s"])).tolist()
    segs = ("pelvis", "thigh", "shank")
    fl = [Orientation(s.for_pelvis() if seg == "pelvis" else s, 0,
                      [int(x) for x in np.round(hard_ut[seg] / MAG_SCALE_UT)]) for seg in segs]
    gn = Gains()
    R = {seg: np.empty((len(rows), 3, 3)) for seg in segs}
    for k in range(len(rows)):
        gn.update(s, s.nominal_us if k == 0 else int((t_us[k] - t_us[k - 1]) % (1 << 30)))
        for j, seg in enumerate(segs):
            fl[j].update(rows[k], 9 * j, static[k], gn, bool(rows[k][31] & (0x02, 0x08, 0x20)[j]))
            R[seg][k] = np.asarray(fl[j].m, float).reshape(3, 3) / 16384.0
    return R, fl


def test_the_board_heading_filter_follows_the_float_one():
    from host.engines import params
    rec = _sim()
    hard = {seg: params.hard_iron_fit_ut(rec, seg) for seg in ("pelvis", "thigh", "shank")}
    orient = params.float_orientation(rec, hard)
    sv = params.settings_values(float(rec.meta["rate_hz"]))
    R_fx, fl = _board_frames(rec, sv, hard)
    first_order = list(sv)
    from shared.aslac.settings import FIELDS
    first_order[FIELDS.index("heading_kf")] = 0
    R_fo, _ = _board_frames(rec, first_order, hard)
    t = np.asarray(rec.t, float)
    late = t > 5.0
    for j, seg in enumerate(("pelvis", "thigh", "shank")):
        assert fl[j].hk_on and fl[j].hk_p00 > 0 and fl[j].hk_p11 > 0
        d = inclination_heading_error_deg(R_fx[seg][late], orient[seg].R[late])[2]
        d_fo = inclination_heading_error_deg(R_fo[seg][late], orient[seg].R[late])[2]
        # the integer filter within 0.05 deg RMS of the float one (measured 0.005 / 0.028 /
        # 0.006); the board's first-order step is not it (0.66 / 7.7 / 0.31)
        assert rms(d) < 0.05 and rms(d_fo) > 3 * rms(d), (seg, rms(d), rms(d_fo))


@pytest.mark.parametrize("rms_deg", [0.5, 20.0, 60.0])
def test_the_board_heading_update_takes_the_float_ones_variance(rms_deg):
    """One period's update from the same state, for a field whose errors' RMS is below, inside and
    above the variance clamps (1-30 deg): R = mean square - P00 clamped, on both sides (the board
    once clamped the mean square before subtracting P00, a gain 3 % high at 60 deg)."""
    import math
    from types import SimpleNamespace
    from host.engines import params
    from host.reference.orientation_filter import OrientationFilter
    from shared.aslac import heading
    from shared.aslac.settings import Gains, Settings
    op = OrientationParams()
    s = Settings(params.settings_values(100.0))
    turn16 = 65536.0 / (2.0 * math.pi)
    p00, p11, z = math.radians(5.0) ** 2, math.radians(0.05) ** 2, math.radians(20.0)
    n = 100
    fl = SimpleNamespace(p=op, delta=0.0, hk_b=0.0, hk_p00=p00, hk_p01=0.0, hk_p11=p11,
                         hk_t=op.heading_kf_period_s - 0.01, hk_sum=z * n, hk_n=n,
                         hk_e2=math.radians(rms_deg) ** 2)
    OrientationFilter._heading_predict(fl, 0.01)
    bd = SimpleNamespace(s=s, delta=0, hk_b=0, hk_p00=int(round(p00 * turn16 ** 2 * 16)),
                         hk_p01=0, hk_p11=int(round(p11 * turn16 ** 2 * 4096)), hk_a00=0,
                         hk_a11=0, hk_t=s.hk_period_us - 10000, hk_sum=int(round(z * turn16)) * n,
                         hk_n=n, hk_e2=int(round((math.radians(rms_deg) * turn16) ** 2)),
                         hk_p01_max=int(math.isqrt(s.hk_prec_p) * math.isqrt(s.hk_bvar_max_p)))
    gn = Gains()
    gn.update(s, 10000)
    heading.heading_predict(bd, gn)
    assert fl.hk_n == 0 and bd.hk_n == 0             # both took their period's update
    d_float = math.degrees(fl.delta)
    d_board = bd.delta * 360.0 / (1 << 28)
    # delta moves by k0 z = P00 / (P00 + R) * 20 deg: 19.0 / 6.0 / 0.54 deg; the board within
    # 0.2 % of it (the 60 deg case was 0.556 against 0.540 before)
    assert d_float > 0.4 and abs(d_board - d_float) < 0.002 * d_float + 1e-4, (d_board, d_float)
