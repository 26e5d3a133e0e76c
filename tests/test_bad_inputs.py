"""Every bad input refused: exit 2, at most 3 short lines naming the key, no traceback, no
output folder created or changed; and valid but unusual inputs still accepted.

The corpus (``tests/corpus.py``, seeded) mutates every shipped scenario and sweep file key
by key and adds whole-file and physical faults by hand; each case runs the real command
line in-process (``cli.main`` with ``sys.argv``), a few in a real process to prove the exit
code end to end.
"""

from __future__ import annotations

import copy
import json
import logging
import os
import re
import signal
import subprocess
import sys
import traceback
from pathlib import Path

import numpy as np
import pytest
import tomli_w

import coopadapt as ca
from coopadapt import cli
from coopadapt.scenario import build, load_scenario

sys.path.insert(0, str(Path(__file__).parent))
from corpus import BASE, MAIN, SCENARIOS, corpus  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = corpus()
MAX_LINES = 3
MAX_CHARS = 2000  # the longest honest message lists a robot's 40 frame names (~1 300 chars)
TIME_LIMIT_S = 30  # a bad input accepted with a run of years would otherwise hang the suite


class _SweepStarted(Exception):
    """The sweep got past its validation: for a bad file, that is the failure."""


def _sweep_started(*args, **kwargs):
    raise _SweepStarted("the bad sweep file was accepted and its cases started")


def _too_long(signum, frame):
    raise TimeoutError(f"the command ran over {TIME_LIMIT_S} s: the bad input was accepted")


def _snapshot(folder: Path):
    """Every file under ``folder`` with its bytes and modification time (None: no folder)."""
    if not folder.exists():
        return None
    return {
        p.relative_to(folder).as_posix(): (p.read_bytes(), p.stat().st_mtime_ns)
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def _earlier_run(folder: Path) -> None:
    folder.mkdir()
    (folder / "scenario.toml").write_text('name = "earlier"\n')
    (folder / "trajectory.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(64))
    (folder / "summary.json").write_text('{"final_error": 0.001}\n')


@pytest.fixture
def invoke(capsys, monkeypatch):
    """Run the command line in-process: (exit code, stdout, stderr)."""

    def call(*argv: str):
        logger = logging.getLogger("coopadapt")  # bind the CLI's handler to this capture
        for handler in list(logger.handlers):
            if getattr(handler, "_coopadapt_cli", False):
                logger.removeHandler(handler)
        monkeypatch.setattr(sys, "argv", ["coopadapt", *argv])
        monkeypatch.setattr("coopadapt.sweep.run_sweep", _sweep_started)
        previous = signal.signal(signal.SIGALRM, _too_long)
        signal.alarm(TIME_LIMIT_S)
        tail = ""
        try:
            cli.main()
            code = 0
        except SystemExit as exc:
            code = exc.code
        except BaseException:  # noqa: BLE001 - what the user would see as a traceback
            code, tail = "exception", traceback.format_exc()
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous)
        captured = capsys.readouterr()
        return code, captured.out, captured.err + tail

    return call


def _argv(command: str, out: Path) -> list[str]:
    if command == "run":
        return ["run", MAIN, "--out", str(out), "--quiet"]
    if command == "sweep":
        return ["sweep", MAIN, "--out", str(out), "--quiet", "--workers", "1"]
    return ["show", MAIN]


def _check_refusal(code, stdout: str, stderr: str, keys) -> None:
    lines = stderr.strip().splitlines()
    assert code == 2, f"exit {code}: {stderr[-3000:]}"
    assert "Traceback" not in stderr, stderr[-3000:]
    assert 1 <= len(lines) <= MAX_LINES, stderr[:3000]
    assert len(stderr) <= MAX_CHARS, stderr[:3000]
    assert lines[-1].startswith("error: "), stderr
    quoted = re.findall(r"'([^']*)'", stderr)  # the key, or a key inside it, is named
    assert any(q == k or q.startswith((f"{k}.", f"{k}[")) for q in quoted for k in keys), (
        keys,
        stderr,
    )
    assert stdout == "", stdout[:3000]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_refused_in_one_line_and_writes_nothing(case, tmp_path, monkeypatch, invoke):
    monkeypatch.chdir(tmp_path)  # the default --out (runs/...) would land here
    for name, content in case.files.items():
        (tmp_path / name).write_bytes(content)
    out = tmp_path / "out"
    if case.existing_out:
        _earlier_run(out)
    before = _snapshot(out)
    code, stdout, stderr = invoke(*_argv(case.command, out))
    _check_refusal(code, stdout, stderr, case.keys)
    assert _snapshot(out) == before  # not created, or the earlier run untouched
    assert not (tmp_path / "runs").exists()


@pytest.mark.skipif(
    not os.environ.get("COOPADAPT_EXHAUSTIVE"),
    reason="every mutation of every key (31 920 inputs, about 75 s): COOPADAPT_EXHAUSTIVE=1",
)
def test_every_mutation_of_every_key_is_refused(tmp_path, monkeypatch, invoke):
    import random

    from corpus import _leaf_cases

    cases = _leaf_cases(random.Random(0), per_file=10**9)  # the whole universe
    failures = []
    for n, case in enumerate(cases):
        folder = tmp_path / str(n)
        folder.mkdir()
        monkeypatch.chdir(folder)
        for name, content in case.files.items():
            (folder / name).write_bytes(content)
        code, stdout, stderr = invoke(*_argv(case.command, folder / "out"))
        try:
            _check_refusal(code, stdout, stderr, case.keys)
            assert not (folder / "out").exists()
        except AssertionError as err:
            failures.append(f"{case.id}: {str(err)[:200]}")
    assert not failures, f"{len(failures)} of {len(cases)} failed:\n" + "\n".join(failures[:50])


def test_the_corpus_covers_every_class():
    ids = [c.id for c in CASES]
    assert len(CASES) >= 300 and len(set(ids)) == len(ids)
    for fragment in ("=nan", "=inf", "=string", "=bool", "=huge", "=negative", "=100k-chars",
                     "=misspelt", "=unknown-key", "=one-more", "=empty", "not-utf8",
                     "inertia-triangle", "single-robot", "duplicate-robot-names",
                     "locked-joints", "lengths-on-ppp", "seed-negative", "values-scalar",
                     "range-without-num", "metrics-unknown", "axis-key-unknown",
                     "two-axes-one-key", "guess-too-short", "unreachable"):  # fmt: skip
        assert any(fragment in i for i in ids), fragment
    commands = {c.command for c in CASES}
    assert commands == {"run", "show", "sweep"}
    assert sum(c.existing_out for c in CASES) >= 20


def _real_process(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "coopadapt", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def _planar(**changes) -> dict:
    data = load_scenario(SCENARIOS / "planar_4r.toml").resolved()
    data["simulation"]["duration"] = 0.1
    data["outputs"]["report"] = False
    for key, value in changes.items():
        section, name = key.split("__")
        data[section][name] = value
    return data


def test_refusals_in_a_real_process_leave_an_earlier_run_untouched(tmp_path):
    (tmp_path / MAIN).write_text(tomli_w.dumps(_planar()))
    out = tmp_path / "out"
    first = _real_process("run", MAIN, "--out", out, "--quiet", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    before = _snapshot(out)
    assert "trajectory.h5" in before
    nan = _planar(load__mass=float("nan"))
    (tmp_path / "nan.toml").write_text(tomli_w.dumps(nan))
    (tmp_path / "latin1.toml").write_bytes(
        tomli_w.dumps(_planar()).encode().replace(b"two", b"tw\xf6")
    )
    (tmp_path / "sweep.toml").write_text(
        f'base = "{MAIN}"\n[[axes]]\nkey = "load.mass"\nvalues = 1.0\n'
    )
    urdf = _planar()
    urdf["robots"][0] = {"model": "arm.urdf", "grasp_frame": "tool", "name": "left"}
    (tmp_path / "urdf.toml").write_text(tomli_w.dumps(urdf))
    (tmp_path / "arm.urdf").write_text("garbage <robot")  # its parser prints to fd 2 itself
    for args, key in (
        (("run", "nan.toml", "--out", out, "--quiet"), "load.mass"),
        (("run", "urdf.toml", "--out", out, "--quiet"), "robots[0]"),
        (("show", "latin1.toml"), "latin1.toml"),
        (("sweep", "sweep.toml", "--out", out / "sweep", "--quiet"), "axes[0].values"),
    ):
        proc = _real_process(*args, cwd=tmp_path)
        _check_refusal(proc.returncode, proc.stdout, proc.stderr, (key,))
        assert _snapshot(out) == before


UNUSUAL = {
    "ints-for-floats": lambda d: _set_all(d, {"load.mass": 2, "load.size": [1, 0.05, 0.05],
                                               "controller.k_r": 10, "controller.gamma": 3,
                                               "robots[0].base.position": [-0.6, 0, 0],
                                               "simulation.control_rate": 500}),
    "negative-squeeze": lambda d: _set_all(d, {"controller.squeeze": -5.0}),
    "no-costs": lambda d: _set_all(d, {"controller.costs": []}),
    "default-robot-names": lambda d: [r.pop("name") for r in d["robots"]] and d,
    "unicode-names": lambda d: _set_all(d, {"name": "zwei Arme, ein Stab ✓",
                                             "robots[0].name": "linker Arm"}),
    "long-but-bounded-description": lambda d: _set_all(d, {"description": "d" * 2000}),
    "com-on-the-box-face": lambda d: _set_all(d, {"load.com": [0.25, 0.0, 0.0]}),
    "custom-inertia-thin-rod": lambda d: _set_all(d, {"load": {
        "shape": "custom", "mass": 1.0, "com": [0.0, 0.0, 0.0],
        "inertia": [[1e-4, 0.0, 0.0], [0.0, 0.0208, 0.0], [0.0, 0.0, 0.0208]]}}),
    "torque-limits-off": lambda d: _set_all(d, {"faults.torque_limits": False}),
    "seed-zero-and-large": lambda d: _set_all(d, {"sensors.seed": 2**62}),
    "tiny-circle": lambda d: _set_all(d, {"trajectory.radius": 1e-6}),
}  # fmt: skip


def _set_all(data: dict, changes: dict) -> dict:
    from corpus import _set

    for path, value in changes.items():
        _set(data, path, value)
    return data


@pytest.mark.parametrize("name", sorted(UNUSUAL))
def test_valid_but_unusual_inputs_are_accepted(name, tmp_path, invoke):
    data = UNUSUAL[name](copy.deepcopy(_planar()))
    path = tmp_path / "unusual.toml"
    path.write_text(tomli_w.dumps(data))
    built = build(load_scenario(path))
    assert built.plant.grasp_residual(built.initial_state) < 1e-9
    code, stdout, stderr = invoke("show", str(path))
    assert code == 0 and "Traceback" not in stderr, stderr
    assert load_scenario(data) == load_scenario(path)


def test_a_byte_order_mark_and_windows_line_ends_are_accepted(tmp_path):
    text = tomli_w.dumps(_planar()).replace("\n", "\r\n")
    path = tmp_path / "windows.toml"
    path.write_bytes("\ufeff".encode() + text.encode())
    assert load_scenario(path) == load_scenario(_planar())


def test_ints_for_floats_run_end_to_end_and_metrics_are_the_summary_numbers(tmp_path, invoke):
    from coopadapt.sweep import METRICS

    data = _planar()
    data["load"]["mass"] = 1
    data["controller"]["k_r"] = 10
    data["robots"][0]["base"]["position"] = [-0.6, 0, 0]
    path = tmp_path / "ints.toml"
    path.write_text(tomli_w.dumps(data))
    code, stdout, stderr = invoke("run", str(path), "--out", str(tmp_path / "o"), "--quiet")
    assert code == 0, stderr
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    numbers = {
        key
        for key, value in summary.items()
        if isinstance(value, int | float) and not isinstance(value, bool)
    }
    unset = {key for key, value in summary.items() if value is None}  # e.g. no torque limits
    assert numbers == set(METRICS) - unset  # a sweep refuses exactly the names a run never writes


def test_a_python_caller_may_pass_tuples_and_numpy_values():
    data = _planar()
    data["robots"][0]["base"]["position"] = (-0.6, 0.0, np.float64(0.0))
    data["robots"][0]["initial_guess"] = np.array(data["robots"][0]["initial_guess"])
    data["load"]["mass"] = np.float32(1.0)
    data["sensors"]["seed"] = np.int64(3)
    assert load_scenario(data).robots[0].base.position == [-0.6, 0.0, 0.0]


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        pytest.param(("run", "--bogus"), "No such option '--bogus'", id="unknown-option"),
        pytest.param(("sweep", "s.toml", "--out", "o", "--workers", "0"), "'--workers'",
                     id="workers-zero"),
        pytest.param(("frobnicate",), "No such command 'frobnicate'", id="unknown-command"),
        pytest.param(("run", "."), "is a directory", id="directory"),
    ],
)  # fmt: skip
def test_usage_errors_are_one_line_too(argv, fragment, invoke, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, stdout, stderr = invoke(*argv)
    assert code == 2 and stderr.count("\n") == 1 and fragment in stderr, stderr
    assert list(tmp_path.iterdir()) == []


def test_sweep_base_beside_the_sweep_file_is_found(tmp_path):
    from coopadapt.sweep import expand_cases, load_sweep

    (tmp_path / BASE).write_text(tomli_w.dumps(_planar()))
    (tmp_path / MAIN).write_text(
        f'base = "{BASE}"\n[[axes]]\nkey = "load.mass"\nvalues = [1, 2.0]\n'
    )
    cases = expand_cases(load_sweep(tmp_path / MAIN))
    assert [c["scenario"]["load"]["mass"] for c in cases] == [1, 2.0]


@pytest.mark.parametrize(("distance", "accepted"), [(0.370, True), (0.378, False)])
def test_a_custom_load_com_may_be_as_far_as_the_diagonal_of_its_equivalent_box(distance, accepted):
    # A custom load with the inertia of a uniform 0.3 x 0.2 x 0.1 m box of 2 kg: the rule's
    # reach, 2 sqrt(1.5 trace(I) / m), must be that box's diagonal, sqrt(0.14) = 0.3742 m.
    a, b, c, m = 0.3, 0.2, 0.1, 2.0
    inertia = np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * m / 12.0
    data = _planar()
    data["load"] = {
        "shape": "custom",
        "mass": m,
        "com": [distance / np.sqrt(2.0), distance / np.sqrt(2.0), 0.0],
        "inertia": inertia.tolist(),
    }
    if accepted:
        load_scenario(data)
    else:
        with pytest.raises(ca.ScenarioError, match="'load.com'.*0.374 m of the load frame"):
            load_scenario(data)


def test_messages_show_numbers_plainly_and_cut_long_values():
    from coopadapt.errors import ParameterError, shown

    assert str(ParameterError("load mass", np.float64(-2.0), "positive")).endswith("got -2.0")
    assert shown([np.float32(0.5), np.int64(3), True]) == "[0.5, 3, true]"
    text = shown("x" * 100_000)
    assert len(text) <= 80 and text.endswith("(100000 characters)")
    assert shown("a\nb") == "'a\\nb'"  # a newline in a value never breaks the line
