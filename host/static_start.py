"""A standing start the recording does not declare: found from the IMUs, for host.process.

    s = undeclared_standing_s(rec)      # seconds, or None

The filters take their first inclination, gyro biases, the mounts' tilt and the 7-state velocity
filter from the declared static start (sidecar `static_s`, the wearer standing still and
upright). A recording from another source may declare none (0) although the wearer stands at
its beginning: the simulated stop-go with its 3 s stand declared as 0 s scores 0.084 / 0.044 /
0.118 m/s instead of 0.039 / 0.037 / 0.048 and its end point 2.7 % instead of 0.2 %. When the
sidecar says 0, the longest opening stretch in which every IMU is still is taken instead, if
it lasts MIN_S and every segment stands upright in it (gravity within UPRIGHT_MAX_DEG of the
declared segment z): a wearer sitting (thigh horizontal) or lying is not a static start. Still
means each sample's gyro (SMOOTH_S moving mean) within GYR_DEV_RAD_S and accelerometer within
ACC_DEV_M_S2 of their means over the first START_S (the orientation filter's rest thresholds);
the first sample that is not ends it, less MARGIN_S. A declared static_s is never changed.
"""
import math

import numpy as np

from host.recording import SEGMENTS
from host.reference.kinematics import trailing_mean
from host.reference.orientation_params import OrientationParams

MIN_S = 1.0
START_S = 0.25
SMOOTH_S = 0.1
MARGIN_S = 0.1
GYR_DEV_RAD_S = OrientationParams.rest_gyr_dev_rad_s      # 2 deg/s
ACC_DEV_M_S2 = OrientationParams.rest_acc_dev_m_s2        # 0.5 m/s^2
UPRIGHT_MAX_DEG = 30.0


def still_prefix_s(rec):
    """Seconds from the first sample during which every IMU is still (see module docstring)."""
    t = np.asarray(rec.t, float)
    rate = float(rec.meta["rate_hz"])
    n0 = max(2, int(round(START_S * rate)))
    if len(t) <= n0:
        return 0.0
    w = max(1, int(round(SMOOTH_S * rate)))
    moving = np.zeros(len(t), dtype=bool)
    for seg in SEGMENTS:
        acc = np.asarray(rec.imu[seg]["acc"], float)
        gyr = trailing_mean(rec.imu[seg]["gyr"], w)
        moving |= np.linalg.norm(gyr - gyr[:n0].mean(axis=0), axis=1) > GYR_DEV_RAD_S
        moving |= np.linalg.norm(acc - acc[:n0].mean(axis=0), axis=1) > ACC_DEV_M_S2
        moving |= ~np.all(np.isfinite(acc), axis=1) | ~np.all(np.isfinite(gyr), axis=1)
    k = int(np.argmax(moving)) if moving.any() else len(t)
    return float(t[k - 1] - t[0]) if k > 0 else 0.0


def tilt_from_declared_deg(rec, seg, static_s):
    """Angle between gravity (mean specific force over the first static_s) and the declared
    segment z axis, in the sensor frame."""
    t = np.asarray(rec.t, float)
    m = (t - t[0]) < static_s
    g = np.asarray(rec.imu[seg]["acc"], float)[m].mean(axis=0)
    z = np.asarray(rec.meta["mount"][seg], float)[2]          # segment z in sensor axes (row)
    c = float(np.dot(g, z) / (np.linalg.norm(g) * np.linalg.norm(z)))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def undeclared_standing_s(rec):
    """(seconds, reason): an undeclared standing start to use as static_s, or (None, why not)."""
    if float(rec.meta.get("static_s", 0.0)) > 0.0:
        return None, "the sidecar declares static_s"
    s = still_prefix_s(rec) - MARGIN_S
    if s < MIN_S:
        return None, "the IMUs are still for less than %.1f s at the start" % MIN_S
    tilt = {seg: tilt_from_declared_deg(rec, seg, s) for seg in SEGMENTS}
    bad = [seg for seg in SEGMENTS if not tilt[seg] <= UPRIGHT_MAX_DEG]
    if bad:
        return None, ("the IMUs are still for the first %.2f s but not upright (%s %.0f deg from "
                      "its declared segment z): not a standing start"
                      % (s, bad[0], tilt[bad[0]]))
    return round(s, 2), "every IMU still and upright for the first %.2f s" % s
