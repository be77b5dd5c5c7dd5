"""shared.fx_vec against float references (numpy): stated error bounds and physics."""
import math

import numpy as np

from shared import fx_vec as V, fx_quat as QV

rng = np.random.default_rng(11)
LIM = 2 ** 30 - 1


def rand_ints(n, lo_shift=0):
    return [int(rng.integers(-LIM, LIM + 1)) >> int(rng.integers(lo_shift, 31)) for _ in range(n)]


def rand_unit_q():
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def q14(qf):
    return [int(round(c * 16384)) for c in qf]


def R(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def hamilton(p, q):
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return [pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw]


def test_normalize3_and_norm3_bounds():
    worst_small = worst_big = norm_small = norm_big = 0.0
    for _ in range(6000):
        v = rand_ints(3)
        out = [0, 0, 0]
        n = V.normalize3_into(out, v)
        nv = math.sqrt(sum(c * c for c in v))
        if nv == 0:
            assert out == [0, 0, 0] and n == 0
            continue
        err = max(abs(out[k] - v[k] / nv * 16384) for k in range(3))
        assert V.norm3(*v) == n
        if max(abs(c) for c in v) < 32768:
            worst_small = max(worst_small, err)
            norm_small = max(norm_small, abs(n - nv))
        else:
            worst_big = max(worst_big, err)
            if nv < LIM:
                norm_big = max(norm_big, abs(n - nv) / nv * 2 ** 14)
            else:
                assert n == LIM  # saturated norm
    assert worst_small <= 1.05 and worst_big <= 1.5, (worst_small, worst_big)
    assert norm_small <= 0.5 + 1e-6 and norm_big <= 1.0, (norm_small, norm_big)


def test_norm3_known_values():
    assert V.norm3(3, 4, 0) == 5 and V.norm3(0, 0, -7) == 7 and V.norm3(0, 0, 0) == 0
    assert V.norm3(1000, 0, 0) == 1000 and V.norm3(577, 577, 577) == 999  # 999.39
    assert V.norm3(LIM, LIM, LIM) == LIM  # sqrt(3) * LIM saturates
    out = [9, 9, 9]
    V.normalize3_into(out, [0, -5, 0])
    assert out == [0, -16384, 0]


def test_qnormalize_bounds_and_zero():
    worst = {True: 0.0, False: 0.0}
    for _ in range(4000):
        q = rand_ints(4)
        out = [0] * 4
        QV.qnormalize_into(out, q)
        nq = math.sqrt(sum(c * c for c in q))
        if nq:
            small = max(abs(c) for c in q) < 32768
            worst[small] = max(worst[small], max(abs(out[k] - q[k] / nq * 16384) for k in range(4)))
    assert worst[True] <= 1.05 and worst[False] <= 1.5, worst
    out = [1, 2, 3, 4]
    assert QV.qnormalize_into(out, [0, 0, 0, 0]) == 0 and out == [16384, 0, 0, 0]


def test_qrenorm_near_unit():
    worst = 0.0
    for _ in range(4000):
        s = 1 + rng.uniform(-2 ** -10, 2 ** -10)
        q = q14(rand_unit_q() * math.sqrt(s))
        out = [0] * 4
        QV.qrenorm_into(out, q)
        nq = math.sqrt(sum(c * c for c in q))
        worst = max(worst, max(abs(out[k] - q[k] / nq * 16384) for k in range(4)))
    assert worst <= 1.0, worst
    # far from unit: clamped step, still moves toward 1
    q = [20000, 0, 0, 0]
    out = [0] * 4
    QV.qrenorm_into(out, q)
    assert 16384 < out[0] < 20000


def test_qmul_one_rounding_and_identities():
    worst = 0.0
    for _ in range(4000):
        p = q14(rand_unit_q())
        q = q14(rand_unit_q())
        out = [0] * 4
        QV.qmul_into(out, p, q)
        ref = hamilton(p, q)
        worst = max(worst, max(abs(out[k] - ref[k] / 16384) for k in range(4)))
        c = [0] * 4
        QV.qconj_into(c, p)
        QV.qmul_into(c, p, c)  # aliasing out with an input; p * conj(p) = |p|^2
        assert abs(c[0] - sum(x * x for x in p) / 16384) <= 0.5 and max(map(abs, c[1:])) <= 1
    assert worst <= 0.5, worst
    ident = [16384, 0, 0, 0]
    out = [0] * 4
    QV.qmul_into(out, ident, p)
    assert out == p


def test_rotation_bounds():
    worst_m = worst_r = worst_t = worst_w = 0.0
    m = [0] * 9
    out = [0] * 3
    for _ in range(3000):
        q = q14(rand_unit_q())
        Rq = R(np.array(q) / 16384)
        QV.qmatrix_into(m, q)
        worst_m = max(worst_m, np.abs(np.array(m).reshape(3, 3) - Rq * 16384).max())
        v = [int(x) for x in rng.integers(-32767, 32768, 3)]
        slack = 0.5 * sum(abs(x) for x in v) / 16384  # matrix elements' own rounding
        QV.qrotate_into(out, q, v)
        worst_r = max(worst_r, np.abs(np.array(out) - Rq @ v).max() - slack)
        QV.qrotate_inv_into(out, q, v)
        worst_t = max(worst_t, np.abs(np.array(out) - Rq.T @ v).max() - slack)
        vw = [int(x) for x in rng.integers(-2 ** 28, 2 ** 28 + 1, 3)]
        V.mrotate_wide_into(out, m, vw)
        slack_w = 0.5 * sum(abs(x) for x in vw) / 16384
        worst_w = max(worst_w, np.abs(np.array(out) - Rq @ vw).max() - slack_w)
    assert worst_m <= 0.5 and worst_r <= 0.5 and worst_t <= 0.5 and worst_w <= 1.5, \
        (worst_m, worst_r, worst_t, worst_w)


def test_rotation_physics():
    # 90 degrees about x: body y -> world z, gravity (0, 0, 1000 mg) in world -> body -y... check both ways
    h = int(round(16384 / math.sqrt(2)))
    q = [h, h, 0, 0]
    out = [0] * 3
    QV.qrotate_into(out, q, [0, 1000, 0])
    assert out == [0, 0, 1000]
    QV.qrotate_inv_into(out, q, [0, 0, 1000])
    assert out == [0, 1000, 0]
    # the rotation keeps lengths of int16 vectors to 1e-4
    for _ in range(500):
        qq = q14(rand_unit_q())
        v = [int(x) for x in rng.integers(-32767, 32768, 3)]
        QV.qrotate_into(out, qq, v)
        assert abs(np.linalg.norm(out) - np.linalg.norm(v)) <= 2 + 2.5e-4 * np.linalg.norm(v)


def test_qdelta_matches_exp_map():
    worst = 0.0
    for scale in (0.5, 1e-2, 1e-4):
        for _ in range(2000):
            t = rng.uniform(-scale, scale, 3)
            th = np.linalg.norm(t)
            ref = [math.cos(th / 2)] + list(t / th * math.sin(th / 2))
            out = [0] * 4
            QV.qdelta_into(out, *[int(round(c * 2 ** 30)) for c in t])
            worst = max(worst, max(abs(out[k] - ref[k] * 16384) for k in range(4)))
    assert worst <= 1.0, worst
    out = [0] * 4
    QV.qdelta_into(out, 0, 0, 0)
    assert out == [16384, 0, 0, 0]
    QV.qdelta_into(out, LIM, -LIM, LIM)  # saturated at 0.5 rad per axis
    th = math.sqrt(3) * 0.5
    assert abs(out[0] - math.cos(th / 2) * 16384) <= 1
    assert abs(out[1] - 0.5 / th * math.sin(th / 2) * 16384) <= 1 and out[2] == -out[1]


def test_integrating_a_constant_rate_reaches_the_right_angle():
    # 1 rad/s about z for 1 s at 100 Hz: qdelta + qmul + qrenorm each step
    q = [16384, 0, 0, 0]
    d = [0] * 4
    step = int(round(0.01 * 2 ** 30))
    for _ in range(100):
        QV.qdelta_into(d, 0, 0, step)
        QV.qmul_into(q, q, d)
        QV.qrenorm_into(q, q)
    angle = 2 * math.atan2(q[3], q[0])
    # Q14 keeps the half-angle step (0.005 rad = 81.92 LSB) to 0.5 LSB: up to 6.1e-5 rad
    # of angle per step, systematic for a constant rate (measured 1.9e-3 rad here)
    assert abs(angle - 1.0) < 100 * 6.1e-5, angle
