"""The estimator's load guard (firmware/runtime/estimator.py): a board too slow for its sample
rate switches the on-board filter off and streams raw samples instead of overrunning its FIFOs.

The virtual board's clock only moves when the test moves it, so a slow board is a filter step
that advances the simulated clock by what the step is estimated to take on an RP2350
(docs/BENCHMARKS.md: about 37 ms per step in bytecode, against a 10 ms period at 100 Hz)."""
import numpy as np

from shared.protocol import EVENT, QUALITY
from tests.firmware_common import frames_of, make_device, run_for

SLOW_US = 37000        # the bytecode step's RP2350 estimate


def _slow(dev, clock, us=SLOW_US):
    """Make every step of the device's current filter take `us` of simulated time."""
    a = dev.estimator.filter
    assert a is not None
    inner = a.step

    def step(raw, t_us):
        inner(raw, t_us)
        clock.advance(us)
    a.step = step


def test_a_filter_too_slow_for_the_rate_is_switched_off_and_raw_flows_without_loss(tmp_path):
    dev, rig, clock, link, _ = make_device(tmp_path, raw=False)
    assert dev.running and dev.estimator.filter is not None
    _slow(dev, clock)
    run_for(dev, clock, 5.0)
    est = dev.estimator
    assert est.shed and est.filter is None and "on-board filter off" in est.error
    assert est.budget_us == 7500                              # 3/4 of the 10 ms period
    assert est.step_us > 0.8 * SLOW_US                   # the running mean of the steps
    ev = [f for f in frames_of(link, "event") if f.get("code") == EVENT.loop_overrun]
    assert len(ev) == 1 and ev[0].get("value") == est.step_us - est.budget_us
    raw = frames_of(link, "raw")
    t_raw = np.array([f.t_us for f in raw])
    assert np.all(np.diff(t_raw) == 10000), np.unique(np.diff(t_raw))   # every sample, none lost
    assert len(raw) > 400
    st = frames_of(link, "status")
    assert st[-1].get("fifo_overruns") == 0
    # raw (off until then) takes over from the sample at which the filter stopped: the FIFOs'
    # backlog of samples taken while the slow steps ran is sent, not lost (the event is stamped
    # with the clock at the switch, the samples with their own times)
    states = frames_of(link, "state")
    t_st = np.array([f.t_us for f in states])
    assert np.all(np.diff(t_st) == 20000)                     # 50 Hz across the switch
    assert t_st[0] < t_raw[0] < ev[0].t_us and t_raw[0] - t_st[t_st < t_raw[0]].max() <= 20000
    late = [f for f in states if f.t_us > t_raw[0]]          # no filter: zero, initialising
    assert late and all(f.get("quality") == QUALITY.initialising and f.get("root_vel_x") == 0
                        for f in late)
    # a `start` brings the filter back (and the guard with it)
    dev.start()
    assert dev.estimator.filter is not None and not dev.estimator.shed


def test_without_the_guard_the_same_board_overruns_its_fifos(tmp_path):
    dev, rig, clock, link, _ = make_device(tmp_path, raw=True)
    dev.estimator.ticks_us = None                             # the step is not timed
    _slow(dev, clock)
    run_for(dev, clock, 5.0)
    assert dev.estimator.filter is not None
    assert frames_of(link, "status")[-1].get("fifo_overruns") >= 1
    t_raw = np.array([f.t_us for f in frames_of(link, "raw")])
    assert np.diff(t_raw).max() > 100000                      # samples lost


def test_a_board_that_keeps_up_keeps_its_filter(tmp_path):
    from firmware.runtime.estimator import GUARD_STEPS
    dev, rig, clock, link, _ = make_device(tmp_path, raw=False)
    _slow(dev, clock, us=6000)                                # 60 % of the period: within budget
    reads = []
    inner = dev.estimator.ticks_us

    def ticks():
        reads.append(1)
        return inner()
    dev.estimator.ticks_us = ticks
    run_for(dev, clock, 5.0)
    assert not dev.estimator.shed and dev.estimator.filter is not None
    # only the first steps are timed (no clock reads per sample afterwards)
    assert dev.estimator.filter.n > 400 and len(reads) <= 2 * GUARD_STEPS
    assert not [f for f in frames_of(link, "event") if f.get("code") == EVENT.loop_overrun]
    assert not frames_of(link, "raw")
    assert frames_of(link, "status")[-1].get("fifo_overruns") == 0
