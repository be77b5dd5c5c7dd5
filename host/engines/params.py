"""Integer settings and calibration for shared/aslac, derived on the host (floats allowed here).

    values = settings_values(rate_hz)                 # shared.aslac.settings.FIELDS order
    values = calibration_values(rec)                  # shared.aslac.calibration.FIELDS order

Settings are the float reference's defaults (host/reference/*Params) converted to the fixed
point units in the field names. The calibration is computed like a user's calibration: the float
reference's calibrate() on the recording's static start and walking (mount refinement, common
heading, declared lengths), then mapped into the sensor-axis vectors the step uses.
"""
import math

import numpy as np

from shared.aslac import calibration as fcal
from shared.aslac import settings as fset
from shared.protocol import schema

ACC_SCALE = float(schema.ACC_SCALE)       # m/s^2 per count
GYRO_SCALE = float(schema.GYRO_SCALE)     # rad/s per count
MAG_SCALE_UT = float(schema.MAG_SCALE) * 1e6   # uT per count


def _q(x, n):
    return int(round(x * (1 << n)))


def pipeline_options(options=None):
    """The float reference's PipelineOptions the board settings are made from (default: its
    defaults); refuses what shared/aslac does not implement, naming the option."""
    from host.reference.pipeline import PipelineOptions
    po = options if options is not None else PipelineOptions()
    unsupported = []
    if po.bias_mode not in ("window", "state"):
        unsupported.append("bias_mode %r (only 'state' and the paper's 'window')" % po.bias_mode)
    if po.smooth:
        unsupported.append("smooth (the RTS smoother is offline-only)")
    if po.wobble_weighting:
        unsupported.append("wobble_weighting")
    if po.sensor_delay_s:
        unsupported.append("sensor_delay_s")
    if po.fix_window_n:
        unsupported.append("fix_window_n (windowed fixes; the float reference only, so far)")
    if po.bias_frame not in ("world", "pelvis"):
        unsupported.append("bias_frame %r (only 'world' and 'pelvis')" % (po.bias_frame,))
    if po.chain_heading and po.chain_reference != "pelvis":
        unsupported.append("chain_reference %r (only 'pelvis')" % po.chain_reference)
    if unsupported:
        raise ValueError("shared/aslac does not implement: " + "; ".join(unsupported))
    return po


def _heading_kf_values(op):
    """The heading filter's settings (shared.aslac.heading units) from OrientationParams."""
    t16 = 65536.0 / (2.0 * math.pi)            # turn16 per rad
    per_mus = (1 << 20) / 1e6                  # seconds per 2^20 us
    ang = lambda deg: math.radians(deg) * t16                  # noqa: E731  turn16
    rate = lambda dps: math.radians(dps) * t16 * per_mus       # noqa: E731  turn16 / 2^20 us
    return {
        "heading_kf": 1 if op.heading_kf else 0,
        "hk_period_us": int(round(op.heading_kf_period_s * 1e6)),
        "hk_adapt_us": int(round(op.mag_adapt_s * 1e6)),
        "hk_e2_init": int(round(ang(op.mag_sigma_init_deg) ** 2)),
        "hk_rmin_p": int(round(ang(op.mag_sigma_min_deg) ** 2 * 16)),
        "hk_rmax_p": int(round(ang(op.mag_sigma_max_deg) ** 2 * 16)),
        "hk_p0_p": int(round(ang(op.heading_p0_deg) ** 2 * 16)),
        "hk_prec_p": int(round(ang(op.heading_recover_deg) ** 2 * 16)),
        "hk_b0_p": int(round(rate(op.heading_bias0_dps) ** 2 * 4096)),
        "hk_bvar_max_p": int(round(rate(op.heading_bias_sigma_max_dps) ** 2 * 4096)),
        "hk_bmax_t28": int(round(rate(op.heading_bias_max_dps) * 4096)),
        "hk_q00_q24_us": min(1023, int(round(ang(op.heading_rw_deg_sqrt_s) ** 2 * 16 / 1e6
                                             * (1 << 24)))),
        "hk_q11_q24_us": min(1023, int(round(rate(op.heading_bias_rw_dps_sqrt_s) ** 2 * 4096
                                             / 1e6 * (1 << 24)))),
    }


def settings_values(rate_hz=100.0, options=None):
    """shared.aslac.settings values for a sample rate, from the float reference's defaults or
    the given PipelineOptions (e.g. PipelineOptions(**pipeline.PAPER) for the paper's method)."""
    from host.reference.contact import ContactParams
    from host.reference import kinematics
    from host.reference.kinematics import KinematicNoise
    from host.reference.orientation_filter import _butter2
    from host.reference.velocity import FilterParams
    if not rate_hz > 0:
        raise ValueError("settings_values: rate_hz must be > 0, got %r" % (rate_hz,))
    po = pipeline_options(options)
    op, cp = po.orientation_params("thigh"), ContactParams()   # thigh and shank's settings
    fp = po.filter or FilterParams(bias_mode=po.bias_mode, huber_sigma=po.huber_sigma)
    kn = KinematicNoise()
    from host.reference.error_state import ErrorStateParams
    es = po.error_state_params or ErrorStateParams()
    nominal_us = 1e6 / rate_hz

    def lp(tau):
        b0, b1, b2, a1, a2 = _butter2(tau, rate_hz)
        return _q(1.0 + a1 + a2, 30), _q(1.0 - a2, 30)

    lpa, lpb = lp(op.tau_acc_s)
    lfa, lfb = lp(op.tau_acc_recover_s)
    op_pelvis = po.orientation_params("pelvis")       # its low-pass and its gap rule
    lppa, lppb = lp(op_pelvis.tau_acc_s)
    c4 = 16.0
    v = {
        "rate_hz": int(round(rate_hz)), "nominal_us": int(round(nominal_us)),
        "lp_a_q30": lpa, "lp_b_q30": lpb, "lpf_a_q30": lfa, "lpf_b_q30": lfb,
        "tau_mag_us": int(op.tau_mag_s * 1e6), "tau_mag_recover_us": int(op.tau_mag_recover_s * 1e6),
        "rest_tau_us": int(op.rest_tau_s * 1e6), "rest_min_us": int(op.rest_min_s * 1e6),
        "rest_gyr_dev2_c4": int(round((op.rest_gyr_dev_rad_s / GYRO_SCALE * c4) ** 2)),
        "rest_acc_dev2_c4": int(round((op.rest_acc_dev_m_s2 / ACC_SCALE * c4) ** 2)),
        "rest_lim2_c4": int(round(((op.bias_max_rad_s + op.rest_gyr_dev_rad_s) / GYRO_SCALE * c4) ** 2)),
        "bias_var0_q40": _q(op.bias_sigma_init_rad_s ** 2, 40),
        "bias_drift_q40_s": _q(op.bias_drift_rad_s_per_sqrt_s ** 2, 40),
        "gyr_noise_var_q40": _q(op.gyr_noise_rad_s ** 2, 40),
        "bias_max_q26": _q(op.bias_max_rad_s, 26),
        "rest_window_us": int(round(op.rest_window_s * 1e6)),
        "rest_sway_q14_us": int(round(op.rest_sway_rad * 16384 * 1e6)),
        "motion_gain_q30": _q(1.0 / (4.0 * op.tau_bias_motion_s), 30) if op.tau_bias_motion_s > 0 else 0,
        "motion_max_rate2_q10": int(round((op.motion_bias_max_rate_rad_s * 1024) ** 2)),
        "mag_norm_tol_q15": _q(op.mag_norm_tol, 15),
        "mag_dip_tol_t16": int(round(op.mag_dip_tol_deg / 360.0 * 65536)),
        "mag_learn_us": int(op.mag_learn_s * 1e6), "mag_relearn_us": int(op.mag_relearn_s * 1e6),
        "mag_min_h_q15": _q(op.mag_min_horizontal, 15),
        "gyr_sat_c": int(math.ceil(op.gyr_range_rad_s / GYRO_SCALE)),
        "acc_sat_c": int(math.ceil(op.acc_range_m_s2 / ACC_SCALE)),
        "frozen_us": int(op.frozen_s * 1e6), "gap_us": int(op.gap_factor * nominal_us),
        "gap_reset_us": int(op.gap_reset_s * 1e6),
        "recover_q30": _q(math.radians(op.recover_deg), 30), "recover_us": int(op.recover_s * 1e6),
        "recover_mag_us": int(getattr(op, "recover_mag_s", op.recover_s) * 1e6),
        "init_mean_us": int(round(getattr(op, "init_mean_s", 0.0) * 1e6)),
        "smooth_tau_us": int(cp.smooth_tau_s * 1e6), "on_q15": _q(cp.on_frac, 15),
        "off_q15": _q(cp.off_frac, 15), "min_range_c": int(round(cp.min_range * 65535)),
        "fsr_frozen_us": int(round(cp.frozen_s * 1e6)),
        "hallux_on_q15": _q(cp.hallux_on_frac, 15),
        "init_range_c": int(round(cp.init_range * 65535)),
        "baseline_tau_us": int(cp.baseline_tau_s * 1e6), "loaded_tau_us": int(cp.loaded_tau_s * 1e6),
        "flat_min_us": int(round(cp.flat_min_s * 1e6)), "stuck_us": int(round(cp.stuck_s * 1e6)),
        "fsr_sat_c": int(math.ceil(cp.saturation * 65535)),
        "q_acc_q8_s": int(round(fp.accel_noise_m_s2 ** 2 * 0.01 * 1e6 * 256)),
        "pbb_q8": int(round(fp.bias_window_sigma_m_s2 ** 2 * 1e6 * 256)),
        "v0_var_q8": int(round(fp.v0_sigma_m_s ** 2 * 1e6 * 256)),
        "window": fp.window, "swing_min_us": int(round(fp.swing_min_s * 1e6)),
        "swing_max_us": int(round(fp.swing_max_s * 1e6)), "bmax_um_s2": int(fp.bias_max_m_s2 * 1e6),
        "gate_q8": int(round(fp.gate_sigma ** 2 * 3 * 256)), "regate_us": int(fp.regate_s * 1e6),
        "regate_count": int(getattr(fp, "regate_count", 1 << 20)),
        "moving_var_q8": min((1 << 29) - 1, int(round(
            max(po.moving_start_sigma_m_s, fp.v0_sigma_m_s) ** 2 * 1e6 * 256))),
        "bad_accel_mm_s2": int(round(po.bad_accel_m_s2 * 1000)),
        "still_q20": int(round((po.still_rad_s * 1024) ** 2)),
        "still_leg_q20": int(round((po.still_leg_rad_s * 1024) ** 2))
        if po.still_leg_rad_s and po.still_fix_s else 0,
        "still_leg_var_q8": int(round(po.still_leg_sigma_m_s ** 2 * 1e6 * 256)),
        "progression_us": int(round(cp.progression_s * 1e6)),
        "prog_min_stance_us": int(round(cp.progression_min_stance_s * 1e6)),
        "ankle_still_mm_s2": int(round(po.ankle_still_m_s2 * 1000)) if po.ankle_still_m_s2 else 0,
        "ankle_tau_us": int(round(kinematics.ANKLE_TAU_S * 1e6)),
        "sg2_q38": _q(kn.gyro_rad_s ** 2, 38), "so2_q38": _q(kn.orientation_rad ** 2, 38),
        "model_var_q8": int(round(kn.model_m_s ** 2 * 1e6 * 256)),
        "chain_var_mm2": int(round((0.01 * 1000) ** 2)),
        "dead_reckoning_us": int(po.dead_reckoning_s * 1e6),
        "static_is_fix": 1 if po.static_is_fix else 0, "even_ground": 1 if po.even_ground else 0,
        "state_every": max(1, int(round(rate_hz / 50.0))),
        "bias_state": 1 if fp.bias_mode == "state" else 0,
        "pbb0_q8": int(round(fp.bias_init_m_s2 ** 2 * 1e6 * 256)),
        "q_bias_q8_s": int(round(fp.bias_rw_m_s2_sqrt_s ** 2 * 1e6 * 256)),
        "chain_heading": 1 if po.chain_heading else 0,
        "chain_tau_us": int(round(po.chain_heading_tau_s * 1e6)),
        "lpp_a_q30": lppa, "lpp_b_q30": lppb,
        "still_fix_n": max(1, int(round(po.still_fix_s * rate_hz))) if po.still_fix_s else 0,
        "bias_frame": 1 if po.bias_frame == "pelvis" else 0,
        # 0 off, 1 on, 2 "auto": on with the default bias settings when the calibration's
        # static start is >= 1 s (decided in Aslac.__init__, as PipelineOptions.use_error_state)
        "error_state": (2 if po.bias_mode == "state" and po.bias_frame == "world" else 0)
        if po.error_state == "auto" else (1 if po.error_state else 0),
        "es_min_static_us": int(round(po.error_state_min_static_s * 1e6)),
        # error_state.py covariance units: phi 2^-15 rad, b 1.25e-4 m/s^2, Q4
        "att_var0_p": int(round((es.att_init_rad * 32768.0) ** 2 * 16)),
        "off_var0_p": int(round((fp.bias_init_m_s2 / 1.25e-4) ** 2 * 16)),
        "q_att_p_s": int(round((es.att_rw_rad_sqrt_s * 32768.0) ** 2 * 16)),
        "q_off_p_s": int(round((es.offset_rw_m_s2_sqrt_s / 1.25e-4) ** 2 * 16)),
        "att_max_q20": int(round(es.att_max_rad * (1 << 20))),
        "fix_noise_n": int(es.fix_noise_n),
        "fix_noise_max_q8": int(round(es.fix_noise_max * 256)),
        "swing_c": (1 << 30) - 1 if cp.swing_rad_s is None else
        int(math.floor(cp.swing_rad_s / GYRO_SCALE)),
        "short_gap_us": int(round(op.short_gap_s * 1e6)),
        "gap_trap_us": int(round(po.gap_trapezoid_s * 1e6)) if po.gap_trapezoid_s else 0,
        "pelvis_spread_q30": _q(math.radians(op_pelvis.recover_spread_deg), 30)
        if op_pelvis.recover_spread_deg else 0,
        "huber_q8": int(round(getattr(fp, "huber_sigma", 0.0) * 256)),
    }
    v.update(_heading_kf_values(op))
    missing = [f for f in fset.FIELDS if f not in v]
    if missing:
        raise AssertionError("settings_values: no value for %s" % missing)
    return [v[f] for f in fset.FIELDS]


def _t28(rad):
    x = int(round(rad / (2 * math.pi) * (1 << 28)))
    return ((x + (1 << 27)) & ((1 << 28) - 1)) - (1 << 27)


def hard_iron_ut(rec, seg, static, t):
    """The float reference's hard-iron estimate (uT, sensor axes) at the end of the recording,
    or zeros when its orientation filter has none (a user's magnetometer calibration)."""
    from host.reference.orientation_filter import OrientationFilter
    from host.reference.orientation_params import OrientationParams
    p = OrientationParams()
    if not getattr(p, "hard_iron", False):
        return np.zeros(3)
    f = OrientationFilter(p, float(rec.meta["rate_hz"]))
    d = rec.imu[seg]
    acc, gyr, mag = d["acc"].tolist(), d["gyr"].tolist(), d["mag"].tolist()
    tl, st = np.asarray(t, float).tolist(), np.asarray(static, bool).tolist()
    for k in range(len(tl)):
        f.update(tl[k], acc[k], gyr[k], mag[k], st[k])
    hi = getattr(f, "hard_iron", None)
    return np.zeros(3) if hi is None else np.asarray(hi.b, float)


class _Rot:
    def __init__(self, R):
        self.R = R


def board_heading_offsets(rec, mounts, hard, static, cal_params, settings=None):
    """Common heading (rad per segment) of the board's own orientation filters, as the float
    reference's calibration computes it from its own: the fixed-point filters (heading offset 0)
    run over the recording on the host, then host.reference.calibration's flexion-axis rule.
    settings: shared.aslac.settings values (default: settings_values at the recording's rate)."""
    from host.reference import calibration
    from host.engines import counts as cnt
    from shared.aslac.orientation import Orientation
    from shared.aslac.settings import Gains, Settings
    s = Settings(settings if settings is not None else
                 settings_values(float(rec.meta["rate_hz"])))
    raw, t_us = cnt.to_counts(rec)
    rows = raw.tolist()
    n = len(rows)
    gn = Gains()
    segs = ("pelvis", "thigh", "shank")
    fl = [Orientation(s.for_pelvis() if seg == "pelvis" else s, 0, [int(x) for x in hard[seg]])
          for seg in segs]
    R = {seg: np.empty((n, 3, 3)) for seg in segs}
    st = np.asarray(static, bool).tolist()
    for k in range(n):
        gn.update(s, s.nominal_us if k == 0 else int((t_us[k] - t_us[k - 1]) % (1 << 30)))
        for j, seg in enumerate(segs):
            fl[j].update(rows[k], 9 * j, st[k], gn, bool(rows[k][31] & (0x02, 0x08, 0x20)[j]))
            R[seg][k] = np.asarray(fl[j].m, float).reshape(3, 3) / 16384.0
    p = cal_params
    rate = float(rec.meta["rate_hz"])
    gait = {}
    for seg in segs:
        gyr = np.asarray(rec.imu[seg]["gyr"], float)
        ok = np.all(np.isfinite(gyr), axis=1)
        g = ~static & ok & (np.linalg.norm(np.where(np.isfinite(gyr), gyr, 0.0), axis=1)
                            > p.gait_min_rate_rad_s)
        idx = np.flatnonzero(g)
        if len(idx) > p.gait_window_s * rate:
            g[idx[int(p.gait_window_s * rate):]] = False
        gait[seg] = g
    return calibration._common_heading({seg: _Rot(R[seg]) for seg in segs}, mounts, static, gait,
                                       p, rate, {})


def hard_iron_fit_ut(rec, seg, options=None):
    """Hard-iron offset (uT, sensor axes) of one magnetometer as the float pipeline subtracts
    it: fitted over the recording (host.reference.magcal) when options.mag_hard_iron (the
    default), else the orientation filter's online estimate (zero unless switched on)."""
    po = pipeline_options(options)
    mag = rec.imu[seg]["mag"]
    if po.mag_hard_iron and mag is not None:
        from host.reference.magcal import fit_hard_iron
        return np.asarray(fit_hard_iron(mag)[0], float)
    t = np.asarray(rec.t, float)
    static = (t - t[0]) < float(rec.meta.get("static_s", 0.0))
    return hard_iron_ut(rec, seg, static, t)


def float_orientation(rec, hard_ut, options=None):
    """The float reference's orientation per IMU as pipeline.run computes it for `options`
    (hard iron subtracted, the pelvis's inclination time constant): the user's calibration
    step refines the mounts from these."""
    from host.reference import orientation
    po = pipeline_options(options)
    t = np.asarray(rec.t, float)
    rate = float(rec.meta["rate_hz"])
    static = (t - t[0]) < float(rec.meta.get("static_s", 0.0))
    out = {}
    for seg in ("pelvis", "thigh", "shank"):
        d = rec.imu[seg]
        mag = d["mag"]
        if po.mag_hard_iron and mag is not None:
            mag = np.asarray(mag, float) - hard_ut[seg]
        out[seg] = orientation.estimate_orientation(d["acc"], d["gyr"], mag, rate,
                                                    static_mask=static, t=t,
                                                    params=po.orientation_params(seg))
    return out


def calibration_values(rec, orient=None, cal=None, options=None):
    """shared.aslac.calibration values for a (right-leg) recording.

    orient/cal: the float reference's orientation results and Calibration, computed here when
    not given (host.reference.orientation / calibration, the user's calibration step, with the
    magnetometer hard iron and pelvis time constant of `options`, as pipeline.run)."""
    from host.reference import calibration
    t = np.asarray(rec.t, float)
    static_s = float(rec.meta.get("static_s", 0.0))
    static = (t - t[0]) < static_s
    segs = ("pelvis", "thigh", "shank")
    hard_ut = {seg: hard_iron_fit_ut(rec, seg, options) for seg in segs}
    if orient is None:
        orient = float_orientation(rec, hard_ut, options)
    if cal is None:
        cal = calibration.calibrate(rec, orient)
    M = {seg: np.asarray(cal.mount[seg], float) for seg in segs}
    hard = {seg: np.round(hard_ut[seg] / MAG_SCALE_UT).astype(int) for seg in segs}
    heading = board_heading_offsets(rec, M, hard, static, cal.params,
                                    settings_values(float(rec.meta["rate_hz"]), options))
    L = cal.lengths
    sig = cal.lengths_sigma
    thigh_z = M["thigh"][2] * float(L["thigh_length_m"]) * 1e6
    shank_z = M["shank"][2] * float(L["shank_length_m"]) * 1e6
    hip = M["pelvis"].T @ np.asarray(L["pelvis_to_hip_m"], float) * 1e6
    off = M["pelvis"].T @ np.asarray(cal.imu_offset_m["pelvis"], float) * 1e6
    shank_ank = M["shank"].T @ (np.asarray(cal.imu_offset_m["shank"], float)
                                + np.array([0.0, 0.0, float(L["shank_length_m"])])) * 1e6
    g = 9.81
    acc = np.asarray(rec.imu["pelvis"]["acc"], float)
    ok = static & np.all(np.isfinite(acc), axis=1)
    if static.sum() >= max(10, int(0.5 * float(rec.meta["rate_hz"]))) and ok.sum() >= 10:
        g = float(np.mean(np.linalg.norm(acc[ok], axis=1)))
    v = {"heading_pelvis_t28": _t28(heading["pelvis"]),
         "heading_thigh_t28": _t28(heading["thigh"]),
         "heading_shank_t28": _t28(heading["shank"]),
         "g_um_s2": int(round(g * 1e6)), "static_us": int(round(static_s * 1e6)),
         "klen_thigh_q30": _q(float(np.mean(sig["thigh_length_m"])) / float(L["thigh_length_m"]) / 1000, 30),
         "klen_shank_q30": _q(float(np.mean(sig["shank_length_m"])) / float(L["shank_length_m"]) / 1000, 30),
         "hip_sigma_mm": int(round(float(np.mean(sig["pelvis_to_hip_m"])) * 1000))}
    for seg in ("pelvis", "thigh", "shank"):
        for i, a in enumerate("xyz"):
            v["hard_%s_%s_c" % (seg, a)] = int(hard[seg][i])
    for name, vec in (("thigh_z", thigh_z), ("shank_z", shank_z), ("hip", hip), ("pelvis_off", off),
                      ("shank_ank", shank_ank)):
        for i, a in enumerate("xyz"):
            v["%s_%s_um" % (name, a)] = int(round(vec[i]))
    for seg in segs:        # segment y (flexion) axis in sensor axes: the chain heading's yaw
        for i, a in enumerate("xyz"):
            v["%s_y_%s_q14" % (seg, a)] = int(round(M[seg][1][i] * 16384))
    return [v[f] for f in fcal.FIELDS]
