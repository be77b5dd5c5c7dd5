"""host.process: the exact CLI, the engine registry, progress and clean interruption."""
import os
import subprocess
import sys

import numpy as np
import pytest

from host import process
from host.recording import read_estimate, write_recording, write_truth

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sim_motion = pytest.importorskip("host.sim.motion")
gait_plan = pytest.importorskip("host.sim.gait_plan")
sim_sensors = pytest.importorskip("host.sim.sensors")


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    Seg = gait_plan.Segment
    m = sim_motion.simulate([Seg("stand", 3.0), Seg("walk", 8.0, speed_m_s=1.2), Seg("stand", 1.0)],
                            seed=3, rate_hz=400.0)
    rec, truth = sim_sensors.make_recording(m, seed=3)
    d = tmp_path_factory.mktemp("proc")
    csv_path, _ = write_recording(str(d / "walk"), rec)
    write_truth(str(d / "walk.truth.csv"), truth)
    return csv_path, rec, d


def _run(args):
    return subprocess.run([sys.executable, "-m", "host.process"] + args, cwd=ROOT,
                          capture_output=True, text=True)


def test_cli_writes_one_row_per_sample_with_all_columns(recording):
    csv_path, rec, d = recording
    out = str(d / "out.csv")
    p = _run([csv_path, "--out", out, "--engine", "float"])
    assert p.returncode == 0, p.stderr
    assert "process:" in p.stderr and "real time" in p.stderr          # progress on stderr
    est = read_estimate(out)
    assert len(est["t"]) == len(rec.t)
    assert np.allclose(est["t"], rec.t)
    for k in ("vx", "vy", "vz", "px", "py", "pz", "contact", "speed", "sigma_vx", "sigma_vy",
              "sigma_vz", "sigma_px", "sigma_py", "sigma_pz", "flags"):
        assert k in est and np.all(np.isfinite(est[k])), k
    assert np.all(est["sigma_vx"] > 0)


def test_cli_smooth_and_evaluate_round_trip(recording):
    csv_path, rec, d = recording
    out = str(d / "out_s.csv")
    p = _run([csv_path, "--out", out, "--engine", "float", "--smooth", "--quiet"])
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""
    q = subprocess.run([sys.executable, "-m", "host.evaluate", out, str(d / "walk.truth.csv"),
                        "--json"], cwd=ROOT, capture_output=True, text=True)
    assert q.returncode == 0, q.stderr
    assert '"vel_rms_along_mps"' in q.stdout.splitlines()[-1]


def test_engine_registry_is_extensible(recording, monkeypatch):
    csv_path, rec, d = recording
    seen = {}

    def fake(rec_, args, progress):
        seen["smooth"] = args.smooth
        return {"t": rec_.t, "vx": 0 * rec_.t, "vy": 0 * rec_.t, "vz": 0 * rec_.t,
                "px": 0 * rec_.t, "py": 0 * rec_.t, "pz": 0 * rec_.t,
                "contact": (0 * rec_.t).astype(int)}

    monkeypatch.setitem(process.ENGINES, "fake", fake)
    assert process.main([csv_path, "--out", str(d / "fake.csv"), "--engine", "fake",
                         "--smooth", "--quiet"]) == 0
    assert seen == {"smooth": True}
    assert len(read_estimate(str(d / "fake.csv"))["t"]) == len(rec.t)


def test_unavailable_engine_is_a_clear_error(recording, monkeypatch, capsys):
    csv_path, _, d = recording
    monkeypatch.setitem(process.ENGINES, "later", process._not_yet("later"))
    assert process.main([csv_path, "--out", str(d / "x.csv"), "--engine", "later"]) == 2
    assert "engine 'later' is not available yet" in capsys.readouterr().err
    assert not os.path.exists(d / "x.csv")


def test_unknown_engine_and_missing_file(recording, tmp_path):
    csv_path, _, d = recording
    p = _run([csv_path, "--out", str(tmp_path / "x.csv"), "--engine", "quantum"])
    assert p.returncode == 2 and "unknown engine 'quantum' (known: " in p.stderr
    assert "float" in p.stderr
    p = _run([str(tmp_path / "nope.csv"), "--out", str(tmp_path / "x.csv")])
    assert p.returncode == 2 and "nope" in p.stderr


def test_ctrl_c_exits_130(recording, monkeypatch, capsys):
    csv_path, _, d = recording

    def interrupted(rec, args, progress):
        raise KeyboardInterrupt

    monkeypatch.setitem(process.ENGINES, "float", interrupted)
    assert process.main([csv_path, "--out", str(d / "y.csv")]) == 130
    assert "interrupted" in capsys.readouterr().err


def test_cli_error_state_float_and_fixed(recording):
    csv_path, rec, d = recording
    out = str(d / "out_es.csv")
    p = _run([csv_path, "--out", out, "--engine", "float", "--error-state", "--smooth", "--quiet"])
    assert p.returncode == 0, p.stderr
    q = subprocess.run([sys.executable, "-m", "host.evaluate", out, str(d / "walk.truth.csv"),
                        "--json"], cwd=ROOT, capture_output=True, text=True)
    assert q.returncode == 0, q.stderr
    import json
    r = json.loads(q.stdout.splitlines()[-1])
    worst = max(r["vel_rms_along_mps"], r["vel_rms_lateral_mps"], r["vel_rms_vertical_mps"])
    assert worst < 0.10, r                     # the walking target on this simulated walk
    outs = {}
    for flag in ("--error-state", "--no-error-state"):
        o = str(d / ("out_fixed%s.csv" % flag))
        p = _run([csv_path, "--out", o, "--engine", "fixed", flag, "--quiet"])
        assert p.returncode == 0, p.stderr
        outs[flag] = read_estimate(o)
    # this walk opens with 3 s standing: the default (auto) is the 7-state filter
    p = _run([csv_path, "--out", str(d / "out_fixed.csv"), "--engine", "fixed", "--quiet"])
    assert p.returncode == 0, p.stderr
    dflt = read_estimate(str(d / "out_fixed.csv"))
    assert np.array_equal(dflt["vx"], outs["--error-state"]["vx"])
    assert not np.array_equal(dflt["vx"], outs["--no-error-state"]["vx"])
