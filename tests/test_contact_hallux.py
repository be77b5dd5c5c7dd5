"""The hallux's load threshold (ContactParams.hallux_on_frac, board settings hallux_on_q15).

Each FSR loads above a fraction of its learnt loaded level. The hallux's loaded level is its
push-off peak, and while the foot is flat it carries only a small part of it: on an insole whose
forefoot is read by the hallux alone (the heel / toe cells of marpino-walk, the product's sensor
set; a met 1 or midfoot sensor broken) the toe read 10-30 % of its peak in the 0.1-0.3 s before
the heel let go, so at on_frac (25 %) the heel unloaded before the toe counted as loaded and those
strides had no foot flat: the 5 m walk came out 8.3 m long. At 12 % (twice off_frac) every stride
of it has one and it is 5.8 m (docs/float-reference-changes.md section 18). The simulator's
hallux loads only after the heel has risen, so its recordings do not change.

Checked here on a made-up heel / hallux gait, float and board alike, and (when ../shared is
beside the repository) on the marpino-walk recording."""
import numpy as np
import pytest

from host.reference import contact
from tests.estimate_common import board_contact

RATE = 100.0
STRIDE = 110            # samples per stride (1.1 s)
STATIC = 100            # 1 s standing start


def _heel_hallux_gait(n_strides=8):
    """(N,4) FSR fractions (heel, mid, met 1, hallux; mid and met 1 unloaded throughout) and the
    static mask: 1 s standing, then strides in which the heel loads at contact and lets go
    over samples 30-40 while the hallux rises from sample 20 (0.12 at 40, 22 % of its 0.55
    push-off peak at 55) and unloads by 65."""
    heel = np.zeros(STRIDE)
    heel[0:3] = np.linspace(0.07, 0.2, 3)
    heel[3:30] = 0.2
    heel[30:41] = np.linspace(0.2, 0.0, 11)
    toe = np.zeros(STRIDE)
    toe[20:41] = np.linspace(0.0, 0.12, 21)
    toe[40:56] = np.linspace(0.12, 0.55, 16)
    toe[56:66] = np.linspace(0.55, 0.0, 10)
    stand = np.tile([0.2, 0.0, 0.0, 0.1], (STATIC, 1))
    walk = np.tile(np.stack([heel, 0 * heel, 0 * heel, toe], 1), (n_strides, 1))
    fsr = np.vstack([stand, walk])
    static = np.arange(len(fsr)) < STATIC
    return fsr, static


def _flat_per_stride(flat):
    w = np.asarray(flat[STATIC:], bool).reshape(-1, STRIDE)
    return w.sum(1), w


def _board_flat(fsr, static, hallux_q15=None):
    from host.engines.params import settings_values
    from shared.aslac.settings import FIELDS
    v = settings_values(RATE)
    if hallux_q15 is not None:
        v[FIELDS.index("hallux_on_q15")] = hallux_q15
    return board_contact(fsr, static, RATE, v)[1]


def test_a_hallux_that_loads_while_the_heel_is_down_makes_a_foot_flat():
    fsr, static = _heel_hallux_gait()
    res = contact.detect_contact(fsr, RATE, static_mask=static)
    n, w = _flat_per_stride(res.flat)
    # from the second stride on (the hallux's level is its first push-off peak) every stance
    # has a foot flat, inside the time both are loaded: the hallux above 0.066, the heel above
    # its off threshold (samples 31-39), after flat_min_s
    assert np.all(n[1:] >= 4), n
    assert not w[1:, :31].any() and not w[1:, 40:].any()
    # the old rule (the hallux at on_frac like the others): the heel let go first, no flat
    old = contact.detect_contact(fsr, RATE, static_mask=static,
                                 params=contact.ContactParams(hallux_on_frac=0.25))
    assert _flat_per_stride(old.flat)[0][1:].sum() == 0


def test_the_board_finds_the_same_foot_flats():
    fsr, static = _heel_hallux_gait()
    ref = contact.detect_contact(fsr, RATE, static_mask=static).flat
    board = _board_flat(fsr, static)
    assert np.array_equal(board, ref), np.flatnonzero(board != ref)[:10]
    from shared.aslac.settings import DEFAULTS_100HZ, FIELDS
    assert DEFAULTS_100HZ[FIELDS.index("hallux_on_q15")] == round(0.12 * 32768)
    old = _board_flat(fsr, static, hallux_q15=round(0.25 * 32768))
    assert _flat_per_stride(old)[0][1:].sum() == 0


def test_four_working_sensors_are_decided_by_met1_as_before():
    """With the met 1 sensor loading at foot flat (a healthy four-sensor insole) the hallux's
    threshold decides nothing: the same flats at either fraction."""
    fsr, static = _heel_hallux_gait()
    walk = np.arange(len(fsr)) >= STATIC
    j = (np.arange(len(fsr)) - STATIC) % STRIDE
    fsr[walk & (j >= 8) & (j < 50), 2] = 0.3
    fsr[~walk, 2] = 0.3
    a = contact.detect_contact(fsr, RATE, static_mask=static).flat
    b = contact.detect_contact(fsr, RATE, static_mask=static,
                               params=contact.ContactParams(hallux_on_frac=0.25)).flat
    assert np.array_equal(a, b) and _flat_per_stride(a)[0][1:].min() >= 20


def test_marpino_straight_walk_has_a_fix_in_every_stride(datasets_dir, tmp_path, capsys):
    """The real heel / toe cells: each of the four walking stances of the 5 m walk (heel
    strikes at about 2.0, 3.4, 4.7 and 6.0 s) gets kinematic fixes, and the walk is within 30 %
    of its 5 m (measured 5.79 m; at the old threshold two stances had none and it was 8.34 m)."""
    import json
    from host.importers.__main__ import main as imp
    from host.process import main as process
    from host.evaluate import main as evaluate
    from host.recording_truth import read_estimate
    pre = str(tmp_path / "m")
    assert imp(["marpino-walk", "--src", datasets_dir + "/marpino-walk", "--out", pre]) == 0
    est = pre + ".est.csv"
    assert process([pre + "_straight5m.csv", "--out", est, "--engine", "float"]) == 0
    e = read_estimate(est)
    t = np.asarray(e["t"])
    fixed = (np.asarray(e["flags"]).astype(int) & 1) != 0
    for t0 in (2.0, 3.4, 4.7, 6.0):
        k = (t >= t0) & (t < t0 + 0.6)
        assert fixed[k].sum() >= 3, "no fix in the stance from %.1f s" % t0
    capsys.readouterr()
    assert evaluate([est, pre + "_straight5m.truth.csv", "--json"]) == 0
    r = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert r["path_known_distance_m"] == 5.0
    assert abs(r["path_distance_error_pct"]) < 30.0, r["path_distance_error_pct"]
