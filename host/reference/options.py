"""The float reference's options: PipelineOptions (each choice with its default and why) and
PAPER, the paper's method exactly. host.reference.pipeline re-exports both."""


class PipelineOptions:
    """Choices of the float reference. PAPER holds the paper's method exactly; the defaults add
    the beyond-paper options that measured better (tools/benchmarks/accuracy.py,
    docs/float-reference-changes.md): after a standing start the 7-state filter with the pelvis
    attitude error (error_state "auto"), otherwise the bias as a per-axis filter state; the
    magnetometer hard iron fitted over the recording; leg headings on the pelvis's through the
    chain. Wobble weighting and delay compensation are selectable.

    bias_mode: "state" (bias as a filter state, default), "window" (paper eq. 12), "none"; not
      used where the 7-state filter runs (error_state).
    smooth: offline RTS smoother (`--smooth`).
    chain_heading: keep thigh and shank headings consistent with the pelvis through the leg
      chain (beyond the paper), time constant chain_heading_tau_s.
    wobble_weighting: widen each kinematic fix by the segment rates' high-frequency roughness
      (soft tissue ringing after impacts; kinematics.rate_roughness), beyond the paper.
    bad_accel_m_s2: acceleration a saturated/frozen pelvis sample may hide (widens sigma_v);
      such samples keep the velocity instead of integrating an unknown acceleration (dropped
      samples are integrated through: pipeline.estimate).
    gap_trapezoid_s: over dropped samples the velocity changes by the trapezoid of the
      accelerations at the gap's two ends for at most this long (None: the whole gap). Beyond
      about a sixth of a running stride the ends no longer describe what lies between (the
      simulator's true change over 0.3 s is smaller than the full trapezoid's error: 0.1-0.5
      m/s horizontal against 0.1-0.8, 0.4-1.1 vertical against 0.4-2.2); the widened variance
      (pipeline.estimate) lets the next fix set the rest. docs/float-reference-changes.md
      section 22.
    sensor_delay_s: group delay of the IMUs' anti-alias filters (datasheet: a 2nd-order low-pass
      at fc delays by sqrt(2)/(2 pi fc), 9 ms at 25 Hz); the output is advanced by it.
    moving_start_sigma_m_s: initial velocity 1-sigma when the recording does not open with the
      foot flat (no static start): the first fixes then set the velocity.
    even_ground: eq. 17.  static_is_fix: the sidecar's static period counts as foot flat where
      every segment turns slower than still_rad_s (a wearer who sets off early is not frozen).
    mag_hard_iron: fit each magnetometer's hard-iron offset over the recording (magcal.py) and
      subtract it before the orientation filter (the device applies its user calibration).
    still_fix_s: beyond the paper: the wearer standing still at any time (every segment slower
      than still_rad_s for this long while an FSR is loaded) is a kinematic fix, whatever the
      FSR pattern (a wearer leaning on the forefoot, a heel sensor that reads nothing); in gait
      the thigh never stays that slow for 0.25 s. None: only foot flat and the static start.
    still_leg_rad_s, still_leg_sigma_m_s: beyond the paper, with still_fix_s: the thigh and the
      shank slower than still_leg_rad_s for still_fix_s while an FSR is loaded is a fix too,
      whatever the pelvis does (a wearer settling after a stop with the thigh still turning a
      little, turning the trunk, leaning: the leg is a nearly still column on a loaded foot, so
      the hip is nearly still and eq. 5's pelvis term carries any turn of the trunk), its
      variance widened by still_leg_sigma_m_s^2 per axis (the foot may roll on its loaded part:
      the ankle then moves up to still_leg_rad_s x ~0.15 m).
      docs/float-reference-changes.md section 19. None: off.
    ankle_still_m_s2: beyond the paper: while the insole shows no heel rise
      (contact.no_progression: its heel and forefoot let go together stance after stance, so
      `flat` covers the whole stance), a foot-flat sample is a fix only while the ankle's own
      acceleration (kinematics.ankle_acceleration, from the shank IMU) is below this. With a
      normal insole nothing changes. None: off. docs/float-reference-changes.md section 21.
    chain_reference: "pelvis" or "mean" (chain_heading's reference heading).
    pelvis_recover_spread_deg: the PELVIS orientation filter recovers from a gap only when its
      trapezoid may be off by more than this (OrientationParams.recover_spread_deg; None: when
      it turned by more than recover_deg, as the legs): a running pelvis turns steadily through
      a burst of dropped samples, and the fast recovery let the running acceleration into its
      tilt (docs/float-reference-changes.md section 22).
    pelvis_tau_acc_s: inclination low-pass time constant of the PELVIS IMU (None = the
      orientation default, 5 s, kept for thigh and shank): the trunk's low-frequency acceleration
      (speeding up, slowing down) leaks into the tilt as mean(a) = dv / T, so a longer average
      helps where the gyro is good (the pelvis turns slowly, no soft-tissue ringing).
    bias_frame: "world" (the horizontal acceleration error is a world-frame state) or "pelvis"
      (held fixed in the pelvis heading frame and turned with the pelvis yaw: a pelvis tilt
      error d gives g*d along a pelvis axis, which flips sign in the world at a 180-deg turn).
    error_state: beyond the paper: the velocity filter carries the pelvis attitude error and the
      accelerometer offset along gravity as states (host/reference/error_state.py, 7 states)
      instead of the per-axis acceleration error. True / False, or "auto" (default): on when the
      recording opens with a declared static start of at least error_state_min_static_s and
      the bias settings are the defaults (bias_mode "state", bias_frame "world"). The model
      holds the attitude error as a near-constant; only after a standing start has the
      orientation filter's tilt settled to that (in a moving start it is a transient of up to
      the first sample's acceleration / g, which the per-axis state copes with better: see
      docs/float-reference-changes.md section 10). error_state_params: its ErrorStateParams.
    huber_sigma: the kinematic fixes' robust (Huber) weight beyond this many sigma of the
      innovation (velocity.FilterParams.huber_sigma; 0: the paper's plain update). Used where
      `filter` is not given.
    fix_window_n: beyond the paper, off by default (the board does not have it yet): eq. 5 from
      the world rates averaged over a Hann window of +-fix_window_n samples centred on the fix
      (soft-tissue ringing of the thigh and shank sensors after an impact is 10-20 Hz; the bones
      turn slower), so a fix is known fix_window_n samples late; the filter runs that far behind
      and each output sample is its state predicted forward through the newest eq. 1
      accelerations (causal: the estimate at t uses nothing after t). See
      docs/float-reference-changes.md section 15.
    heading_kf: every orientation filter's heading as the Kalman filter with a learnt
      magnetometer variance (OrientationParams.heading_kf, beyond the paper; False: the
      first-order step of tau_mag_s, as in PAPER).
    filter / noise: velocity.FilterParams and kinematics.KinematicNoise.
    progress: optional callable(stage_name, fraction) for long recordings."""

    def __init__(self, bias_mode="state", smooth=False, chain_heading=True,
                 chain_heading_tau_s=2.0, even_ground=True, static_is_fix=True,
                 dead_reckoning_s=2.0, still_rad_s=0.3, wobble_weighting=False, bad_accel_m_s2=50.0,
                 moving_start_sigma_m_s=3.0, sensor_delay_s=0.0,
                 mag_hard_iron=True, chain_reference="pelvis", pelvis_tau_acc_s=10.0,
                 bias_frame="world", still_fix_s=0.25, filter=None,
                 noise=None, progress=None, error_state="auto", error_state_params=None,
                 error_state_min_static_s=1.0, huber_sigma=2.0, heading_kf=True,
                 fix_window_n=0, still_leg_rad_s=0.5, still_leg_sigma_m_s=0.075,
                 ankle_still_m_s2=2.0, gap_trapezoid_s=0.1, pelvis_recover_spread_deg=3.0):
        self.bias_mode = bias_mode
        if not isinstance(fix_window_n, int) or not 0 <= fix_window_n <= 10:
            raise ValueError("fix_window_n must be an int 0..10 (samples), not %r" % (fix_window_n,))
        self.fix_window_n = fix_window_n
        self.heading_kf = heading_kf
        self.huber_sigma = huber_sigma
        self.smooth = smooth
        self.chain_heading = chain_heading
        self.chain_heading_tau_s = chain_heading_tau_s
        self.even_ground = even_ground
        self.static_is_fix = static_is_fix
        self.still_fix_s = still_fix_s
        self.still_leg_rad_s = still_leg_rad_s
        self.still_leg_sigma_m_s = still_leg_sigma_m_s
        self.ankle_still_m_s2 = ankle_still_m_s2
        self.dead_reckoning_s = dead_reckoning_s
        self.still_rad_s = still_rad_s
        self.wobble_weighting = wobble_weighting
        self.bad_accel_m_s2 = bad_accel_m_s2
        if gap_trapezoid_s is not None and not gap_trapezoid_s > 0:
            raise ValueError("gap_trapezoid_s must be > 0 s or None, not %r" % (gap_trapezoid_s,))
        self.gap_trapezoid_s = gap_trapezoid_s
        self.pelvis_recover_spread_deg = pelvis_recover_spread_deg
        self.moving_start_sigma_m_s = moving_start_sigma_m_s
        self.sensor_delay_s = sensor_delay_s
        self.mag_hard_iron = mag_hard_iron
        self.chain_reference = chain_reference
        self.pelvis_tau_acc_s = pelvis_tau_acc_s
        if bias_frame not in ("world", "pelvis"):
            raise ValueError("bias_frame must be 'world' or 'pelvis', not %r" % (bias_frame,))
        self.bias_frame = bias_frame
        self.filter = filter
        self.noise = noise
        self.progress = progress
        if error_state not in (True, False, "auto"):
            raise ValueError("error_state must be True, False or 'auto', not %r" % (error_state,))
        self.error_state = error_state
        self.error_state_params = error_state_params
        self.error_state_min_static_s = error_state_min_static_s

    def orientation_params(self, seg):
        """The OrientationParams of segment `seg`'s filter under these options (the pelvis's
        inclination time constant, the heading filter)."""
        from host.reference.orientation_params import OrientationParams
        kw = {"heading_kf": bool(self.heading_kf)}
        if seg == "pelvis" and self.pelvis_tau_acc_s is not None:
            kw["tau_acc_s"] = float(self.pelvis_tau_acc_s)
        if seg == "pelvis" and self.pelvis_recover_spread_deg is not None:
            kw["recover_spread_deg"] = float(self.pelvis_recover_spread_deg)
        return OrientationParams(**kw)

    def use_error_state(self, static_s):
        """Whether the 7-state filter runs for a recording with this declared static start."""
        if self.error_state != "auto":
            return bool(self.error_state)
        return (self.bias_mode == "state" and self.bias_frame == "world"
                and float(static_s or 0.0) >= self.error_state_min_static_s)


# the paper's method; mag_hard_iron off as on the board, which applies its stored user
# calibration instead (shared/aslac/calibration.py hard_<seg>_c; zero for a raw recording)
PAPER = {"bias_mode": "window", "chain_heading": False, "smooth": False, "still_fix_s": None,
         "ankle_still_m_s2": None,
         "wobble_weighting": False, "mag_hard_iron": False, "pelvis_tau_acc_s": None,
         "error_state": False, "huber_sigma": 0.0, "heading_kf": False}
