"""Host-side integer parameters of the fixed-point filter: defaults, scales, calibration."""
import numpy as np

from host.engines import counts, params
from shared.aslac import settings
from shared.aslac.calibration import FIELDS as CAL_FIELDS
from shared.aslac.calibration import Calibration
from shared.aslac.kinematics import _ACC_UM_S2_Q16
from shared.aslac.orientation import _GYR_Q30
from tests.fixtures.recording_factory import make_recording


def test_board_defaults_are_the_float_reference_defaults_at_100hz():
    assert list(settings.DEFAULTS_100HZ) == params.settings_values(100.0)


def test_count_scales_are_the_raw_packet_scales():
    assert _GYR_Q30 == round(params.GYRO_SCALE * 2 ** 30)
    assert _ACC_UM_S2_Q16 == round(params.ACC_SCALE * 1e6 * 2 ** 16)


def test_counts_round_trip_and_mark_missing_readings():
    rec = make_recording(n=300)
    rec.imu["thigh"]["mag"][5] = np.nan
    raw, t_us = counts.to_counts(rec)
    assert raw.shape == (300, 32)
    assert np.allclose(raw[:, 0:3] * params.ACC_SCALE, rec.imu["pelvis"]["acc"], atol=params.ACC_SCALE)
    assert np.allclose(raw[:, 27:31] / 65535.0, rec.fsr, atol=1 / 65535.0)
    assert raw[5, 31] == 0x7F & ~0x08 and raw[6, 31] == 0x7F
    assert t_us[0] == 0 and t_us[1] == 10000


def test_calibration_vectors_have_the_declared_lengths():
    rec = make_recording(n=600)
    cal = Calibration(params.calibration_values(rec))
    assert len(cal.values()) == len(CAL_FIELDS)
    L = rec.meta["body"]
    assert abs(np.linalg.norm(cal.thigh_z_um) - L["thigh_length_m"] * 1e6) < 2
    assert abs(np.linalg.norm(cal.shank_z_um) - L["shank_length_m"] * 1e6) < 2
    assert abs(np.linalg.norm(cal.hip_um) - np.linalg.norm(L["pelvis_to_hip_m"]) * 1e6) < 2
    assert abs(cal.g_um_s2 - 9.81e6) < 0.05e6 and cal.static_us == 2000000


def test_paper_settings_switch_the_beyond_paper_options_off():
    from host.reference import pipeline
    d = dict(zip(settings.FIELDS, params.settings_values(100.0)))
    p = dict(zip(settings.FIELDS, params.settings_values(
        100.0, pipeline.PipelineOptions(**pipeline.PAPER))))
    assert (d["bias_state"], d["chain_heading"]) == (1, 1)
    assert (p["bias_state"], p["chain_heading"]) == (0, 0)
    assert (p["lpp_a_q30"], p["lpp_b_q30"]) == (p["lp_a_q30"], p["lp_b_q30"])
    assert d["lpp_a_q30"] < d["lp_a_q30"]                  # pelvis 10 s vs 5 s
    assert d["chain_tau_us"] == 2000000
    # bias random walk 0.02 m/s^2/sqrt(s) and initial 0.2 m/s^2, in (mm/s^2)^2 Q8
    assert d["q_bias_q8_s"] == round(20.0 ** 2 * 256) and d["pbb0_q8"] == round(200.0 ** 2 * 256)
    assert (d["still_fix_n"], p["still_fix_n"]) == (25, 0)   # standing still: 0.25 s at 100 Hz
    assert (d["still_leg_q20"], p["still_leg_q20"]) == (round(512.0 ** 2), 0)   # legs 0.5 rad/s
    assert (d["error_state"], p["error_state"]) == (2, 0)   # "auto" (7 states after a stand), off
    assert (d["huber_q8"], p["huber_q8"]) == (512, 0)       # Huber weight beyond 2 sigma, off
    assert (d["heading_kf"], p["heading_kf"]) == (1, 0)     # heading Kalman filter, first-order
    diff = sorted(f for f in settings.FIELDS if d[f] != p[f])
    assert (d["ankle_still_mm_s2"], p["ankle_still_mm_s2"]) == (2000, 0)   # no-heel-rise check
    assert diff == ["ankle_still_mm_s2", "bias_state", "chain_heading", "error_state", "heading_kf",
                    "huber_q8", "lpp_a_q30", "lpp_b_q30", "still_fix_n", "still_leg_q20"], diff


def test_hard_iron_is_fitted_like_the_float_default_and_absent_in_paper():
    from host.reference import pipeline
    from host.reference.magcal import fit_hard_iron
    rec = make_recording(n=1500)
    n = len(rec.t)
    # the pelvis magnetometer turns twice about its z axis, tilted 20 deg back and forth
    a = np.linspace(0.0, 4 * np.pi, n)
    tilt = np.radians(20.0) * np.sin(np.linspace(0.0, 6 * np.pi, n))
    earth = np.array([20.0, 0.0, -40.0])                   # uT
    x = earth[0] * np.cos(a)
    y = earth[0] * np.sin(a)
    z = earth[2] * np.ones(n)
    m = np.column_stack([x, y * np.cos(tilt) - z * np.sin(tilt), y * np.sin(tilt) + z * np.cos(tilt)])
    b_true = np.array([12.0, -7.0, 0.0])
    rec.imu["pelvis"]["mag"] = m + b_true
    cal = Calibration(params.calibration_values(rec))
    want = np.round(fit_hard_iron(rec.imu["pelvis"]["mag"])[0] / params.MAG_SCALE_UT)
    got = np.array([cal.hard_pelvis_x_c, cal.hard_pelvis_y_c, cal.hard_pelvis_z_c])
    assert np.array_equal(got, want), (got, want)
    assert np.all(np.abs(got * params.MAG_SCALE_UT - b_true) < 1.0), got * params.MAG_SCALE_UT
    cal_p = Calibration(params.calibration_values(
        rec, options=pipeline.PipelineOptions(**pipeline.PAPER)))
    assert cal_p.hard_c == [[0, 0, 0]] * 3
    # the segment y axes are unit vectors (Q14) for the chain heading
    for y in cal.y_q14:
        assert abs(sum(c * c for c in y) ** 0.5 - 16384) < 3
