"""Results folders never mix runs: refusal, --force, refused inputs, bad paths, a full disk."""

from __future__ import annotations

import hashlib
import os
import resource
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import pytest
import tomli_w

from coopadapt import cli
from coopadapt.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONUNBUFFERED="1")


def _planar(duration):
    data = load_scenario(ROOT / "scenarios" / "planar_4r.toml").resolved()
    data["simulation"]["duration"] = duration
    return data


def _write(tmp_path, data, name="scenario.toml"):
    path = tmp_path / name
    path.write_text(tomli_w.dumps(data))
    return path


def _run_cli(*args, **options):
    return subprocess.run(
        [sys.executable, "-m", "coopadapt", *map(str, args)],
        capture_output=True, text=True, cwd=ROOT, timeout=300, **options,
    )  # fmt: skip


def _contents(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` (hidden ones too) with a hash of its bytes."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def _one_line_error(proc, fragment):
    assert proc.returncode == 2, proc.stdout + proc.stderr
    err = proc.stderr.strip()
    assert err.startswith("error: ") and "\n" not in err, err
    assert fragment in err, err


@pytest.fixture(scope="module")
def earlier_run(tmp_path_factory):
    """A finished run's folder (with report.png), to copy."""
    base = tmp_path_factory.mktemp("earlier")
    out = base / "run"
    proc = _run_cli("run", _write(base, _planar(0.2)), "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    return out


def _copy_of(folder: Path, to: Path) -> Path:
    subprocess.run(["cp", "-a", str(folder), str(to)], check=True)
    return to


def test_a_folder_holding_a_run_is_refused_and_left_as_it_was(tmp_path, earlier_run):
    out = _copy_of(earlier_run, tmp_path / "out")
    before = _contents(out)
    proc = _run_cli("run", _write(tmp_path, _planar(0.1)), "--out", out, "--quiet")
    _one_line_error(proc, "already holds files (report.png, scenario.toml, summary.json")
    assert "--force" in proc.stderr
    assert _contents(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scenario.toml"]


def test_force_replaces_the_folder_as_a_whole(tmp_path, earlier_run):
    out = _copy_of(earlier_run, tmp_path / "out")
    path = _write(tmp_path, _planar(0.1))
    proc = _run_cli("run", path, "--out", out, "--quiet", "--no-report", "--force")
    assert proc.returncode == 0, proc.stderr
    assert sorted(os.listdir(out)) == ["scenario.toml", "summary.json", "trajectory.h5"]
    assert load_scenario(out / "scenario.toml").simulation.duration == 0.1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scenario.toml"]  # no leftovers


def test_ctrl_c_with_force_leaves_the_partial_new_run_and_nothing_of_the_old(tmp_path, earlier_run):
    out = _copy_of(earlier_run, tmp_path / "out")
    proc = subprocess.Popen(
        [sys.executable, "-m", "coopadapt", "run", str(_write(tmp_path, _planar(60.0))),
         "--out", str(out), "--quiet", "--force"],
        cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list(tmp_path.glob(".out.new-*/trajectory.h5")):
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert sorted(os.listdir(out)) == ["scenario.toml", "trajectory.h5"], stderr
    assert load_scenario(out / "scenario.toml").simulation.duration == 60.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "scenario.toml"]


def _bad_key(data):
    data["load"]["mass"] = -1.0
    return data


def _unreachable(data):  # valid keys; refused when the system is built
    data["load"]["pose"] = {"position": [0.0, 3.0, 0.0]}
    for robot, x in zip(data["robots"], (-0.25, 0.25), strict=True):
        robot["grasp_on_load"] = {"position": [x, 0.0, 0.0]}
    return data


@pytest.mark.parametrize("spoil", [_bad_key, _unreachable], ids=["bad-key", "unreachable"])
@pytest.mark.parametrize("force", [False, True], ids=["", "force"])
def test_a_refused_input_creates_and_changes_nothing(
    tmp_path, monkeypatch, capsys, earlier_run, spoil, force
):
    path = _write(tmp_path, spoil(_planar(0.1)))
    existing = _copy_of(earlier_run, tmp_path / "existing")
    before = _contents(existing)
    for out in (tmp_path / "new", existing):
        argv = ["coopadapt", "run", str(path), "--out", str(out), "--quiet"]
        monkeypatch.setattr(sys, "argv", argv + (["--force"] if force else []))
        with pytest.raises(SystemExit) as exc:
            cli.main()
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("error: ") and "\n" not in err, err
    assert not (tmp_path / "new").exists()
    assert _contents(existing) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["existing", "scenario.toml"]


@contextmanager
def _tmpfs(where: Path, size: str, read_only: bool = False):
    """A real small file system (root only); the test is skipped where it cannot be had."""
    where.mkdir()
    options = f"size={size}" + (",ro" if read_only else "")
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)])
    if made.returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield where
    finally:
        subprocess.run(["umount", str(where)], check=True)


def test_out_under_a_regular_file_or_on_a_file_is_one_line_exit_2(tmp_path):
    path = _write(tmp_path, _planar(0.1))
    (tmp_path / "afile").write_text("x")
    proc = _run_cli("run", path, "--out", tmp_path / "afile" / "sub", "--quiet")
    _one_line_error(proc, "afile' is a file, not a folder; choose another --out")
    proc = _run_cli("run", path, "--out", tmp_path / "afile", "--quiet")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert (tmp_path / "afile").read_text() == "x"


def test_out_on_a_read_only_file_system_is_one_line_exit_2(tmp_path):
    path = _write(tmp_path, _planar(0.1))
    with _tmpfs(tmp_path / "ro", "1m", read_only=True) as ro:
        proc = _run_cli("run", path, "--out", ro / "run", "--quiet")
        _one_line_error(proc, "is on a read-only file system; choose another --out")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write in any folder")
def test_out_in_a_folder_without_permission_is_one_line_exit_2(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    proc = _run_cli("run", _write(tmp_path, _planar(0.1)), "--out", locked / "run", "--quiet")
    _one_line_error(proc, "no permission to write in")


@pytest.mark.parametrize("size", ["3m", "14m"], ids=["full-before-the-run", "full-when-closing"])
def test_a_full_disk_is_one_line_exit_2_and_the_earlier_run_survives(tmp_path, earlier_run, size):
    # The 10 s planar run's file is about 9 MB (5001 rows of 1.8 kB), allocated before the
    # first sample and copied once more when it closes: a 3 MB disk is full before the
    # run, a 14 MB one when the file closes.
    path = _write(tmp_path, _planar(10.0))
    with _tmpfs(tmp_path / "disk", size) as disk:
        out = _copy_of(earlier_run, disk / "run")
        before = _contents(out)
        proc = _run_cli("run", path, "--out", out, "--quiet", "--force")
        _one_line_error(proc, "cannot write there (No space left on device)")
        assert _contents(out) == before
        assert os.listdir(disk) == ["run"]
        if size == "3m":  # a new folder: nothing is left behind either
            proc = _run_cli("run", path, "--out", disk / "fresh", "--quiet")
            _one_line_error(proc, "No space left on device")
            assert os.listdir(disk) == ["run"]


def test_a_file_size_limit_is_one_line_exit_2_and_leaves_nothing(tmp_path):
    # RLIMIT_FSIZE makes every write past 3 MB fail (EFBIG) for any user: a real write
    # failure where no small disk can be mounted.
    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (3_000_000, 3_000_000))

    out = tmp_path / "run"
    proc = _run_cli("run", _write(tmp_path, _planar(20.0)), "--out", out, "--quiet",
                    preexec_fn=limit)  # fmt: skip
    _one_line_error(proc, "cannot write there (File too large)")
    assert not out.exists()
