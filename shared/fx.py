"""Fixed-point arithmetic for the board: Q formats, rounding, saturation, sqrt, division.

Everything here is a plain int that stays inside MicroPython's small-int range on
32-bit ports, so nothing is promoted to a heap-allocated big int and CPython gives
bit-identical results. The library keeps values inside the *symmetric* range
``[-SMALL_MAX, SMALL_MAX]`` = ±(2^30 - 1), so that ``-x`` and ``abs(x)`` are always
small too; every saturating function clips to it.

Rounding is the same everywhere: **round to nearest, ties away from zero**, so every
function is odd-symmetric (``f(-a, b) == -f(a, b)``). Python's ``>>``, ``//`` and ``%``
floor in both VMs; this module never relies on anything else.

Formats (``Qn`` means value = int / 2^n):

| name    | 1.0 (or unit) is | range used                   | resolution          | for |
|---------|------------------|------------------------------|---------------------|-----|
| Q14     | 16384            | ±2 (int16: -32768..32767)    | 6.10e-5             | unit quaternions, rotation-matrix elements, unit vectors, sin/cos |
| Q15     | 32768            | ±1 (gains 0..32768)          | 3.05e-5             | gains and filter coefficients in [0, 1] |
| Q16     | 65536            | ±16384                       | 1.53e-5             | gains and ratios that may exceed 1 |
| Q28     | 2^28             | ±4                           | 3.73e-9             | squared norms of Q14 vectors; high-resolution quaternions (shared.fx_quat28) |
| Q30     | 2^30 (not held)  | (-1, 1)                      | 9.31e-10            | small angles in rad (`rad_q30`), e.g. a gyro increment |
| turn16  | 65536 = 1 turn   | -32768..32767 = [-pi, pi)    | 9.59e-5 rad (0.0055 deg) | angles for sin/cos/atan2 (shared.fx_trig) |
| mm      | 1 mm             | ±1073 km                     | 1 mm                | position |
| mm_s    | 1 mm/s           | ±2^30                        | 1 mm/s              | velocity |
| mm_s2   | 1 mm/s^2         | ±2^30                        | 1 mm/s^2            | acceleration |
| mrad_s  | 1 mrad/s         | ±2^30 (±2000 deg/s = ±34907) | 1 mrad/s            | angular rate |
| mg      | 1/1000 g         | ±2^30 (±16 g = ±16000)       | 1 mg                | specific force |
| us      | 1 microsecond    | ±2^30 (about ±17.9 min)      | 1 us                | time steps; longer runs use wrapping 30-bit counters (wrap_add / wrap_diff) |

Float appears only in `to_fixed` / `to_float`, for the host side and tests. Everything
else is integer-only and allocation-free (returns one small int).

Input ranges are stated per function; "any" means any int in ±SMALL_MAX. Q14 vectors
and matrices are in `shared.fx_vec`, Q14 quaternions in `shared.fx_quat`, Q28 quaternions
for gyro integration in `shared.fx_quat28`, trigonometry in `shared.fx_trig`. Where bounds are known, inline
``(p >> (n-1)) + 1 >> 1`` style rounding is cheaper than a call (a MicroPython call
costs more than the arithmetic); tests/test_fx_bounds.py covers the inlined forms in
these modules, code elsewhere must state its own bounds.

Cost in the MicroPython VM on the development machine (python -m tools.bench --only
fx_vm_us_mul_small ...): a call to mul is ~1 us when both operands are below 2^15, ~1.5 us
when one is (1.5-2.5 us measured), ~2-3 us through the full split; div ~1 us on its fast path; isqrt ~4 us.
"""
from shared.compat import const

SMALL_MAX = const(0x3FFFFFFF)  # 2^30 - 1, the largest small int on 32-bit ports
SMALL_MIN = const(-0x3FFFFFFF)  # symmetric lower bound used by every saturation here
INT16_MAX = const(32767)
INT16_MIN = const(-32768)

Q14 = const(14)
Q15 = const(15)
Q16 = const(16)
Q28 = const(28)
Q30 = const(30)
ONE_Q14 = const(16384)
ONE_Q15 = const(32768)
ONE_Q16 = const(65536)
ONE_Q28 = const(0x10000000)

_LO15 = const(0x7FFF)


# --- host-side conversions (float allowed here only) ---------------------------------

def to_fixed(x, q):
    """round(x * 2^q), ties away from zero, saturated to ±SMALL_MAX. Host side only."""
    v = x * (1 << q) if q >= 0 else x / (1 << -q)
    if v != v:  # NaN
        raise ValueError("to_fixed: NaN cannot be converted")
    if v >= 0:
        v = v + 0.5
        if v >= SMALL_MAX:
            return SMALL_MAX
        return int(v)
    v = v - 0.5
    if v <= SMALL_MIN:
        return SMALL_MIN
    return int(v)  # int() truncates toward zero, so -0.5 rounds away from zero


def to_float(v, q):
    """v / 2^q as a float. Host side only."""
    return v / (1 << q)


# --- saturation and shifts -----------------------------------------------------------

def sat(x, lo, hi):
    """x clipped to [lo, hi]."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


def sat16(x):
    """x clipped to int16 [-32768, 32767]."""
    if x < INT16_MIN:
        return INT16_MIN
    if x > INT16_MAX:
        return INT16_MAX
    return x


def rshift(x, n):
    """round(x / 2^n), ties away from zero. x: any; n: 0..30.

    floor(|x| / 2^n) plus bit n-1 of |x| (the half), so no intermediate exceeds |x|."""
    if n <= 0:
        return x
    if x >= 0:
        return (x >> n) + ((x >> (n - 1)) & 1)
    x = -x
    return -((x >> n) + ((x >> (n - 1)) & 1))


def lshift(x, n):
    """x * 2^n saturated to ±SMALL_MAX. x: any; n: 0..30."""
    if x >= 0:
        if x > (SMALL_MAX >> n):
            return SMALL_MAX
        return x << n
    if -x > (SMALL_MAX >> n):
        return SMALL_MIN
    return x << n


# --- wrapping 30-bit counters (e.g. microseconds over a 24 h run) -------------------

WRAP_MASK = const(0x3FFFFFFF)  # counters live in 0 .. 2^30 - 1 and wrap (17.9 min of us)


def wrap_add(a, d):
    """(a + d) modulo 2^30 for a counter a in 0..2^30-1 and a step |d| <= 2^29.

    a + d itself could reach 2^30 + 2^29, so the wrap is taken before adding."""
    if d >= 0:
        r = a - (WRAP_MASK - d) - 1  # a + d - 2^30, >= -2^30
        if r >= 0:
            return r
        return a + d  # < 2^30 here
    r = a + d  # >= -2^29
    if r < 0:
        r = r + WRAP_MASK + 1
    return r


def wrap_diff(a, b):
    """Signed a - b of two wrapping 30-bit counters, in -2^29 .. 2^29 - 1.

    a, b in 0..2^30-1: a - b is in ±(2^30-1); 2^30 is never written as a literal
    (it would be a heap big int on the board)."""
    d = (a - b) & WRAP_MASK
    if d >= 0x20000000:
        d = d - 0x20000000 - 0x20000000
    return d


# --- multiply / divide ---------------------------------------------------------------

def mul(a, b, n):
    """round(a * b / 2^n), ties away from zero, saturated to ±SMALL_MAX.

    a, b: any (±(2^30-1)); n: 0..30. Exact for every input: when |a| or |b| is 2^15 or
    more the product is split into 15-bit digits a*b = d2*2^30 + d1*2^15 + d0 and
    each partial product (< 2^30) is carried separately. Fast path (both < 2^15):
    one multiply, product < 2^30; one operand < 2^15 (n >= 2, result below 2^30 by the
    guards): two partial products. All three give the same exact rounding.
    """
    neg = False
    if a < 0:
        a = -a
        neg = True
    if b < 0:
        b = -b
        neg = not neg
    if a <= _LO15:
        if b <= _LO15:
            p = a * b  # <= (2^15-1)^2 < 2^30
            if n > 0:
                p = ((p >> (n - 1)) + 1) >> 1
            return -p if neg else p
    elif b <= _LO15:
        p = a  # the small operand in a
        a = b
        b = p
    if a <= _LO15 and n >= 2:
        # one small operand (a gain times a count, a Q14 element times a wide value): two
        # partial products a*b = hi*2^15 + lo, hi = a*(b >> 15) and lo = a*(b & 2^15-1) < 2^30
        hi = a * (b >> 15)
        lo = a * (b & _LO15)
        if n >= 15:  # hi <= (2^15-1)^2, so hi + the carries < 2^30 and so is the result
            if n == 15:
                p = hi + ((lo + 0x4000) >> 15)
            else:  # the half 2^(n-1) = 2^(n-16) * 2^15 added above the low digit
                p = (hi + (lo >> 15) + (1 << (n - 16))) >> (n - 15)
            return -p if neg else p
        elif (hi >> (14 + n)) == 0:  # hi * 2^(15-n) < 2^29
            p = (hi << (15 - n)) + (((lo >> (n - 1)) + 1) >> 1)
            return -p if neg else p
    ah = a >> 15
    al = a & _LO15
    bh = b >> 15
    bl = b & _LO15
    lo = al * bl  # < 2^30
    m1 = ah * bl  # < 2^30
    m2 = al * bh  # < 2^30
    d0 = lo & _LO15
    d1 = (lo >> 15) + (m1 & _LO15) + (m2 & _LO15)  # < 3 * 2^15
    # d2 = floor(a*b / 2^30) < 2^30 because a, b < 2^30; partial sums only grow to it.
    d2 = ah * bh + (m1 >> 15) + (m2 >> 15) + (d1 >> 15)
    d1 &= _LO15
    if n > 0:  # add the rounding half 2^(n-1) into its digit, then carry
        if n <= 15:
            d0 += 1 << (n - 1)
            d1 += d0 >> 15
            d0 &= _LO15
        else:
            d1 += 1 << (n - 16)
        d2 += d1 >> 15  # a*b + 2^29 < 2^60 - 2^30, so d2 stays < 2^30 - 1
        d1 &= _LO15
    if d2 >> n:  # the result would be >= 2^30
        return SMALL_MIN if neg else SMALL_MAX
    if n <= 15:
        r = (d2 << (30 - n)) + (d1 << (15 - n)) + (d0 >> n)
    else:
        r = (d2 << (30 - n)) + (d1 >> (n - 15))
    if r > SMALL_MAX:
        r = SMALL_MAX
    return -r if neg else r


def mul_q14(a, b):
    """round(a * b / 2^14), ties away from zero: the hot-path Q14 multiply.

    Requires |a * b| <= 2^30 - 1, e.g. |a|, |b| <= 32767 (int16), or |a| <= 2^14
    (a Q14 unit value) and |b| <= 65535. No check, no saturation (|result| <= 2^16)."""
    p = a * b
    if p >= 0:
        return ((p >> 13) + 1) >> 1
    return -((((-p) >> 13) + 1) >> 1)


def div(a, b, n):
    """round(a * 2^n / b), ties away from zero, saturated to ±SMALL_MAX.

    a, b: any; n: 0..30. b == 0 gives ±SMALL_MAX (0 when a == 0), never an exception.
    Fast path when |a| < 2^(30-n) (a << n fits): one integer division. Otherwise long
    division: 15 quotient bits per step when |b| < 2^15, 10 / 6 / 4 / 2 below 2^20 / 2^24 /
    2^26 / 2^28, else one bit per step (up to n steps), where the remainder r < |b| is
    doubled as r + r only when r < |b| - r.
    """
    neg = False
    if a < 0:
        a = -a
        neg = True
    if b < 0:
        b = -b
        neg = not neg
    if b == 0:
        if a == 0:
            return 0
        return SMALL_MIN if neg else SMALL_MAX
    if (a >> (30 - n)) == 0:  # a << n < 2^30
        num = a << n
        q = num // b
        r = num - q * b
        if r >= b - r:  # r >= b/2; here q < 2^29 whenever r > 0, so q + 1 fits
            q += 1
        return -q if neg else q
    q = a // b
    r = a - q * b
    if q >> (30 - n):  # q * 2^n >= 2^30
        return SMALL_MIN if neg else SMALL_MAX
    k = n
    if b < 0x10000000:
        # long division c bits per step, c as large as r << c < 2^30 allows (r < b); base 2^c
        # gives the same quotient and remainder as bit by bit
        if b <= _LO15:
            c = 15
        elif b < 0x100000:
            c = 10
        elif b < 0x1000000:
            c = 6
        elif b < 0x4000000:
            c = 4
        else:
            c = 2
        while k > 0:
            s = c if k > c else k
            num = r << s  # r < b, so < 2^30
            d = num // b
            r = num - d * b
            q = (q << s) + d
            k -= s
    else:
        while k > 0:
            q += q
            if r >= b - r:
                r = r - (b - r)
                q += 1
            else:
                r += r
            k -= 1
    if r >= b - r and q < SMALL_MAX:
        q += 1
    return -q if neg else q


def recip(x, n):
    """round(2^n / x), saturated: the reciprocal of x scaled by 2^n.

    For x in Qa and a result in Qb use n = a + b (n <= 30; x: any). x == 0 gives
    SMALL_MAX. Example: recip(x_q14, 28) is 1/x in Q14."""
    return div(1, x, n)


# --- square roots --------------------------------------------------------------------

def isqrt(x):
    """floor(sqrt(x)) for 0 <= x <= 2^30 - 1 (exact; x < 0 gives 0).

    bit = 4^k <= x < 4^(k+1) gives the start r = 2^(k+1) > sqrt(x); integer Newton steps
    r = (r + x // r) / 2 from above then decrease to floor(sqrt(x)) and stop there (about 5
    steps instead of the 15 of a digit-by-digit root). r + x // r < 2^16."""
    if x <= 0:
        return 0
    bit = 1 << 28
    r = 1 << 15
    while bit > x:
        bit >>= 2
        r >>= 1
    while True:
        y = (r + x // r) >> 1
        if y >= r:
            return r
        r = y


def isqrt_round(x):
    """round(sqrt(x)) for 0 <= x <= 2^30 - 1 (exact; no ties exist for integers)."""
    r = isqrt(x)
    if x - r * r > r:  # x >= r^2 + r + 1  <=>  sqrt(x) > r + 1/2
        r += 1
    return r


def sqrt_q14(x):
    """sqrt of a Q14 value, in Q14: round(sqrt(x * 2^14)) for 0 <= x < 2^16 (value < 4).

    Exact to the nearest LSB. Larger x saturates at sqrt of the largest valid input."""
    if x >= 65536:
        x = 65535
    return isqrt_round(x << 14)
