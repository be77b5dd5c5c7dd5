"""The gyro bias is not learnt from the inclination being found at the start.

While the inclination is the running mean of gravity (the first init_mean_s, or after a long
gap) each correction is the attitude being acquired: the very first one turns the filter from
the identity onto the sensor's tilt, tens of degrees in one sample. Fed to the motion bias
integral (1/tau_bias_motion_s) a 60 deg tilt became ~1 deg/s of bias in one sample whenever the
declared static start was not still enough for a rest update (a wearer turning on the spot at
the start; marpino-walk's circle: 1.3 deg/s in the pelvis before any rate was measured). Both the
float filter and the board's integer one must leave the bias alone then.
"""
import math
from types import SimpleNamespace

import numpy as np
from scipy.spatial.transform import Rotation

from host.reference.orientation_filter import OrientationFilter
from tests.test_heading_kf import _board_frames

RATE = 100.0
G = 9.81
TILT_DEG = 60.0
TURN_DPS = 20.0      # about the vertical: the rest detector's |rate| < bias_max + 2 deg/s fails


def _turning_on_the_spot(seconds):
    """A bias-free sensor tilted 60 deg, turning about the world vertical at 20 deg/s: gravity and
    the rate are constant in the sensor frame, the field turns."""
    n = int(seconds * RATE)
    t = np.arange(n) / RATE
    tilt = Rotation.from_euler("x", TILT_DEG, degrees=True)
    R = Rotation.from_euler("z", np.radians(TURN_DPS) * t[:, None]) * tilt        # sensor -> world
    acc = R.inv().apply([0.0, 0.0, G])
    gyr = R.inv().apply([0.0, 0.0, math.radians(TURN_DPS)])
    mag = R.inv().apply([0.0, 20.0, -40.0])
    imu = {"acc": acc, "gyr": gyr, "mag": mag}
    return SimpleNamespace(t=t, rate_hz=RATE, imu={s: imu for s in ("pelvis", "thigh", "shank")},
                           fsr=np.zeros((n, 4)), meta={"rate_hz": RATE, "static_s": seconds})


def test_the_float_bias_stays_zero_while_the_inclination_is_found():
    rec = _turning_on_the_spot(3.0)
    d = rec.imu["pelvis"]
    f = OrientationFilter(rate_hz=RATE)
    n_init = int(f.p.init_mean_s * RATE)
    for k in range(len(rec.t)):
        _, flags = f.update(rec.t[k], d["acc"][k], d["gyr"][k], d["mag"][k], static=True)
        assert flags & 4 == 0                       # never a rest: the rate is 20 deg/s
        if k == n_init - 2:
            # inside the running mean: not a single correction went into the bias (before the
            # fix: 1.0 deg/s from the first sample's 60 deg)
            assert f.bias == [0.0, 0.0, 0.0]
    # and after it the motion bias sees a consistent gyro: it stays near the true zero
    assert max(abs(b) for b in f.bias) < math.radians(0.05), np.degrees(f.bias)


def test_the_board_bias_stays_zero_while_the_inclination_is_found():
    from host.engines import params
    rec = _turning_on_the_spot(0.9)                 # within the board's running mean too
    sv = params.settings_values(RATE)
    _, fl = _board_frames(rec, sv, {s: np.zeros(3) for s in ("pelvis", "thigh", "shank")})
    for o in fl:
        assert o.bias == [0, 0, 0], o.bias
