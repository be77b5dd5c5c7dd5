"""Rest updates of the gyro bias in blocks, float and board: what a standing wearer's own motion
may put into a "rest" stays out of the bias.

The rest detector calls a sample still when the rates and the specific force stay close to
their low-passes; a body that turns slowly and steadily (settling after a stop, a pelvis sensor
whose x axis is vertical: the turn is about that axis and the accelerometer sees nothing) passes
it, and sample by sample its turn rate was taken as gyro bias: on the simulator's stop-go seed 4
a 0.73 s settling turn of 1.3 deg/s moved the pelvis bias by 0.46 deg/s and its heading drifted
15 deg over the next 35 s. Now every rest_block_s of rest (and the rest's last part) is checked
as one measurement: its mean rate against the bias it started from, within 3 sigma of the bias's
variance, the gyro noise and a standing wearer's own mean rate (rest_sway_rad_s * 1 s / T).
"""
import math
from types import SimpleNamespace

import numpy as np
from scipy.spatial.transform import Rotation

from host.reference.orientation_filter import OrientationFilter
from host.reference.orientation_params import REST, OrientationParams
from tests.test_heading_kf import _board_frames

RATE = 100.0
G = 9.81
BIAS_DPS = np.array([0.6, -0.4, 0.5])
SEGS = ("pelvis", "thigh", "shank")


def _rec(static_s, phases, seed=0, start_rate_dps=None):
    """A still start of static_s, then phases [(seconds, kind)] with kind 'wave' (a 1 Hz, 40 deg/s
    nod about the sensor y axis: motion), 'turn' (1.3 deg/s about the vertical: still to the
    detector) or 'still'. The sensor is tilted 30 deg; gyro bias BIAS_DPS, white noise.
    start_rate_dps: the still start is instead a sway at that rate about the sensor x axis."""
    rng = np.random.default_rng(seed)
    spans = [(static_s, "start")] + list(phases)
    n = int(round(sum(s for s, _ in spans) * RATE))
    t = np.arange(n) / RATE
    w_s = np.zeros((n, 3))                      # true rate, sensor frame
    tilt = Rotation.from_euler("x", 30.0, degrees=True)
    up_s = tilt.inv().apply([0.0, 0.0, 1.0])    # world vertical in the sensor frame
    t0 = 0.0
    for dur, kind in spans:
        sel = (t >= t0) & (t < t0 + dur)
        if kind == "wave":
            w_s[sel, 1] = math.radians(40.0) * np.sin(2 * np.pi * (t[sel] - t0))
        elif kind == "turn":
            w_s[sel] = math.radians(1.3) * up_s
        elif kind == "start" and start_rate_dps is not None:
            w_s[sel, 0] = math.radians(start_rate_dps)
        t0 += dur
    # attitude by integrating the true rate (body frame), sensor -> world
    q = [tilt]
    for k in range(1, n):
        q.append(q[-1] * Rotation.from_rotvec(w_s[k - 1] / RATE))
    R = Rotation.concatenate(q)
    acc = R.inv().apply([0.0, 0.0, G]) + rng.normal(0.0, 0.02, (n, 3))
    gyr = w_s + np.radians(BIAS_DPS) + rng.normal(0.0, math.radians(0.1), (n, 3))
    mag = R.inv().apply([0.0, 20.0, -40.0]) + rng.normal(0.0, 0.3, (n, 3))
    imu = {"acc": acc, "gyr": gyr, "mag": mag}
    return SimpleNamespace(t=t, rate_hz=RATE, imu={s: imu for s in SEGS}, fsr=np.zeros((n, 4)),
                           meta={"rate_hz": RATE, "static_s": static_s})


def _float(rec, **kw):
    d = rec.imu["pelvis"]
    f = OrientationFilter(OrientationParams(**kw), rate_hz=RATE)
    rest = np.zeros(len(rec.t), dtype=bool)
    for k in range(len(rec.t)):
        _, fl = f.update(rec.t[k], d["acc"][k], d["gyr"][k], d["mag"][k],
                         static=bool(rec.t[k] < rec.meta["static_s"]))
        rest[k] = fl & REST
    return f, rest


def _bias_err_dps(bias):
    return float(np.max(np.abs(np.degrees(np.asarray(bias, float)) - BIAS_DPS)))


SETTLE = [(6.0, "wave"), (4.0, "turn"), (3.0, "still")]   # the rest starts ~3 s after the wave


def test_a_settling_turn_is_not_taken_as_bias_by_the_float_filter():
    rec = _rec(3.0, SETTLE)
    f, rest = _float(rec)
    t = rec.t
    assert rest[(t > 12.2) & (t < 13.0)].all()          # the turn IS a rest to the detector
    assert f.rest_rejected >= 1
    assert _bias_err_dps(f.bias) < 0.08, np.degrees(f.bias)       # measured 0.046
    # sample by sample (the earlier filter) the turn's 1.3 deg/s went into the bias, and the
    # 3 s still after it took it only partly out (measured 0.26 deg/s left)
    g, _ = _float(rec, rest_block_s=0.0)
    assert _bias_err_dps(g.bias) > 0.2, np.degrees(g.bias)


def test_a_settling_turn_is_not_taken_as_bias_by_the_board_filter():
    from host.engines import params
    from shared.aslac.settings import FIELDS
    rec = _rec(3.0, SETTLE)
    zero = {s: np.zeros(3) for s in SEGS}
    sv = params.settings_values(RATE)
    _, fl = _board_frames(rec, sv, zero)
    f, _ = _float(rec)
    b = np.asarray(fl[0].bias, float) / 2.0 ** 26
    assert fl[0].rest_rejected == f.rest_rejected
    assert _bias_err_dps(b) < 0.08 and np.max(np.abs(np.degrees(b - f.bias))) < 0.005
    off = list(sv)
    off[FIELDS.index("rest_block_us")] = 0
    _, fl0 = _board_frames(rec, off, zero)
    assert _bias_err_dps(np.asarray(fl0[0].bias, float) / 2.0 ** 26) > 0.2


def test_a_short_swaying_start_is_one_weak_measurement():
    # 0.3 s of static start in which the wearer sways at 4 deg/s (marpino-walk's 0.3 s start
    # read (-3.2, 4.1, 0.4) deg/s): sample by sample the bias became that sway, as one 0.3 s
    # block it is a measurement of sigma 0.5 deg/s beside the 0.5 deg/s prior, over the gate
    rec = _rec(0.3, [(3.0, "wave")], start_rate_dps=4.0)
    f, _ = _float(rec)
    g, _ = _float(rec, rest_block_s=0.0)
    sway = math.radians(4.0)
    assert abs(g.bias[0] - math.radians(BIAS_DPS[0]) - sway) < math.radians(0.6)   # taken
    b0 = math.radians(BIAS_DPS[0])
    assert abs(f.bias[0] - b0) < abs(g.bias[0] - b0) / 4      # measured 0.6 against 3.8 deg/s


def test_a_still_start_gives_the_bias_as_before():
    rec = _rec(3.0, [(2.0, "wave")])
    f, _ = _float(rec)
    g, _ = _float(rec, rest_block_s=0.0)
    assert f.rest_rejected == 0
    # three 1 s blocks with 0.15 deg/s of wearer's own rate each: shrunk towards the prior by
    # ~3 %, i.e. 0.02 deg/s here, where the per-sample mean is good to 0.01
    assert _bias_err_dps(f.bias) < 0.04 and _bias_err_dps(g.bias) < 0.02
