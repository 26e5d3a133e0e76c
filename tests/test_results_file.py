"""trajectory.h5 survives anything: SIGKILL at any moment, Ctrl-C twice, a first-sample divergence.

Also its format: ``format_version``, the bases it records, and the reader on old and
partial files.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import tomli_w
from scipy.spatial.transform import Rotation

from coopadapt.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
ENV = dict(os.environ, PYTHONUNBUFFERED="1")


def _planar(duration, **changes):
    data = load_scenario(SCENARIOS / "planar_4r.toml").resolved()
    data["simulation"]["duration"] = duration
    for key, value in changes.items():
        data[key] = {**data.get(key, {}), **value}
    return data


def _write(tmp_path, data, name="scenario.toml"):
    path = tmp_path / name
    path.write_text(tomli_w.dumps(data))
    return path


def _start(path, out, *extra):
    return subprocess.Popen(
        [sys.executable, "-m", "coopadapt", "run", str(path), "--out", str(out), "--quiet",
         "--no-report", *extra],
        cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def _run_cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "coopadapt", *map(str, args)],
        capture_output=True, text=True, cwd=ROOT, timeout=300,
    )  # fmt: skip


def _check_file(h5: Path) -> tuple[int, str]:
    """Open the file as any HDF5 reader would; every per-sample dataset has one length."""
    with h5py.File(h5, "r") as f:
        lengths = {name: f[name].shape[0] for name in f if f[name].ndim and name != "P_r_true"}
        assert len(set(lengths.values())) == 1, lengths
        n = int(f["n_samples"][()]) if "n_samples" in f else f["t"].shape[0]  # format 1
        t = f["t"][:n]
        assert np.all(np.isfinite(f["q"][:n])) and np.all(np.isfinite(t))
        assert np.all(np.diff(t) > 0)
        if n:  # the samples are on the control grid: none lost in between
            np.testing.assert_allclose(t, 0.002 * np.arange(n), atol=1e-9)
        return n, str(f.attrs["failure"])


def _samples_in(h5: Path) -> int:
    """How many samples a file holds now (0 if it cannot be read yet)."""
    try:
        with h5py.File(h5, "r") as f:
            return int(f["n_samples"][()]) if "n_samples" in f else f["t"].shape[0]
    except (OSError, KeyError):
        return 0


def _life_of_a_run(path, out) -> tuple[float, float]:
    """Seconds until ``trajectory.h5`` appears and until the run ends, of one whole run.

    It also loads the compiled kernels into Numba's cache, so the runs after it start as a
    user's would (a first run after installing compiles them for about a minute).
    """
    begin = time.monotonic()
    proc = _start(path, out)
    appeared = None
    while proc.poll() is None:
        if appeared is None and (out / "trajectory.h5").exists():
            appeared = time.monotonic() - begin
        time.sleep(0.01)
    assert proc.returncode == 0, proc.stderr.read()
    ended = time.monotonic() - begin
    return (ended if appeared is None else appeared), ended


def test_sigkill_at_20_random_moments_leaves_a_readable_file(tmp_path):
    # A 15 s planar run lasts some 8 s on 2 cores, start-up and files included (measured
    # first, by one whole run; on 2026-12-23 a 60 s run took 12.9 s and a 30 s one 9.5 s, so
    # 60 s made this test 94-112 s); kills drawn from 0.3 s to a little past the run's end
    # land in the start-up (no folder yet), in the run and after it.
    path = _write(tmp_path, _planar(15.0))
    appears, ends = _life_of_a_run(path, tmp_path / "whole")
    rng = random.Random(20)
    files = []
    for pair in range(10):  # two runs at a time (2 cores)
        runs = []
        for j in range(2):
            out = tmp_path / f"run{pair}_{j}"
            when = rng.uniform(0.3, 1.1 * ends) if j == 0 else rng.uniform(appears, ends)
            runs.append((_start(path, out), out, time.monotonic() + when))
        for proc, out, when in sorted(runs, key=lambda r: r[2]):
            time.sleep(max(0.0, when - time.monotonic()))
            proc.kill()
            proc.communicate()
            h5 = out / "trajectory.h5"
            if not h5.exists():  # killed before the file was whole (it is built aside)
                left = set(os.listdir(out)) if out.exists() else set()
                assert left <= {"scenario.toml", ".trajectory.h5.part"}, left
                continue
            files.append((h5, _check_file(h5)[0]))
    from coopadapt.results import read_trajectory, trajectory_status

    states = []
    for h5, n in files:
        status = trajectory_status(h5)
        assert status.samples == n and status.state in ("unfinished", "complete"), status
        with read_trajectory(h5) as data:  # the reader keeps the samples only
            assert data["q"].shape == (n, 8) and data["e"].shape == (n, 3)
        states.append(status.state)
    assert "unfinished" in states, states  # some kills did land mid-run


_CLOSE_SCRIPT = """
import sys, numpy as np
from coopadapt.scenario import build, load_scenario
from coopadapt.results import TrajectoryWriter
data = load_scenario(sys.argv[1]).resolved()
data["simulation"]["duration"] = 100.0
built = build(load_scenario(data))
writer = TrajectoryWriter(sys.argv[2], built)
row = {"t": 0.0, "q": np.ones(8), "e": np.ones(3), "F_e": np.ones(6)}
for i in range(50000):
    writer.append({**row, "t": 0.002 * i})
print("closing", flush=True)
writer.close(complete=False, failure="stopped")
print("closed", flush=True)
"""


def test_sigkill_while_the_file_is_being_closed_leaves_a_readable_file(tmp_path):
    from coopadapt.results import trajectory_status

    # Closing copies the rows into a file of exact lengths (about 0.1 s for 50 000 rows
    # here); kills inside that window must leave the first file, or the final one.
    states = set()
    for trial in range(3):
        h5 = tmp_path / f"close{trial}.h5"
        proc = subprocess.Popen(
            [sys.executable, "-c", _CLOSE_SCRIPT, str(SCENARIOS / "planar_4r.toml"), str(h5)],
            cwd=ROOT, env=ENV, stdout=subprocess.PIPE, text=True,
        )  # fmt: skip
        assert proc.stdout.readline().strip() == "closing"
        time.sleep(0.01 + 0.05 * trial)
        proc.kill()
        proc.communicate()
        n, failure = _check_file(h5)
        assert n == 50000
        states.add(trajectory_status(h5).state)
    assert "unfinished" in states and states <= {"unfinished", "diverged"}  # "stopped": early


@pytest.mark.parametrize("gap_ms", [1, 4, 12])
def test_two_ctrl_c_close_the_file_with_equal_lengths(tmp_path, gap_ms):
    path = _write(tmp_path, _planar(60.0))
    out = tmp_path / "out"
    proc = _start(path, out)
    h5 = out / "trajectory.h5"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (h5.exists() and _samples_in(h5) > 0):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    time.sleep(gap_ms / 1000)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert len(stderr.strip().splitlines()) == 1 and "Traceback" not in stderr, stderr
    n, failure = _check_file(h5)
    assert failure == "interrupted" and n > 0
    with h5py.File(h5, "r") as f:  # closed: exact lengths, no NaN tail
        assert f["t"].shape == (n,) and not f.attrs["complete"]


def test_ctrl_c_during_start_up_is_one_line_and_exit_130(tmp_path):
    # Start-up (imports, build, compiled-kernel loading) takes about 1.3 s here. The first
    # ~0.1 s are the interpreter's own start and the command line's imports, before any
    # handler of ours can exist (a Ctrl-C there gets Python's traceback): not tested.
    # Before the imports and Numba's loading were shielded, 8 of 160 moments over
    # [0.2, 1.6] s gave a traceback from a ctypes callback, or an exit by SIGINT (-2).
    path = _write(tmp_path, _planar(60.0))
    trials = [(0.25, 1), (0.45, 1), (0.65, 1), (0.85, 1), (1.05, 1), (0.5, 3)]
    for k, (delay, presses) in enumerate(trials):  # 3 presses: no waiting for the kernels
        proc = _start(path, tmp_path / f"o{k}")
        time.sleep(delay)
        for _ in range(presses):
            proc.send_signal(signal.SIGINT)
            time.sleep(0.01)
        _, stderr = proc.communicate(timeout=60)
        assert proc.returncode == 130, (delay, stderr)
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("interrupted"), (delay, stderr)


def _diverging_at(tmp_path, period_index):
    # a waypoint 20 m away reached after `period_index` control periods: the load error
    # exceeds the 10 m divergence limit at that sample, before it is recorded
    data = _planar(1.0)
    data["trajectory"] = {
        "kind": "waypoints",
        "waypoints": [{"time": 0.002 * max(period_index, 1), "translation": [20.0, 0.0, 0.0]}],
    }
    if period_index == 0:
        data["trajectory"] = {
            "kind": "hold",
            "offset": {"time": 0.0, "translation": [20.0, 0.0, 0.0]},
        }
    return _write(tmp_path, data, f"diverge{period_index}.toml")


@pytest.mark.parametrize("samples", [0, 1])
def test_divergence_at_the_first_samples_exits_3_with_a_readable_file(tmp_path, samples):
    out = tmp_path / "out"
    proc = _run_cli("run", _diverging_at(tmp_path, samples), "--out", out, "--quiet")
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr and "diverged at t =" in proc.stderr
    n, failure = _check_file(out / "trajectory.h5")
    assert n == samples and "diverged at t =" in failure
    verify = _run_cli("verify", out)
    assert "Traceback" not in verify.stderr, verify.stderr
    assert verify.stdout.startswith("partial run (simulation diverged at t ="), verify.stdout
    assert f"{samples} samples" in verify.stdout or "no samples" in verify.stdout
    assert verify.returncode == (2 if samples == 0 else 3)  # nothing to judge; diverged


def test_the_file_records_its_format_and_each_robots_base(tmp_path):
    import coopadapt as ca
    from coopadapt.results import FORMAT_VERSION

    data = load_scenario(SCENARIOS / "default.toml").resolved()
    data["simulation"]["duration"] = 0.01
    result = ca.simulate(data, tmp_path / "out", report=False)
    with h5py.File(tmp_path / "out" / "trajectory.h5") as f:
        assert f.attrs["format_version"] == FORMAT_VERSION == 2
        bases = f.attrs["base_placements"]
    for robot, stored in zip(data["robots"], bases, strict=True):
        base = robot["base"]  # from the scenario text, not from the code under test
        np.testing.assert_allclose(stored[:3], base["position"], atol=1e-12)
        quat = Rotation.from_euler("xyz", base.get("rpy", [0, 0, 0])).as_quat()  # x y z w
        assert min(np.abs(stored[3:] - quat).max(), np.abs(stored[3:] + quat).max()) < 1e-12
    # format 1 stored the first joint instead: for a Panda 0.333 m above its base
    assert result.summary["samples"] == 6


def test_the_reader_reads_format_1_and_tolerates_absent_datasets(tmp_path):
    from coopadapt.results import read_trajectory, trajectory_status

    path = tmp_path / "old.h5"
    with h5py.File(path, "w") as f:  # what main wrote before format 2
        f.create_dataset("t", data=0.002 * np.arange(4))
        f.create_dataset("e", data=np.ones((4, 3)))
        f.attrs["complete"] = True
        f.attrs["failure"] = ""
    status = trajectory_status(path)
    assert (status.samples, status.format_version, status.state) == (4, 1, "complete")
    with read_trajectory(path) as data:
        assert data["e"].shape == (4, 3) and "V" not in data
    with h5py.File(path, "w") as f:  # the empty file main left after a first-sample divergence
        f.attrs["complete"] = False
        f.attrs["failure"] = "simulation diverged at t = 0 s: ..."
    status = trajectory_status(path)
    assert status.samples == 0 and status.state == "diverged"
    assert "no samples" in status.describe()


@pytest.mark.parametrize("copy", ["copy_file_range", "read_and_write"])
@pytest.mark.parametrize("rows", [0, 1, 613])
def test_the_closed_file_holds_every_appended_row_as_it_was_given(
    tmp_path, monkeypatch, copy, rows
):
    """Closing copies the rows as bytes: each dataset is the stack of the rows, exactly.

    ``read_and_write``: the fallback where ``copy_file_range`` is missing (EXDEV, ENOSYS).
    613 rows: two flushes of 250 and a partial third; the run stops before its 1001 samples.
    """
    import errno

    from coopadapt.results import TrajectoryWriter, read_trajectory, trajectory_status
    from coopadapt.results.trajectory_file import sample_shapes
    from coopadapt.scenario import build

    if copy == "read_and_write":

        def missing(*args):
            raise OSError(errno.EXDEV, "cross-device")

        monkeypatch.setattr(os, "copy_file_range", missing)
    built = build(load_scenario(_planar(2.0)))
    shapes = sample_shapes(built.system, built.controller)
    rng = np.random.default_rng(rows)
    given = [
        {name: rng.standard_normal(shape) for name, shape in shapes.items()} for _ in range(rows)
    ]
    path = tmp_path / "trajectory.h5"
    writer = TrajectoryWriter(path, built)
    for row in given:
        writer.append(row)
    writer.close(failure="stopped early")
    with h5py.File(path) as f:
        assert f["n_samples"][()] == rows and f.attrs["failure"] == "stopped early"
        for name, shape in shapes.items():
            expected = np.array([row[name] for row in given]).reshape(rows, *shape)
            np.testing.assert_array_equal(f[name][()], expected, err_msg=name)
        stored = {name: f[name][()] for name in f}
        attrs = dict(f.attrs)
    assert trajectory_status(path).samples == rows
    old = tmp_path / "lzf.h5"  # as main closed files before: chunked, LZF-compressed
    with h5py.File(old, "w") as f:
        f.attrs.update(attrs)
        for name, value in stored.items():
            packed = {"chunks": (min(rows, 256), *value.shape[1:]), "compression": "lzf"}
            f.create_dataset(name, data=value, **(packed if rows and name in shapes else {}))
    with read_trajectory(old) as data, read_trajectory(path) as new:
        for name in shapes:
            np.testing.assert_array_equal(data[name], new[name], err_msg=name)
