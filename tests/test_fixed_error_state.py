"""The board's 7-state filter (settings.error_state = 1, shared/aslac/error_state.py) against the
float reference's (host/reference/error_state.py).

Unit level: the same simulated running pelvis as tests/test_ref_error_state.py (a known attitude
error, exact eq. 1 inputs) in integers through ErrorStateFilter and in floats through
run_filter. Engine level: a simulated run-and-jump recording through the fixed and float
engines with the option, the VM byte-identical to CPython, the step under heap_lock(), and the
full-scale bounds run with the option on."""
import numpy as np
import pytest

from shared.aslac.error_state import FIX, ErrorStateFilter
from shared.aslac.settings import FIELDS, Settings


def _settings(**kw):
    s = Settings()
    s.error_state = 1
    for k, v in kw.items():
        setattr(s, k, v)
    return Settings(s.values())


def test_integer_filter_tracks_the_float_filter():
    from host.reference import error_state as ES
    from tests.test_ref_error_state import PHI, _run
    t, a, z, zv, fix, R, f, v = _run(seconds=40.0, seed=7, z_sigma=0.06)
    zv = np.full(zv.shape, 0.03 ** 2)       # fixes noisier than declared: the R scale moves
    from host.reference.pipeline import PipelineOptions
    from host.reference.velocity import FilterParams
    fp = FilterParams(bias_mode="state", huber_sigma=PipelineOptions().huber_sigma)
    log = ES.run_filter(t, a, z, zv, fix, R, f, fp)       # the defaults' Huber weight, both
    assert log.r_scale[-1].min() > 2.0
    ef = ErrorStateFilter(_settings())
    n = len(t)
    dt_q30 = int(round(0.01 * (1 << 30)))
    vi = np.zeros((n, 3))
    ph = np.zeros((n, 3))
    rs = np.zeros((n, 3))
    flags = np.zeros(n, int)
    for k in range(n):
        m = [int(round(x * 16384)) for x in R[k].ravel()]
        ef.couple(m, [int(round(x * 1e6)) for x in f[k]])
        ef.predict([int(round(x * 1e6)) for x in a[k]], 0 if k == 0 else dt_q30, 0)
        r = [int(round(x * 1e6 * 256)) for x in zv[k]]
        flags[k] = ef.update(bool(fix[k]), [int(round(x * 1e6)) for x in z[k]], r, 10000)
        vi[k] = ef.v
        ph[k] = ef.ph
        rs[k] = ef.rs
        for x in ef.p + ef.v + ef.ph + ef.b:
            assert -(1 << 30) < x < (1 << 30)
    vi *= 1e-6
    ph /= float(1 << 20)
    assert np.array_equal((flags & FIX) != 0, (log.flags & 1) != 0)
    d = float(np.sqrt(np.mean((vi - log.v) ** 2)))
    assert d < 0.002, d                                   # m/s RMS, integer vs float
    late = t > 20.0
    assert np.abs(ph[late] - log.x[late, 3:6]).max() < 0.002     # rad (0.1 deg)
    assert np.abs(ph[late].mean(axis=0) - PHI).max() < 0.005     # and it learnt phi
    assert np.abs(rs / 256.0 - log.r_scale).max() < 0.02         # the fixes' noise scale
    sig = np.sqrt(np.array([ef.pvv[i] / 256.0 for i in range(3)])) * 1e-3
    assert np.allclose(sig, ES.sigma_v(log)[-1], rtol=0.05, atol=2e-4)


def test_settings_carry_the_option_and_the_default_is_auto():
    from host.engines.params import settings_values
    from host.reference import pipeline
    from shared.aslac.settings import DEFAULTS_100HZ
    i = FIELDS.index("error_state")
    assert i == FIELDS.index("bias_frame") + 1             # appended, never inserted
    assert DEFAULTS_100HZ[i] == 2 and pipeline.PipelineOptions().error_state == "auto"
    for opt, val in ((True, 1), (False, 0)):
        sv = settings_values(100, pipeline.PipelineOptions(error_state=opt))
        assert sv[i] == val and sv[:i] == list(DEFAULTS_100HZ[:i])
        assert sv[i + 1:] == list(DEFAULTS_100HZ[i + 1:])
    # auto with another bias setting is off, as the float's use_error_state
    for kw in (dict(bias_mode="window"), dict(bias_frame="pelvis")):
        assert settings_values(100, pipeline.PipelineOptions(**kw))[i] == 0
        assert not pipeline.PipelineOptions(**kw).use_error_state(3.0)
    po = pipeline.PipelineOptions()
    assert po.use_error_state(1.0) and not po.use_error_state(0.9) and not po.use_error_state(0)


def test_board_auto_follows_the_static_start():
    from shared.aslac.calibration import FIELDS as CF, Calibration
    from shared.aslac.step import Aslac
    from tests import test_fixed_bounds as tb
    cal = tb._aslac(Settings()).cal.values()
    for static_us, es in ((3000000, True), (999999, False), (0, False)):
        cal[CF.index("static_us")] = static_us
        a = Aslac(Settings(), Calibration(list(cal)))
        assert a.es is es and isinstance(a.vel, ErrorStateFilter) is es
    import argparse
    from host.engines import fixed
    ns = argparse.Namespace(bias_mode=None, smooth=False, chain_heading=None, paper=False,
                            sensor_delay_ms=0.0, bias_frame=None, error_state=True)
    fixed.check_options(ns)                                # host.process --engine fixed accepts it
    assert fixed.options_from_args(ns).error_state


# --- the engines ---------------------------------------------------------------------------

motion = pytest.importorskip("host.sim.motion")
gait_plan = pytest.importorskip("host.sim.gait_plan")


@pytest.fixture(scope="module")
def runjump():
    """3 s standing, a jog, jumps forward, a jog back after a turn (the attitude error shows)."""
    from host.sim.sensors import make_recording
    Seg = gait_plan.Segment
    m = motion.simulate([Seg("stand", 3.0), Seg("jog", 5.0, speed_m_s=2.5),
                         Seg("turn", 2.0, turn_rad=np.pi), Seg("jump", 4.0),
                         Seg("walk", 3.0, speed_m_s=1.3)], 11)
    return make_recording(m, 11)[0]


def test_fixed_error_state_tracks_the_float_error_state(runjump):
    from host.engines import fixed
    from host.engines.compare import compare
    from host.reference import pipeline
    po = pipeline.PipelineOptions(error_state=True)
    pw = pipeline.PipelineOptions(error_state=False)
    fl_e, fl_w = pipeline.run(runjump, po), pipeline.run(runjump, pw)
    fx_e = fixed.run(runjump, options=po)
    d = compare(fx_e, fl_e)
    assert d["vel_rms_mps"] < 0.01 and d["end_point_pct"] < 0.5, d
    keys = ("vx", "vy", "vz")
    eff = float(np.sqrt(np.mean(np.stack([fl_e[k] - fl_w[k] for k in keys]) ** 2)))
    # the option matters more than the rounding (measured 0.0190 against 0.0038 m/s)
    assert eff > 4 * d["vel_rms_mps"], (eff, d)


def test_error_state_vm_byte_identical_and_heap_locked(runjump, vm):   # vm: skips without the VM
    from host.engines import fixed, micropython, vmcheck
    from host.reference import pipeline
    po = pipeline.PipelineOptions(error_state=True)
    rec, sv, cv, raw, t_us = fixed.prepare(runjump, po)
    assert sv[FIELDS.index("error_state")] == 1
    k0, n = 250, 600                       # the start of the jog
    a = fixed.run_counts(sv, cv, raw[k0:k0 + n], t_us[k0:k0 + n])
    b = micropython.run_counts(sv, cv, raw[k0:k0 + n], t_us[k0:k0 + n])
    assert a == b
    r = vmcheck.heap_and_time(runjump, n=300, warm=50, options=po, start=k0)
    assert r["bytes"] == 0, r                 # bytes allocated over 125 steps
    assert r["locked_error"] is None and r["locked_steps"] == 125, r   # heap_lock()ed, no MemoryError


def test_full_scale_inputs_with_the_error_state():
    from tests import test_fixed_bounds as tb
    a = tb._aslac(_settings())
    tb.full_scale_run(a, 800, seed=3)
