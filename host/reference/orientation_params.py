"""Settings of the orientation filter (host/reference/orientation_filter.py), with documented defaults.

The accelerometer low-pass follows the argument of the VQF paper (Laidig & Seel 2023): in the
gyro-integrated frame, long enough to average the translational acceleration of walking and
running out of the gravity estimate, short enough to track gyro drift. Both time constants are
longer than VQF's (tau_acc_s, tau_mag_s: measured reasons there). Thresholds are physical
quantities a user could set.
"""
import math
from dataclasses import dataclass

# flag bits of OrientationResult.flags (per sample)
ACC_REJECTED = 1     # accelerometer not used for inclination (impact, saturation, frozen, invalid)
MAG_REJECTED = 2     # magnetometer not used for heading (disturbed field, missing, invalid)
REST = 4             # sensor at rest: gyro bias re-estimated
SATURATED = 8        # an accelerometer or gyro axis at its range limit
FROZEN = 16          # identical readings for frozen_s: sensor stuck, orientation held
GAP = 32             # missing samples before this one (t step > gap_factor / rate_hz)
BAD_INPUT = 64       # NaN / inf in the accelerometer or gyro sample: orientation held
RECOVERING = 128     # inclination being re-found after the rotation was lost (gyro saturated,
                     # frozen or gap longer than gap_reset_s): not yet trustworthy

FLAG_NAMES = {ACC_REJECTED: "ACC_REJECTED", MAG_REJECTED: "MAG_REJECTED", REST: "REST",
              SATURATED: "SATURATED", FROZEN: "FROZEN", GAP: "GAP", BAD_INPUT: "BAD_INPUT",
              RECOVERING: "RECOVERING"}


@dataclass
class OrientationParams:
    """Settings of the orientation filter. Units are in the names."""
    g_m_s2: float = 9.81
    # inclination: 2nd-order Butterworth low-pass of the specific force in the gyro-integrated
    # frame with this time constant; its output is aligned with world z every sample. 5 s rather
    # than VQF's 3 s: body-worn in gait, turns and speed changes put more low-frequency
    # acceleration in than a hand-held box, and the gyro bias is known from the static start.
    # Inclination RMS deg (pelvis/thigh/shank) 3 s -> 5 s: sim loop 0.68/1.36/2.04 ->
    # 0.47/1.19/1.91, jumpwalk 1.36/1.27/1.29 -> 1.06/1.33/0.95, jog 1.60/2.20/2.51 ->
    # 1.27/1.13/2.33, stopgo 1.45/1.61/2.15 -> 0.89/1.06/1.90; BROAD 09 0.85 -> 0.86, 16 0.48
    # -> 0.45 (8-12 s help jog/jumps further but start to lose on BROAD and the shank).
    tau_acc_s: float = 5.0
    # accelerometer rejection: | |f| - g | above this (impacts) -> sample not fed to the low-pass
    # (it holds; the gyro carries the inclination through). OFF by default (None): the low-pass in
    # the gyro frame averages translation out only if every sample is in the average; dropping
    # the large ones biases it. Measured on BROAD trial 16 (fast translation): 0.63 deg RMS with
    # no rejection, 18-30 deg with 20-50 m/s^2 thresholds. A saturated accelerometer sample is
    # always rejected (flagged SATURATED): it says only that the force exceeded the range, and
    # every axis pinned at 16 g adds ~27 g of a wrong direction to the average (a 0.3 s knock fed
    # to the 1 s recovery low-pass tilted the pelvis by tens of degrees). Frozen / NaN: rejected.
    acc_reject_m_s2: float = None
    # heading: first-order correction of the heading offset towards the magnetometer heading.
    # 30 s rather than VQF's 9 s: with the bias learnt in the static start the gyro heading drifts
    # ~0.01 deg/s, while the field indoors and near the body is disturbed. Heading RMS deg
    # (pelvis, thigh, shank), 9 s -> 30 s: sim loop 14.1/12.6/8.2 -> 8.3/7.6/8.5, jog
    # 0.4/7.9/1.1 -> 0.4/4.2/0.6, stopgo 1.9/1.2/2.8 -> 1.7/0.6/1.4; BROAD total 09 1.41 ->
    # 1.17, 16 0.63 -> 0.87.
    tau_mag_s: float = 30.0
    # heading as a 2-state Kalman filter (offset delta and the gyro's residual rate bias about
    # the vertical, which turns the gyro heading by b t), instead of the first-order step of
    # tau_mag_s (kept for recovery and with heading_kf False, the paper's settings). The
    # magnetometer enters once per heading_kf_period_s as the mean of that period's heading
    # errors (its error is correlated over a second or so: the field near the body and the
    # route's disturbers change as the wearer moves, not sample by sample); its variance is
    # learnt from the recent spread of those errors (mean square over mag_adapt_s, between
    # mag_sigma_min_deg and mag_sigma_max_deg): a clean calibrated field is followed closely, a
    # field with a residual hard iron (a heading error that changes with the heading) or beside
    # steel is followed slowly while the gyro holds the heading. The gyro side: heading random
    # walk heading_rw_deg_sqrt_s (rate noise 3.8 mdps/sqrt(Hz), rounded up), residual bias
    # heading_bias0_dps after the static start, its random walk heading_bias_rw_dps_sqrt_s
    # (warm-up drift, 0.01 dps/degC). Heading RMS deg, pelvis / thigh / shank, first-order ->
    # this filter: jog seeds 1-3 0.68/0.46/0.36 -> 0.93/0.78/1.09, 2.20/1.12/6.87 ->
    # 0.56/1.04/0.77, 0.51/3.27/0.93 -> 0.71/0.64/0.80; loop 0.47/1.28/1.09 -> 0.47/1.11/0.67;
    # jumpwalk 2.45/6.04/4.32 -> 2.66/2.55/2.63; BROAD 09 / 16 0.81 / 0.71 -> 0.76 / 0.44
    # (docs/float-reference-changes.md section 14).
    heading_kf: bool = True
    heading_kf_period_s: float = 1.0
    mag_adapt_s: float = 3.0
    mag_sigma_init_deg: float = 5.0
    mag_sigma_min_deg: float = 1.0
    mag_sigma_max_deg: float = 30.0
    heading_rw_deg_sqrt_s: float = 0.01
    heading_bias0_dps: float = 0.02
    heading_bias_rw_dps_sqrt_s: float = 0.0003
    heading_bias_max_dps: float = 0.5        # the bias estimate is clipped to this
    heading_p0_deg: float = 2.0              # offset 1-sigma after the first field sample
    heading_recover_deg: float = 10.0        # ... after a recovery or a snap; also its cap
    heading_bias_sigma_max_dps: float = 0.2  # cap of the bias 1-sigma (no field for long)
    # magnetometer disturbance rejection against the reference learnt in the static period
    mag_norm_tol: float = 0.10           # relative field-norm deviation allowed
    mag_dip_tol_deg: float = 8.0         # dip-angle deviation allowed
    mag_learn_s: float = 2.0             # reference learning time when no static_mask is given
    mag_relearn_s: float = 20.0          # a new field stable this long becomes the reference
    mag_min_horizontal: float = 0.1      # horizontal part of the field / norm needed for heading
    # hard iron (magnetometer offset) estimated online from gyro-predicted field rotation
    # (orientation_hardiron.py); the reference norm/dip is recomputed with each new estimate and
    # the heading re-converges fast. EXPERIMENTAL, OFF by default: exact on synthetic data, but
    # heading RMS deg (pelvis/thigh/shank) got worse on most realistic runs: sim jog
    # 0.4/4.2/0.6 -> 5.9/9.7/9.2, stopgo 1.4/0.6/1.4 -> 9.7/8.9/12.3, BROAD 09 total 1.17 -> 5.67
    # (its magnetometer is already calibrated); only the sim loop improved (8.3/7.2/7.8 ->
    # 5.1/2.9/8.0). Suspected: magnetometer vs gyro timing (a 10 ms skew at 5 rad/s looks like
    # 2.5 uT of offset) and soft iron, neither modelled.
    hard_iron: bool = False
    hard_iron_step_s: float = 0.1        # sample pairs this far apart feed the estimator
    hard_iron_sigma0_ut: float = 15.0    # prior 1-sigma per axis
    hard_iron_noise_ut: float = 1.5      # per-sample field noise incl. soft iron, gradients
    # rest detection (gyro bias re-estimation): deviations from a low-pass of time constant
    # rest_tau_s below these thresholds for rest_min_s
    rest_tau_s: float = 0.5
    rest_gyr_dev_rad_s: float = math.radians(2.0)
    rest_acc_dev_m_s2: float = 0.5
    rest_min_s: float = 1.5
    # gyro bias: scalar-covariance Kalman filter (state b (3), covariance p*I3)
    bias_sigma_init_rad_s: float = math.radians(0.5)    # prior 1-sigma without a static start
    bias_drift_rad_s_per_sqrt_s: float = math.radians(0.01)   # random-walk density of the bias
    gyr_noise_rad_s: float = math.radians(0.5)          # per-sample gyro noise seen at rest
    bias_max_rad_s: float = math.radians(5.0)           # estimates are clipped to this
    # gyro bias at rest: the mean rate over the whole rest so far is ONE measurement of the bias
    # (from the bias the rest began with), of variance gyr_noise^2 / n + (rest_sway_rad / T)^2:
    # a standing body sways and settles within a small angle, so T seconds of it hold up to
    # rest_sway_rad / T of its own mean rate. 0.15 deg: the 1 s means of the real static starts
    # of neura and ipol-gait are 0.02-0.17 deg/s per axis (one ipol wearer up to 0.76; the
    # simulator's standing 0.2-0.6). Sample by sample, as before, a 0.73 s rest after a stop in
    # which the body settled at 1.3 deg/s moved the pelvis bias by 0.46 deg/s (simulator stop-go
    # seed 4: its heading drifted 15 deg), and a swaying 0.3 s static start gave a 4 deg/s bias
    # (marpino-walk). A rest longer than rest_window_s continues as a new measurement from where
    # it got to. rest_window_s = 0: every sample one measurement of noise gyr_noise_rad_s.
    rest_window_s: float = 20.0
    rest_sway_rad: float = math.radians(0.15)
    # bias in motion: integral action on the inclination correction, time constant (0 = off),
    # only while the rate is below motion_bias_max_rate_rad_s (gyro scale errors dominate above)
    tau_bias_motion_s: float = 60.0
    motion_bias_max_rate_rad_s: float = 2.0
    # bad input
    gyr_range_rad_s: float = math.radians(2000.0) * 0.995   # |axis| at or above = saturated
    acc_range_m_s2: float = 16 * 9.80665 * 0.995
    frozen_s: float = 0.25               # identical 6-axis readings this long = frozen sensor
    gap_factor: float = 1.5              # t step above gap_factor / rate_hz = missing samples
    gap_reset_s: float = 0.5             # gaps longer than this re-initialise inclination/heading
    # recovery after an interruption (a gap over which the attitude may have moved more than
    # recover_deg, a frozen or invalid stretch, gyro saturation): for recover_s the low-pass and
    # heading run with the short time constants below, and motion bias estimation pauses
    # (the heading for recover_mag_s, outlasting the inclination so it is fixed with a good tilt;
    # tau_acc_recover_s 1 s: shorter lets gait acceleration into the tilt, ~3-4 deg)
    # start without a standing period, and restart after a long gap (gap_reset_s): the
    # inclination comes from the running MEAN of the specific force in the gyro frame over the
    # first init_mean_s (gravity dominates the mean of human motion: a pelvis velocity change
    # of 0.2 m/s over 1 s tilts it by ~1 deg, while a single mid-stride sample can be 30-90 deg
    # off), then the low-pass continues from that mean with the recovery time constants.
    # Before: a single sample started the low-pass (5 s, or 1 s after a gap).
    # A saturated gyro (the clipped rate is still integrated: a lower bound with the right sign)
    # or a frozen stretch longer than gap_reset_s loses the rotation: the inclination restarts
    # from the mean the same way (flag RECOVERING until it is done) and, after gyro saturation,
    # the heading is re-set from the next accepted magnetometer sample.
    init_mean_s: float = 1.0
    recover_deg: float = 2.0
    # None: a gap longer than short_gap_s over which the sensor turned by more than recover_deg
    # is recovered from. A number (the pelvis's, PipelineOptions.pelvis_recover_spread_deg):
    # only when the trapezoid over it may be off by more than this, half the change of the rate
    # across the gap times its length, so a steady turn is integrated through. A running pelvis
    # turns 5-16 deg through a 0.1 s gap while its trapezoid is off by p90 0.7-1.2 deg (the
    # simulator), and the fast recovery let the running acceleration into its tilt; a limb's
    # rate and a glitch in a real log (RepoIMU's pendulum: 3-5 deg off with equal rates at both
    # ends) are better recovered from. docs/float-reference-changes.md section 22.
    recover_spread_deg: float = None
    short_gap_s: float = 0.1            # a gap up to this long is integrated through, never
                                        # recovered from (its trapezoid is good to a degree)
    recover_s: float = 4.0
    recover_mag_s: float = 10.0
    tau_acc_recover_s: float = 1.0
    tau_mag_recover_s: float = 2.0
