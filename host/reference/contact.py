"""Gait phase of the instrumented foot from its four FSRs (issue 4 item 3).

    res = detect_contact(fsr, rate_hz, static_mask=None, params=None, t=None, gyr_shank=None)
    res.phase (N,) 0 swing, 1 heel strike / heel rocker, 2 foot flat, 3 heel rise (forefoot rocker)
    res.flat  (N,) bool: foot flat and settled -> the ankle is still (kinematic update, eq. 5)

The FSRs are uncalibrated (gains differ, response nonlinear), so each sensor gets its own
adaptive thresholds, causally, sample by sample:
  baseline  unloaded level: follows the signal down at once, up with time constant
            baseline_tau_s, but only while the sensor is unloaded (so long standing does not
            pull it up); starts at 0 (the format says "near 0 when unloaded"). A sensor loaded
            for stuck_s while another sensor of the foot unloads within that time (gait)
            and that fell below its `on` threshold meanwhile has an offset above its baseline:
            the minimum since it loaded becomes its baseline. A preloaded insole (every
            sensor reads an offset, so none drops below `off` to show the others the gait):
            a sensor loaded for stuck_s while the shank turns faster than swing_rad_s
            (about its largest axis: the foot is in the air) takes that reading as its
            baseline, unless it is within 2 min_range of its loaded level (a short). Not
            from the FSRs alone: standing after walking loads a sensor less than half as
            much as a stride does, as an offset would look.
  level     loaded level: follows the smoothed signal up at once, down with loaded_tau_s, only
            while loaded; starts at baseline + init_range, learnt in the static standing period.
  on / off  baseline + on_frac / off_frac of (level - baseline), at least min_range apart:
            hysteresis, a loaded sensor unloads below `off`, an unloaded one loads above `on`.
            The hallux loads above hallux_on_frac (0.12, twice off_frac) instead: its loaded
            level is its push-off peak, and while the foot is flat it carries a small part of
            it. On the real heel / toe cells of marpino-walk (the product's sensor set; no
            midfoot or met 1 sensor) the toe reads 10-30 % of its push-off peak in the 0.1-0.3 s
            before the heel lets go, so at on_frac (25 %) two of five strides of the 5 m walk
            had no foot flat at all and the walk came out 8.3 m long; at 12 % every stride has
            one and it is 5.8 m (docs/float-reference-changes.md section 18). The simulator's
            hallux loads only once the heel has risen, so nothing changes there.
Heel = fsr_heel; forefoot = any of fsr_mid, fsr_meta, fsr_toe. Phase: heel only -> 1, heel and
forefoot -> 2, forefoot only -> 3, none -> 0. `flat` = phase 2 held for flat_min_s (the
foot-slap transient after forefoot contact is skipped), optionally with the shank rate below
flat_max_shank_rate_rad_s. The declared static start is foot flat while any sensor is loaded
(a foot already lifted in the declared static time - the first step - is believed).

Dead or stuck sensors (issue 8, issue 4 "Bad input"; _Evidence): an open wire reads 0 V like an
unloaded FSR, a short reads loaded like a pressed one, so no single reading tells. A sensor that
never loads (FSR_DEAD) or never unloads (FSR_STUCK) in bad_stances gait cycles in a row of the
other sensors (stance start to stance start: 3 strides plus the one the fault starts in, 4.3 s on
a simulated 1.3 m/s walk) is left out until its first contradicting sample. Heel out: foot flat =
lateral midfoot AND (met 1 or hallux); the lateral arch is down essentially only with the foot
flat. With the heel zeroed this flat has precision / recall 0.54 / 0.43 against the simulator's
truth (heel and forefoot: 0.94 / 0.60) - the midfoot lets go some 0.1 s after the heel rises -
and it keeps the velocity error where the fault-free run has it (0.06 m/s RMS) instead of
dead-reckoning (0.59 m/s): tests/test_contact_dead_fsr.py. With all four sensors working
nothing changes. A heel that never loads (forefoot strike) gets the same fallback.

flat_min_s trades precision (our flat samples that are truly flat: the kinematic update must not
see a rolling foot) against recall. On simulator walks (1.0, 1.6 m/s) and a jog (2.8 m/s),
precision / recall: 0.03 s -> 0.90-0.97 / 0.59-0.71 walk, 0.96 / 0.65 jog; 0.04 s (default) ->
0.95-1.00 / 0.56-0.71 walk, 0.97 / 0.54 jog; 0.05 s -> 0.98-1.00 / 0.53-0.71, 0.96 / 0.42.
off_frac 0.06 instead of 0.12 raises walking recall by 0.05-0.06 at the same precision.
Recall is capped in walking by the FSR dead zone: the heel reads 0 below ~10-20 N while the
heel still touches (the truth's flat runs until the heel really lifts).
"""
import math
from dataclasses import dataclass, field

import numpy as np

SWING, HEEL_STRIKE, FOOT_FLAT, HEEL_RISE = 0, 1, 2, 3

# flag bits of ContactResult.flags
FSR_SATURATED = 1    # a sensor at full scale
FSR_FROZEN = 2       # all four readings identical (and not all unloaded) for frozen_s
FSR_BAD_INPUT = 4    # NaN / inf reading: that sensor holds its previous state
FSR_GAP = 8          # missing samples before this one
NO_FLAT = 16         # no foot-flat phase for more than never_flat_s (foot never flattens)
FSR_DEAD = 32        # a sensor never loaded in bad_stances gait cycles of the others: left out
FSR_STUCK = 64       # a sensor never unloaded in bad_stances gait cycles of the others: left out


@dataclass
class ContactParams:
    """Settings of detect_contact; FSR values are fractions of ADC full scale."""
    smooth_tau_s: float = 0.005         # first-order smoothing of each FSR before thresholds
    on_frac: float = 0.25               # load threshold, fraction of (level - baseline)
    off_frac: float = 0.06              # unload threshold (hysteresis)
    hallux_on_frac: float = 0.12        # the hallux's load threshold (see the module
    #   docstring: it carries a small part of its push-off peak while the foot is flat)
    min_range: float = 0.03             # smallest level - baseline span
    init_range: float = 0.15            # initial level above baseline before any load is seen
    baseline_tau_s: float = 2.0
    loaded_tau_s: float = 20.0
    stuck_s: float = 1.5                # loaded this long while another sensor cycles: offset
    swing_rad_s: float = 2.5            # shank turning faster (largest axis): foot in the air
                                        # (offsets of a preloaded insole are learnt then)
    flat_min_s: float = 0.04            # phase 2 must last this long before `flat` (see below)
    flat_max_shank_rate_rad_s: float = None   # optional ankle-still confirmation (off)
    never_flat_s: float = 3.0           # NO_FLAT after this long loaded without a flat phase
    saturation: float = 0.995
    frozen_s: float = 1.0               # identical loaded readings this long: stuck insole
    gap_factor: float = 1.5
    bad_stances: int = 3                # gait cycles of the others before a sensor is dead / stuck
    progression_s: float = 0.03         # the heel lets go at least this long before the forefoot
    progression_min_stance_s: float = 0.15   # stances shorter than this do not count


@dataclass
class ContactResult:
    phase: np.ndarray          # (N,) int codes SWING..HEEL_RISE
    flat: np.ndarray           # (N,) bool
    loaded: np.ndarray         # (N,4) bool per sensor (hysteresis state)
    thresholds: np.ndarray     # (N,4) load (on) thresholds
    thresholds_off: np.ndarray  # (N,4) unload (off) thresholds
    baseline: np.ndarray       # (N,4)
    level: np.ndarray          # (N,4) loaded level
    flags: np.ndarray          # (N,) int bits above
    params: ContactParams = field(default_factory=ContactParams)
    bad: np.ndarray = None     # (N,4) bool: sensor dead or stuck, left out of the phase

    @property
    def contact(self):
        """(N,) int 0/1: foot flat (the estimate CSV's `contact` column)."""
        return self.flat.astype(int)


def detect_contact(fsr, rate_hz, static_mask=None, params=None, t=None, gyr_shank=None):
    """Classify every sample; fsr (N,4) in FSR_NAMES order (heel, mid, meta, toe)."""
    p = params if params is not None else ContactParams()
    fsr = np.asarray(fsr, dtype=float)
    if fsr.ndim != 2 or fsr.shape[1] != 4:
        raise ValueError("detect_contact: fsr must be (N,4) heel, mid, meta, toe; got shape %s"
                         % (fsr.shape,))
    n = fsr.shape[0]
    if rate_hz <= 0:
        raise ValueError("detect_contact: rate_hz must be > 0, got %r" % (rate_hz,))
    t = np.arange(n) / float(rate_hz) if t is None else np.asarray(t, dtype=float)
    static = np.zeros(n, bool) if static_mask is None else np.asarray(static_mask, bool)
    if t.shape != (n,) or static.shape != (n,):
        raise ValueError("detect_contact: t and static_mask must be (N,) = (%d,)" % n)
    shank_rate = None
    if gyr_shank is not None and p.flat_max_shank_rate_rad_s is not None:
        shank_rate = np.linalg.norm(np.asarray(gyr_shank, float), axis=1).tolist()
    swing = [False] * n         # the shank turns faster than swing_rad_s about some axis
    if gyr_shank is not None and p.swing_rad_s is not None:
        g = np.nan_to_num(np.abs(np.asarray(gyr_shank, float)), nan=0.0)
        swing = (g.max(axis=1) > p.swing_rad_s).tolist()

    phase = np.zeros(n, dtype=np.int64)
    flat = np.zeros(n, dtype=bool)
    loaded_out = np.zeros((n, 4), dtype=bool)
    on_out = np.empty((n, 4))
    off_out = np.empty((n, 4))
    base_out = np.empty((n, 4))
    level_out = np.empty((n, 4))
    flags = np.zeros(n, dtype=np.int64)

    nominal = 1.0 / rate_hz
    on_frac = [p.on_frac, p.on_frac, p.on_frac, p.hallux_on_frac]   # heel, mid, met 1, hallux
    base = [0.0] * 4
    level = [p.init_range] * 4
    smooth = [0.0] * 4
    min_loaded = [math.inf] * 4
    since_unloaded = [0.0] * 4
    loaded = [False] * 4
    bad_out = np.zeros((n, 4), dtype=bool)
    ev = _Evidence(p.bad_stances)
    started = False
    flat_time = 0.0
    since_flat = 0.0
    frozen_time = 0.0
    last = None
    t_l, x_l, st_l = t.tolist(), fsr.tolist(), static.tolist()
    for k in range(n):
        fk = 0
        dt = nominal if k == 0 else t_l[k] - t_l[k - 1]
        if not dt > 0:
            dt = 0.0
        elif dt > p.gap_factor * nominal:
            fk |= FSR_GAP
        x = x_l[k]
        if x == last and max(x) > p.min_range:     # all-zero is just an unloaded foot
            frozen_time += dt
        else:
            frozen_time = 0.0
        last = x
        if frozen_time >= p.frozen_s:
            fk |= FSR_FROZEN
        ks = 1.0 if not started else 1.0 - math.exp(-dt / p.smooth_tau_s)
        kb = 1.0 - math.exp(-dt / p.baseline_tau_s)
        kl = 1.0 - math.exp(-dt / p.loaded_tau_s)
        for i in range(4):
            xi = x[i]
            if not math.isfinite(xi):
                fk |= FSR_BAD_INPUT
                span = max(level[i] - base[i], p.min_range)
                on_out[k, i] = base[i] + on_frac[i] * span
                off_out[k, i] = base[i] + p.off_frac * span
                continue
            if xi >= p.saturation:
                fk |= FSR_SATURATED
            s = smooth[i] + ks * (xi - smooth[i])
            smooth[i] = s
            if st_l[k]:                      # standing: loaded sensors teach the loaded level
                if s > base[i] + p.min_range:
                    loaded[i] = True
                    level[i] = max(level[i], s) if started else max(s, base[i] + p.min_range)
            span = max(level[i] - base[i], p.min_range)
            if (swing[k] and loaded[i] and since_unloaded[i] > p.stuck_s and not st_l[k]
                    and s < level[i] - 2.0 * p.min_range):
                # loaded for stuck_s while the shank swings, below its loaded level: the foot
                # is in the air and this is the sensor's unloaded level (an FSR with an
                # offset; a preloaded insole, where no sensor drops below `off` to teach the
                # others). At its loaded level it is a short, left to _Evidence.
                base[i] = s
                span = max(level[i] - base[i], p.min_range)
            on = base[i] + on_frac[i] * span
            off = base[i] + p.off_frac * span
            if loaded[i]:
                if s < off:
                    loaded[i] = False
            elif s > on:
                loaded[i] = True
            # stuck loaded while another sensor of the foot unloads and reloads (gait): the
            # minimum since loading is this sensor's unloaded level (an FSR with an offset)
            if loaded[i]:
                min_loaded[i] = min(min_loaded[i], s)
                since_unloaded[i] += dt
                others = min(since_unloaded[j] for j in range(4) if j != i)
                if (since_unloaded[i] > p.stuck_s and others < p.stuck_s
                        and min_loaded[i] < on):   # it fell below `on`, never below `off`
                    base[i] = min_loaded[i]
                    since_unloaded[i] = 0.0
                    min_loaded[i] = s
            else:
                min_loaded[i] = s
                since_unloaded[i] = 0.0
            if loaded[i]:
                level[i] = s if s > level[i] else level[i] + kl * (s - level[i])
            else:
                base[i] = s if s < base[i] else base[i] + kb * (s - base[i])
            level[i] = max(level[i], base[i] + p.min_range)
            on_out[k, i] = on
            off_out[k, i] = off
        started = True
        fk |= ev.update(loaded)
        if fk & FSR_FROZEN:      # a stuck insole says nothing: keep the last phase, no flat
            ph = phase[k - 1] if k else SWING
            fl = False
        else:
            heel, fore = ev.rear_fore(loaded)
            ph = (FOOT_FLAT if fore else HEEL_STRIKE) if heel else (HEEL_RISE if fore else SWING)
            standing = st_l[k] and ph != SWING    # declared static, and the insole agrees
            if standing:
                ph = FOOT_FLAT
            flat_time = flat_time + dt if ph == FOOT_FLAT else 0.0
            # 1 us tolerance (the device clock's resolution): summed float dt of exactly
            # flat_min_s would otherwise land on either side of it at random
            fl = standing or (ph == FOOT_FLAT and flat_time >= p.flat_min_s - 1e-6)
            if fl and shank_rate is not None and not standing:
                fl = shank_rate[k] < p.flat_max_shank_rate_rad_s
        since_flat = 0.0 if fl else since_flat + dt
        if since_flat > p.never_flat_s:
            fk |= NO_FLAT
        phase[k] = ph
        flat[k] = fl
        loaded_out[k] = loaded
        base_out[k] = base
        level_out[k] = level
        bad_out[k] = ev.bad
        flags[k] = fk
    return ContactResult(phase=phase, flat=flat, loaded=loaded_out, thresholds=on_out,
                         thresholds_off=off_out, baseline=base_out, level=level_out,
                         flags=flags, params=p, bad=bad_out)


class _Evidence:
    """Dead / stuck FSRs from the FSR states alone, over gait cycles (one reading cannot tell).

    A cycle of sensor i runs from one stance start of the other good sensors (none of them
    loaded -> one loaded) to the next. Sensor i is dead after n_bad cycles in a row in which it
    never loaded (an open wire reads 0 V, as an unloaded FSR does), stuck after n_bad in which it
    never unloaded (a short, or a stuck insole, reads loaded through every swing). Standing is
    part of one cycle, so it proves nothing. Either clears at the first sample that contradicts
    it. A bad sensor is left out of the phase and of the other sensors' cycles."""

    def __init__(self, n_bad):
        self.n_bad = int(n_bad)
        self.dead_n = [0] * 4       # cycles in a row without a load
        self.stuck_n = [0] * 4      # cycles in a row without an unload
        self.saw_on = [False] * 4   # sensor i loaded / unloaded in the current cycle
        self.saw_off = [False] * 4
        self.open = [False] * 4     # a cycle of sensor i has started
        self.was = [True] * 4       # the others were in stance at the previous sample
        self.bad = [False] * 4

    def update(self, loaded):
        """Update with this sample's hysteresis states; the FSR_DEAD | FSR_STUCK flag bits."""
        bad = self.bad
        fk = 0
        for i in range(4):
            on = False
            for j in range(4):
                if j != i and loaded[j] and not bad[j]:
                    on = True
            if on and not self.was[i]:              # the others start a stance: a cycle ends
                if self.open[i]:
                    self.dead_n[i] = 0 if self.saw_on[i] else self.dead_n[i] + 1
                    self.stuck_n[i] = 0 if self.saw_off[i] else self.stuck_n[i] + 1
                self.open[i] = True
                self.saw_on[i] = False
                self.saw_off[i] = False
            self.was[i] = on
            if loaded[i]:
                self.saw_on[i] = True
                self.dead_n[i] = 0
            else:
                self.saw_off[i] = True
                self.stuck_n[i] = 0
        for i in range(4):
            dead = self.dead_n[i] >= self.n_bad
            stuck = self.stuck_n[i] >= self.n_bad
            bad[i] = dead or stuck
            if dead:
                fk |= FSR_DEAD
            if stuck:
                fk |= FSR_STUCK
        return fk

    def rear_fore(self, loaded):
        """(rear, fore) loaded, from the good sensors. Normally rear = heel, fore = mid, met 1 or
        hallux. Heel bad: rear = lateral midfoot, which touches the ground only when the foot is
        flat (its lateral arch is down), fore = met 1 or hallux. Both bad: no rear, no foot flat."""
        bad = self.bad
        fore = (loaded[2] and not bad[2]) or (loaded[3] and not bad[3])
        if not bad[0]:
            return loaded[0], fore or (loaded[1] and not bad[1])
        if not bad[1]:
            return loaded[1], fore
        return False, fore


def all_still(omega, still_rad_s):
    """(N,) bool: every segment's world rate (dict of (N, 3) rad/s) is below still_rad_s."""
    still = None
    for w in omega.values():
        s = np.linalg.norm(w, axis=1) < still_rad_s
        still = s if still is None else still & s
    return still


def still_standing(still, loaded, n_min):
    """(N,) bool: every segment still (all_still) for the last n_min samples while an FSR was
    loaded: the wearer stands still, so the loaded foot's ankle does not move."""
    still = np.asarray(still, dtype=bool) & np.any(np.asarray(loaded, dtype=bool), axis=1)
    run = np.zeros(len(still), dtype=np.int64)
    c = 0
    for i, x in enumerate(still):
        c = c + 1 if x else 0
        run[i] = c
    return run >= n_min


def no_progression(loaded, t, params=None):
    """(N,) bool: the insole cannot tell foot flat from the rest of the stance, causally.

    In every gait the heel lets go before the forefoot (heel rise), and with real pressure
    cells the heel's dead zone makes that gap longer still. An insole whose heel and forefoot
    sensors load and unload together (a stand-in that writes one contact signal to all four, a
    single pressure summed into each) shows the whole stance as heel-and-forefoot, so `flat`
    covers heel strike and heel rise too, when the ankle moves: on the simulated stop-go with
    such an insole the estimate was 23 % short. After params.bad_stances stances in a row (each
    at least progression_min_stance_s long, heel and forefoot both loaded in it) in which the
    forefoot let go less than progression_s after the heel, this is True from the end of the last
    of them until a stance with a heel rise; pipeline.run then confirms each flat sample with the
    ankle's own acceleration (kinematics.ankle_acceleration)."""
    p = params if params is not None else ContactParams()
    L = np.asarray(loaded, dtype=bool)
    heel = L[:, 0].tolist()
    fore = L[:, 1:].any(axis=1).tolist()
    t_l = np.asarray(t, dtype=float).tolist()
    out = np.zeros(len(heel), dtype=bool)
    mode = False
    count = 0
    t_on = None
    heel_off = fore_off = None
    for k in range(len(heel)):
        if heel[k] or fore[k]:
            if t_on is None:
                t_on, heel_off, fore_off = t_l[k], None, None
            if heel[k]:
                heel_off = t_l[k]
            if fore[k]:
                fore_off = t_l[k]
        elif t_on is not None:          # the stance ended at k - 1
            if (heel_off is not None and fore_off is not None
                    and t_l[k - 1] - t_on >= p.progression_min_stance_s):
                if fore_off - heel_off < p.progression_s:
                    count += 1
                    mode = mode or count >= p.bad_stances
                else:
                    count, mode = 0, False
            t_on = None
        out[k] = mode
    return out
