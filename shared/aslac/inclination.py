"""Inclination of one IMU's orientation filter (port of the float reference's low-pass in the
gyro frame and its smallest-rotation correction), integers; the pieces Orientation.update calls.

  lowpass      2nd-order low-pass of the specific force in the gyro-integrated frame (Q12
               counts), state-variable form with the float Butterworth's poles
  init_mean    start / long gap: the running mean of the specific force instead, for
               init_mean_us, then the low-pass from that mean
  tilt_correct the smallest rotation taking the low-pass output onto +z, applied to q_inc (Q28)
Functions of the Orientation object `o` (its preallocated lists), as heading.mag_update; no
allocation.
"""
from shared.compat import const
from shared.fx import div, mul
from shared.fx_quat28 import q28_mul_into, q28_normalize_into, q28_renorm_into, q28_to_q14_into
from shared.fx_quat import qmatrix_into
from shared.fx_vec import mrotate_wide_into, norm3

_ONE28 = const(0x10000000)
_LP_MAX = const(0xFFFFFFF)        # low-pass output saturates at 2^28 - 1 (Q12 counts)
_S2_EXACT = const(0x8000)         # tilt^2 (Q28) below which one Newton renorm is exact

def lp_reset(o, v):
    """Low-pass state set to v (Q12 counts), at rest."""
    for i in range(3):
        o.lp_y[i] = v[i]
        o.lp_d[i] = 0


def lowpass(o, v):
    """2nd-order low-pass of v (Q12 counts) in place, state-variable form with the poles of
    the float reference's bilinear Butterworth (a1 = A + B - 2, a2 = 1 - B):
        d += A (x - y) - B d   (d: y's step, Q12 counts * 2^8)     y += d
    so the tiny A (2.2e-5 at tau 3 s, 100 Hz) acts on a 2^8 finer state: dead band 0.04
    counts instead of the 16 counts of a direct-form biquad."""
    s = o.s
    fast = o.recover_us > 0
    if fast != o.lp_fast:
        o.lp_fast = fast
        lp_reset(o, o.lp_y)
    if fast:
        ka = s.lpf_a_q30
        kb = s.lpf_b_q30
    else:
        ka = s.lp_a_q30
        kb = s.lp_b_q30
    y = o.lp_y
    d = o.lp_d
    for i in range(3):
        yi = y[i]
        di = d[i] + mul(ka, v[i] - yi, 22) - mul(kb, d[i], 30)
        if di > 0x1FFFFFFF:
            di = 0x1FFFFFFF
        elif di < -0x1FFFFFFF:
            di = -0x1FFFFFFF
        d[i] = di
        yi += (di >> 7) + 1 >> 1 if di >= 0 else -((-di >> 7) + 1 >> 1)   # rshift(di, 8)
        if yi > _LP_MAX:
            yi = _LP_MAX
        elif yi < -_LP_MAX:
            yi = -_LP_MAX
        y[i] = yi
        v[i] = yi


def init_mean(o, v, dt, static):
    """Start / long gap: inclination from the running mean of the specific force in the gyro
    frame (v, counts, replaced by the mean in Q12) for init_mean_us, then the low-pass from
    that mean (recovery time constants unless every sample was in the static start)."""
    sm = o.init_sum
    o.init_n += 1
    for i in range(3):
        sm[i] += v[i]                       # < 56755 * samples in init_mean_us
        v[i] = div(sm[i], o.init_n, 12)
    o.init_us += dt
    if not static:
        o.init_moving = True
    if o.init_moving:
        o.recover_us = o.s.recover_us    # bias in motion paused, dip not checked
    if o.init_us >= o.s.init_mean_us or o.init_n >= 4096:   # (sum < 2^28)
        o.init_us = -1
        o.lp_fast = o.init_moving
        lp_reset(o, v)
        if o.reinit:                     # heading: re-converge fast, now on a good tilt
            o.reinit = False
            o.recover_mag_us = o.s.recover_mag_us


def tilt_correct(o, v, m):
    """Rotate q_inc by the smallest rotation taking the low-pass output v (gyro frame, Q12
    counts; overwritten) onto +z; o.u[0], o.u[1] get that direction's x, y (Q28). m: 9-list
    scratch. False when v is zero (no correction)."""
    qi = o.q_inc
    q28_to_q14_into(o.q14, qi)
    qmatrix_into(m, o.q14)
    mrotate_wide_into(v, m, v)                      # low-pass in E' (Q12 counts)
    n = norm3(v[0], v[1], v[2])
    if n <= 0:
        return False
    ux = div(v[0], n, 28)
    uy = div(v[1], n, 28)
    uz = div(v[2], n, 28)
    c = o._c
    if uz > -0x10000000 + 26844:                    # az > -0.9999
        c[0] = (_ONE28 + uz) >> 1                   # cw * corr = [(1+uz)/2, uy/2, -ux/2, 0]
        c[1] = uy >> 1
        c[2] = -(ux >> 1)
        c[3] = 0
    else:
        c[0] = 0
        c[1] = _ONE28
        c[2] = 0
        c[3] = 0
    q28_mul_into(qi, c, qi)
    s2 = mul(ux, ux, 28) + mul(uy, uy, 28)
    if s2 < _S2_EXACT:
        q28_renorm_into(qi, qi)
        q28_renorm_into(qi, qi)
    else:
        q28_normalize_into(qi, qi)
    u = o.u
    u[0] = ux
    u[1] = uy
    return True
