"""Integer settings of the fixed-point filter and the per-step gains derived from dt.

`Settings` holds plain ints (computed on the host by host.engines.params.settings_for, or the
100 Hz defaults in DEFAULTS_100HZ); FIELDS gives their order so a host can send them as a list.
`Gains` is filled once per step from the step's dt so every module shares the same gains.
Units are in the names: _us microseconds, _q30 fraction * 2^30, _c gyro/acc/mag counts,
_c4 counts * 16, _q40 (rad/s)^2 * 2^40, _t28 angle in turns * 2^28.

Beyond-the-paper switches (appended fields; the float reference's PipelineOptions defaults):
  bias_state    1: acceleration error as a state of a per-axis 2-state (v, b) Kalman filter
                (float bias_mode "state"); 0: the paper's eq. 10-12 window estimate
  chain_heading 1: thigh and shank headings follow the pelvis's through the leg chain, EMA of
                their yaw difference with time constant chain_tau_us (float chain_heading)
  lpp_*_q30     the PELVIS IMU's inclination low-pass (float pelvis_tau_acc_s, 10 s); the
                paper's settings give it the same coefficients as lp_*_q30 (5 s)
  bias_frame    0: the horizontal acceleration error is a world-frame state (float
                bias_frame "world"); 1: held in the pelvis heading frame and turned with the
                pelvis y-axis heading each sample (float "pelvis"; VelocityFilter.turn)
  error_state   1: the velocity filter carries the pelvis attitude error and the vertical
                accelerometer offset as states (float error_state; error_state.py), bias_state
                and bias_frame then do not apply; 0: the per-axis VelocityFilter; 2 (default,
                float "auto"): 1 when the calibration's static start is >= es_min_static_us;
                fix_noise_n / fix_noise_max_q8: the fixes' variance scaled by their innovations
                (ErrorStateParams.fix_noise_n / fix_noise_max)
  huber_q8      eq. 13's robust weight (float FilterParams.huber_sigma, Q8; 0: the paper's
                plain update): velocity.huber_var
"""
from shared.compat import const
from shared.fx import SMALL_MAX, div, mul, rshift

_X_SMALL_Q24 = const(838861)    # 0.05 in Q24: below it the series of 1 - exp(-x) is used

FIELDS = (
    "rate_hz", "nominal_us",
    # orientation: low-pass A = a1 + a2 + 1, B = 1 - a2 of the Butterworth (Q30), tau_acc / recovery
    "lp_a_q30", "lp_b_q30", "lpf_a_q30", "lpf_b_q30",
    "tau_mag_us", "tau_mag_recover_us", "rest_tau_us", "rest_min_us",
    "rest_gyr_dev2_c4", "rest_acc_dev2_c4", "rest_lim2_c4",
    "bias_var0_q40", "bias_drift_q40_s", "gyr_noise_var_q40", "bias_max_q26",
    "motion_gain_q30", "motion_max_rate2_q10",
    "mag_norm_tol_q15", "mag_dip_tol_t16", "mag_learn_us", "mag_relearn_us", "mag_min_h_q15",
    "gyr_sat_c", "acc_sat_c", "frozen_us", "gap_us", "gap_reset_us",
    "recover_q30", "recover_us", "recover_mag_us", "init_mean_us",
    # contact (FSR counts 0..65535)
    "smooth_tau_us", "on_q15", "off_q15", "min_range_c", "init_range_c", "baseline_tau_us",
    "loaded_tau_us", "stuck_us", "flat_min_us", "fsr_sat_c",
    # velocity filter (window mode, eq. 8-13)
    "q_acc_q8_s", "pbb_q8", "v0_var_q8", "window", "swing_min_us", "swing_max_us", "bmax_um_s2",
    "gate_q8", "regate_us", "regate_count", "moving_var_q8", "bad_accel_mm_s2", "still_q20",
    # kinematic noise (eq. 6-7)
    "sg2_q38", "so2_q38", "model_var_q8",
    # position
    "chain_var_mm2", "dead_reckoning_us",
    # pipeline switches (0/1) and the state packet decimation
    "static_is_fix", "even_ground", "state_every",
    # beyond the paper (appended): bias as a state (initial variance, random walk), chain
    # heading (switch, time constant), pelvis inclination low-pass
    "bias_state", "pbb0_q8", "q_bias_q8_s", "chain_heading", "chain_tau_us",
    "lpp_a_q30", "lpp_b_q30",
    # standing still at any time is a fix after this many samples (0: off; beyond the paper)
    "still_fix_n",
    # horizontal acceleration error kept in 0: the world frame, 1: the pelvis heading frame
    "bias_frame",
    # 1: the 7-state filter with the pelvis attitude error (shared/aslac/error_state.py; its
    # covariance units there): initial variances, random walks per second, attitude clamp
    "error_state", "att_var0_p", "off_var0_p", "q_att_p_s", "q_off_p_s", "att_max_q20",
    "es_min_static_us", "fix_noise_n", "fix_noise_max_q8",
    # contact: a shank gyro axis above this many counts is a swing (an FSR offset is learnt then)
    "swing_c",
    # orientation: a gap up to this long is integrated through (no recovery)
    "short_gap_us",
    # eq. 13: a fix axis beyond this many sigma (Q8) of its innovation is Huber-weighted (0: off)
    "huber_q8",
    # orientation heading as a Kalman filter (1; 0: first-order tau_mag): period of the field's
    # update, its mean-square time constant and start, variance clamps, priors and caps, bias
    # clamp, process noise per us (Q24; at most 1023); units in shared.aslac.heading
    "heading_kf", "hk_period_us", "hk_adapt_us", "hk_e2_init", "hk_rmin_p", "hk_rmax_p",
    "hk_p0_p", "hk_prec_p", "hk_b0_p", "hk_bvar_max_p", "hk_bmax_t28", "hk_q00_q24_us",
    "hk_q11_q24_us",
    # orientation: the bias at rest from the mean over a rest of up to this many us (0: sample
    # by sample) against the wearer's own sway angle, rad Q14 * 1e6 (orientation.py)
    "rest_window_us", "rest_sway_q14_us",
    # contact: identical readings of a loaded insole this long are a frozen insole (frozen_us
    # is the IMUs')
    "fsr_frozen_us",
    # contact: the hallux's load threshold, fraction of its (level - baseline) Q15 (on_q15 for
    # the others): its loaded level is its push-off peak (contact.py)
    "hallux_on_q15",
    # the thigh and shank slower than this (Q20, as still_q20) for still_fix_n samples on a
    # loaded foot is a fix whatever the pelvis does, its variance widened by still_leg_var_q8
    # ((mm/s)^2 Q8, as model_var_q8); 0: off
    "still_leg_q20", "still_leg_var_q8",
    # contact: no heel rise when the forefoot lets go less than progression_us after the heel,
    # in stances of at least prog_min_stance_us (contact.py); then a flat sample is a fix only
    # while the ankle's acceleration, low-passed over ankle_tau_us, is below ankle_still_mm_s2
    # (ankle.py; 0: off)
    "progression_us", "prog_min_stance_us", "ankle_still_mm_s2", "ankle_tau_us",
    # eq. 2 over dropped samples: the trapezoid of the gap's two end accelerations for at most
    # this long (float PipelineOptions.gap_trapezoid_s; 0: the whole gap); the pelvis
    # orientation recovers from a gap only when its trapezoid may be off by more than
    # pelvis_spread_q30 (rad Q30; 0: when it turned by more than recover_q30, as the legs)
    "gap_trap_us", "pelvis_spread_q30",
)


# The float reference's defaults at 100 Hz in FIELDS order (host.engines.params.settings_values(100)
# regenerates them; tests/test_fixed_params.py checks they agree), for a board without a host.
DEFAULTS_100HZ = (
    100, 10000, 8573, 4286389, 212619, 21261513, 30000000, 2000000, 500000, 1500000, 208980,
    2794467, 2560000, 83732599, 33493, 83732599, 5856353, 4473924, 4194304, 3277, 1456, 2000000,
    20000000, 3277, 28429, 32623, 250000, 15000, 500000, 37480660, 4000000, 10000000, 1000000, 5000,
    8192, 1966, 1966, 9830, 2000000, 20000000, 1500000, 40000, 65208, 230400, 640000, 640000, 4,
    150000, 3000000, 1000000, 27648, 1000000, 5, 536870911, 50000, 94372, 109951163, 109951163,
    230400, 100, 2000000, 1, 1, 2, 1, 10240000, 102400, 1, 2000000, 2145, 2145338, 25, 0, 2,
    42949673, 40960000, 154619, 25600, 209715, 1000000, 50, 4096, 2046, 100000, 512, 1, 1000000,
    3000000, 828504, 530243, 477218588, 2120972, 53024288, 59700, 5970004, 390937, 890, 225,
    20000000, 42893212, 1000000, 3932, 262144, 1440000, 30000, 150000, 2000, 30000, 100000,
    56220990,
)


class Settings:
    """All settings as ints; attribute names are FIELDS. spread_q30 (not a field): the gap
    recovery rule of the orientation filters reading this copy, 0 (the rotation over the gap)
    except in for_pelvis's copy (pelvis_spread_q30)."""

    def __init__(self, values=DEFAULTS_100HZ):
        if len(values) != len(FIELDS):
            raise ValueError("Settings: %d values given, %d fields (%s ...)"
                             % (len(values), len(FIELDS), FIELDS[0]))
        for i in range(len(FIELDS)):
            v = values[i]
            if not isinstance(v, int) or v > SMALL_MAX or v < -SMALL_MAX:
                raise ValueError("Settings.%s = %r is not an int inside +-(2^30-1)" % (FIELDS[i], v))
            setattr(self, FIELDS[i], v)
        self.spread_q30 = 0

    def values(self):
        return [getattr(self, f) for f in FIELDS]

    def for_pelvis(self):
        """A copy with the pelvis IMU's inclination low-pass (lpp_*) as lp_* and its gap
        recovery rule (pelvis_spread_q30 as spread_q30), made once at start-up: the pelvis
        Orientation reads its coefficients from it."""
        v = self.values()
        v[FIELDS.index("lp_a_q30")] = self.lpp_a_q30
        v[FIELDS.index("lp_b_q30")] = self.lpp_b_q30
        p = Settings(v)
        p.spread_q30 = self.pelvis_spread_q30
        return p


def lp_gain_q30(dt_us, tau_us):
    """1 - exp(-dt / tau) in Q30 (saturated just below 1.0) for dt_us >= 0, tau_us > 0.

    Below x = dt/tau = 0.05 the series x (1 - x/2 + x^2/6) of the float reference is used;
    above, exp(-x) = exp(-x / 2^m)^(2^m) from the series on x / 2^m < 0.05 (squared m times)."""
    if dt_us <= 0:
        return 0
    if dt_us >= (tau_us << 4):      # x >= 16: exp(-16) = 1.1e-7, gain is 1 to Q23
        return SMALL_MAX
    x = div(dt_us, tau_us, 24)      # x in Q24, < 16 * 2^24 = 2^28
    if x < _X_SMALL_Q24:
        x = x << 6                  # Q30, < 0.05 * 2^30
        x2 = mul(x, x, 30)
        return x - rshift(x2, 1) + mul(x2, x, 30) // 6
    m = 0
    while x >= _X_SMALL_Q24:
        x = (x + 1) >> 1
        m += 1
    x = x << 6
    x2 = mul(x, x, 30)
    e = SMALL_MAX - x + rshift(x2, 1) - mul(x2, x, 30) // 6   # exp(-x) in Q30 (1.0 ~ 2^30 - 1)
    for _ in range(m):
        e = mul(e, e, 30)
    return SMALL_MAX - e


class Gains:
    """Per-step values shared by the modules: dt and the first-order gains for this dt."""

    def __init__(self):
        self.dt_us = 0
        self.dt_q30 = 0          # dt in s, Q30 (dt <= 1 s)
        self.step_q30 = 0        # what eq. 2 integrates for: dt, over a gap at most gap_trap_us
        self.gap = False
        self.gap_reset = False
        self.k_rest = 0
        self.k_mag = 0
        self.k_mag_recover = 0
        self.k_smooth = 0
        self.k_base = 0
        self.k_level = 0
        self.k_chain = 0          # chain heading EMA gain min(1, dt / tau), Q30
        self.k_hk = 0             # heading filter: the field errors' mean-square gain, Q30
        self.hk_q00 = 0           # heading filter: process noise of this step, Q24
        self.hk_q11 = 0

    def update(self, s, dt_us):
        """Fill for a step of dt_us microseconds (clamped to 0..1 s)."""
        if dt_us < 0:
            dt_us = 0
        if dt_us > 1000000:
            dt_us = 1000000
        self.gap = dt_us > s.gap_us   # dt > gap_factor * nominal
        self.gap_reset = dt_us > s.gap_reset_us
        if dt_us == self.dt_us and self.dt_q30:
            return                    # same dt as the last step (the usual case): same gains
        self.dt_us = dt_us
        self.dt_q30 = mul(dt_us, 70368744, 16)   # 2^30 / 1e6 = 1073.74 = 70368744 / 2^16
        cap = s.gap_trap_us if s.gap_trap_us > s.nominal_us else s.nominal_us
        if self.gap and s.gap_trap_us > 0 and dt_us > cap:
            self.step_q30 = mul(cap, 70368744, 16)
        else:
            self.step_q30 = self.dt_q30
        self.k_rest = lp_gain_q30(dt_us, s.rest_tau_us)
        self.k_mag = lp_gain_q30(dt_us, s.tau_mag_us)
        self.k_mag_recover = lp_gain_q30(dt_us, s.tau_mag_recover_us)
        self.k_smooth = lp_gain_q30(dt_us, s.smooth_tau_us)
        self.k_base = lp_gain_q30(dt_us, s.baseline_tau_us)
        self.k_level = lp_gain_q30(dt_us, s.loaded_tau_us)
        self.k_hk = lp_gain_q30(dt_us, s.hk_adapt_us) if s.hk_adapt_us > 0 else SMALL_MAX
        q = s.hk_q00_q24_us                        # at most 1023: q * dt <= 1023 * 10^6 < 2^30
        self.hk_q00 = (q if q < 1024 else 1023) * dt_us
        q = s.hk_q11_q24_us
        self.hk_q11 = (q if q < 1024 else 1023) * dt_us
        # the float reference's chain EMA uses the linear gain min(1, dt / tau) (pipeline._ema)
        if s.chain_tau_us <= dt_us:
            self.k_chain = SMALL_MAX
        else:
            self.k_chain = div(dt_us, s.chain_tau_us, 30)
