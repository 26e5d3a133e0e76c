"""Reading a run back: load_results, the Result mapping, its reprs, plot, progress, warnings."""

from __future__ import annotations

import json
import shutil
import sys
import warnings
from pathlib import Path

import h5py
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")  # the tests draw off screen; a notebook keeps its own backend

import coopadapt as ca  # noqa: E402
from coopadapt import cli  # noqa: E402
from coopadapt.results import DATASETS  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PLANAR = ROOT / "scenarios" / "planar_4r.toml"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """The README's notebook lines, run once: change a gain, run, read back (0.5 s)."""
    out = tmp_path_factory.mktemp("notebook") / "runs" / "notebook"
    sc = ca.load_scenario(PLANAR).with_updates({"controller.k_r": 5, "simulation.duration": 0.5})
    ca.simulate(sc, out, force=True, progress=True)
    r = ca.load_results(out)
    axes = r.plot()
    assert len(axes) == 6 and all(ax.lines for ax in axes if ax.axison)
    return out


def test_the_readme_notebook_lines_run(tmp_path):
    # the five lines of README's "From a notebook", verbatim but for the folder
    text = (ROOT / "README.md").read_text()
    block = text.split("## From a notebook", 1)[1].split("```python\n", 1)[1].split("```", 1)[0]
    lines = [line for line in block.splitlines() if line.strip()]
    assert len(lines) == 5, lines
    code = "\n".join(lines).replace('"runs/notebook"', repr(str(tmp_path / "nb")))
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102
    assert namespace["r"].summary["samples"] > 2
    assert (tmp_path / "nb" / "trajectory.h5").is_file()


def test_load_results_gives_what_simulate_returned(folder):
    again = ca.load_results(folder)
    sc = again.scenario
    assert sc.controller.k_r == 5.0 and again.name == sc.name
    assert again.summary == json.loads((folder / "summary.json").read_text())
    fresh = ca.simulate(sc)  # the same scenario again, into a temporary folder
    assert set(fresh.keys()) == set(again.keys())
    for name in again:
        np.testing.assert_array_equal(again[name], fresh[name], err_msg=name)
    assert {n: c.as_dict() for n, c in again.claims.items()} == again.summary["claims"]
    assert [c.status for c in again.claims.values()] == [c.status for c in fresh.claims.values()]


def test_a_result_is_a_read_only_mapping_of_the_datasets(folder):
    r = ca.load_results(folder)
    assert set(r) == {name for name in DATASETS if name in r.data} | {"P_r_true"} - {None}
    assert "e" in r and "attrs" not in r and len(r) == len(list(r.keys()))
    name, value = next(iter(r.items()))
    assert isinstance(value, np.ndarray) and value.shape[0] in (r.summary["samples"], 60)
    assert r.get("nope") is None
    with pytest.raises(KeyError, match="result.attrs"):
        r["attrs"]
    assert r.attrs["robot_names"] == ["left", "right"] and r.status == "complete"
    assert r == r and r != ca.load_results(folder)  # a run is itself: no array comparison


def test_repr_is_short_and_names_the_run_its_claims_and_figures(folder):
    r = ca.load_results(folder)
    text = repr(r)
    assert len(text) < 700 and "array" not in text and text.count("\n") == 2, text
    assert text.startswith("<Result 'two planar 4R arms carry a bar': 0.5 s simulated, 251 ")
    assert "complete" in text and "theorem1 holds" in text and "final tracking error" in text
    page = r._repr_html_()
    assert page.startswith("<table>") and page.count("<tr>") == 3 + 6 + len(r.claims)
    assert "theorem2" in page and "&lt;" not in page[:50]


def test_plot_draws_into_given_axes_and_refuses_an_unknown_panel(folder):
    import matplotlib.pyplot as plt

    r = ca.load_results(folder)
    fig, (left, right, third) = plt.subplots(1, 3)
    drawn = r.plot([left, right], panels=["tracking_error", "torque:1"])
    assert drawn == [left, right]
    assert left.get_yscale() == "log" and len(right.lines) >= 4  # four joints of the right arm
    one = r.plot(third, panels="lyapunov")
    assert one == [third] and len(third.lines) == 3
    figure = plt.figure()
    assert len(r.plot(figure, panels=["load_path", "estimates", "redundancy"])) == 3
    with pytest.raises(ValueError, match="unknown panel 'torques'; the panels are load_path"):
        r.plot(panels=["torques"])
    with pytest.raises(ValueError, match="2 panels need 2 axes, got 1"):
        r.plot([left], panels=["load_path", "estimates"])
    plt.close("all")


def test_a_folder_without_summary_is_judged_again_from_its_file(folder, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    (copy / "summary.json").unlink()
    again = ca.load_results(copy)
    recorded = json.loads((folder / "summary.json").read_text())
    assert json.dumps(again.summary["claims"]) == json.dumps(recorded["claims"])  # NaN too
    assert again.summary["final_error"] == recorded["final_error"]
    with pytest.raises(ca.CoopAdaptError, match="no results folder"):
        ca.load_results(tmp_path / "nowhere")


def _overflowed(folder, tmp_path):
    """A copy of the run whose last samples hold numbers near the float limit (a divergence)."""
    copy = tmp_path / "overflowed"
    shutil.copytree(folder, copy)
    (copy / "summary.json").unlink()
    with h5py.File(copy / "trajectory.h5", "r+") as f:
        n = int(f["n_samples"][()]) if "n_samples" in f else f["t"].shape[0]
        for name in ("P_r_hat", "P_o_hat", "tau", "F_I", "s_r"):
            f[name][n - 3 : n] = 1e200
        f.attrs["complete"] = False
        f.attrs["failure"] = "simulation diverged at t = 0.5 s: (made up for this test)"
    return copy


def test_a_diverged_run_is_read_judged_and_drawn_without_numpy_warnings(
    folder, tmp_path, monkeypatch, capsys
):
    copy = _overflowed(folder, tmp_path)
    with warnings.catch_warnings():  # the data do overflow NumPy's norms ...
        warnings.simplefilter("error")
        with pytest.raises(RuntimeWarning, match="overflow"):
            np.linalg.norm(h5py.File(copy / "trajectory.h5")["P_r_hat"][-1])
    with warnings.catch_warnings():  # ... but reading, judging and drawing them does not warn
        warnings.simplefilter("error")
        r = ca.load_results(copy)
        assert r.status == "diverged" and r.claims
        r.plot()
        monkeypatch.setattr(sys, "argv", ["coopadapt", "verify", str(copy)])
        with pytest.raises(SystemExit):
            cli.main()
    assert "Warning" not in capsys.readouterr().err


def test_progress_shows_the_kernels_compilation_as_its_own_phase(monkeypatch, capsys):
    import coopadapt.kernels

    monkeypatch.setattr(coopadapt.kernels, "compiled_cache_present", lambda: False)
    times = []
    sc = ca.load_scenario(PLANAR).with_updates({"simulation.duration": 0.1})
    ca.simulate(sc, progress=True)
    ca.simulate(sc, progress=times.append)
    err = capsys.readouterr().err
    phase, run = err.find("compiling the numeric kernels: "), err.find(f"{sc.name}: ")
    assert 0 <= phase < run, err  # the run's bar (and its ETA) starts after the phase
    assert "0.10/0.10 s" in err and "100%" in err
    assert len(times) == 50 and times[-1] == pytest.approx(0.1)


def test_verbose_and_quiet_set_what_goes_to_stderr(tmp_path, monkeypatch, capsys):
    def run(*flags):
        out = tmp_path / f"run{len(flags)}{flags[:1]}"
        argv = ["coopadapt", "run", str(PLANAR), "--out", str(out), "--no-report", *flags]
        monkeypatch.setattr(sys, "argv", [*argv, "-s", "simulation.duration=0.05"])
        cli.main()
        return capsys.readouterr().err

    assert run("-q") == ""
    verbose = run("--verbose")
    assert "debug: kernels loaded in" in verbose and "debug: ran 26 samples" in verbose
    default = run()
    assert "debug:" not in default and "0.05/0.05 s" in default
    cli.common.configure_logging()  # back to the command line's default level
