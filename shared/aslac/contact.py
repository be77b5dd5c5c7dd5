"""Foot contact from the four FSRs in fixed point: port of host/reference/contact.py.

    c = Contact(settings)
    c.update(raw, at, static, gains, swing)   # raw[at:at+4] = heel, lat_mid, met1, hallux ADC
                                              # counts; swing: the shank gyro above swing_c
    c.flat, c.phase, c.loaded[i], c.flags

Per-sensor adaptive thresholds with hysteresis as the float reference: smoothed signal,
baseline (unloaded level) and level (loaded level) in counts Q8 (65535 * 2^8 < 2^24), load
threshold on = base + on_frac * span (the hallux: hallux_on_frac, its loaded level is its
push-off peak), unload threshold off = base + off_frac * span. Phase
0 swing, 1 heel strike, 2 foot flat, 3 heel rise; flat = phase 2 held for flat_min_us (or the
declared static start while the insole is loaded). A sensor stuck loaded while the others
cycle learns its offset as baseline (stuck_us), and so does one loaded for stuck_us while the
shank swings (every sensor offset: a preloaded insole).

A dead sensor (never loaded) or a stuck one (never unloaded) in _BAD_CYCLES gait cycles in a row
of the other good sensors (stance start to stance start) is left out (self.bad[i], flags
FSR_DEAD / FSR_STUCK) until its first contradicting sample; with the heel out, foot flat is
lateral midfoot AND (met 1 or hallux), as host/reference/contact.py (_Evidence).

No heel rise (float contact.no_progression): after _BAD_CYCLES stances in a row (each at least
prog_min_stance_us, heel and forefoot both loaded) whose forefoot let go less than
progression_us after the heel, self.same is True until a stance with a heel rise; the step then
confirms each flat sample with the ankle's acceleration (shared/aslac/ankle.py).
"""
from shared.compat import const
from shared.fx import mul

SWING = const(0)
HEEL_STRIKE = const(1)
FOOT_FLAT = const(2)
HEEL_RISE = const(3)

FSR_SATURATED = const(1)
FSR_FROZEN = const(2)
FSR_GAP = const(8)
NO_FLAT = const(16)
FSR_DEAD = const(32)
FSR_STUCK = const(64)

_BAD_CYCLES = const(3)     # gait cycles of the others before dead / stuck (float bad_stances)

_CAP = const(0x20000000)


class Contact:
    """Gait phase of the instrumented foot; update() once per sample."""

    def __init__(self, s):
        self.s = s
        self.base = [0, 0, 0, 0]                 # counts Q8
        self.level = [s.init_range_c << 8] * 4   # counts Q8
        self.smooth = [0, 0, 0, 0]
        self.loaded = [False, False, False, False]
        self.last = [-1, -1, -1, -1]
        self.min_loaded = [_CAP, _CAP, _CAP, _CAP]   # counts Q8, lowest smoothed value while loaded
        self.since_unloaded = [0, 0, 0, 0]       # us loaded without a break
        self.started = False
        self.flat_us = 0
        self.since_flat_us = 0
        self.frozen_us = 0
        self.phase = SWING
        self.flat = False
        self.flags = 0
        self.dead_n = [0, 0, 0, 0]               # gait cycles of the others without a load
        self.stuck_n = [0, 0, 0, 0]              # and without an unload
        self.saw_on = [False, False, False, False]
        self.saw_off = [False, False, False, False]
        self.cycling = [False, False, False, False]   # a cycle of sensor i has started
        self.was = [True, True, True, True]      # the others were in stance at the last sample
        self.bad = [False, False, False, False]  # dead or stuck: left out of the phase
        self.degraded = False
        self.same = False                        # no heel rise: flat is the whole stance
        self.same_n = 0                          # stances in a row without one (<= _BAD_CYCLES)
        self.st_on = False                       # in a stance (any sensor loaded)
        self.st_us = 0                           # us since its first loaded sample
        self.heel_last = -1                      # st_us of the last heel / forefoot load
        self.fore_last = -1

    def update(self, raw, at, static, gn, swing=False):
        s = self.s
        fk = 0
        dt = gn.dt_us
        if gn.gap:
            fk |= FSR_GAP
        same = True
        most = 0
        last = self.last
        for i in range(4):
            if raw[at + i] != last[i]:
                same = False
            if raw[at + i] > most:
                most = raw[at + i]
            last[i] = raw[at + i]
        if same and most > s.min_range_c:      # all unloaded is just a foot in the air
            if self.frozen_us < _CAP:
                self.frozen_us += dt
        else:
            self.frozen_us = 0
        if self.frozen_us >= s.fsr_frozen_us:
            fk |= FSR_FROZEN
        ks = gn.k_smooth if self.started else 0x3FFFFFFF
        kb = gn.k_base
        kl = gn.k_level
        min_range = s.min_range_c << 8
        base = self.base
        level = self.level
        smooth = self.smooth
        loaded = self.loaded
        for i in range(4):
            x = raw[at + i]
            if x >= s.fsr_sat_c:
                fk |= FSR_SATURATED
            x = x << 8
            if ks >= 0x3FFFFFFF:
                sm = x
            else:
                sm = smooth[i] + mul(ks, x - smooth[i], 30)
            smooth[i] = sm
            if static and sm > base[i] + min_range:   # standing: loaded sensors teach the level
                loaded[i] = True
                if self.started:
                    if sm > level[i]:
                        level[i] = sm
                else:
                    level[i] = sm if sm > base[i] + min_range else base[i] + min_range
            span = level[i] - base[i]
            if span < min_range:
                span = min_range
            if (swing and loaded[i] and self.since_unloaded[i] > s.stuck_us and not static
                    and sm < level[i] - (min_range << 1)):
                # loaded for stuck_us while the shank swings, below its loaded level: the foot
                # is in the air, this is its unloaded level (an offset; a preloaded insole,
                # where none unloads). At its loaded level it is a short (_evidence).
                base[i] = sm
                span = level[i] - sm
                if span < min_range:
                    span = min_range
            on = base[i] + mul(s.hallux_on_q15 if i == 3 else s.on_q15, span, 15)
            if loaded[i]:
                if sm < base[i] + mul(s.off_q15, span, 15):
                    loaded[i] = False
            elif sm > on:
                loaded[i] = True
            # stuck loaded while another sensor unloads and reloads (gait): the minimum since
            # loading is this sensor's unloaded level (an FSR with an offset)
            if loaded[i]:
                if sm < self.min_loaded[i]:
                    self.min_loaded[i] = sm
                if self.since_unloaded[i] < _CAP:
                    self.since_unloaded[i] += dt
                others = _CAP
                for j in range(4):
                    if j != i and self.since_unloaded[j] < others:
                        others = self.since_unloaded[j]
                if (self.since_unloaded[i] > s.stuck_us and others < s.stuck_us
                        and self.min_loaded[i] < on):
                    base[i] = self.min_loaded[i]
                    self.since_unloaded[i] = 0
                    self.min_loaded[i] = sm
            else:
                self.min_loaded[i] = sm
                self.since_unloaded[i] = 0
            if loaded[i]:
                if sm > level[i]:
                    level[i] = sm
                else:
                    level[i] += mul(kl, sm - level[i], 30)
            else:
                if sm < base[i]:
                    base[i] = sm
                else:
                    base[i] += mul(kb, sm - base[i], 30)
            if level[i] < base[i] + min_range:
                level[i] = base[i] + min_range
        self.started = True
        fk |= self._evidence(loaded)
        if s.ankle_still_mm_s2 > 0:     # only the ankle check reads self.same (step.py)
            self._progression(loaded, dt)
        if fk & FSR_FROZEN:        # a stuck insole says nothing: keep the last phase, no flat
            fl = False
        else:
            bad = self.bad
            fore = (loaded[2] and not bad[2]) or (loaded[3] and not bad[3])
            if not bad[0]:
                heel = loaded[0]
                fore = fore or (loaded[1] and not bad[1])
            elif not bad[1]:       # heel out: the lateral midfoot is down only with the foot flat
                heel = loaded[1]
            else:
                heel = False
            if heel:
                ph = FOOT_FLAT if fore else HEEL_STRIKE
            else:
                ph = HEEL_RISE if fore else SWING
            standing = static and ph != SWING    # declared static, and the insole agrees
            if standing:
                ph = FOOT_FLAT
            if ph == FOOT_FLAT:
                if self.flat_us < _CAP:
                    self.flat_us += dt
            else:
                self.flat_us = 0
            # integer us: flat_min_s = 0.04 s at 100 Hz starts flat on the 4th sample, as the float
            # reference does with its 1 us tolerance on summed float dt (host/reference/contact.py)
            fl = standing or (ph == FOOT_FLAT and self.flat_us >= s.flat_min_us)
            self.phase = ph
        if fl:
            self.since_flat_us = 0
        elif self.since_flat_us < _CAP:
            self.since_flat_us += dt
        if self.since_flat_us > 3000000:
            fk |= NO_FLAT
        self.flat = fl
        self.flags = fk

    def _progression(self, loaded, dt):
        """self.same: the heel and forefoot let go together stance after stance."""
        heel = loaded[0]
        fore = loaded[1] or loaded[2] or loaded[3]
        if heel or fore:
            if not self.st_on:
                self.st_on = True
                self.st_us = 0
                self.heel_last = -1
                self.fore_last = -1
            elif self.st_us < _CAP:
                self.st_us += dt
            if heel:
                self.heel_last = self.st_us
            if fore:
                self.fore_last = self.st_us
        elif self.st_on:                        # the stance ended at the previous sample
            self.st_on = False
            s = self.s
            if self.heel_last >= 0 and self.fore_last >= 0 and self.st_us >= s.prog_min_stance_us:
                if self.fore_last - self.heel_last < s.progression_us:
                    if self.same_n < _BAD_CYCLES:
                        self.same_n += 1
                    if self.same_n >= _BAD_CYCLES:
                        self.same = True
                else:
                    self.same_n = 0
                    self.same = False

    def _evidence(self, loaded):
        """Dead / stuck evidence over the other good sensors' gait cycles; FSR_DEAD | FSR_STUCK."""
        bad = self.bad
        for i in range(4):
            on = False
            for j in range(4):
                if j != i and loaded[j] and not bad[j]:
                    on = True
            if on and not self.was[i]:              # the others start a stance: a cycle ends
                if self.cycling[i]:
                    if self.saw_on[i]:
                        self.dead_n[i] = 0
                    elif self.dead_n[i] < _BAD_CYCLES:
                        self.dead_n[i] += 1
                    if self.saw_off[i]:
                        self.stuck_n[i] = 0
                    elif self.stuck_n[i] < _BAD_CYCLES:
                        self.stuck_n[i] += 1
                self.cycling[i] = True
                self.saw_on[i] = False
                self.saw_off[i] = False
            self.was[i] = on
            if loaded[i]:
                self.saw_on[i] = True
                self.dead_n[i] = 0
            else:
                self.saw_off[i] = True
                self.stuck_n[i] = 0
        fk = 0
        for i in range(4):
            bad[i] = False
            if self.dead_n[i] >= _BAD_CYCLES:
                bad[i] = True
                fk |= FSR_DEAD
            if self.stuck_n[i] >= _BAD_CYCLES:
                bad[i] = True
                fk |= FSR_STUCK
        self.degraded = fk != 0
        return fk
