"""The board's bias_frame "pelvis" (settings.bias_frame = 1): the horizontal acceleration-error
state turned with the pelvis heading, against the float reference's run_filter rotation.

Unit level: VelocityFilter.turn on Q14 pelvis frames whose y-axis heading follows a known
sequence (small steps, a 180-deg turn, several full turns), against the float formula of
host/reference/velocity.run_filter applied to the same frames' headings. Engine level: a short
simulated walk with a U-turn through the fixed and float engines with the option, the VM
byte-identical to CPython, the step under heap_lock(), and the full-scale bounds run."""
import math

import numpy as np
import pytest

from shared.aslac.settings import Settings
from shared.aslac.velocity import VelocityFilter

Y_Q14 = [0, 16384, 0]      # the pelvis y axis in sensor axes (sensor = segment here)


def _settings(**kw):
    s = Settings()
    s.bias_frame = 1
    for k, v in kw.items():
        setattr(s, k, v)
    return Settings(s.values())


def _frame_q14(yaw, tilt_x=0.0, tilt_y=0.0):
    """Sensor -> world Q14 row-major: Rz(yaw) Ry(tilt_y) Rx(tilt_x)."""
    cz, sz = math.cos(yaw), math.sin(yaw)
    cy, sy = math.cos(tilt_y), math.sin(tilt_y)
    cx, sx = math.cos(tilt_x), math.sin(tilt_x)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return [int(round(x * 16384)) for x in (rz @ ry @ rx).ravel()]


def _float_turn(b, pvb, pbb, dyaw):
    """host/reference/velocity.run_filter's rotation for one yaw increment (floats)."""
    c, sn = math.cos(dyaw), math.sin(dyaw)
    b[0], b[1] = c * b[0] - sn * b[1], sn * b[0] + c * b[1]
    pvb[0], pvb[1] = c * pvb[0], c * pvb[1]
    pbb[0], pbb[1] = c * c * pbb[0] + sn * sn * pbb[1], sn * sn * pbb[0] + c * c * pbb[1]


def _yaw_of(m):
    """The float pipeline's yaw: atan2 of the pelvis y axis's world y and x."""
    return math.atan2(m[4] / 16384.0, m[1] / 16384.0)


def _run(yaws, tilts, b0=(300000, -150000, 40000), pvb0=(2000000, -3000000, 10000),
         pbb0=(4000000, 9000000, 500000)):
    """b um/s^2; pvb, pbb Q8 as the filter holds them (pbb 4e6: sigma 0.125 m/s^2)."""
    f = VelocityFilter(_settings())
    f.b[:] = list(b0)
    f.pvb[:] = list(pvb0)
    f.pbb[:] = list(pbb0)
    b, pvb, pbb = [float(x) for x in b0], [float(x) for x in pvb0], [float(x) for x in pbb0]
    worst = [0.0, 0.0, 0.0]
    prev = None
    for yaw, tilt in zip(yaws, tilts):
        m = _frame_q14(yaw, *tilt)
        f.turn(m, Y_Q14)
        y = _yaw_of(m)
        if prev is not None:
            _float_turn(b, pvb, pbb, (y - prev + math.pi) % (2 * math.pi) - math.pi)
        prev = y
        worst[0] = max(worst[0], max(abs(f.b[i] - b[i]) for i in range(2)))
        worst[1] = max(worst[1], max(abs(f.pvb[i] - pvb[i]) for i in range(2)))
        worst[2] = max(worst[2], max(abs(f.pbb[i] - pbb[i]) for i in range(2)))
    return f, (b, pvb, pbb), worst


def test_turn_follows_the_float_rotation_through_turns_and_tilts():
    rng = np.random.default_rng(3)
    n = 3000
    # walking sway (+-0.02 rad per sample), a 180-deg turn in 1 s, two full turns in 4 s
    d = rng.normal(0.0, 0.02, n)
    d[500:600] += math.pi / 100
    d[1500:1900] += 4 * math.pi / 400
    yaws = np.cumsum(d)
    tilts = list(zip(0.15 * np.sin(np.arange(n) * 0.05), 0.1 * np.cos(np.arange(n) * 0.031)))
    f, (b, pvb, pbb), worst = _run(yaws, tilts)
    # b: |b0| = 0.34 m/s^2; the heading of a Q14 frame is good to ~1e-4 rad, so 1e-3 of |b|
    assert worst[0] < 340, worst
    assert worst[1] < 3000 and worst[2] < 4000, worst     # 1e-3 of pvb, pbb
    assert f.b[2] == 40000 and f.pvb[2] == 10000 and f.pbb[2] == 500000   # vertical untouched
    # the trace of the horizontal bias variance is kept exactly (c^2 = 1 - s^2)
    assert f.pbb[0] + f.pbb[1] == 13000000
    # a rotation keeps |b|: (c, s) is unit to ~1e-8, what is left is b's rounding to 1 um/s^2
    # per step, a random walk of ~0.4 sqrt(n) = 22 um/s^2 here (the filter's own bias random
    # walk adds 2000 um/s^2 per step); 100 = 3e-4 of |b|
    r0 = math.hypot(300000, -150000)
    assert abs(math.hypot(f.b[0], f.b[1]) - r0) < 100, f.b


def test_full_turns_bring_the_bias_back():
    n = 2000                               # five full turns, 400 samples each
    yaws = np.arange(n + 1) * (5 * 2 * math.pi / n)
    f, _, _ = _run(yaws, [(0.05, 0.0)] * (n + 1), pvb0=(0, 0, 0))
    # the angles add up exactly; what is left is b's rounding to 1 um/s^2 per step, a random
    # walk of ~0.4 sqrt(n) = 18 um/s^2 (2e-5 m/s^2: 0.02 mm/s over a 1 s swing)
    assert abs(f.b[0] - 300000) < 100 and abs(f.b[1] + 150000) < 100, f.b
    # a quarter turn moves x into y
    f, (b, pvb, pbb), _ = _run(np.linspace(0.0, math.pi / 2, 101), [(0.0, 0.0)] * 101)
    assert abs(f.b[0] - 150000) < 40 and abs(f.b[1] - 300000) < 40, f.b
    # the float keeps only the variances' diagonal: 100 small steps mix them by sum(s^2) =
    # 2.5 %, one quarter-turn step swaps them
    assert abs(f.pbb[0] - pbb[0]) < 900 and abs(f.pbb[1] - pbb[1]) < 900, (f.pbb, pbb)
    assert 4100000 < f.pbb[0] < 4200000
    f, (b, pvb, pbb), _ = _run([0.0, math.pi / 2], [(0.0, 0.0)] * 2)
    assert f.pbb[:2] == [9000000, 4000000] and f.pvb[:2] == [0, 0], (f.pbb, f.pvb)


def test_no_turn_without_a_heading_change_or_a_defined_heading():
    f = VelocityFilter(_settings())
    f.b[:] = [300000, -150000, 0]
    m = _frame_q14(0.7, 0.1)
    for _ in range(50):
        f.turn(m, Y_Q14)
    assert f.b == [300000, -150000, 0]
    # pelvis y axis vertical (pitched 90 deg about x): no heading, the last one is kept ...
    for yaw in np.linspace(0.7, 3.0, 20):
        f.turn(_frame_q14(yaw, math.pi / 2), Y_Q14)
    assert f.b == [300000, -150000, 0]
    # ... and the turn is taken in one go when the heading is back (0.7 -> 0.7 + pi/2)
    f.turn(_frame_q14(0.7 + math.pi / 2, 0.1), Y_Q14)
    assert abs(f.b[0] - 150000) < 40 and abs(f.b[1] - 300000) < 40, f.b


def test_turn_keeps_extreme_states_inside_small_ints():
    s = _settings()
    f = VelocityFilter(s)
    lim = (1 << 29) - 1
    rng = np.random.default_rng(5)
    for k in range(400):
        f.b[0] = s.bmax_um_s2 if k % 2 else -s.bmax_um_s2
        f.b[1] = s.bmax_um_s2
        f.pvb[0], f.pvb[1] = lim, -lim
        f.pbb[0], f.pbb[1] = (lim, 0) if k % 3 else (0, lim)
        m = [int(x) for x in rng.integers(-16384, 16385, 9)]   # even a non-rotation Q14 matrix
        f.turn(m, [int(x) for x in rng.integers(-16384, 16385, 3)])
        for x in f.b + f.pvb + f.pbb:
            assert -(1 << 30) < x < (1 << 30), (k, f.b, f.pvb, f.pbb)
        assert 0 <= f.pbb[0] <= lim and 0 <= f.pbb[1] <= lim
        assert max(abs(f.b[0]), abs(f.b[1])) <= s.bmax_um_s2 * 3 // 2


def test_settings_carry_the_option_and_the_default_is_world():
    from host.engines.params import settings_values
    from host.reference import pipeline
    from shared.aslac.settings import DEFAULTS_100HZ, FIELDS
    i = FIELDS.index("bias_frame")
    assert i == FIELDS.index("still_fix_n") + 1            # appended, never inserted
    assert DEFAULTS_100HZ[i] == 0 == pipeline.PipelineOptions().bias_frame.count("pelvis")
    sv = settings_values(100, pipeline.PipelineOptions(bias_frame="pelvis"))
    assert sv[i] == 1
    j = FIELDS.index("error_state")                        # "auto" is off with this bias frame
    assert sv[j] == 0 and DEFAULTS_100HZ[j] == 2
    assert sv[:i] == list(DEFAULTS_100HZ[:i]) and sv[i + 1:j] == list(DEFAULTS_100HZ[i + 1:j])
    import argparse
    from host.engines import fixed
    ns = argparse.Namespace(bias_mode=None, smooth=False, chain_heading=None, paper=False,
                            sensor_delay_ms=0.0, bias_frame="pelvis")
    fixed.check_options(ns)                                # host.process --engine fixed accepts it
    assert fixed.options_from_args(ns).bias_frame == "pelvis"


# --- the engines ---------------------------------------------------------------------------

motion = pytest.importorskip("host.sim.motion")
gait_plan = pytest.importorskip("host.sim.gait_plan")


@pytest.fixture(scope="module")
def uturn():
    """3 s standing, a walk out, a 180-deg turn and the walk back (the bias frame matters)."""
    from host.sim.sensors import make_recording
    Seg = gait_plan.Segment
    m = motion.simulate([Seg("stand", 3.0), Seg("walk", 6.0, speed_m_s=1.3),
                         Seg("turn", 2.0, turn_rad=math.pi), Seg("walk", 6.0, speed_m_s=1.3)], 7)
    return make_recording(m, 7)[0]


def test_fixed_pelvis_frame_tracks_the_float_pelvis_frame(uturn):
    from host.engines import fixed
    from host.engines.compare import compare
    from host.reference import pipeline
    po = pipeline.PipelineOptions(bias_frame="pelvis")
    pw = pipeline.PipelineOptions()
    fl_p, fl_w = pipeline.run(uturn, po), pipeline.run(uturn, pw)
    fx_p, fx_w = fixed.run(uturn, options=po), fixed.run(uturn, options=pw)
    d = compare(fx_p, fl_p)
    assert d["vel_rms_mps"] < 0.02 and d["end_point_pct"] < 0.5, d
    # the option changes the fixed estimate as it changes the float one
    keys = ("vx", "vy")
    dfl = np.stack([fl_p[k] - fl_w[k] for k in keys])
    dfx = np.stack([fx_p[k] - fx_w[k] for k in keys])
    eff = float(np.sqrt(np.mean(dfl ** 2)))
    assert eff > 0.002, eff                         # the option does something on this walk
    assert float(np.sqrt(np.mean((dfx - dfl) ** 2))) < 0.5 * eff


def test_pelvis_frame_vm_byte_identical_and_heap_locked(uturn, vm):   # vm: skips without the VM
    from host.engines import fixed, micropython, vmcheck
    from host.reference import pipeline
    po = pipeline.PipelineOptions(bias_frame="pelvis")
    rec, sv, cv, raw, t_us = fixed.prepare(uturn, po)
    from shared.aslac.settings import FIELDS
    assert sv[FIELDS.index("bias_frame")] == 1
    k0, n = 800, 500                       # walking into the turn
    a = fixed.run_counts(sv, cv, raw[k0:k0 + n], t_us[k0:k0 + n])
    b = micropython.run_counts(sv, cv, raw[k0:k0 + n], t_us[k0:k0 + n])
    assert a == b
    r = vmcheck.heap_and_time(uturn, n=300, warm=50, options=po, start=k0)
    assert r["bytes"] == 0, r                 # bytes allocated over 125 steps
    assert r["locked_error"] is None and r["locked_steps"] == 125, r   # heap_lock()ed, no MemoryError


def test_full_scale_inputs_with_the_pelvis_frame():
    from tests import test_fixed_bounds as tb
    a = tb._aslac(_settings())
    tb.full_scale_run(a, 800, seed=2)
    assert a.vel.turned                       # the heading was defined and turns were taken
