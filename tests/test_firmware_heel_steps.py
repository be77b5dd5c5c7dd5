"""The heel-FSR step counter a board uses while it runs no filter (firmware/runtime/heel_steps.py):
against synthetic loads and against the simulator's right heel strikes."""
import numpy as np

from firmware.runtime.heel_steps import MIN_RANGE_C, HeelSteps


def _count(counts):
    h = HeelSteps()
    for c in counts:
        h.update(int(c))
    return h.steps


def test_each_heel_load_is_one_step_with_a_preload_and_noise():
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 12.0, 0.01)
    load = np.clip(np.sin(2 * np.pi * 0.9 * t), 0, None) ** 2       # 0.9 Hz right strides
    counts = 9000 + 30000 * load + rng.normal(0, 400, len(t))       # a preloaded insole
    assert _count(counts) == 11                                     # 10.8 strides, 11 loads
    # ringing around the threshold does not count twice (hysteresis: 1/4 .. 1/2 of the range)
    assert _count(np.r_[counts, 9000 + 30000 * np.tile([0.4, 0.6], 50)]) == 12


def test_a_heel_that_does_not_move_counts_nothing():
    rng = np.random.default_rng(2)
    assert _count(20000 + rng.normal(0, MIN_RANGE_C / 8, 3000)) == 0    # standing: noise only
    assert _count(np.full(500, 65535)) == 0                            # saturated, never released


def test_the_simulated_walk_counts_its_right_heel_strikes():
    from host.engines import counts as cnt
    from host.sim import gait_plan, motion
    from host.sim.record import simulate
    Seg = gait_plan.Segment
    m = motion.simulate([Seg("stand", 3.0), Seg("walk", 12.0, speed_m_s=1.3)], 6)
    rec, truth, _ = simulate(m, 6)
    raw, _ = cnt.to_counts(rec)
    strikes = int(np.sum(np.diff(np.asarray(truth.contact).astype(int)) == 1))
    assert strikes > 8 and abs(_count(raw[:, 27]) - strikes) <= 1
