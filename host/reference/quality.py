"""Bad-input detection for the float reference: saturation, frozen sensors, dropped samples.

The velocity pipeline keeps running through all of these: it flags the samples, widens the
prediction noise where the pelvis accelerometer cannot be trusted, and refuses kinematic fixes
from segments whose gyro is saturated or frozen, then recovers when good data returns.
"""
import numpy as np

GAP = 32
ACC_SATURATED = 4
GYRO_SATURATED = 8
FROZEN = 16

ACC_RANGE_MIN_M_S2 = 19.0     # a channel is only called saturated if it clips above ~2 g
GYRO_RANGE_MIN_RAD_S = 4.0    # ... or above ~230 deg/s
FROZEN_MIN_SAMPLES = 10       # identical acc+gyro readings on all six channels this long
# full-scale settings MEMS IMUs offer; a channel reaching one of them has clipped even if only
# for one sample
ACC_FULL_SCALES_M_S2 = tuple(g * 9.80665 for g in (2, 4, 8, 16, 32))
GYRO_FULL_SCALES_RAD_S = tuple(d * 0.017453292519943295 for d in (125, 250, 500, 1000, 2000, 4000))


def clipped(x, floor, full_scales=()):
    """(N,) bool: samples where any axis sits on the channel's extreme plateau.

    A clipped channel repeats its extreme value exactly; require the extreme to be reached on at
    least 3 samples and to be above `floor` so ordinary peaks are not called saturation, or the
    extreme to lie within 0.2 % below one of the standard `full_scales`. A chip's top code in SI
    is its full scale times 32767/32768 (or, with a datasheet sensitivity such as the LSM6DSOX's
    0.488 mg/LSB, 0.06 % below the nominal range); a 1 % band also took ordinary peaks near a
    smaller range for clipping: a 38.9 m/s^2 pelvis impact of a ±16 g chip, 0.8 % below 4 g, held
    the velocity for a sample (0.39 m/s lost) in a simulated stop-and-go sprint."""
    x = np.asarray(x, dtype=float)
    out = np.zeros(len(x), dtype=bool)
    for i in range(x.shape[1]):
        col = np.abs(x[:, i])
        if not len(col):
            continue
        top = float(np.max(col))
        if top < floor:
            continue
        at = col >= top * (1.0 - 1e-6)
        on_fs = any(0.998 * fs <= top <= 1.001 * fs for fs in full_scales)
        if int(at.sum()) >= 3 or on_fs:
            out |= at
    return out


def frozen(acc, gyr, min_samples=FROZEN_MIN_SAMPLES):
    """(N,) bool: runs of >= min_samples where all six acc+gyro channels repeat exactly."""
    x = np.hstack([acc, gyr])
    same = np.zeros(len(x), dtype=bool)
    if len(x) > 1:
        same[1:] = np.all(x[1:] == x[:-1], axis=1)
    out = np.zeros(len(x), dtype=bool)
    k = 0
    n = len(x)
    while k < n:
        if same[k]:
            j = k
            while j < n and same[j]:
                j += 1
            if j - k + 1 >= min_samples:
                out[k - 1:j] = True
            k = j
        else:
            k += 1
    return out


def gaps(t, rate_hz):
    """(N,) bool: True at the first sample after a gap of more than 1.5 sample periods."""
    t = np.asarray(t, dtype=float)
    out = np.zeros(len(t), dtype=bool)
    if len(t) > 1:
        out[1:] = np.diff(t) > 1.5 / float(rate_hz)
    return out


def assess(t, imu, rate_hz):
    """Per-segment masks and combined flags.

    imu: {seg: {"acc", "gyr", ...}}. Returns (flags (N,) int, bad {seg: {"acc": mask,
    "gyr": mask}}) where a bad acc/gyr mask marks samples the filter must not trust."""
    n = len(t)
    flags = np.zeros(n, dtype=np.int64)
    bad = {}
    for seg, d in imu.items():
        acc = np.asarray(d["acc"], dtype=float)
        gyr = np.asarray(d["gyr"], dtype=float)
        fin = np.all(np.isfinite(acc), axis=1) & np.all(np.isfinite(gyr), axis=1)
        sa = clipped(np.nan_to_num(acc), ACC_RANGE_MIN_M_S2, ACC_FULL_SCALES_M_S2)
        sg = clipped(np.nan_to_num(gyr), GYRO_RANGE_MIN_RAD_S, GYRO_FULL_SCALES_RAD_S)
        fr = frozen(acc, gyr)
        flags[sa] |= ACC_SATURATED
        flags[sg] |= GYRO_SATURATED
        flags[fr] |= FROZEN
        bad[seg] = {"acc": sa | fr | ~fin, "gyr": sg | fr | ~fin}
    flags[gaps(t, rate_hz)] |= GAP
    return flags, bad


STATIC_TILT_MAX_DEG = 1.0     # a standing body sways the pelvis and legs by a few tenths (neura:
                              # 0.25-0.54 deg over its 2 s pre-roll; the simulator 0.01-0.04)
STATIC_END_S = 0.1            # the gravity direction is the mean over this much at each end


def static_start_motion(acc, static_s, rate_hz, max_tilt_deg=STATIC_TILT_MAX_DEG):
    """Degrees the gravity direction turned in the sensor frame between the first and the last
    STATIC_END_S of the declared static start, if more than max_tilt_deg; else None (also when
    the static start is too short to tell). The orientation filter takes its first inclination
    and gyro bias from the static start: a body that tilts there (a wearer swaying, stepping off
    a box) puts its motion into them (the marpino-walk back sensor: 1.5 deg in 0.3 s, a 4 deg/s
    "bias" sample by sample, its inclination 15 deg off after 8 s; the rest measurement now
    weighs a short start as a swaying one; docs/float-reference-changes.md sections 16-17). A
    rotation about gravity is not seen."""
    n = int(round(static_s * rate_hz))
    m = max(1, int(round(STATIC_END_S * rate_hz)))
    a = np.asarray(acc, dtype=float)[:n]
    if n < 2 * m or not np.all(np.isfinite(a)):
        return None
    a0, a1 = a[:m].mean(axis=0), a[-m:].mean(axis=0)
    d = float(np.linalg.norm(a0) * np.linalg.norm(a1))
    if d <= 0.0:
        return None
    ang = float(np.degrees(np.arccos(np.clip(np.dot(a0, a1) / d, -1.0, 1.0))))
    return ang if ang > max_tilt_deg else None
