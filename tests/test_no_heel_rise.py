"""An insole without heel rise (its heel and forefoot let go together: one contact signal in all
four channels, or one pressure summed into each, as a simple simulator might write): the
contact detector marks the whole stance as foot flat, heel strike and heel rise too, when the
ankle moves. contact.no_progression / shared.aslac.contact notice it after three stances and
both engines then take a flat sample as a fix only while the ankle's own acceleration
(kinematics.ankle_acceleration / shared.aslac.ankle) is small. Measured on the simulated stop-go
with such an insole: distance -23 % -> -1.3 %; with a normal insole nothing changes (both
engines' outputs byte for byte the same on the bench's recordings)."""
import copy

import numpy as np
import pytest

from host.reference import contact, pipeline
from tests.estimate_common import board_contact


def _cycles(windows, n_cycles, period=110):
    """(N,4) FSR fractions: sensor i loaded (0.5) in windows[i] = (start, end) of each cycle."""
    fsr = np.zeros((n_cycles * period, 4))
    for k in range(len(fsr)):
        j = k % period
        for i, (a, b) in enumerate(windows):
            if a <= j < b:
                fsr[k, i] = 0.5
    return fsr


NORMAL = ((0, 30), (8, 45), (15, 65), (35, 68))      # heel rise 0.38 s before toe-off
SAME = ((0, 60),) * 4                                 # everything loads and lets go together


def _board_same(fsr, rate=100):
    from host.engines.params import settings_values
    from shared.aslac.contact import Contact
    from shared.aslac.settings import Gains, Settings
    s = Settings(settings_values(rate))
    gn = Gains()
    gn.update(s, int(1e6 / rate))
    c = Contact(s)
    out = []
    for row in np.round(fsr * 65535).astype(int).tolist():
        c.update(row, 0, False, gn)
        out.append(c.same)
    return np.asarray(out)


def test_the_mode_starts_after_three_stances_and_ends_with_a_heel_rise():
    fsr = np.vstack([_cycles(NORMAL, 3), _cycles(SAME, 5), _cycles(NORMAL, 3)])
    rate = 100.0
    t = np.arange(len(fsr)) / rate
    loaded = contact.detect_contact(fsr, rate, t=t).loaded
    same = contact.no_progression(loaded, t)
    on = np.flatnonzero(np.diff(same.astype(int)) == 1) + 1
    off = np.flatnonzero(np.diff(same.astype(int)) == -1) + 1
    # on at the end of the third stance without heel rise (cycles 3-5), off at the end of the
    # first normal stance after them (cycle 8)
    assert len(on) == 1 and len(off) == 1, (on, off)
    assert 5 * 110 + 55 <= on[0] <= 5 * 110 + 65 and 8 * 110 + 60 <= off[0] <= 8 * 110 + 72, (on, off)
    assert not contact.no_progression(contact.detect_contact(_cycles(NORMAL, 8), rate, t=np.arange(880) / rate).loaded,
                                      np.arange(880) / rate).any()
    assert np.array_equal(_board_same(fsr), same)             # the board's contact agrees
    flags, flat = board_contact(fsr, np.zeros(len(fsr), bool), rate)
    assert flat[5 * 110 + 20:5 * 110 + 50].all()              # the whole stance reads flat there


@pytest.fixture(scope="module")
def walk_same():
    """(normal Recording, the same with a no-heel-rise insole, Truth): 3 s standing, 8 s walking."""
    from host.sim import gait_plan, motion
    from host.sim.record import simulate
    seg = gait_plan.Segment
    m = motion.simulate([seg("stand", 3.0), seg("walk", 8.0, speed_m_s=1.3)], 4)
    rec, truth, _ = simulate(m, 4)
    idx = np.clip(np.round((rec.t - m.t[0]) * m.rate_hz).astype(int), 0, len(m.t) - 1)
    phase = np.asarray(m.phase)[idx]            # 0 swing, 1-3 the foot on the ground
    same = copy.copy(rec)
    same.fsr = np.repeat((phase > 0).astype(float)[:, None] * 0.6, 4, axis=1)
    return rec, same, truth


def _dist(cols, truth):
    from host import evaluate
    return evaluate.evaluate(cols, truth)[0]


def test_both_engines_take_fixes_only_where_the_ankle_is_still(walk_same):
    from host.engines import fixed
    from host.engines.compare import compare
    rec, same, truth = walk_same
    normal = pipeline.run(rec)
    fl = pipeline.run(same)
    off = pipeline.run(same, pipeline.PipelineOptions(ankle_still_m_s2=None))
    r, r_off, r_n = _dist(fl, truth), _dist(off, truth), _dist(normal, truth)
    # without the check the heel-strike and heel-rise samples pull the estimate back (measured:
    # distance -19.7 % against -4.5 % with the normal insole on this short walk); with it -9.0 %,
    # the first two walking stances being before the mode starts (5.7 s)
    cost_off = r_off["distance_error_pct"] - r_n["distance_error_pct"]
    cost = r["distance_error_pct"] - r_n["distance_error_pct"]
    assert cost_off < -10.0, (r_off["distance_error_pct"], r_n["distance_error_pct"])
    assert abs(cost) < 0.4 * abs(cost_off), (cost, cost_off)
    assert r["vel_rms_along_mps"] < 0.6 * r_off["vel_rms_along_mps"], (r, r_off)
    assert np.any((fl["flags"] & pipeline.FSR_DEGRADED) != 0)
    assert not np.any((normal["flags"] & pipeline.FSR_DEGRADED) != 0)
    fx = fixed.run(same)
    d = compare(fx, fl)
    assert d["vel_rms_mps"] < 0.01 and d["end_point_pct"] < 0.5, d
    assert np.array_equal(pipeline.run(rec)["vx"], normal["vx"])


def test_the_ankle_check_vm_byte_identical_and_heap_locked(walk_same, vm):   # skips without the VM
    from host.engines import fixed, micropython, vmcheck
    _, same, _ = walk_same
    rec, sv, cv, raw, t_us = fixed.prepare(same)
    a = fixed.run_counts(sv, cv, raw[:900], t_us[:900])
    b = micropython.run_counts(sv, cv, raw[:900], t_us[:900])
    assert a == b
    r = vmcheck.heap_and_time(same, n=1100, warm=600)          # the mode is on from ~5 s
    assert r["bytes"] == 0, r
    assert r["locked_error"] is None and r["locked_steps"] == 250, r
