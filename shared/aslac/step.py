"""The fixed-point A-SLAC step: one call per sample, integers only, nothing allocated.

    from shared.aslac.step import Aslac, RECORD_FMT
    a = Aslac(Settings(values), Calibration(values))
    a.step(raw, t_us)     # raw: the 32 values of a `raw` packet in table order (27 int16 IMU
                          # counts, 4 FSR counts, fresh bits); t_us: time.ticks_us() (wraps 2^30)
    a.record              # this sample's estimate, packed RECORD_FMT (host decodes it to the CSV)
    a.frame               # memoryview of the last `state` frame (every settings.state_every steps)

Stages as host/reference/pipeline.py: orientation per IMU (calibration heading applied; the
pelvis with its own inclination low-pass) -> chain heading (settings.chain_heading) ->
world rates -> contact -> eq. 1 root acceleration -> eq. 5-7 kinematic velocity -> eq. 2, 4,
8-13 velocity filter -> eq. 14-17 stride position; plus the naive integration of eq. 1-2.
"""
import struct

from shared.aslac import velocity
from shared.aslac.ankle import AnkleStill
from shared.aslac.chain import ChainHeading
from shared.aslac.contact import Contact
from shared.aslac.error_state import ErrorStateFilter
from shared.aslac.kinematics import (alpha_into, cross_into, root_acceleration_into, sat29,
                                     term_var_into, world_force_into)
from shared.aslac.orientation import (ACC_REJECTED, BAD_INPUT, FROZEN, MAG_REJECTED, RECOVERING,
                                      SATURATED, Orientation)
from shared.aslac.settings import Gains
from shared.aslac.stride import Stride, add_um
from shared.aslac.velocity import VelocityFilter
from shared.compat import const
from shared.fx import isqrt, lshift, mul, rshift, sat16, wrap_diff
from shared.fx_vec import mrotate_wide_into, norm3
from shared.protocol.encoder import Encoder

# flag bits of the `flags` output column (as host/reference/pipeline.py)
FIX = const(1)
DEAD_RECKONING = const(2)
ACC_SATURATED = const(4)
GYRO_SATURATED = const(8)
FROZEN_SENSOR = const(16)
GAP_BEFORE = const(32)
FIX_REJECTED = const(64)
ORIENT_ACC_REJECTED = const(128)
ORIENT_MAG_REJECTED = const(256)
STATIC = const(512)
FSR_DEGRADED = const(2048)      # an FSR dead or stuck, or no heel rise (contact.py, ankle.py)

_MAG_BITS = (0x02, 0x08, 0x20)     # HEALTH bits of the three magnetometers in `fresh`
_IMU_BITS = (0x01, 0x04, 0x10)     # and of the three accelerometer/gyro chips
_FSR_AT = const(27)
_CAP = const(0x20000000)

# t_us, v (um/s), p (mm), p remainder (um), sigma_v (mm/s Q4), sigma_p (mm), contact, flags,
# naive v (um/s), naive p (mm)
RECORD_FMT = "<Iiiiiiihhhiiiiii" + "BH" + "iiiiii"
RECORD_BYTES = struct.calcsize(RECORD_FMT)


class Aslac:
    """The whole filter for one wearer; step() once per sample."""

    def __init__(self, settings, calibration):
        s = settings
        cal = calibration
        self.s = s
        self.cal = cal
        self.gn = Gains()
        self.orient = [Orientation(s.for_pelvis() if k == 0 else s, cal.heading_t28[k],
                                   cal.hard_c[k]) for k in range(3)]
        # sensor -> world matrices (Q14) used downstream: the filters' own, or the thigh's and
        # shank's after the chain heading
        self.chain = ChainHeading(cal.y_q14) if s.chain_heading else None
        self.ms = [o.m for o in self.orient]
        if self.chain is not None:
            self.ms[1] = self.chain.m[0]
            self.ms[2] = self.chain.m[1]
        self.contact = Contact(s)
        self.ankle = AnkleStill()       # confirms foot flat on an insole without heel rise
        # error_state 2 ("auto"): the attitude-error model wants a standing start
        self.es = s.error_state == 1 or (s.error_state == 2 and s.bias_state == 1
                                         and s.bias_frame == 0
                                         and cal.static_us >= s.es_min_static_us)
        self.vel = ErrorStateFilter(s) if self.es else VelocityFilter(s)
        self.stride = Stride(s, s.even_ground != 0)
        self.omega = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]   # world rates rad/s Q20
        self.w_prev = [0, 0, 0]                           # pelvis world rate, previous sample
        self.alpha = [0, 0, 0]
        self.f = [0, 0, 0]
        self.a = [0, 0, 0]
        self.r = [0, 0, 0]
        self.t1 = [0, 0, 0]
        self.t2 = [0, 0, 0]
        self.ak = [0, 0, 0]
        self.kh = [0, 0, 0]
        self.hr = [0, 0, 0]
        self.lc = [0, 0, 0]       # leg chain root - ankle (eq. 14), um
        self.z = [0, 0, 0]
        self.u = [0, 0, 0]
        self.zvar = [0, 0, 0]
        self.rm = [0, 0, 0]
        self.nv = [0, 0, 0]       # naive velocity um/s
        self.na = [0, 0, 0]       # previous acceleration (naive trapezoid)
        self.nmm = [0, 0, 0]      # naive position mm + um remainder
        self.nfr = [0, 0, 0]
        self.nvp = [0, 0, 0]
        self.sv = [0, 0, 0]
        self.sp = [0, 0, 0]
        self.t_prev = 0
        self.started = False
        self.elapsed_us = 0
        self.steps = 0
        self.was_flat = False
        self.still_n = 0                # samples standing still with an FSR loaded (<= still_fix_n)
        self.leg_n = 0                  # samples with the legs still on a loaded foot (same cap)
        self.pelvis_was_bad = False     # the sample after a bad pelvis sample is held too (trapezoid)
        self.nominal_q30 = mul(settings.nominal_us, 70368744, 16)   # the sample period, s Q30
        self.contact_bits = 0
        self.quality = 0
        self.flags = 0
        self.fix = False
        self.flat = False
        self.n = 0
        self.record = bytearray(RECORD_BYTES)
        self.enc = Encoder()
        self.frame = None
        self._q_since = 0

    def _still(self, w):
        """True when the world rate w (Q20 rad/s) turns slower than still_rad_s."""
        return self._slower(w, self.s.still_q20)

    def _slower(self, w, lim_q20):
        """True when the rate w (Q20 rad/s, any frame) is below sqrt(lim_q20) (Q10 rad/s)."""
        n2 = 0
        for i in range(3):
            x = rshift(w[i], 10)           # Q10 rad/s, clamped so the squares fit
            if x > 16383:
                x = 16383
            elif x < -16383:
                x = -16383
            n2 += x * x
        return n2 < lim_q20

    def step(self, raw, t_us):
        s = self.s
        cal = self.cal
        gn = self.gn
        if self.started:
            dt = wrap_diff(t_us, self.t_prev)
        else:
            dt = s.nominal_us
        self.t_prev = t_us
        gn.update(s, dt)
        dt = gn.dt_us
        if self.started and self.elapsed_us < _CAP:
            self.elapsed_us += dt
        static = self.elapsed_us < cal.static_us
        flags = STATIC if static else 0
        if gn.gap and self.started:
            flags |= GAP_BEFORE
        self.started = True
        fresh = raw[31]
        bad_gyr = False
        pelvis_bad = False
        mag_used = False
        for k in range(3):
            o = self.orient[k]
            if fresh & _IMU_BITS[k]:
                of = o.update(raw, 9 * k, static, gn, (fresh & _MAG_BITS[k]) != 0)
            else:
                of = o.hold()
            if of & ACC_REJECTED:
                flags |= ORIENT_ACC_REJECTED
            if of & MAG_REJECTED:
                flags |= ORIENT_MAG_REJECTED
            else:
                mag_used = True
            if of & (SATURATED | FROZEN | BAD_INPUT | RECOVERING):    # recovering: tilt re-found
                bad_gyr = True
                if k == 0:
                    pelvis_bad = True
                if of & FROZEN:
                    flags |= FROZEN_SENSOR
                if of & SATURATED:
                    flags |= GYRO_SATURATED | ACC_SATURATED
        ms = self.ms
        ch = self.chain
        if ch is not None:      # the chain's EMA runs every sample
            ch.update(ms[0], self.orient[1].m, self.orient[2].m,   # held over bad input
                      0 if bad_gyr else gn.k_chain)
        om = self.omega
        wp = om[0]
        mrotate_wide_into(wp, ms[0], self.orient[0].w)
        # contact and the fix decision
        c = self.contact
        sw = s.swing_c             # the shank gyro (raw counts) above swing_c on some axis
        c.update(raw, _FSR_AT, static, gn,
                 raw[21] > sw or raw[21] < -sw or raw[22] > sw or raw[22] < -sw
                 or raw[23] > sw or raw[23] < -sw)
        if c.degraded:
            flags |= FSR_DEGRADED
        fix = c.flat
        if c.same and s.ankle_still_mm_s2 > 0:     # no heel rise: flat only with the ankle still
            flags |= FSR_DEGRADED
            if not self.ankle.update(self.orient[2], raw, cal, s, dt):
                fix = False
        else:
            self.ankle.on = False
        cand = s.static_is_fix and static and not fix
        ld = c.loaded
        # standing still at any time (beyond the paper): an FSR loaded, the pelvis still first
        loaded = ld[0] or ld[1] or ld[2] or ld[3]
        stand = s.still_fix_n > 0 and loaded and self._still(wp)
        if not stand:
            self.still_n = 0
        # the legs still on a loaded foot, the trunk free to turn (beyond the paper; the norm of
        # the bias-corrected sensor rate is the world rate's)
        legs = (s.still_fix_n > 0 and s.still_leg_q20 > 0 and loaded
                and self._slower(self.orient[1].w, s.still_leg_q20)
                and self._slower(self.orient[2].w, s.still_leg_q20))
        if not legs:
            self.leg_n = 0
        elif self.leg_n < s.still_fix_n:
            self.leg_n += 1
        lean = legs and self.leg_n >= s.still_fix_n
        if fix or cand or stand or lean:
            # thigh and shank frames and world rates: used only by eq. 5 and the still checks
            if ch is not None:
                ch.apply(self.orient[1].m, self.orient[2].m)
            for k in range(1, 3):
                mrotate_wide_into(om[k], ms[k], self.orient[k].w)
        if cand or stand:
            still = self._still(om[1]) and self._still(om[2]) and (stand or self._still(wp))
            if stand:
                if not still:
                    self.still_n = 0
                elif self.still_n < s.still_fix_n:
                    self.still_n += 1
            if still and (cand or self.still_n >= s.still_fix_n):
                fix = True
        wide = lean and not fix         # a fix from the still legs alone: its variance wider
        if lean:
            fix = True
        self.flat = fix                 # foot flat, whether or not the fix can be used
        if bad_gyr:
            fix = False
        if fix and not self.was_flat:
            self.steps = (self.steps + 1) & 0xFFFF
        self.was_flat = fix
        # eq. 1: root acceleration
        m = self.orient[0].m
        world_force_into(self.f, m, raw, 0)
        mrotate_wide_into(self.r, m, cal.pelvis_off_um)
        first = self.n == 0
        alpha_into(self.alpha, wp, self.w_prev, dt, first)
        a = self.a
        root_acceleration_into(a, self.f, cal.g_um_s2, self.alpha, wp, self.r, self.t1, self.t2)
        if not fresh & 0x01:    # no pelvis sample: no acceleration (the float's finite_or 0)
            for i in range(3):
                a[i] = 0
        # eq. 5: kinematic root velocity, its variance (eq. 6-7) and the leg chain: only
        # needed while the foot is flat (a fix), so skipped in swing
        if fix:
            mrotate_wide_into(self.ak, ms[2], cal.shank_z_um)
            mrotate_wide_into(self.kh, ms[1], cal.thigh_z_um)
            mrotate_wide_into(self.hr, m, cal.hip_um)
            hr = self.hr
            for i in range(3):
                hr[i] = -hr[i]
            z = self.z
            u = self.u
            zv = self.zvar
            for i in range(3):
                zv[i] = s.model_var_q8
            cross_into(u, om[2], self.ak)
            term_var_into(zv, om[2], self.ak, u, cal.klen_shank_q30, 0, s, self.rm)
            for i in range(3):
                z[i] = u[i]
            cross_into(u, om[1], self.kh)
            term_var_into(zv, om[1], self.kh, u, cal.klen_thigh_q30, 0, s, self.rm)
            for i in range(3):
                z[i] = sat29(z[i] + u[i])
            cross_into(u, wp, hr)
            term_var_into(zv, wp, hr, u, 0, cal.hip_sigma_mm, s, self.rm)
            ch = self.lc
            for i in range(3):
                z[i] = sat29(z[i] + u[i])
                ch[i] = sat29(self.ak[i] + self.kh[i] + hr[i])
                if wide:                # the foot may roll on its loaded part
                    x = zv[i] + s.still_leg_var_q8
                    zv[i] = x if x < 0x1FFFFFFF else 0x1FFFFFFF
        # eq. 2, 4, 8-13: velocity filter
        vf = self.vel
        extra = 0
        if pelvis_bad:      # an untrusted pelvis sample may hide bad_accel for one period
            x = mul(s.bad_accel_mm_s2, gn.dt_q30, 30)
            x = x if x < 16383 else 16383
            extra = lshift(x * x, 8)
            if extra > 0x1FFFFFFF:
                extra = 0x1FFFFFFF
        if gn.gap and not first:   # the trapezoid over missing samples is off by up to half
            ap = vf.a_prev         # the change of a across them (as the float reference)
            d = self.t1            # scratch: each change held to 2^28 um/s^2 (27 g), norm < 2^29
            for i in range(3):
                x = a[i] - ap[i]
                d[i] = x if -0x10000000 < x < 0x10000000 else (
                    0x10000000 if x > 0 else -0x10000000)
            x = mul(norm3(d[0], d[1], d[2]), gn.dt_q30 - self.nominal_q30, 30) // 2000  # mm/s
            x = lshift(x * x, 8) if x < 16383 else 0x1FFFFFFF
            extra = extra + x if extra < 0x1FFFFFFF - x else 0x1FFFFFFF
        if self.es:         # eq. 1': the attitude error's coupling for this sample
            vf.couple(m, self.f)
        elif s.bias_frame:  # bias held in the pelvis heading frame: turned with the pelvis
            vf.turn(ms[0], cal.y_q14[0])
        # the first sample has no interval before it: nothing to integrate (float dt = 0)
        vf.predict(a, 0 if first else gn.dt_q30, extra, pelvis_bad or self.pelvis_was_bad,
                   0 if first else gn.step_q30)
        self.pelvis_was_bad = pelvis_bad
        vflag = vf.update(fix, self.z, self.zvar, dt)
        if vflag == velocity.FIX:
            flags |= FIX
        elif vflag == velocity.FIX_REJECTED:
            flags |= FIX_REJECTED
        if vf.since_fix_us > s.dead_reckoning_us:
            flags |= DEAD_RECKONING
        applied = vflag == velocity.FIX
        # eq. 14-17: position
        st = self.stride
        st.update(vf.v, vf.pvv, applied, self.lc, gn.dt_q30)
        # naive integration (eq. 1-2 alone)
        nv = self.nv
        na = self.na
        nvp = self.nvp
        for i in range(3):
            nvp[i] = nv[i]
            if not first:
                nv[i] = sat29(nv[i] + mul((a[i] + na[i]) >> 1, gn.dt_q30, 30))
                add_um(self.nmm, self.nfr, i, rshift(mul(nv[i] + nvp[i], gn.dt_q30, 30), 1))
            na[i] = a[i]
        self.n += 1
        # outputs
        sv = self.sv
        sp = self.sp
        smax = 0
        for i in range(3):
            sv[i] = isqrt(vf.pvv[i])                # (mm/s) Q4
            if sv[i] > smax:
                smax = sv[i]
            sp[i] = isqrt(st.var[i])                # mm
        self.fix = applied
        self.flags = flags
        cb = 1 if applied else 0
        for i in range(4):
            if c.loaded[i]:
                cb |= 2 << i
        self.contact_bits = cb
        q = 1
        if applied:
            q |= 4
        if mag_used:
            q |= 8
        if flags & (ACC_SATURATED | GYRO_SATURATED):
            q |= 0x20
        if bad_gyr or c.degraded:               # QUALITY degraded: fewer inputs
            q |= 0x10
        if static:
            q |= 0x80
        self._q_since |= q
        v = vf.v
        pm = st.mm
        pf = st.fr
        struct.pack_into(RECORD_FMT, self.record, 0, t_us, v[0], v[1], v[2], pm[0], pm[1], pm[2],
                         pf[0], pf[1], pf[2], sv[0], sv[1], sv[2], sp[0], sp[1], sp[2],
                         1 if self.flat else 0, flags, nv[0], nv[1], nv[2],
                         self.nmm[0], self.nmm[1], self.nmm[2])
        if self.n % s.state_every == 0:
            sg = rshift(smax, 6)                    # Q4 mm/s -> 4 mm/s per LSB
            self.frame = self.enc.state(t_us, sat16(_um_to_mm(v[0])),
                                        sat16(_um_to_mm(v[1])), sat16(_um_to_mm(v[2])),
                                        pm[0], pm[1], sat16(pm[2]), sg if sg < 255 else 255,
                                        cb, self._q_since, self.steps)
            self._q_since = 0


def _um_to_mm(x):
    """um -> mm, rounded (ties away from zero). |x| <= 2^30 - 1."""
    if x >= 0:
        return (x + 500) // 1000
    return -((500 - x) // 1000)
