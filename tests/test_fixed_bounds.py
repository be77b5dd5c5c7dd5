"""No value can overflow: every input at full scale keeps the fixed-point state bounded.

Inputs: accelerometer and gyro at +-32767 counts (beyond +-16 g / +-2000 dps), magnetometer at
+-32767, FSRs saturated / zero, time stamps that wrap at 2^30 us with gaps, and the counters of a
24 h run (elapsed time, time since the last fix, position 170 km from the start). In CPython the
whole state is walked after every step (|x| <= 2^30 - 1); in the VM the same steps run under
micropython.heap_lock(), where any intermediate big int would raise MemoryError."""
import random

import pytest

from shared.aslac.calibration import FIELDS as CAL_FIELDS
from shared.aslac.calibration import Calibration
from shared.aslac.settings import Settings
from shared.aslac.step import Aslac

LIM = (1 << 30) - 1
# a plausible calibration (right leg, tape lengths, 2 uT hard iron), integers as the host makes
CAL = {"heading_pelvis_t28": 0, "heading_thigh_t28": 3000000, "heading_shank_t28": -5000000,
       "thigh_z_x_um": 0, "thigh_z_y_um": -420000, "thigh_z_z_um": 0,
       "shank_z_x_um": 41000, "shank_z_y_um": -408000, "shank_z_z_um": 0,
       "hip_x_um": 0, "hip_y_um": 90000, "hip_z_um": -80000,
       "pelvis_off_x_um": 120000, "pelvis_off_y_um": 0, "pelvis_off_z_um": 20000,
       "g_um_s2": 9810000, "static_us": 2000000, "klen_thigh_q30": 51130, "klen_shank_q30": 52377,
       "hip_sigma_mm": 20, "hard_pelvis_x_c": 100, "hard_pelvis_y_c": -50, "hard_pelvis_z_c": 0,
       "hard_thigh_x_c": 0, "hard_thigh_y_c": 0, "hard_thigh_z_c": 0,
       "hard_shank_x_c": -300, "hard_shank_y_c": 200, "hard_shank_z_c": 10,
       "pelvis_y_x_q14": 0, "pelvis_y_y_q14": 16384, "pelvis_y_z_q14": 0,
       "thigh_y_x_q14": 0, "thigh_y_y_q14": 0, "thigh_y_z_q14": 16384,
       "shank_y_x_q14": 1600, "shank_y_y_q14": 0, "shank_y_z_q14": 16306,
       "shank_ank_x_um": 27000, "shank_ank_y_um": -265000, "shank_ank_z_um": -50000}


def _inputs(n, seed=1):
    rng = random.Random(seed)
    t = (1 << 30) - 3 * 10000          # wraps after three samples
    rows = []
    for k in range(n):
        mode = (k // 50) % 4
        raw = []
        for _ in range(27):
            if mode == 0:
                raw.append(rng.choice((-32768, 32767)))
            elif mode == 1:
                raw.append(32767)          # stuck at full scale (frozen + saturated)
            else:
                raw.append(rng.randint(-32768, 32767))
        for _ in range(4):
            raw.append(rng.choice((0, 65535)) if mode != 3 else rng.randint(0, 65535))
        raw.append(0x7F if k % 7 else 0x15)
        dt = 10000 if k % 97 else rng.choice((0, 3000000, 200000))   # repeated stamps and gaps
        t = (t + dt) & LIM
        rows.append((raw, t))
    return rows


def _walk(obj, path, seen, bad):
    if id(obj) in seen:
        return
    seen.add(id(obj))
    if isinstance(obj, bool):
        return
    if isinstance(obj, int):
        if not -LIM <= obj <= LIM:
            bad.append((path, obj))
        return
    if isinstance(obj, (list, tuple)):
        for i, x in enumerate(obj):
            _walk(x, "%s[%d]" % (path, i), seen, bad)
        return
    if hasattr(obj, "__dict__") and type(obj).__module__.startswith("shared.aslac"):
        for k, v in vars(obj).items():
            _walk(v, path + "." + k, seen, bad)


def _paper_settings():
    """DEFAULTS_100HZ with the paper's method: eq. 12 window, no chain heading, pelvis 5 s."""
    s = Settings()
    s.bias_state = 0
    s.chain_heading = 0
    s.lpp_a_q30 = s.lp_a_q30
    s.lpp_b_q30 = s.lp_b_q30
    return Settings(s.values())


def _aslac(settings=None):
    return Aslac(settings or Settings(), Calibration([CAL[f] for f in CAL_FIELDS]))


def _long_run_counters(a):
    """The counters of a 24 h run: elapsed time and time since the last fix at their caps, a
    position 170 km away (2 m/s for 24 h)."""
    a.elapsed_us = (1 << 29)
    a.vel.since_fix_us = (1 << 29)
    a.stride.mm[0] = 170000000
    a.stride.mm[1] = -170000000
    a.nmm[0] = 170000000
    a.steps = 65535


def full_scale_run(a, n, seed=1, no_heel_rise=False):
    """Step `a` through n full-scale samples (the 24 h counters set half way), checking after
    every step that each state value stays inside the small-int range. no_heel_rise: the
    contact's no-heel-rise mode held on, so the ankle check (shared/aslac/ankle.py) runs on
    every flat sample."""
    for k, (raw, t) in enumerate(_inputs(n, seed)):
        if k == n // 2:
            _long_run_counters(a)
        if no_heel_rise:
            a.contact.same = True
        a.step(raw, t)
        bad = []
        _walk(a, "a", set(), bad)
        assert not bad, (k, bad[:5])


@pytest.mark.parametrize("method", ["default", "paper", "no heel rise"])
def test_full_scale_inputs_keep_every_state_value_small(method):
    a = _aslac(_paper_settings() if method == "paper" else None)
    assert (a.chain is not None) == (method != "paper")       # the chain state is walked too
    full_scale_run(a, 1200, no_heel_rise=method == "no heel rise")
    assert a.ankle.y_q8 != 0      # the ankle check ran (the random insole also starts it alone)
    # still finite and meaningful: flags name the condition, sigma grew but is capped
    assert a.flags & (4 | 8 | 16)
    assert a.stride.mm[0] > 160000000      # the 24 h position survived (no wrap, no reset)


def test_full_scale_steps_do_not_allocate_in_the_vm(vm):
    rows = _inputs(400)
    code = """
from shared.aslac.calibration import Calibration
from shared.aslac.settings import Settings
from shared.aslac.step import Aslac
a = Aslac(Settings(), Calibration(%r))
rows = %r
def run(k0, k1):
    for k in range(k0, k1):
        a.step(rows[k][0], rows[k][1])
    return k1 - k0
run(0, 5)
r, err = locked_call(run, 5, 200)
a.elapsed_us = 1 << 29
a.vel.since_fix_us = 1 << 29
a.stride.mm[0] = 170000000
a.steps = 65535
r2, err2 = locked_call(run, 200, len(rows))
print('RESULT', r, err, r2, err2, a.stride.mm[0] > 160000000)
""" % ([CAL[f] for f in CAL_FIELDS], [[list(raw), t] for raw, t in rows])
    res = vm.run(code, heapsize=4 * 1024 * 1024)
    res.check()
    line = [x for x in res.stdout.splitlines() if x.startswith("RESULT")][-1]
    assert line == "RESULT 195 None 200 None True", line


def test_missing_samples_are_held_flagged_and_widen_sigma():
    from host.engines import fixed
    from tests.fixtures.recording_factory import make_recording
    import numpy as np
    rec = make_recording(n=800)
    ref = fixed.run(rec)
    rec.imu["pelvis"]["acc"][300:305] = np.nan       # five pelvis samples that did not arrive
    got = fixed.run(rec)
    assert np.all((got["flags"][300:305] & 128) != 0)   # orientation: accelerometer not used
    assert np.all(got["sigma_vx"][300:305] > ref["sigma_vx"][300:305])
    d = np.abs(got["vz"] - ref["vz"])
    assert d[300:306].max() < 0.05                        # held, not integrated as free fall
    assert d[-1] < 0.25 * d[305:].max()                   # and converging back when data returned
    assert all(np.all(np.isfinite(got[k])) for k in got)
