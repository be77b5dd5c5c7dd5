"""Score an estimate against a known path when the truth has no positions (host.evaluate).

Real recordings without an optical system still know where the wearer walked: floor marks (a
5 m straight, a 10 m out-and-back) and the times the wearer stood. The importers write that to
PREFIX.truth.json beside PREFIX.truth.csv (format `aslac-truth-extra/1`, docs/importers.md):

  known_distance_m   the distance walked (floor marks), m; null when unknown
  walk_s             [from, to] s: the walk; else [walk_onset_s, end of the estimate]
  legs               [{"from_s", "to_s", "distance_m"}]: straight stretches of known length
  start_equals_end   true: the walk ends where it began (out and back)

Figures (plain floats, None where they do not apply), in the estimate's own frame (a known path
has no heading to align with):
  path_distance_m            horizontal path length of the estimate over the walk (speed
                             integrated, as evaluate's distance)
  path_distance_error_pct    against known_distance_m
  path_net_m                 straight-line displacement from the walk's start to its end
  path_return_error_m / _pct start_equals_end: that displacement, m and % of the distance
  path_leg<i>_error_pct      each leg: the estimate's net displacement over it against its length
  still_speed_rms_mps / still_s  RMS horizontal speed where the truth says the wearer stands
                             (v = 0), and how long that is: drift at rest, frame-free
"""
import json
import math
import os

import numpy as np

FORMAT = "aslac-truth-extra/1"


class NotAPathFile(ValueError):
    """The JSON file beside the truth is not one of ours (not JSON, or another format): it is
    left alone and the evaluation goes on without a known path."""


def path_file(truth_csv):
    """PREFIX.truth.json for PREFIX.truth.csv (any NAME.csv -> NAME.json)."""
    base, ext = os.path.splitext(os.fspath(truth_csv))
    return base + ".json"


def _number(d, key, path, allow_none=True):
    v = d.get(key)
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError("%s: '%s' must be a finite number, got %r" % (path, key, v))
    return float(v)


def read_path(truth_csv):
    """The known path beside truth_csv as a checked dict, or None when there is no such file.
    A file that is not JSON or of another format raises NotAPathFile (someone else's file: the
    caller goes on without it); an aslac-truth-extra/1 file with a malformed key raises
    ValueError naming the file and the key."""
    path = path_file(truth_csv)
    if not os.path.exists(path):
        return None
    try:
        with open(path) as f:
            d = json.load(f)
    except (OSError, ValueError) as e:
        raise NotAPathFile("%s: not a readable JSON file (%s)" % (path, e)) from None
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        got = d.get("format") if isinstance(d, dict) else type(d).__name__
        raise NotAPathFile("%s: 'format' is %r, not %r" % (path, got, FORMAT))
    out = {"known_distance_m": _number(d, "known_distance_m", path),
           "walk_onset_s": _number(d, "walk_onset_s", path),
           "start_equals_end": d.get("start_equals_end", False), "walk_s": None, "legs": []}
    if out["known_distance_m"] is not None and out["known_distance_m"] <= 0:
        raise ValueError("%s: 'known_distance_m' must be > 0, got %r" % (path, d["known_distance_m"]))
    if not isinstance(out["start_equals_end"], bool):
        raise ValueError("%s: 'start_equals_end' must be true or false, got %r"
                         % (path, out["start_equals_end"]))
    if d.get("walk_s") is not None:
        w = d["walk_s"]
        if (not isinstance(w, list) or len(w) != 2
                or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in w)
                or not w[0] < w[1]):
            raise ValueError("%s: 'walk_s' must be [from, to] seconds with from < to, got %r"
                             % (path, w))
        out["walk_s"] = (float(w[0]), float(w[1]))
    legs = d.get("legs") or []
    if not isinstance(legs, list):
        raise ValueError("%s: 'legs' must be a list, got %r" % (path, legs))
    for i, leg in enumerate(legs):
        where = "%s: legs[%d]" % (path, i)
        if not isinstance(leg, dict):
            raise ValueError("%s must be an object, got %r" % (where, leg))
        a, b = _number(leg, "from_s", where, False), _number(leg, "to_s", where, False)
        dist = _number(leg, "distance_m", where, False)
        if not a < b or dist <= 0:
            raise ValueError("%s: needs from_s < to_s and distance_m > 0, got %r" % (where, leg))
        out["legs"].append((a, b, dist))
    return out


def at_time(t, x, when):
    """x (N, k) linearly interpolated at time `when` (clamped to t's span)."""
    return np.array([np.interp(when, t, x[:, j]) for j in range(x.shape[1])])


def walk_window(known, t):
    """(from, to) s of the known walk within the estimate's times t: walk_s, else walk_onset_s
    (or the start) to the end; ValueError when it lies outside them."""
    t0, t1 = float(t[0]), float(t[-1])
    if known["walk_s"] is not None:
        a, b = known["walk_s"]
    else:
        a = known["walk_onset_s"] if known["walk_onset_s"] is not None else t0
        b = t1
    a, b = max(a, t0), min(b, t1)
    if not b > a:
        raise ValueError("the known walk %.2f..%.2f s lies outside the estimate (%.2f..%.2f s)"
                         % (a, b, t0, t1))
    return a, b


def score_path(est, truth, known):
    """Figures of the module docstring for the estimate columns `est` (host.recording
    read_estimate), the Truth `truth` (only its standing rows are used) and `known` from
    read_path."""
    from host.evaluate import path_length
    t = np.asarray(est["t"], float)
    p = np.column_stack([est["px"], est["py"]])
    v = np.column_stack([est["vx"], est["vy"]])
    a, b = walk_window(known, t)
    m = (t >= a) & (t <= b)
    r = {"path_walk_s": float(b - a), "path_distance_m": path_length(t[m], v[m])}
    known_d = known["known_distance_m"]
    r["path_known_distance_m"] = known_d
    r["path_distance_error_pct"] = (100.0 * (r["path_distance_m"] - known_d) / known_d
                                    if known_d else None)
    net = float(np.hypot(*(at_time(t, p, b) - at_time(t, p, a))))
    r["path_net_m"] = net
    ret = known["start_equals_end"]
    r["path_return_error_m"] = net if ret else None
    r["path_return_error_pct"] = 100.0 * net / known_d if ret and known_d else None
    for i, (la, lb, dist) in enumerate(known["legs"], 1):
        d = float(np.hypot(*(at_time(t, p, min(lb, t[-1])) - at_time(t, p, max(la, t[0])))))
        r["path_leg%d_error_pct" % i] = 100.0 * (d - dist) / dist
    tt = np.asarray(truth.t, float)
    still = np.all(np.isfinite(truth.v), axis=1) & np.all(truth.v == 0.0, axis=1)
    still &= (tt >= t[0]) & (tt <= t[-1])
    if still.any():
        sp = np.hypot(np.interp(tt[still], t, v[:, 0]), np.interp(tt[still], t, v[:, 1]))
        dt = float(np.median(np.diff(tt))) if len(tt) > 1 else 0.0
        r["still_speed_rms_mps"] = float(np.sqrt(np.mean(sp ** 2)))
        r["still_s"] = float(still.sum() * dt)
    else:
        r["still_speed_rms_mps"] = None
        r["still_s"] = 0.0
    return r
