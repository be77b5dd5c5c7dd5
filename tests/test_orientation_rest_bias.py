"""The gyro bias at rest, float and board: the mean rate over the whole rest so far is one
measurement whose variance knows a standing wearer sways.

The rest detector calls a sample still when the rates and the specific force stay close to
their low-passes; a body that turns slowly and steadily (settling after a stop; a pelvis sensor
whose x axis is vertical turns about that axis and the accelerometer sees nothing) passes it,
and sample by sample its turn rate was taken as gyro bias: on the simulator's stop-go seed 4 a
0.73 s settling turn of 1.3 deg/s moved the pelvis bias by 0.46 deg/s and its heading drifted
15 deg over the next 35 s. As one measurement of variance gyro noise / n + (rest_sway_rad / T)^2
a short rest moves the bias little and a long one converges on its mean.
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


# a rest of ~0.8 s inside the turn (the detector needs the wave's low-passes settled and 1.5 s
# of stillness), then walking again
SETTLE = [(6.0, "wave"), (3.8, "turn"), (3.0, "wave")]


def test_a_short_settling_rest_moves_the_float_bias_little():
    rec = _rec(3.0, SETTLE)
    f, rest = _float(rec)
    t = rec.t
    assert rest[(t > 12.2) & (t < 12.7)].all()          # the turn IS a rest to the detector
    # sample by sample (the earlier filter) the turn's 1.3 deg/s went into the bias: 0.57 deg/s
    # of error; as one measurement weighed against the static start's, 0.26
    g, _ = _float(rec, rest_window_s=0.0)
    assert _bias_err_dps(g.bias) > 0.4, np.degrees(g.bias)
    assert _bias_err_dps(f.bias) < 0.6 * _bias_err_dps(g.bias), np.degrees(f.bias)


def test_the_board_bias_at_rest_follows_the_float_one():
    from host.engines import params
    from shared.aslac.settings import FIELDS
    zero = {s: np.zeros(3) for s in SEGS}
    sv = params.settings_values(RATE)
    off = list(sv)
    off[FIELDS.index("rest_window_us")] = 0
    for rec in (_rec(3.0, SETTLE), _rec(0.3, [(3.0, "wave")], start_rate_dps=4.0)):
        f, _ = _float(rec)
        g, _ = _float(rec, rest_window_s=0.0)
        for values, ref in ((sv, f), (off, g)):
            _, fl = _board_frames(rec, values, zero)
            b = np.asarray(fl[0].bias, float) / 2.0 ** 26
            assert np.max(np.abs(np.degrees(b - np.asarray(ref.bias)))) < 0.01   # 0.007 measured


def test_a_short_swaying_start_is_one_weak_measurement():
    # 0.3 s of static start in which the wearer sways at 4 deg/s (marpino-walk's 0.3 s start
    # read (-3.2, 4.1, 0.4) deg/s): sample by sample the bias became that sway; as one
    # measurement of 0.3 s its variance, (0.15 deg / 0.3 s)^2, equals the 0.5 deg/s prior's
    b0 = math.radians(BIAS_DPS[0])
    rec = _rec(0.3, [(3.0, "wave")], start_rate_dps=4.0)
    f, _ = _float(rec)
    g, _ = _float(rec, rest_window_s=0.0)
    sway = math.radians(4.0)
    assert abs(g.bias[0] - b0 - sway) < math.radians(0.6)         # taken
    assert abs(f.bias[0] - b0) < 0.6 * abs(g.bias[0] - b0)       # measured 1.7 against 3.8 deg/s


def test_a_still_start_gives_the_bias_as_before():
    rec = _rec(3.0, [(2.0, "wave")])
    f, _ = _float(rec)
    g, _ = _float(rec, rest_window_s=0.0)
    # 3 s of rest: the wearer's allowance (0.15 deg / 3 s)^2 shrinks the mean towards the prior
    # by ~1 %, i.e. < 0.01 deg/s here, where the per-sample mean is good to 0.01
    assert _bias_err_dps(f.bias) < 0.03 and _bias_err_dps(g.bias) < 0.02
