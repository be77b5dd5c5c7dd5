"""shared.fx_quat28 against float references, and why it exists: Q14 loses slow rotations."""
import math

import numpy as np

from shared import fx_quat28 as Q, fx_vec as V, fx_quat as QV

ONE = 1 << 28
rng = np.random.default_rng(28)


def hamilton(p, q):
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return [pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw]


def integrate(theta_q30, steps, q=None):
    q = q or [ONE, 0, 0, 0]
    for _ in range(steps):
        Q.q28_integrate_into(q, q, *theta_q30)
        Q.q28_renorm_into(q, q)
    return q


def test_q28_mul_bound():
    worst = 0.0
    for _ in range(4000):
        # components up to 0.95 * 2^28, so |p|, |q| <= 1.9 (the documented limit)
        p = [int(x) * 19 // 20 for x in rng.integers(-ONE, ONE + 1, 4)]
        q = [int(x) * 19 // 20 for x in rng.integers(-ONE, ONE + 1, 4)]
        out = [0] * 4
        Q.q28_mul_into(out, p, q)
        ref = hamilton(p, q)
        worst = max(worst, max(abs(out[k] - ref[k] / ONE) for k in range(4)))
    assert worst <= 2.0, worst


def test_integration_of_a_general_rotation():
    t = np.array([0.3, -0.2, 0.25])  # 0.44 rad per step: fast motion at 100 Hz
    tq = [int(round(c * 2 ** 30)) for c in t]
    q = integrate(tq, 50)
    tv = np.array(tq) / 2 ** 30
    th = np.linalg.norm(tv) * 50
    ref = [math.cos(th / 2)] + list(tv / np.linalg.norm(tv) * math.sin(th / 2))
    err = max(abs(q[k] - ref[k] * ONE) for k in range(4))
    assert err <= 50 * 4, err  # the stated 4 LSB per step


def test_constant_rate_is_integrated_far_better_than_in_q14():
    step = int(round(0.01 * 2 ** 30))  # 1 rad/s, 100 Hz, 1 s
    q = integrate((0, 0, step), 100)
    err28 = abs(2 * math.atan2(q[3], q[0]) - step / 2 ** 30 * 100)
    q14 = [16384, 0, 0, 0]
    d = [0] * 4
    for _ in range(100):
        QV.qdelta_into(d, 0, 0, step)
        QV.qmul_into(q14, q14, d)
        QV.qrenorm_into(q14, q14)
    err14 = abs(2 * math.atan2(q14[3], q14[0]) - step / 2 ** 30 * 100)
    assert err28 < 1e-6 and err14 > 100 * err28, (err28, err14)


def test_slow_rotation_survives():
    # 0.1 deg/s for 100 s at 100 Hz: 1.75e-5 rad per step, a quarter of a Q14 LSB
    step = int(round(math.radians(0.1) * 0.01 * 2 ** 30))
    q = integrate((step, 0, 0), 10000)
    want = step / 2 ** 30 * 10000
    got = 2 * math.atan2(q[1], q[0])
    # the half-angle step is 2342.5 LSB and ties round away from zero, so each step is
    # 0.5 LSB long (3.7e-9 rad of angle, a drift of 1e-5 deg/s); allow 0.55 LSB
    assert abs(got - want) <= 10000 * 2 * 0.55 / ONE, (got, want)
    q14 = [16384, 0, 0, 0]
    d = [0] * 4
    for _ in range(100):
        QV.qdelta_into(d, step, 0, 0)
        QV.qmul_into(q14, q14, d)
    assert q14 == [16384, 0, 0, 0]  # Q14 loses it entirely


def test_renorm_and_normalize():
    worst = 0.0
    for _ in range(2000):
        qf = rng.normal(size=4)
        qf /= np.linalg.norm(qf)
        scale = math.sqrt(1 + rng.uniform(-2 ** -13, 2 ** -13))  # | |q|^2 - 1 | <= 2^-13
        q = [int(round(c * ONE * scale)) for c in qf]
        out = [0] * 4
        Q.q28_renorm_into(out, q)
        n = math.sqrt(sum(c * c for c in q))
        worst = max(worst, max(abs(out[k] - q[k] / n * ONE) for k in range(4)))
    assert worst <= 2.0, worst
    worst = {True: 0.0, False: 0.0}
    for _ in range(3000):
        q = [int(x) >> int(rng.integers(0, 31)) for x in rng.integers(-2 ** 30 + 1, 2 ** 30, 4)]
        out = [0] * 4
        r = Q.q28_normalize_into(out, q)
        n = math.sqrt(sum(c * c for c in q))
        if n == 0:
            assert r == 0 and out == [ONE, 0, 0, 0]
            continue
        small = max(abs(c) for c in q) < 2 ** 27
        worst[small] = max(worst[small], max(abs(out[k] - q[k] / n * ONE) for k in range(4)))
    assert worst[True] <= 2.0 and worst[False] <= 3.0, worst


def test_q14_conversions():
    q14 = [11585, -11585, 3, -4]
    q28 = [0] * 4
    Q.q28_from_q14_into(q28, q14)
    assert q28 == [c << 14 for c in q14]
    back = [0] * 4
    Q.q28_to_q14_into(back, q28)
    assert back == q14
    Q.q28_to_q14_into(back, [8192, -8192, 8191, -8191])
    assert back == [1, -1, 0, 0]
