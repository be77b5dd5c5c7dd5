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
    # measured (deg): clean 0.16 / 0.25, hard iron 0.68 / 1.09, drift 0.30 / 0.47
    assert kf < 0.75 * fo and kf < 0.8, (kf, fo)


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
