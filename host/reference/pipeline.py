"""The float reference A-SLAC end to end: recording in, estimate columns out.

    from host.reference import pipeline
    cols = pipeline.run(rec, pipeline.PipelineOptions(smooth=True))

Stages: bad-input checks (quality) -> orientation per IMU -> calibration and one common world
frame (REF-A) -> foot contact -> kinematic root velocity (eq. 5-7) -> root acceleration (eq. 1)
-> velocity filter with fine tuning (eq. 2, 4, 8-13) [-> RTS smoother] -> stride-vector position
(eq. 14-17). Also the naive integration of eq. 1-2 alone (columns *_naive) for figs. 15-16.

Output flag bits (column `flags`):
  1 FIX            kinematic fix applied        2 DEAD_RECKONING  no fix for > dead_reckoning_s
  4 ACC_SATURATED  8 GYRO_SATURATED  16 FROZEN sensor  32 GAP (dropped samples before this row)
  64 FIX_REJECTED  kinematic fix failed the innovation gate
  128 ORIENT_ACC_REJECTED / 256 ORIENT_MAG_REJECTED on any IMU  512 STATIC period
  1024 RECOVERING  an IMU re-finds its inclination after saturation / freezing / a long gap
                   (orientation flag RECOVERING): no fix from that leg, a recovering pelvis
                   holds the velocity with sigma widened, the chain heading is held
  2048 FSR_DEGRADED an FSR dead or stuck (contact FSR_DEAD / FSR_STUCK): foot flat from the others;
                   or an insole without heel rise (contact.no_progression): flat confirmed by
                   the ankle acceleration (options ankle_still_m_s2)
Bad input (saturated, frozen, non-finite, recovering; issue 4 "Bad input") is handled as the
fixed-point step (shared/aslac/step.py) does: no kinematic fix while any IMU is bad, the
pelvis velocity held (not integrated) with sigma widened by bad_accel_m_s2 while the pelvis is
bad, and the chain-heading average held. Dropped samples (GAP) are integrated through by the
trapezoid between the gap's two ends, sigma widened by half the change of the acceleration
across the missing time (tests/test_gaps_dropped.py).
"""
import copy

import numpy as np

from host.reference import kinematics, position, quality, smoother, velocity
from host.reference.options import PAPER, PipelineOptions  # noqa: F401 (re-exported)

DEAD_RECKONING = 2
ORIENT_ACC_REJECTED = 128
ORIENT_MAG_REJECTED = 256
STATIC = 512
RECOVERING = 1024
FSR_DEGRADED = 2048

SEGMENTS = kinematics.LEG_SEGMENTS
COLUMNS = ("t", "vx", "vy", "vz", "px", "py", "pz", "speed", "contact",
           "sigma_vx", "sigma_vy", "sigma_vz", "sigma_px", "sigma_py", "sigma_pz", "flags",
           "vx_naive", "vy_naive", "vz_naive", "px_naive", "py_naive", "pz_naive")


def _note(opts, stage, frac):
    if opts.progress is not None:
        opts.progress(stage, frac)


def _rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    R = np.zeros((len(angle), 3, 3))
    R[:, 0, 0] = c
    R[:, 0, 1] = -s
    R[:, 1, 0] = s
    R[:, 1, 1] = c
    R[:, 2, 2] = 1.0
    return R


def _shifted(m, k):
    """m moved by k samples (k > 0: later), False where nothing moved in."""
    out = np.zeros_like(m)
    if k > 0:
        out[k:] = m[:-k]
    else:
        out[:k] = m[-k:]
    return out


def _widened(m, k):
    """m or'ed with itself moved by up to k samples either way."""
    out = m.copy()
    for j in range(1, k + 1):
        out |= _shifted(m, j) | _shifted(m, -j)
    return out


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _ema_angle(x, t, tau_s, hold=None):
    """Exponential average of the angles x (rad) with time constant tau_s, on the wrapped
    innovation (an angle that spun round during bad input adds no 2 pi); held (not updated)
    where hold is True."""
    out = np.empty_like(x)
    xs = x.tolist()
    ts = t.tolist()
    hl = hold.tolist() if hold is not None else None
    acc = xs[0]
    pi = np.pi
    for k in range(len(xs)):
        dt = ts[k] - ts[k - 1] if k else 0.0
        a = 0.0 if hl is not None and hl[k] else min(1.0, dt / tau_s)
        acc = acc + a * ((xs[k] - acc + pi) % (2 * pi) - pi)
        out[k] = acc
    return out


def chain_heading(t, R_seg, tau_s=2.0, reference="pelvis", hold=None):
    """Beyond the paper: rotate the segments about world z so their flexion axes (segment y)
    stay parallel, on average over tau_s: the knee is a hinge, and the hip's internal/external
    rotation averages out over strides. reference "pelvis": thigh and shank follow the pelvis
    heading; "mean": all three follow the mean of the three headings (each IMU's heading error,
    gyro drift and accepted magnetic disturbance, is its own; averaging three shrinks it, while
    following the pelvis alone hands its error to the legs, which dominate eq. 5).
    hold (N,) bool: samples where some IMU is bad or recovering; the averages are held there
    (as shared/aslac/chain.py with gain 0), so a knocked segment does not drag the others.
    Returns a new {seg: R} dict."""
    def yaw_y(R):
        return np.arctan2(R[:, 1, 1], R[:, 0, 1])

    t = np.asarray(t, float)
    yp = yaw_y(R_seg["pelvis"])
    d_t = _wrap(yaw_y(R_seg["thigh"]) - yp)
    d_s = _wrap(yaw_y(R_seg["shank"]) - yaw_y(R_seg["thigh"]))
    corr_t = _ema_angle(d_t, t, tau_s, hold)
    corr_s = _ema_angle(d_s, t, tau_s, hold) + corr_t
    out = dict(R_seg)
    if reference == "mean":        # segment error minus the mean error of the three
        mean = (corr_t + corr_s) / 3.0
        out["pelvis"] = np.einsum("nij,njk->nik", _rot_z(mean), R_seg["pelvis"])
        corr_t = corr_t - mean
        corr_s = corr_s - mean
    elif reference != "pelvis":
        raise ValueError("chain_heading: reference must be 'pelvis' or 'mean', got %r" % (reference,))
    out["thigh"] = np.einsum("nij,njk->nik", _rot_z(-corr_t), R_seg["thigh"])
    out["shank"] = np.einsum("nij,njk->nik", _rot_z(-corr_s), R_seg["shank"])
    return out


def estimate(t, R_seg, omega, f_world, fix, lengths, pelvis_offset_m, options=None,
             length_sigma_m=None, bad=None, flags_in=None, g_m_s2=velocity.G_M_S2,
             R_pelvis_sensor=None, static_s=0.0, fix_var_m2_s2=None):
    """The A-SLAC core on given segment frames (used by run() and by tests on true frames).

    t (N,) s; R_seg {seg: (N,3,3) segment->world, common world frame}; omega {seg: (N,3) world
    rad/s}; f_world (N,3) pelvis specific force rotated to world (R_ws f); fix (N,) bool foot
    flat; lengths {thigh_length_m, shank_length_m, pelvis_to_hip_m}; pelvis_offset_m [x,y,z]
    pelvis sensor from the root in the pelvis frame; bad {seg: {"acc","gyr"}} masks;
    R_pelvis_sensor (N,3,3) pelvis sensor -> world (f_world = R f_sensor), for error_state;
    static_s: the declared static start (for error_state "auto"); fix_var_m2_s2 (N,) or None:
    added to the fixes' variance on every axis (run()'s fixes from still legs, whose ankle may
    roll).
    Returns the column dict (see COLUMNS)."""
    opts = options or PipelineOptions()
    t = np.asarray(t, dtype=float)
    n = len(t)
    flags = np.zeros(n, dtype=np.int64) if flags_in is None else np.asarray(flags_in).copy()
    fix = np.asarray(fix, dtype=bool).copy()
    contact = fix.copy()            # foot flat, whether or not the fix can be used
    extra_var = np.zeros(n)
    dt = np.diff(t, prepend=t[0])
    # across a gap the acceleration is known only at its two ends: the trapezoid between them
    # is integrated (as the board does); the velocity is widened below, once eq. 1 is known
    nominal = float(np.median(dt[1:])) if n > 2 else 0.0
    gap = dt > 1.5 * nominal if n > 2 else np.zeros(n, dtype=bool)
    hold = np.zeros(n, dtype=bool)
    if bad is not None:
        for seg in SEGMENTS:
            if seg in bad:
                fix &= ~bad[seg]["gyr"]
        # an untrusted pelvis sample may hide up to bad_accel_m_s2 for one sample period
        pel = bad["pelvis"]["acc"] | bad["pelvis"]["gyr"]
        gyr_bad = np.asarray(bad["pelvis"]["gyr"], bool)
        # eq. 1's angular acceleration is a central difference: a bad rate spoils both
        # neighbours' root acceleration too (a 2000 deg/s knock gave 1.3 m/s in one sample)
        pel = pel | _shifted(gyr_bad, 1) | _shifted(gyr_bad, -1)
        pel2 = pel | _shifted(pel, 1)         # the trapezoid into and out of a bad sample
        hold |= pel2
        extra_var[pel2] += (opts.bad_accel_m_s2 * dt[pel2]) ** 2
    r_world = np.einsum("nij,j->ni", R_seg["pelvis"], np.asarray(pelvis_offset_m, float))
    a = velocity.root_acceleration(t, f_world, np.tile(np.eye(3), (n, 1, 1)), omega["pelvis"],
                                   r_world, g_m_s2)                               # eq. 1
    a = velocity.finite_or(a, 0.0)
    step_dt = None      # the time the trapezoid over a gap is integrated for (gap_trapezoid_s)
    if gap.any():   # the trapezoid's error: up to half the change of a across the missing time
        da = np.linalg.norm(np.diff(a, axis=0, prepend=a[:1]), axis=1)
        extra_var[gap] += (0.5 * da[gap] * (dt[gap] - nominal)) ** 2
        if opts.gap_trapezoid_s is not None:
            step_dt = dt.copy()
            step_dt[gap] = np.minimum(dt[gap], max(float(opts.gap_trapezoid_s), nominal))
    _note(opts, "kinematics", 0.5)
    nw = opts.fix_window_n          # windowed fixes (beyond the paper): known nw samples late
    om_fix = kinematics.windowed_rates(omega, nw)
    if nw:
        fix[max(0, n - nw):] = False               # their window would end after the recording
        if bad is not None:                        # a bad rate spoils every window it is in
            for seg in SEGMENTS:
                if seg in bad:
                    fix &= ~_widened(np.asarray(bad[seg]["gyr"], bool), nw)
    z = kinematics.kinematic_root_velocity(R_seg, om_fix, lengths)
    fix &= np.all(np.isfinite(z), axis=1)
    z = velocity.finite_or(z, 0.0)
    rough = None
    if opts.wobble_weighting:
        rough = {seg: kinematics.rate_roughness(omega[seg]) for seg in SEGMENTS}
    zcov = kinematics.kinematic_velocity_cov(R_seg, om_fix, lengths, opts.noise, length_sigma_m,
                                             rough)
    zvar = velocity.finite_or(np.einsum("nii->ni", zcov), 1.0)
    if fix_var_m2_s2 is not None:
        zvar = zvar + np.asarray(fix_var_m2_s2, float).reshape(n, 1)
    fp = opts.filter or velocity.FilterParams(bias_mode=opts.bias_mode,
                                              huber_sigma=opts.huber_sigma)
    if not fix[:max(1, min(n, 10))].all() and fp.v0_sigma_m_s < opts.moving_start_sigma_m_s:
        # the recording does not open standing still: the start velocity is unknown
        fp = copy.copy(fp)
        fp.v0_sigma_m_s = opts.moving_start_sigma_m_s
    _note(opts, "filter", 0.6)
    yaw = None
    if opts.bias_frame == "pelvis":
        yaw = np.arctan2(R_seg["pelvis"][:, 1, 1], R_seg["pelvis"][:, 0, 1])   # y-axis heading
    use_es = opts.use_error_state(static_s)
    if use_es:
        from host.reference import error_state
        if R_pelvis_sensor is None:
            raise ValueError("estimate: error_state needs R_pelvis_sensor (sensor -> world)")
        log = error_state.run_filter(t, a, z, zvar, fix, R_pelvis_sensor, f_world, fp,
                                     opts.error_state_params, extra_var=extra_var, hold=hold,
                                     step_dt=step_dt)
        smooth_fn, sigma_fn = error_state.rts_smooth, error_state.sigma_v
    else:
        log = velocity.run_filter(t, a, z, zvar, fix, fp, extra_var=extra_var, hold=hold, yaw=yaw,
                                  step_dt=step_dt)
        smooth_fn, sigma_fn = smoother.rts_smooth, velocity.sigma_v
    flags |= log.flags
    if opts.smooth:
        _note(opts, "smoother", 0.8)
        v, sv = smooth_fn(log)
    else:
        v, sv = log.v, sigma_fn(log)
    # dead reckoning: time since the last applied fix
    fixed = (log.flags & velocity.FIX) != 0
    last = np.where(fixed, t, -np.inf)
    last = np.maximum.accumulate(last)
    last[~np.isfinite(last)] = t[0]
    flags[(t - last) > opts.dead_reckoning_s] |= DEAD_RECKONING
    _note(opts, "position", 0.9)
    chain = kinematics.root_from_ankle(R_seg, lengths)
    p, sp, _strides = position.stride_position(t, v, fixed, chain, sv,
                                               even_ground=opts.even_ground)      # eq. 14-17
    if nw and not opts.smooth:      # the filter ran nw samples behind: predict up to now
        from host.reference.ahead import predict_ahead
        if use_es:
            v, p = predict_ahead(nw, t, a, v, p, e_state=log.x[:, 3:7],
                                 coupling=error_state.coupling(R_pelvis_sensor, f_world),
                                 hold=hold)
        else:
            v, p = predict_ahead(nw, t, a, v, p, b=log.b, hold=hold)
        base = np.maximum(np.arange(n) - nw, 0)
        sv, sp = sv[base], sp[base]
    if opts.sensor_delay_s:
        # the sensors' anti-alias filters delay every signal by about sensor_delay_s: predict
        # the present from the (delayed) estimate, v + a d and p + v d (causal)
        d = float(opts.sensor_delay_s)
        a_corr = a - log.b
        p = p + v * d
        v = v + a_corr * d
    v_naive = velocity.integrate_velocity(t, a)
    p_naive = velocity.integrate_velocity(t, v_naive)
    cols = {"t": t}
    for i, ax in enumerate("xyz"):
        cols["v" + ax] = v[:, i]
    for i, ax in enumerate("xyz"):
        cols["p" + ax] = p[:, i]
    cols["speed"] = np.hypot(v[:, 0], v[:, 1])
    cols["contact"] = contact.astype(np.int64)
    for i, ax in enumerate("xyz"):
        cols["sigma_v" + ax] = sv[:, i]
    for i, ax in enumerate("xyz"):
        cols["sigma_p" + ax] = sp[:, i]
    cols["flags"] = flags
    for i, ax in enumerate("xyz"):
        cols["v%s_naive" % ax] = v_naive[:, i]
    for i, ax in enumerate("xyz"):
        cols["p%s_naive" % ax] = p_naive[:, i]
    for k in cols:
        if k not in ("t", "flags", "contact"):
            cols[k] = velocity.finite_or(cols[k], 0.0)
    return cols


def _static_mask(t, meta):
    return (t - t[0]) < float(meta.get("static_s", 0.0))


def run(rec, options=None):
    """Recording (host.recording.Recording) -> estimate columns (dict of (N,) arrays)."""
    from host.reference import calibration, contact, orientation
    from host.reference.orientation_params import RECOVERING as ORIENT_RECOVERING
    opts = options or PipelineOptions()
    left = rec.meta.get("leg", "right") == "left"
    if left:           # run on the mirror image, then mirror the estimate back (y -> -y)
        from host.recording import mirror_left_to_right
        rec = mirror_left_to_right(rec)
    t = np.asarray(rec.t, dtype=float)
    rate = float(rec.meta["rate_hz"])
    static = _static_mask(t, rec.meta)
    flags, bad = quality.assess(t, rec.imu, rate)
    flags[static] |= STATIC
    orient = {}
    for i, seg in enumerate(SEGMENTS):
        _note(opts, "orientation " + seg, 0.1 + 0.1 * i)
        d = rec.imu[seg]
        mag = d["mag"]
        if opts.mag_hard_iron and mag is not None:
            from host.reference.magcal import fit_hard_iron
            mag = np.asarray(mag, float) - fit_hard_iron(mag)[0]
        orient[seg] = orientation.estimate_orientation(d["acc"], d["gyr"], mag, rate,
                                                       static_mask=static, t=t,
                                                       params=opts.orientation_params(seg))
        of = np.asarray(orient[seg].flags)
        flags[(of & 1) != 0] |= ORIENT_ACC_REJECTED
        flags[(of & 2) != 0] |= ORIENT_MAG_REJECTED
        # re-finding its inclination: the segment frame is not trusted yet (as a bad gyro: no
        # fix from this leg; the pelvis: velocity held, as a bad accelerometer)
        recovering = (of & ORIENT_RECOVERING) != 0
        flags[recovering] |= RECOVERING
        bad[seg]["gyr"] = bad[seg]["gyr"] | recovering
        bad[seg]["acc"] = bad[seg]["acc"] | recovering
    _note(opts, "calibration", 0.4)
    cal = calibration.calibrate(rec, orient, bad=bad)
    R_seg = calibration.segment_rotations(orient, cal)
    if opts.chain_heading:
        any_bad = np.zeros(len(t), dtype=bool)
        for seg in SEGMENTS:
            any_bad |= bad[seg]["acc"] | bad[seg]["gyr"]
        R_seg = chain_heading(t, R_seg, opts.chain_heading_tau_s, opts.chain_reference,
                              hold=any_bad)
    omega = {}
    R_ws_of = {}
    for seg in SEGMENTS:
        R_ws = R_ws_of[seg] = np.einsum("nij,jk->nik", R_seg[seg], np.asarray(cal.mount[seg], float))
        omega[seg] = velocity.finite_or(
            kinematics.world_rate(R_ws, rec.imu[seg]["gyr"], orient[seg].gyro_bias), 0.0)
        if seg == "pelvis":
            f_world = np.einsum("nij,nj->ni", R_ws, rec.imu[seg]["acc"])
            R_pelvis_sensor = R_ws
    _note(opts, "contact", 0.45)
    cres = contact.detect_contact(rec.fsr, rate, static_mask=static, t=t,
                                  gyr_shank=rec.imu["shank"]["gyr"])
    fix = np.asarray(cres.flat, dtype=bool)
    flags[(cres.flags & (contact.FSR_DEAD | contact.FSR_STUCK)) != 0] |= FSR_DEGRADED
    g = velocity.G_M_S2
    if static.sum() >= max(10, int(0.5 * rate)):   # local gravity as the pelvis sensor sees it
        ok = static & ~bad["pelvis"]["acc"]
        if ok.sum() >= 10:
            g = float(np.mean(np.linalg.norm(rec.imu["pelvis"]["acc"][ok], axis=1)))
    if opts.ankle_still_m_s2:       # an insole without heel rise: flat only where the ankle is
        same = contact.no_progression(cres.loaded, t)
        if same.any():              # the shank sensor from the ankle: imu_offset_m + Ls z
            r_seg = (np.asarray(cal.imu_offset_m["shank"], float)
                     + np.array([0.0, 0.0, float(cal.lengths["shank_length_m"])]))
            a_ankle = kinematics.ankle_acceleration(
                t, same, R_ws_of["shank"], rec.imu["shank"]["acc"], omega["shank"],
                np.einsum("nij,j->ni", R_seg["shank"], r_seg), g)
            fix &= ~same | (a_ankle < opts.ankle_still_m_s2)
            flags[same] |= FSR_DEGRADED
    if opts.static_is_fix or opts.still_fix_s:
        still = contact.all_still(omega, opts.still_rad_s)
    if opts.static_is_fix:      # declared static start, where every IMU is really still
        fix = fix | (static & still)
    fix_var = None
    if opts.still_fix_s:        # standing still at any time: every segment still, an FSR loaded
        n_still = max(1, int(round(opts.still_fix_s * rate)))
        standing = contact.still_standing(still, cres.loaded, n_still)
        if opts.still_leg_rad_s:    # the legs still on a loaded foot, the trunk free to turn
            legs = contact.all_still({seg: omega[seg] for seg in ("thigh", "shank")},
                                     opts.still_leg_rad_s)
            leaning = contact.still_standing(legs, cres.loaded, n_still) & ~standing & ~fix
            fix_var = np.where(leaning, float(opts.still_leg_sigma_m_s) ** 2, 0.0)
            fix = fix | leaning
        fix = fix | standing
    lengths = {k: cal.lengths[k] for k in ("thigh_length_m", "shank_length_m", "pelvis_to_hip_m")}
    sig = getattr(cal, "lengths_sigma", None) or getattr(cal, "sigma", None)
    off = cal.imu_offset_m["pelvis"] if hasattr(cal, "imu_offset_m") else \
        rec.meta["imu_offset_m"]["pelvis"]
    cols = estimate(t, R_seg, omega, f_world, fix, lengths, off, opts,
                    length_sigma_m=sig if isinstance(sig, dict) else None, bad=bad,
                    flags_in=flags, g_m_s2=g, R_pelvis_sensor=R_pelvis_sensor,
                    static_s=float(rec.meta.get("static_s", 0.0)), fix_var_m2_s2=fix_var)
    if left:
        for k in ("vy", "py", "vy_naive", "py_naive"):
            cols[k] = -cols[k]
    _note(opts, "done", 1.0)
    return cols
