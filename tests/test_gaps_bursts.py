"""Bursts of dropped samples (issue 4 "Bad input: missing samples"), float and fixed: a radio
link that loses 0.1-0.5 s at a time, as Wi-Fi and BLE do under load.

Three things went wrong with a gap longer than short_gap_s (0.1 s):
- the orientation filter went into its fast recovery (tau_acc 1 s for 4 s) whenever the segment
  had turned by more than 2 deg across the gap. A running pelvis turns at up to 2.7 rad/s, so
  nearly every burst recovered it, and the recovery let the running acceleration into its tilt:
  several degrees, an acceleration error of about 1 m/s^2 in eq. 1 for seconds. For the pelvis
  what matters is how far the trapezoid over the gap may be off, half the change of the rate
  across it times its length; a steady rotation is integrated through exactly. The pelvis filter
  now recovers when that is over PipelineOptions.pelvis_recover_spread_deg (3 deg; the
  simulator's trapezoid error over 0.1 s is p90 0.7-1.2 deg for the pelvis). The thigh and shank
  keep the rotation rule: their trapezoid is off by p90 5-8 deg, and the real RepoIMU pendulum
  (a limb-like swing) scores worse without it (4.85 -> 5.30 deg on its segment 1).
- eq. 2 integrated the trapezoid of the gap's two end accelerations over the whole gap. Past
  about 0.1 s the ends no longer describe what lies between (the simulator's true change of
  velocity over 0.3 s is smaller than that trapezoid's error). It is now integrated for at most
  PipelineOptions.gap_trapezoid_s (0.1 s; board gap_trap_us), the variance widened over the
  whole gap as before.
- the board clamped each component of a step's rotation at 0.5 rad (shared.fx_quat28): over a
  0.12 s gap a swinging thigh turns 1.2 rad, and the board's thigh ended 15 deg from the float's.
  It now integrates such a step in pieces of at most 0.5 rad.

The scenario below (3 s stand, 10 s jog at 2.8 m/s, six bursts of 0.12 s in the jog), worst
axis of the velocity RMS against the truth, m/s, measured at the commit (before in brackets):
gapless float / fixed 0.084 / 0.083; with the bursts float 0.185 (0.242), fixed 0.182 (0.290);
fixed against float 0.021 m/s RMS (0.19). The simulator's scenario library with longer bursts
is in docs/float-reference-changes.md section 22; bursts of 0.15 s and more in its jog still
cost about 1 m/s along (the running pelvis's tilt after a burst is the limit).
"""
import functools
import math

import numpy as np
import pytest

from host import evaluate
from host.engines.params import settings_values
from host.reference.frames import quat_to_matrix
from host.reference.options import PipelineOptions
from host.reference.orientation_filter import OrientationFilter
from host.sim import gait_plan
from shared.aslac.settings import Gains, Settings
from tests.estimate_common import edited, run_engine, simulated
from tests.test_heading_kf import _board_frames

SEGS = ("pelvis", "thigh", "shank")
ZERO_HARD = {seg: np.zeros(3) for seg in SEGS}
BURSTS_S = (4.6, 6.1, 7.7, 9.2, 10.8, 12.3)
BURST_LEN_S = 0.115          # 11 samples dropped: a 0.12 s step in t


@functools.lru_cache(maxsize=1)
def _recs():
    seg = gait_plan.Segment
    plan = [seg("stand", 3.0), seg("jog", 10.0, speed_m_s=2.8)]
    rec, truth = simulated(plan, 5, 7)
    t = rec.t - rec.t[0]
    keep = np.ones(len(t), bool)
    for s in BURSTS_S:
        keep &= ~((t > s) & (t < s + BURST_LEN_S))
    return rec, edited(rec, "bursts", lambda cols, tt: keep), keep, truth


@pytest.fixture(scope="module")
def runs():
    rec, bursts, _, _ = _recs()
    return {(name, eng): run_engine(r, eng)
            for name, r in (("clean", rec), ("bursts", bursts)) for eng in ("float", "fixed")}


def _worst(cols, truth):
    r = evaluate.evaluate(cols, truth)[0]
    return max(r["vel_rms_along_mps"], r["vel_rms_lateral_mps"], r["vel_rms_vertical_mps"])


def _turning(rate_before, rate_after, gap_s, rest_s=3.0):
    """A recording whose three IMUs lie still under gravity and turn about their z axis at
    rate_before (rad/s) from rest_s, then rate_after from the end of a gap of gap_s."""
    rec, _, _, _ = _recs()
    rng = np.random.default_rng(3)

    def edit(cols, t):
        w = np.where(t < rest_s, 0.0, np.where(t < rest_s + 1.0, rate_before, rate_after))
        n = len(t)
        for seg in ("pelvis", "thigh", "shank"):       # sensor noise: not a frozen sensor
            for ax in "xyz":
                cols["%s_a%s" % (seg, ax)][:] = (9.81 if ax == "z" else 0.0) \
                    + rng.normal(0.0, 0.02, n)
                cols["%s_g%s" % (seg, ax)][:] = (w if ax == "z" else 0.0) \
                    + rng.normal(0.0, 0.005, n)
            yaw = np.concatenate([[0.0], np.cumsum(w[1:] * np.diff(t))])   # the field turns
            cols["%s_mx" % seg][:] = 20.0 * np.cos(yaw) + rng.normal(0.0, 0.3, n)
            cols["%s_my" % seg][:] = -20.0 * np.sin(yaw) + rng.normal(0.0, 0.3, n)
            cols["%s_mz" % seg][:] = -40.0 + rng.normal(0.0, 0.3, n)
        return ~((t > rest_s + 1.0 - 1e-9) & (t < rest_s + 1.0 + gap_s - 0.005))
    return edited(rec, "turning", edit)


def _upto_gap(rec):
    """(the recording up to and including the first sample after its gap, that sample's index)"""
    t = np.asarray(rec.t, float)
    k_gap = int(np.argmax(np.diff(t) > 0.05)) + 1
    return edited(rec, "upto", lambda cols, tt: np.arange(len(tt)) <= k_gap), k_gap


def _float_filter(rec, seg):
    """seg's float orientation filter (the pipeline's parameters for it) run over rec."""
    t = np.asarray(rec.t, float)
    static = (t - t[0]) < float(rec.meta["static_s"])
    d = rec.imu[seg]
    f = OrientationFilter(PipelineOptions().orientation_params(seg), rate_hz=100.0)
    for k in range(len(t)):
        q, _ = f.update(t[k], d["acc"][k], d["gyr"][k], d["mag"][k], static=bool(static[k]))
    return f, q


def _recovering_after_gap(rec, seg="pelvis"):
    """(float, board) of seg's filter: is it in its fast recovery just after the gap?"""
    upto, _ = _upto_gap(rec)
    f, _ = _float_filter(upto, seg)
    _, fl = _board_frames(upto, settings_values(100.0), ZERO_HARD)
    return f.recover_time > 0, fl[SEGS.index(seg)].recover_us > 0


def test_a_steady_turn_through_a_gap_is_integrated_through_by_the_pelvis():
    """2.7 rad/s on both sides of a 0.3 s gap: 46 deg turned, the trapezoid exact."""
    assert _recovering_after_gap(_turning(2.7, 2.7, 0.3)) == (False, False)


def test_a_limb_still_recovers_from_any_turn_through_a_gap():
    """The thigh and shank keep the rotation rule (over recover_deg, 2 deg: a limb's rate
    swings inside a gap, and RepoIMU's real pendulum log had 3-5 deg trapezoid errors at a
    0.12 s gap with the same rate at both ends)."""
    rec = _turning(2.7, 2.7, 0.3)
    assert _recovering_after_gap(rec, "thigh") == (True, True)
    assert _recovering_after_gap(rec, "shank") == (True, True)


def test_a_rate_change_across_a_gap_is_recovered_from():
    """0 -> 1 rad/s across 0.2 s: the trapezoid may be 0.5 x 1 x 0.2 rad = 5.7 deg off."""
    assert _recovering_after_gap(_turning(0.0, 1.0, 0.2)) == (True, True)


def test_a_small_rate_change_across_a_gap_is_not():
    """0.4 -> 0.5 rad/s across 0.3 s: 0.9 deg at most."""
    assert _recovering_after_gap(_turning(0.4, 0.5, 0.3)) == (False, False)


def test_the_board_turns_through_a_long_gap_as_the_float():
    """8 rad/s through 0.2 s: 1.6 rad in one step, past the 0.5 rad the board's step takes."""
    upto, k_gap = _upto_gap(_turning(8.0, 8.0, 0.2))
    _, q = _float_filter(upto, "shank")
    R_fx, _ = _board_frames(upto, settings_values(100.0), ZERO_HARD)
    e = R_fx["shank"][k_gap].T @ quat_to_matrix(np.asarray(q, float))
    ang = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(e) - 1) / 2))))
    assert ang < 0.5, ang       # the 0.5 rad clamp left it 64 deg behind


@pytest.mark.parametrize("engine", ("float", "fixed"))
def test_velocity_through_bursts_while_running(runs, engine):
    _, _, _, truth = _recs()
    clean, got = _worst(runs["clean", engine], truth), _worst(runs["bursts", engine], truth)
    assert clean < 0.1
    assert got < 0.21, (clean, got)           # 0.185 / 0.182 measured (0.242 / 0.290 before)
    flags = np.asarray(runs["bursts", engine]["flags"]).astype(int)
    assert np.sum((flags & 32) != 0) == len(BURSTS_S)          # GAP flagged at each


def test_fixed_follows_float_over_bursts(runs):
    f, x = runs["bursts", "float"], runs["bursts", "fixed"]
    d = np.stack([np.asarray(f[k]) - np.asarray(x[k]) for k in ("vx", "vy", "vz")], 1)
    assert float(np.sqrt(np.mean(np.sum(d ** 2, axis=1)))) < 0.04      # 0.021 measured
    assert np.array_equal(np.asarray(f["contact"]), np.asarray(x["contact"]))


def test_trapezoid_over_a_gap_is_held_to_gap_trapezoid_s():
    """A constant 2 m/s^2 across a 0.3 s gap: the velocity gains 2 x 0.1 m/s over the gap in
    both engines' filters (the board's in um/s), not 2 x 0.3."""
    from host.reference import velocity
    from shared.aslac.velocity import VelocityFilter
    t = np.array([0.0, 0.01, 0.31, 0.32])
    a = np.tile([2.0, 0.0, 0.0], (4, 1))
    step = np.array([0.0, 0.01, 0.1, 0.01])
    log = velocity.run_filter(t, a, np.zeros((4, 3)), np.ones((4, 3)), np.zeros(4, bool),
                              step_dt=step)
    assert log.v[2, 0] - log.v[1, 0] == pytest.approx(0.2, abs=1e-9)
    s = Settings(settings_values(100))
    gn = Gains()
    gn.update(s, 300000)
    assert gn.gap and 0 < gn.step_q30 < gn.dt_q30
    vf = VelocityFilter(s)
    a_um = [2000000, 0, 0]
    vf.predict(a_um, 0, 0, False, 0)                       # the first sample
    v0 = vf.v[0]
    vf.predict(a_um, gn.dt_q30, 0, False, gn.step_q30)
    assert abs((vf.v[0] - v0) - 200000) <= 2                 # um/s
