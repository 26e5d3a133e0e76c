"""The main job end to end: ``coopadapt run``, the results folder, ``verify``, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import tomli_w

from coopadapt import cli
from coopadapt.cli.verify import STATUS_LABELS
from coopadapt.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def _planar(duration=0.5, **simulation):
    data = load_scenario(SCENARIOS / "planar_4r.toml").resolved()
    data["simulation"]["duration"] = duration
    data["simulation"].update(simulation)
    return data


def _write(tmp_path, data, name="scenario.toml"):
    path = tmp_path / name
    path.write_text(tomli_w.dumps(data))
    return path


def _run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "coopadapt", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )


def _check_folder(out, n_joints, k, task_dim, n_samples):
    for name in ("scenario.toml", "trajectory.h5", "summary.json", "report.png"):
        assert (out / name).is_file(), name
    with h5py.File(out / "trajectory.h5") as f:
        shapes = {name: f[name].shape for name in f}
        assert f.attrs["complete"]
        assert list(f.attrs["n_i"]) == [n_joints // k] * k
        assert f.attrs["task_dim"] == task_dim
        assert len(f.attrs["joint_names"]) == n_joints
    n, p = n_samples, shapes["P_r_hat"][1]
    expected = {
        "t": (n,),
        "q": (n, n_joints),
        "qd": (n, n_joints),
        "tau": (n, n_joints),
        "x": (n, 7),
        "x_des": (n, 7),
        "xd": (n, 6),
        "xd_des": (n, 6),
        "e": (n, task_dim),
        "F_e": (n, 6 * k),
        "F_I": (n, 6 * k),
        "F_I_des": (n, 6 * k),
        "P_r_hat": (n, p),
        "P_o_hat": (n, 10),
        "P_o_true": (n, 10),
        "P_r_true": (p,),
        "V": (n,),
        "V_balance": (n,),
        "w": (n,),
        "H": (n, k),
        "null_grad": (n, k),
        "grasp_residual": (n,),
    }
    for name, shape in expected.items():
        assert shapes[name] == shape, name
    assert p == 10 * n_joints  # one body per joint for these arms


def _verify_agrees_with_summary(out):
    verify = _run_cli("verify", out)
    summary = json.loads((out / "summary.json").read_text())
    any_failed = any(c["status"] == "fails" for c in summary["claims"].values())
    assert verify.returncode == (1 if any_failed else 0), verify.stdout + verify.stderr
    for name, claim in summary["claims"].items():
        assert claim["passed"] == {"holds": True, "fails": False}.get(claim["status"])
        assert f"{name:13s} {STATUS_LABELS[claim['status']]}" in verify.stdout
    assert "warning" not in verify.stderr


def test_run_planar_scenario_end_to_end(tmp_path):
    out = tmp_path / "out"
    proc = _run_cli("run", _write(tmp_path, _planar(0.5)), "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "final tracking error" in proc.stdout and "theorem1" in proc.stdout
    _check_folder(out, n_joints=8, k=2, task_dim=3, n_samples=251)
    _verify_agrees_with_summary(out)
    resolved = load_scenario(out / "scenario.toml")
    assert resolved.simulation.duration == 0.5
    assert resolved.controller.weighting.kind == "capped"


def test_run_two_pandas_end_to_end_with_animation(tmp_path):
    data = load_scenario(SCENARIOS / "default.toml").resolved()
    data["simulation"]["duration"] = 0.2
    out = tmp_path / "pandas"
    proc = _run_cli("run", _write(tmp_path, data), "--out", out, "--quiet", "--animate")
    assert proc.returncode == 0, proc.stderr
    _check_folder(out, n_joints=14, k=2, task_dim=6, n_samples=101)
    assert (out / "animation.mp4").stat().st_size > 1000  # 0.2 s at 20 frames/s: 5 frames
    _verify_agrees_with_summary(out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["max_grasp_residual"] < 1e-9


def test_python_api_returns_the_same_data_as_the_file(tmp_path):
    import coopadapt as ca

    result = ca.simulate(_planar(0.2), tmp_path / "api", report=False)
    with h5py.File(tmp_path / "api" / "trajectory.h5") as f:
        np.testing.assert_array_equal(f["q"][()], result["q"])
    assert result.summary["samples"] == 101
    in_memory = ca.simulate(_planar(0.2))  # no folder: nothing written, same numbers
    np.testing.assert_array_equal(in_memory["q"], result["q"])


def test_divergence_keeps_the_data_and_exits_3(tmp_path):
    data = _planar(1.0)
    data["controller"]["k_r"] = 400.0  # far too stiff for a 2 ms period
    out = tmp_path / "diverged"
    proc = _run_cli("run", _write(tmp_path, data), "--out", out, "--quiet", "--no-report")
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert "diverged" in proc.stderr and "Traceback" not in proc.stderr
    with h5py.File(out / "trajectory.h5") as f:
        assert not f.attrs["complete"]
        assert "diverged at t =" in f.attrs["failure"]
        assert 0 < f["t"].shape[0] < 501
        assert np.all(np.isfinite(f["t"][()]))


def test_interrupt_leaves_a_readable_partial_file(tmp_path):
    out = tmp_path / "interrupted"
    path = _write(tmp_path, _planar(30.0))
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "coopadapt", "run", str(path), "--out", str(out), "--quiet"],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    h5 = out / "trajectory.h5"
    deadline = time.time() + 120
    while time.time() < deadline:  # wait until some rows were flushed
        time.sleep(0.5)
        if h5.is_file() and h5.stat().st_size > 20000:
            break
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    with h5py.File(h5, "r") as f:
        n = f["t"].shape[0]
        assert 0 < n < 15001
        assert f["q"].shape == (n, 8)
        assert not f.attrs["complete"]
        assert f.attrs["failure"] == "interrupted"


def _mutate(path, value):
    def apply(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        if value is _DELETE:
            del node[path[-1]]
        else:
            node[path[-1]] = value
        return data

    return apply


_DELETE = object()

BAD = [
    (
        "wrong-type",
        _mutate(("simulation", "duration"), "ten"),
        "scenario key 'simulation.duration': expected a number, found 'ten'",
    ),
    (
        "unknown-top-key",
        lambda d: {**d, "simulaton": {"duration": 1.0}},
        "scenario key 'simulaton': unknown key",
    ),
    (
        "unknown-nested-key",
        _mutate(("controller", "gama"), 2.0),
        "scenario key 'controller.gama': unknown key",
    ),
    (
        "negative-mass",
        _mutate(("load", "mass"), -2.5),
        "scenario key 'load.mass': expected a number greater than 0, found -2.5",
    ),
    (
        "base-shape",
        _mutate(("robots", 0, "base", "position"), [0.0, 1.0]),
        "scenario key 'robots[0].base.position': expected a list of exactly 3 items",
    ),
    (
        "unknown-robot",
        _mutate(("robots", 0, "model"), "pandaa"),
        "scenario key 'robots[0].model': a built-in robot (panda, xarm7",
    ),
    (
        "unknown-frame",
        _mutate(("robots", 1, "grasp_frame"), "toll"),
        "robot 'right' has no frame 'toll'; its frames are",
    ),
    (
        "guess-length",
        _mutate(("robots", 0, "initial_guess"), [1.2, -0.9, -0.6]),
        "scenario key 'robots[0].initial_guess': expected 4 joint values for 'left'",
    ),
    (
        "unreachable-start",
        lambda d: {
            **d,
            "load": {**d["load"], "pose": {"position": [0.0, 3.0, 0.0]}},
            "robots": [
                {**r, "grasp_on_load": {"position": [x, 0.0, 0.0]}}
                for r, x in zip(d["robots"], (-0.25, 0.25), strict=True)
            ],
        },
        "cannot reach its grasp pose",
    ),
    (
        "negative-gain",
        _mutate(("controller", "k_r"), -1.0),
        "scenario key 'controller.k_r': expected a number greater than 0",
    ),
    (
        "gain-list-length",
        _mutate(("controller", "k_o"), [1.0, 2.0]),
        "scenario key 'controller.k_o': expected one number or 3 numbers",
    ),
    (
        "plant-step",
        _mutate(("simulation", "plant_step"), 0.0015),
        "plant_step 0.0015 s must divide the control period 0.002 s",
    ),
    (
        "weighting-kind",
        _mutate(("controller", "weighting", "kind"), "exp"),
        "scenario key 'controller.weighting.kind': expected 'exponential', 'constant' or",
    ),
    (
        "box-without-size",
        lambda d: {**d, "load": {"shape": "box", "mass": 1.0}},
        "scenario key 'load.size': a box needs 'size'",
    ),
    (
        "no-robots",
        lambda d: {k: v for k, v in d.items() if k != "robots"},
        "scenario key 'robots': missing: this key is required",
    ),
    (
        "trajectory-kind",
        _mutate(("trajectory", "kind"), "spiral"),
        "scenario key 'trajectory.kind': expected 'hold', 'waypoints', 'circle' or",
    ),
    (
        "missing-urdf",
        lambda d: {
            **d,
            "robots": [
                {"model": "nowhere/arm.urdf", "grasp_frame": "tool", "name": "left"},
                d["robots"][1],
            ],
        },
        "does not exist; check the path",
    ),
    (
        "parameter-error",
        _mutate(("robots", 0, "parameter_error"), 1.5),
        "scenario key 'robots[0].parameter_error': expected a number less than 1",
    ),
]


@pytest.mark.parametrize(("mutate", "fragment"), [pytest.param(m, f, id=i) for i, m, f in BAD])
def test_bad_scenario_gives_one_line_and_exit_code_2(
    tmp_path, monkeypatch, capsys, mutate, fragment
):
    path = _write(tmp_path, mutate(_planar(0.1)))
    monkeypatch.setattr(
        sys, "argv", ["coopadapt", "run", str(path), "--out", str(tmp_path / "o"), "--quiet"]
    )
    with pytest.raises(SystemExit) as exc:
        cli.main()
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err, err
    assert fragment in err, err
    assert not (tmp_path / "o" / "trajectory.h5").exists()  # nothing half-run


def test_bad_toml_and_missing_file_in_a_real_process(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[simulation\nduration = 1\n")
    proc = _run_cli("run", bad)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: scenario file '") and "bad.toml': is not valid TOML" in (
        proc.stderr
    )
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1
    proc = _run_cli("run", tmp_path / "missing.toml")
    assert proc.returncode == 2 and "missing.toml': no such file" in proc.stderr


@pytest.mark.parametrize("name", sorted(p.stem for p in SCENARIOS.glob("*.toml")))
def test_example_scenarios_validate_and_build(name):
    from coopadapt.scenario import build

    built = build(load_scenario(SCENARIOS / f"{name}.toml"))
    assert built.plant.grasp_residual(built.initial_state) < 1e-12


def test_show_prints_the_resolved_default(capsys, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["coopadapt", "show"])
    cli.main()  # returns normally: exit code 0
    text = capsys.readouterr().out
    assert 'model = "panda"' in text and "control_rate = 500.0" in text
