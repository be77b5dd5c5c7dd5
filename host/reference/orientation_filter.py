"""Causal per-sample orientation filter for one IMU: `OrientationFilter(params, rate_hz).update(...)`.

Structure (a complementary filter in the VQF arrangement, chosen because every step is a small
closed-form update that ports to fixed point; no matrix covariance):

  q = Rz(delta) * q_inc * q_gyr            sensor -> world (x east, y north, z up)

  q_gyr   strapdown integration of the bias-corrected gyro (sensor -> gyro frame I)
  q_inc   inclination correction I -> E': the specific force rotated into I is low-passed
          (2nd-order Butterworth, tau_acc_s) and the smallest rotation taking the low-passed
          vector onto +z is applied in full every sample. In I the translational acceleration of
          gait averages to zero over a few seconds, so no acceleration model is needed; impacts
          (| |f| - g | large) may be kept out of the low-pass (acc_reject_m_s2; off by default, see
          orientation_params.py for why).
  delta   heading offset (rad) about world z, pulled towards the magnetometer heading with time
          constant tau_mag_s; the magnetometer never touches inclination. A sample is used only
          while its field norm and dip angle match the reference learnt in the static period.
  b       gyro bias (rad/s, sensor frame) with scalar covariance p*I3: Kalman update with the raw
          gyro at rest (static start and detected rests; the mean over the rest so far as one
          measurement that knows a standing wearer sways), plus slow integral action on the
          inclination correction in motion.

Bad input (saturation, frozen sensor, NaN, gaps in t) keeps the filter finite and is flagged;
afterwards the low-pass and the heading run with short time constants for a few seconds
("recovery", recover_* settings) so the attitude re-converges fast. A saturated accelerometer
sample never enters the inclination. When the rotation itself is lost (gyro saturated: beyond
2000 deg/s the true rotation is unknown; frozen longer than gap_reset_s) the inclination restarts
from the running mean of gravity as at a moving start (flag RECOVERING meanwhile) and after a
saturated gyro the heading is re-set from the next accepted magnetometer sample. Optional (off by default):
an online hard-iron estimate (orientation_hardiron.py, 3 states with a 3x3 covariance).
Cost: ~20-30 us per sample in CPython on this machine (tools/bench orient_us_per_sample_ours).
"""
import math

from .orientation_hardiron import HardIronEstimator
from .orientation_math import butter2 as _butter2  # noqa: F401  (host/engines/params.py uses it)
from .orientation_math import lp_gain as _k
from .orientation_math import qmul as _qmul
from .orientation_math import qnorm as _qnorm
from .orientation_math import qrot as _qrot
from .orientation_math import wrap as _wrap
from .orientation_params import (ACC_REJECTED, BAD_INPUT, FROZEN, GAP, MAG_REJECTED,
                                 RECOVERING, REST, SATURATED, OrientationParams)

_HALF_PI = 0.5 * math.pi
# after a saturated gyro, a heading error above this at the first accepted field sample is the
# lost rotation and is taken at once; below it, it may come from the tilt still left after the
# mean (a 10 deg tilt error shows as ~17 deg of heading at a 60 deg dip) and is filtered
SNAP_RAD = math.radians(30.0)


class OrientationFilter:
    """One IMU's orientation; call update() once per sample in time order."""

    def __init__(self, params=None, rate_hz=100.0):
        if rate_hz <= 0:
            raise ValueError("orientation filter: rate_hz must be > 0, got %r" % (rate_hz,))
        self.p = params if params is not None else OrientationParams()
        self.rate_hz = float(rate_hz)
        self.lpf = _butter2(self.p.tau_acc_s, self.rate_hz)
        self.lpf_fast = _butter2(self.p.tau_acc_recover_s, self.rate_hz)
        self.recover_time = 0.0      # > 0: fast re-convergence after an interruption
        self.recover_mag_time = 0.0  # > 0: faster heading correction (longer than the above)
        self.recover_pending = False
        self.lp_fast_mode = False
        self.q_gyr = [1.0, 0.0, 0.0, 0.0]
        self.q_inc = [1.0, 0.0, 0.0, 0.0]
        self.delta = 0.0
        self.heading_init = False
        self.bias = [0.0, 0.0, 0.0]
        self.bias_var = self.p.bias_sigma_init_rad_s ** 2
        self.acc_init = False
        self.init_time = -1.0                      # >= 0: inclination from the running mean
        self.init_n = 0                            # samples in that mean
        self.init_sum = [0.0, 0.0, 0.0]            # sum of the specific force, gyro frame
        self.init_moving = False                   # a sample of the mean was not static
        self.lp_x = [[0.0] * 3 for _ in range(2)]   # biquad input history x[n-1], x[n-2]
        self.lp_y = [[0.0] * 3 for _ in range(2)]   # output history
        self.rest_gyr = [0.0, 0.0, 0.0]
        self.rest_acc = [0.0, 0.0, 0.0]
        self.rest_time = 0.0
        self.rb_sum = [0.0, 0.0, 0.0]              # this rest's gyro sum, rad/s
        self.rb_n = 0                              # its samples (0: not in a rest)
        self.rb_time = 0.0                         # its duration, s
        self.rb_bias = [0.0, 0.0, 0.0]             # the bias and its variance at its start
        self.rb_var = 0.0
        self.rest_init = False
        self.mag_ref_norm = 0.0
        self.mag_ref_dip = 0.0
        self.mag_learn_n = 0
        self.mag_learn_time = 0.0
        self.mag_ref_fixed = False
        self.mag_cand = None                       # [norm, dip, time stable]
        self.mag_learn_raw = [0.0, 0.0, 0.0]       # mean raw field while learning (sensor)
        self.mag_learn_q6 = None                   # attitude at the end of static learning
        self.mag_ref_b = [0.0, 0.0, 0.0]           # hard iron the reference was computed with
        self.mag_heading_b = [0.0, 0.0, 0.0]       # hard iron when the heading last re-converged
        self.hard_iron = (HardIronEstimator(self.rate_hz, self.p.hard_iron_step_s,
                                            self.p.hard_iron_sigma0_ut, self.p.hard_iron_noise_ut)
                          if self.p.hard_iron else None)
        self.last_raw = None
        self.last_gyr = None
        self.frozen_time = 0.0
        self.bad_time = 0.0                        # time held over invalid samples
        self.t_prev = None
        self.gap_reset = False
        self.reinit = False          # the running mean restarted after a fault: RECOVERING
        self.heading_snap = False    # after a saturated gyro: a large heading error is taken at once
        # heading Kalman filter (params.heading_kf): rate bias about the vertical (rad/s), the
        # covariance of (delta, bias), and this period's field heading errors
        self.hk_on = False
        self.hk_b = 0.0
        self.hk_p00 = self.hk_p01 = self.hk_p11 = 0.0
        self.hk_sum = 0.0
        self.hk_n = 0
        self.hk_t = 0.0
        self.hk_e2 = math.radians(self.p.mag_sigma_init_deg) ** 2

    # -- pieces -----------------------------------------------------------------------------
    def _lowpass(self, v):
        fast = self.recover_time > 0
        if fast != self.lp_fast_mode:    # switching time constant: restart from steady state,
            self.lp_fast_mode = fast     # else the slow filter carries on the fast one's slope
            self._lowpass_reset(self.lp_y[0])
        b0, b1, b2, a1, a2 = self.lpf_fast if fast else self.lpf
        x1, x2 = self.lp_x
        y1, y2 = self.lp_y
        out = [b0 * v[i] + b1 * x1[i] + b2 * x2[i] - a1 * y1[i] - a2 * y2[i] for i in range(3)]
        self.lp_x = [list(v), x1]
        self.lp_y = [out, y1]
        return out

    def _lowpass_reset(self, v):
        self.lp_x = [list(v), list(v)]
        self.lp_y = [list(v), list(v)]

    def _rest_detect(self, gyr, acc, dt):
        """(rest, still): still = this sample is close to the low-passes of gyro and acc;
        rest = still for rest_min_s."""
        p = self.p
        if not self.rest_init:
            self.rest_gyr = list(gyr)
            self.rest_acc = list(acc)
            self.rest_init = True
        k = _k(dt, p.rest_tau_s)
        rg = self.rest_gyr
        ra = self.rest_acc
        dg = 0.0
        da = 0.0
        for i in range(3):
            e = gyr[i] - rg[i]
            rg[i] += k * e
            dg += e * e * (1.0 - k) * (1.0 - k)
            e = acc[i] - ra[i]
            ra[i] += k * e
            da += e * e * (1.0 - k) * (1.0 - k)
        lim = p.bias_max_rad_s + p.rest_gyr_dev_rad_s
        still = (dg < p.rest_gyr_dev_rad_s ** 2 and da < p.rest_acc_dev_m_s2 ** 2
                 and rg[0] * rg[0] + rg[1] * rg[1] + rg[2] * rg[2] < lim * lim)
        self.rest_time = self.rest_time + dt if still else 0.0
        return self.rest_time >= p.rest_min_s, still

    def _bias_rest_update(self, gyr, dt):
        """Kalman update of the bias at rest (true rate = 0) with the mean rate over the whole
        rest so far as ONE measurement from the bias the rest began with. A standing body is
        not still to the gyro: it sways, and settles after a stop, within a small angle, so the
        mean of T seconds carries up to rest_sway_rad / T of the wearer's own rate besides the
        gyro noise. A short rest (a stop, a 0.3 s static start) then moves the bias little,
        a long one converges on its mean. rest_window_s = 0: every sample a measurement of
        noise gyr_noise_rad_s (the earlier filter)."""
        p = self.p
        lim = p.bias_max_rad_s
        if p.rest_window_s <= 0:
            r = p.gyr_noise_rad_s ** 2
            k = self.bias_var / (self.bias_var + r)
            for i in range(3):
                self.bias[i] = min(lim, max(-lim, self.bias[i] + k * (gyr[i] - self.bias[i])))
            self.bias_var *= (1.0 - k)
            return
        if self.rb_n == 0 or self.rb_n >= 4096 or self.rb_time >= p.rest_window_s:
            self.rb_bias = list(self.bias)        # a rest (or its next window) starts from here
            self.rb_var = self.bias_var
            self.rb_sum = [0.0, 0.0, 0.0]
            self.rb_n = 0
            self.rb_time = 0.0
        sm = self.rb_sum
        for i in range(3):
            sm[i] += gyr[i]
        self.rb_n += 1
        self.rb_time += dt
        n, T = self.rb_n, self.rb_time
        if T <= 0.0:
            return
        r = p.gyr_noise_rad_s ** 2 / n + (p.rest_sway_rad / T) ** 2
        k = self.rb_var / (self.rb_var + r)
        b = self.rb_bias
        for i in range(3):
            self.bias[i] = min(lim, max(-lim, b[i] + k * (sm[i] / n - b[i])))
        self.bias_var = self.rb_var * (1.0 - k)

    def _mag_reference_refresh(self):
        """Recompute the static-start reference with the current hard-iron estimate."""
        b = self.hard_iron.b
        hb = self.mag_heading_b
        if abs(b[0] - hb[0]) + abs(b[1] - hb[1]) + abs(b[2] - hb[2]) > 2.0:
            self.mag_heading_b = list(b)         # the heading followed a wrong field: redo it
            self.recover_mag_time = self.p.recover_mag_s
        if (self.mag_learn_q6 is None or abs(b[0] - self.mag_ref_b[0]) + abs(b[1] - self.mag_ref_b[1])
                + abs(b[2] - self.mag_ref_b[2]) < 0.5):
            return
        raw = self.mag_learn_raw
        m = _qrot(self.mag_learn_q6, [raw[0] - b[0], raw[1] - b[1], raw[2] - b[2]])
        norm = math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])
        if norm > 1e-6:
            self.mag_ref_norm = norm
            self.mag_ref_dip = math.asin(max(-1.0, min(1.0, m[2] / norm)))
        self.mag_ref_b = list(b)

    def _mag_update(self, mag_raw, q6, dt, learning):
        """Heading correction; returns True if the sample was used."""
        p = self.p
        mag = mag_raw
        if self.hard_iron is not None:
            b = self.hard_iron.b
            mag = [mag_raw[0] - b[0], mag_raw[1] - b[1], mag_raw[2] - b[2]]
        m = _qrot(q6, mag)
        norm = math.sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2])
        if not norm > 1e-6:
            return False
        dip = math.asin(max(-1.0, min(1.0, m[2] / norm)))
        if learning or not self.mag_ref_fixed and self.mag_learn_time < p.mag_learn_s:
            self.mag_learn_n += 1
            self.mag_learn_time += dt
            w = 1.0 / self.mag_learn_n
            self.mag_ref_norm += w * (norm - self.mag_ref_norm)
            self.mag_ref_dip += w * (dip - self.mag_ref_dip)
            for i in range(3):
                self.mag_learn_raw[i] += w * (mag_raw[i] - self.mag_learn_raw[i])
            self.mag_learn_q6 = list(q6) if learning else None
            if self.hard_iron is not None:
                self.mag_ref_b = list(self.hard_iron.b)
            ok = True
        else:
            self.mag_ref_fixed = True
            if self.hard_iron is not None:
                self._mag_reference_refresh()
            tol_dip = math.radians(p.mag_dip_tol_deg)
            # while recovering the inclination may be off, so only the (attitude-free) norm counts
            ok = (abs(norm - self.mag_ref_norm) < p.mag_norm_tol * self.mag_ref_norm
                  and (abs(dip - self.mag_ref_dip) < tol_dip or self.recover_time > 0))
            if ok:
                self.mag_cand = None
            else:   # a different but steady field for mag_relearn_s becomes the new reference
                c = self.mag_cand
                if (c is not None and abs(norm - c[0]) < p.mag_norm_tol * c[0]
                        and abs(dip - c[1]) < tol_dip):
                    c[2] += dt
                    if c[2] >= p.mag_relearn_s:
                        self.mag_ref_norm, self.mag_ref_dip = c[0], c[1]
                        self.mag_cand = None
                        ok = True
                else:
                    self.mag_cand = [norm, dip, 0.0]
        horiz = math.sqrt(m[0] * m[0] + m[1] * m[1])
        if not ok or horiz < p.mag_min_horizontal * norm:
            return False
        err = _wrap(_HALF_PI - math.atan2(m[1], m[0]) - self.delta)   # field horizontal -> +y
        snap = self.heading_snap and self.init_time < 0.0    # tilt known again
        if snap:
            self.heading_snap = False
        if not self.heading_init or snap and abs(err) > SNAP_RAD:
            self.delta = _wrap(self.delta + err)
            if p.heading_kf:
                self._heading_start(first=not self.heading_init)
            self.heading_init = True
        elif p.heading_kf and self.recover_mag_time <= 0:
            self._heading_measure(err, dt)
        else:
            tau = p.tau_mag_recover_s if self.recover_mag_time > 0 else p.tau_mag_s
            self.delta = _wrap(self.delta + _k(dt, tau) * err)
            if p.heading_kf:
                self._heading_start(first=False)   # recovering: the offset is not known well
        return True

    # -- heading Kalman filter (params.heading_kf) -------------------------------------------
    def _heading_start(self, first):
        """The offset was just set from the field (first: the filter starts)."""
        p = self.p
        if first:
            self.hk_on = True
            self.hk_b = 0.0
            self.hk_p00 = math.radians(p.heading_p0_deg) ** 2
            self.hk_p11 = math.radians(p.heading_bias0_dps) ** 2
        else:
            self.hk_p00 = math.radians(p.heading_recover_deg) ** 2
        self.hk_p01 = 0.0
        self.hk_sum = 0.0
        self.hk_n = 0

    def _heading_measure(self, err, dt):
        """One field sample's heading error (rad): into this period's mean and the spread."""
        e = max(-_HALF_PI, min(_HALF_PI, err))
        self.hk_sum += e
        self.hk_n += 1
        self.hk_e2 += _k(dt, self.p.mag_adapt_s) * (e * e - self.hk_e2)

    def _heading_predict(self, dt):
        """Every sample: delta follows the bias; once per period the field's mean error."""
        p = self.p
        self.delta = _wrap(self.delta - self.hk_b * dt)
        p00, p01, p11 = self.hk_p00, self.hk_p01, self.hk_p11
        self.hk_p00 = min(p00 - 2.0 * dt * p01 + dt * dt * p11
                          + math.radians(p.heading_rw_deg_sqrt_s) ** 2 * dt,
                          math.radians(p.heading_recover_deg) ** 2)
        lim = math.radians(p.heading_recover_deg) * math.radians(p.heading_bias_sigma_max_dps)
        self.hk_p01 = max(-lim, min(lim, p01 - dt * p11))
        self.hk_p11 = min(p11 + math.radians(p.heading_bias_rw_dps_sqrt_s) ** 2 * dt,
                          math.radians(p.heading_bias_sigma_max_dps) ** 2)
        self.hk_t += dt
        if self.hk_t < p.heading_kf_period_s:
            return
        self.hk_t = 0.0
        if not self.hk_n:
            return
        z = self.hk_sum / self.hk_n
        self.hk_sum = 0.0
        self.hk_n = 0
        p00, p01, p11 = self.hk_p00, self.hk_p01, self.hk_p11
        r = min(max(self.hk_e2 - p00, math.radians(p.mag_sigma_min_deg) ** 2),
                math.radians(p.mag_sigma_max_deg) ** 2)
        s = p00 + r
        k0, k1 = p00 / s, p01 / s
        self.delta = _wrap(self.delta + k0 * z)
        bmax = math.radians(p.heading_bias_max_dps)
        self.hk_b = max(-bmax, min(bmax, self.hk_b + k1 * z))
        self.hk_p11 = p11 - k1 * p01
        self.hk_p01 = p01 - k0 * p01
        self.hk_p00 = p00 - k0 * p00

    def _init_mean(self, a_i, dt, static):
        """Start / long gap: inclination from the running mean of the specific force in the
        gyro frame for init_mean_s, then the low-pass from that mean (recovery time constants
        for recover_s unless every sample of the mean was in the declared static period)."""
        s = self.init_sum
        for i in range(3):
            s[i] += a_i[i]
        self.init_n += 1
        self.init_time += dt
        m = [s[0] / self.init_n, s[1] / self.init_n, s[2] / self.init_n]
        if not static:
            self.init_moving = True
        if self.init_moving:
            self.recover_time = self.p.recover_s        # bias in motion paused, dip not checked
        if self.init_time >= self.p.init_mean_s:
            self.init_time = -1.0
            self.lp_fast_mode = self.init_moving
            self._lowpass_reset(m)
            if self.reinit:                  # heading: re-converge fast, now on a good tilt
                self.reinit = False
                self.recover_mag_time = self.p.recover_mag_s
        return m

    # -- one sample --------------------------------------------------------------------------
    def update(self, t, acc, gyr, mag=None, static=False):
        """Advance to time t (s) with acc (m/s^2), gyr (rad/s), mag (uT or None), sensor frame.

        static=True marks the declared static start (rest without waiting rest_min_s, magnetic
        reference learning). Returns (q [w,x,y,z] sensor->world, flags)."""
        p = self.p
        flags = 0
        nominal = 1.0 / self.rate_hz
        if self.t_prev is None:
            dt = nominal
        else:
            dt = t - self.t_prev
            if not dt > 0.0:            # repeated or reversed time stamp: integrate nothing
                dt = 0.0
            elif dt > p.gap_factor * nominal:
                flags |= GAP
                if dt > p.gap_reset_s:
                    self.gap_reset = True
        self.t_prev = t
        if not math.isfinite(acc[0] + acc[1] + acc[2] + gyr[0] + gyr[1] + gyr[2]):
            flags |= BAD_INPUT | ACC_REJECTED | MAG_REJECTED
            self.recover_pending = True
            self.bad_time += dt
            if self.bad_time > p.gap_reset_s:        # held this long: treat as a long gap
                self.gap_reset = True
            return self._output(), flags
        self.bad_time = 0.0
        raw = (acc[0], acc[1], acc[2], gyr[0], gyr[1], gyr[2])
        if raw == self.last_raw:
            self.frozen_time += dt
        else:
            self.frozen_time = 0.0
        self.last_raw = raw
        if self.frozen_time >= p.frozen_s and self.frozen_time > 0.0:
            flags |= FROZEN | ACC_REJECTED | MAG_REJECTED
            self.recover_pending = True
            if self.frozen_time > p.gap_reset_s:    # held this long: treat as a long gap
                self.gap_reset = True
            return self._output(), flags
        gyr_sat = max(abs(gyr[0]), abs(gyr[1]), abs(gyr[2])) >= p.gyr_range_rad_s
        acc_sat = max(abs(acc[0]), abs(acc[1]), abs(acc[2])) >= p.acc_range_m_s2
        sat = gyr_sat or acc_sat
        if sat:
            flags |= SATURATED
        if acc_sat:
            flags |= ACC_REJECTED

        # gyro bias: prediction, rest update
        self.bias_var += p.bias_drift_rad_s_per_sqrt_s ** 2 * dt
        at_rest, still = self._rest_detect(gyr, acc, max(dt, 1e-6))
        at_rest = at_rest or (static and still)   # declared static: no wait, but still needed
        if at_rest and not sat:
            flags |= REST
            self._bias_rest_update(gyr, dt)
        else:
            self.rb_n = 0                          # the rest ended: the next one starts anew

        # strapdown integration of the bias-corrected rate
        g = gyr
        spread = 0.0        # how far the trapezoid over a gap may be off, rad
        if flags & GAP and self.last_gyr is not None:   # over a gap: mean of both ends' rates
            g = [0.5 * (gyr[i] + self.last_gyr[i]) for i in range(3)]
            d = [gyr[i] - self.last_gyr[i] for i in range(3)]
            spread = 0.5 * math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) * dt
        self.last_gyr = gyr
        wx, wy, wz = g[0] - self.bias[0], g[1] - self.bias[1], g[2] - self.bias[2]
        rate = math.sqrt(wx * wx + wy * wy + wz * wz)
        ang = rate * dt
        # a gap up to short_gap_s is integrated through: its trapezoid is off by less than the
        # fast recovery's own error in gait (3-4 deg of acceleration in the tilt, the heading
        # pulled onto the field for recover_mag_s); a longer one may hide any rotation, and is
        # recovered from when the sensor turned by more than recover_deg across it, or (the
        # pelvis: recover_spread_deg) when the trapezoid may be off by more than that: a steady
        # turn is integrated through exactly, what a gap hides is the rate changing inside it.
        # (0.5 us tolerance: the board compares whole microseconds, and a gap of exactly
        # short_gap_s summed in float lands on either side of it at random)
        off, lim = (ang, p.recover_deg) if p.recover_spread_deg is None else \
            (spread, p.recover_spread_deg)
        lost = flags & GAP and dt > p.short_gap_s + 5e-7 and off > math.radians(lim)
        if self.recover_pending or gyr_sat or lost:
            self.recover_time = p.recover_s      # the attitude may be off: re-converge fast
            self.recover_mag_time = p.recover_mag_s
            self.recover_pending = False
        if ang > 1e-12:
            s = math.sin(0.5 * ang) / rate
            self.q_gyr = _qnorm(_qmul(self.q_gyr, [math.cos(0.5 * ang), s * wx, s * wy, s * wz]))

        # inclination from the low-passed specific force in the gyro frame
        fn = math.sqrt(acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2])
        a_i = _qrot(self.q_gyr, acc)
        if not self.acc_init or self.gap_reset or gyr_sat:   # start / long gap / rotation lost:
            if self.acc_init:                                 # the mean of gravity again
                self.reinit = True
            if gyr_sat:
                self.heading_snap = True
            self.acc_init = True
            self.init_time = 0.0
            self.init_n = 0
            self.init_sum = [0.0, 0.0, 0.0]
            self.init_moving = False
        if self.reinit or self.heading_snap and self.recover_time > 0:   # tilt / heading not back
            flags |= RECOVERING
        # while the inclination is the running mean of gravity (start, after a long gap) its
        # corrections are the attitude being found, not a rate error: no bias from them
        initialising = self.init_time >= 0.0
        if initialising:
            lp = None if sat else self._init_mean(a_i, dt, static)
        elif acc_sat or p.acc_reject_m_s2 is not None and abs(fn - p.g_m_s2) > p.acc_reject_m_s2:
            flags |= ACC_REJECTED
            lp = self.lp_y[0]
        else:
            lp = self._lowpass(a_i)
        an = 0.0
        if lp is not None:
            a_e = _qrot(self.q_inc, lp)
            an = math.sqrt(a_e[0] * a_e[0] + a_e[1] * a_e[1] + a_e[2] * a_e[2])
        if an > 1e-6:
            ax, ay, az = a_e[0] / an, a_e[1] / an, a_e[2] / an
            if az > -0.9999:
                cw = math.sqrt(0.5 * (az + 1.0))
                corr = [cw, 0.5 * ay / cw, -0.5 * ax / cw, 0.0]
            else:
                corr = [0.0, 1.0, 0.0, 0.0]
            self.q_inc = _qnorm(_qmul(corr, self.q_inc))
        q6 = _qmul(self.q_inc, self.q_gyr)
        if an > 1e-6:
            # motion bias: the correction angle (world) maps to a rate error in the sensor frame
            if (p.tau_bias_motion_s > 0 and not at_rest and flags & ACC_REJECTED == 0
                    and self.recover_time <= 0 and not initialising
                    and rate < p.motion_bias_max_rate_rad_s and dt > 0):
                c_s = _qrot([q6[0], -q6[1], -q6[2], -q6[3]], [2.0 * corr[1], 2.0 * corr[2], 0.0])
                lim = p.bias_max_rad_s
                for i in range(3):
                    b = self.bias[i] - c_s[i] / p.tau_bias_motion_s
                    self.bias[i] = min(lim, max(-lim, b))

        # heading from the magnetometer
        if self.hk_on:
            self._heading_predict(dt)
        used = False
        if mag is not None and not self.reinit and math.isfinite(mag[0] + mag[1] + mag[2]):
            if self.hard_iron is not None:
                self.hard_iron.update(self.q_gyr, mag)
            used = self._mag_update(mag, q6, max(dt, 1e-6), static)
        if not used:
            flags |= MAG_REJECTED
        self.gap_reset = False
        self.recover_time -= dt
        self.recover_mag_time -= dt
        return self._output(q6), flags

    def _output(self, q6=None):
        """Rz(delta) * q_inc * q_gyr, written out for a rotation about z."""
        if q6 is None:
            q6 = _qmul(self.q_inc, self.q_gyr)
        h = 0.5 * self.delta
        c, s = math.cos(h), math.sin(h)
        w, x, y, z = q6
        return [c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w]
