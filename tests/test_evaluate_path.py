"""host.evaluate with a known path (host/evaluate_path.py): a truth without positions scored by
its floor-mark distance, legs, return to the start and the speed where the wearer stands."""
import json
import math

import numpy as np
import pytest

from host import evaluate as E
from host.evaluate_path import read_path
from host.recording import Truth, write_estimate, write_truth

RATE = 100.0


def _out_and_back(leg_m=10.0, speed=1.25, stand_s=2.0, turn_s=2.0):
    """Stand, walk leg_m along +x, stand turn_s (the U-turn), walk back, stand: (t, p (N,3)),
    with the legs' times."""
    walk_s = leg_m / speed
    bounds = np.cumsum([0, stand_s, walk_s, turn_s, walk_s, stand_s])
    t = np.arange(0.0, bounds[-1], 1 / RATE)
    x = np.interp(t, bounds, [0, 0, leg_m, leg_m, 0, 0])
    p = np.column_stack([x, np.zeros_like(t), np.full_like(t, 0.9)])
    legs = [(bounds[1], bounds[2]), (bounds[3], bounds[4])]
    return t, p, legs, (bounds[1], bounds[4])


def _est(t, p, scale=1.0, yaw_deg=30.0, shift=(3.0, -2.0, 0.0), drift_after_s=None, drift=0.0):
    """Estimate columns: the path scaled, turned and shifted (heading and origin are free), with
    velocity its derivative; optionally drifting at `drift` m/s along x after drift_after_s."""
    R = E.rot_z(math.radians(yaw_deg))
    q = (p - p[0]) * scale
    if drift_after_s is not None:
        q[:, 0] += drift * np.clip(t - drift_after_s, 0.0, None)
    q = q @ R.T + np.asarray(shift)
    v = np.gradient(q, t, axis=0)
    cols = {"t": t, "contact": np.zeros(len(t), dtype=np.int64)}
    for i, ax in enumerate("xyz"):
        cols["v" + ax] = v[:, i]
        cols["p" + ax] = q[:, i]
    return cols


def _write(tmp_path, t, est, still, extra, positions=None):
    """OUT.csv, T.truth.csv (positions NaN unless given; v = 0 where still, else NaN) and
    T.truth.json (extra, unless None); returns the two CSV paths."""
    n = len(t)
    v = np.full((n, 3), np.nan)
    v[still] = 0.0
    p = np.full((n, 3), np.nan)
    if positions is not None:
        p, v = positions, np.gradient(positions, t, axis=0)
    out, tr = tmp_path / "OUT.csv", tmp_path / "T.truth.csv"
    write_estimate(out, est)
    write_truth(tr, Truth(t, p, v, np.zeros(n, dtype=np.int64)))
    if extra is not None:
        (tmp_path / "T.truth.json").write_text(json.dumps(extra))
    return str(out), str(tr)


def _extra(legs, walk, **kw):
    d = {"format": "aslac-truth-extra/1", "known_distance_m": 20.0, "start_equals_end": True,
         "walk_s": list(walk),
         "legs": [{"from_s": a, "to_s": b, "distance_m": 10.0} for a, b in legs]}
    d.update(kw)
    return d


def _run(capsys, out, tr):
    rc = E.main([out, tr, "--json"])
    cap = capsys.readouterr()
    return rc, (json.loads(cap.out.strip().splitlines()[-1]) if rc == 0 else None), cap.err


def test_scaled_out_and_back_scores_its_scale_and_returns(tmp_path, capsys):
    t, p, legs, walk = _out_and_back()
    still = (t < walk[0]) | (t > walk[1])
    out, tr = _write(tmp_path, t, _est(t, p, scale=1.04), still, _extra(legs, walk))
    rc, r, err = _run(capsys, out, tr)
    assert rc == 0, err
    assert r["path_known_distance_m"] == 20.0
    # a path 4 % long, in a frame turned by 30 deg: +4 % overall and on each leg, back at start
    assert r["path_distance_m"] == pytest.approx(20.8, abs=0.01)
    assert r["path_distance_error_pct"] == pytest.approx(4.0, abs=0.05)
    assert r["path_leg1_error_pct"] == pytest.approx(4.0, abs=0.05)
    assert r["path_leg2_error_pct"] == pytest.approx(4.0, abs=0.05)
    assert r["path_return_error_m"] == pytest.approx(0.0, abs=1e-6)
    assert r["still_speed_rms_mps"] == pytest.approx(0.0, abs=1e-9)
    assert r["still_s"] == pytest.approx(4.0, abs=0.02)
    assert "vel_rms_along_mps" not in r          # no positions: no travel-frame figures


def test_drift_while_standing_shows_in_return_and_still_speed(tmp_path, capsys):
    t, p, legs, walk = _out_and_back()
    still = (t < walk[0]) | (t > walk[1])
    # 0.1 m/s of drift through the final 2 s stand (after the walk): it is not in the walk's
    # window, so the return error stays 0, but half the standing time shows 0.1 m/s
    est = _est(t, p, drift_after_s=walk[1], drift=0.1)
    out, tr = _write(tmp_path, t, est, still, _extra(legs, walk))
    rc, r, err = _run(capsys, out, tr)
    assert rc == 0, err
    assert r["path_return_error_m"] == pytest.approx(0.0, abs=1e-3)
    assert r["still_speed_rms_mps"] == pytest.approx(0.1 * math.sqrt(0.5), rel=0.02)
    # a drift inside the walk (from the U-turn on) moves the end: 0.1 m/s over the 10 s after it
    est = _est(t, p, drift_after_s=legs[0][1], drift=0.1)
    out, tr = _write(tmp_path, t, est, still, _extra(legs, walk))
    rc, r, err = _run(capsys, out, tr)
    assert rc == 0, err
    back = walk[1] - legs[0][1]
    assert r["path_return_error_m"] == pytest.approx(0.1 * back, abs=0.01)
    assert r["path_return_error_pct"] == pytest.approx(100 * 0.1 * back / 20.0, abs=0.05)


def test_with_positions_the_path_figures_join_the_full_score(tmp_path, capsys):
    t, p, legs, walk = _out_and_back()
    still = (t < walk[0]) | (t > walk[1])
    out, tr = _write(tmp_path, t, _est(t, p, scale=1.02), still, _extra(legs, walk), positions=p)
    rc, r, err = _run(capsys, out, tr)
    assert rc == 0, err
    # the full score's distance error and the known path's agree when the floor marks are right
    assert r["distance_error_pct"] == pytest.approx(2.0, abs=0.05)
    assert r["path_distance_error_pct"] == pytest.approx(r["distance_error_pct"], abs=0.05)
    assert "vel_rms_along_mps" in r


def test_walk_window_defaults_to_walk_onset_then_the_estimate(tmp_path, capsys):
    t, p, legs, walk = _out_and_back()
    extra = {"format": "aslac-truth-extra/1", "known_distance_m": 20.0, "walk_onset_s": 1.0}
    out, tr = _write(tmp_path, t, _est(t, p), t < 1.0, extra)
    rc, r, err = _run(capsys, out, tr)
    assert rc == 0, err
    assert r["path_walk_s"] == pytest.approx(t[-1] - 1.0)
    assert r["path_return_error_m"] is None and r["path_net_m"] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize("change, named", [
    ({"walk_s": [12.0, 3.0]}, "'walk_s'"),
    ({"known_distance_m": -5}, "'known_distance_m'"),
    ({"known_distance_m": "20 m"}, "'known_distance_m'"),
    ({"start_equals_end": "yes"}, "'start_equals_end'"),
    ({"legs": [{"from_s": 1.0, "to_s": 0.5, "distance_m": 10.0}]}, "legs[0]"),
])
def test_a_malformed_path_file_is_refused_by_name(tmp_path, capsys, change, named):
    t, p, legs, walk = _out_and_back()
    extra = _extra(legs, walk)
    extra.update(change)
    out, tr = _write(tmp_path, t, _est(t, p), t < 1.0, extra)
    rc, r, err = _run(capsys, out, tr)
    assert rc == 2
    assert "T.truth.json" in err and named in err


def test_no_path_at_all_says_what_is_missing(tmp_path, capsys):
    t, p, legs, walk = _out_and_back()
    out, tr = _write(tmp_path, t, _est(t, p), t < 1.0, None)
    rc, r, err = _run(capsys, out, tr)
    assert rc == 2
    assert "no position" in err and "T.truth.json" in err
    assert read_path(tmp_path / "none.truth.csv") is None


@pytest.mark.parametrize("text", ["{not json", json.dumps({"format": "aslac-recording/1"}),
                                  json.dumps([1, 2])])
def test_someone_elses_json_beside_the_truth_is_left_alone(tmp_path, capsys, text):
    """A truth named T.csv may have a T.json of another kind beside it: the full score is the
    same as without it, with a note saying no known path was read."""
    t, p, legs, walk = _out_and_back()
    out, tr = _write(tmp_path, t, _est(t, p, scale=1.02), t < 1.0, None, positions=p)
    rc, plain, err = _run(capsys, out, tr)
    assert rc == 0, err
    (tmp_path / "T.truth.json").write_text(text)
    rc, r, err = _run(capsys, out, tr)
    assert rc == 0, err
    assert r == plain and "no known path read" in err and "T.truth.json" in err


def test_marpino_known_path_is_scored_from_the_importers_files(datasets_dir, tmp_path, capsys):
    """The importer's truth.json and the evaluator agree on the format (real thigh, shank and
    back IMUs, heel / toe pressure, a 5 m straight walk; docs/float-reference-changes.md 16)."""
    from host.importers.__main__ import main as imp
    from host.process import main as process
    pre = str(tmp_path / "m")
    assert imp(["marpino-walk", "--src", datasets_dir + "/marpino-walk", "--out", pre]) == 0
    assert process([pre + "_straight5m.csv", "--out", pre + ".est.csv", "--engine", "float"]) == 0
    rc, r, err = _run(capsys, pre + ".est.csv", pre + "_straight5m.truth.csv")
    assert rc == 0, err
    assert r["path_known_distance_m"] == 5.0
    assert r["path_walk_s"] == pytest.approx(8.53 - 0.3, abs=0.02)
    assert r["still_s"] == pytest.approx(0.3, abs=0.02)
    assert np.isfinite(r["path_distance_m"]) and r["path_distance_m"] > 0


def test_figures_for_a_known_path(tmp_path, capsys):
    """Without positions the paper's figures cannot be drawn; the known path's is (the
    trajectory in its own frame, the distance walked against the known distance)."""
    t, p, legs, walk = _out_and_back()
    still = (t < walk[0]) | (t > walk[1])
    out, tr = _write(tmp_path, t, _est(t, p, scale=1.04), still, _extra(legs, walk))
    figs = tmp_path / "fig"
    assert E.main([out, tr, "--figures", str(figs)]) == 0
    assert sorted(x.name for x in figs.iterdir()) == ["path_known.png"]
    assert (figs / "path_known.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out, tr = _write(tmp_path, t, _est(t, p), still, _extra(legs, walk), positions=p)
    figs = tmp_path / "fig_both"
    assert E.main([out, tr, "--figures", str(figs)]) == 0
    names = sorted(x.name for x in figs.iterdir())
    assert "path_known.png" in names and "fig12_trajectory.png" in names
    capsys.readouterr()
