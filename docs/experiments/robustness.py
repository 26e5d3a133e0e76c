"""The figures of README's "Results folder" section: kills, memory, a sweep's Ctrl-C.

    .venv/bin/python docs/experiments/robustness.py kill [--trials 200] [--after-file]
    .venv/bin/python docs/experiments/robustness.py memory            # peak RSS, 10 s, 100 s
    .venv/bin/python docs/experiments/robustness.py sweep-interrupt   # Ctrl-C on a sweep

Each runs ``coopadapt`` on a shipped scenario, its duration set with ``-s``. ``kill`` (a
SIGKILL) runs the planar scenario for 60 s simulated (about 2 s of work after 1.3 s of
start-up here) and kills ``coopadapt run`` at a moment drawn uniformly over [0.3, 3.5] s;
each ``trajectory.h5`` left must open with h5py, have one length for all its per-sample
datasets, and hold ``n_samples`` samples on the control grid. ``memory`` runs the default
scenario (two Pandas) for 10 s and for 100 s, report included, each in a fresh process, and
prints each process's peak resident set (``ru_maxrss`` from ``wait4``). ``sweep-interrupt``
starts a 4-case sweep in its own process group, sends SIGINT to the group once a case has
finished (what a terminal's Ctrl-C does), and prints how long the sweep took to exit and
what it printed.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
COOPADAPT = [sys.executable, "-m", "coopadapt"]


def _run_command(name: str, duration: float, out: Path) -> list[str]:
    """``coopadapt run scenarios/<name>.toml -s simulation.duration=<duration> ...``."""
    path = ROOT / "scenarios" / f"{name}.toml"
    return [
        *COOPADAPT,
        "run",
        str(path),
        "-s",
        f"simulation.duration={duration}",
        "--out",
        str(out),
    ]


def _readable(h5: Path) -> bool:
    with h5py.File(h5, "r") as f:
        lengths = {f[n].shape[0] for n in f if f[n].ndim and n != "P_r_true"}
        n = int(f["n_samples"][()]) if "n_samples" in f else f["t"].shape[0]  # format 1
        t = f["t"][:n]
        grid = np.allclose(t, 0.002 * np.arange(n), atol=1e-9)
        return len(lengths) == 1 and grid and bool(np.isfinite(f["q"][:n]).all())


def kill(trials: int, seed: int, after_file: bool) -> None:
    """SIGKILL ``coopadapt run`` at random moments; count the files that read back whole.

    ``after_file``: the moment is drawn over [0, 2] s after ``trajectory.h5`` appears (all
    kills then land in the run, its closing or after it), instead of over the process's
    life.
    """
    rng = random.Random(seed)
    tally = {"no file yet": 0, "readable": 0, "unreadable": 0}
    states: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for k in range(trials):
            out = folder / f"run{k}"
            proc = subprocess.Popen(
                [*_run_command("planar_4r", 60.0, out), "--quiet", "--no-report"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            if after_file:
                while not (out / "trajectory.h5").exists() and proc.poll() is None:
                    time.sleep(0.005)
                time.sleep(rng.uniform(0.0, 2.0))
            else:
                time.sleep(rng.uniform(0.3, 3.5))
            proc.kill()
            proc.wait()
            h5 = out / "trajectory.h5"
            if not h5.exists():
                tally["no file yet"] += 1
                continue
            try:
                ok = _readable(h5)
                with h5py.File(h5, "r") as f:
                    state = "complete" if f.attrs["complete"] else "unfinished"
            except (OSError, KeyError):
                ok, state = False, "unreadable"
            tally["readable" if ok else "unreadable"] += 1
            states[state] = states.get(state, 0) + 1
    print(f"{trials} kills: {tally}; files by state: {states}")


def memory() -> None:
    """Peak RSS of the default scenario run for 10 s and for 100 s (report included)."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for duration in (10.0, 100.0):
            out = folder / f"out{duration:g}"
            proc = subprocess.Popen(
                [*_run_command("default", duration, out), "--quiet"],
                stdout=subprocess.DEVNULL,
            )
            _, status, usage = os.wait4(proc.pid, 0)
            print(
                f"default scenario, {duration:5.0f} s simulated: peak RSS "
                f"{usage.ru_maxrss / 1024:.0f} MiB (exit {os.waitstatus_to_exitcode(status)})"
            )


def sweep_interrupt() -> None:
    """A terminal Ctrl-C on a running sweep: how long it takes, what it prints."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        sweep = folder / "sweep.toml"
        sweep.write_text(
            f'base = "{ROOT / "scenarios" / "planar_4r.toml"}"\n'
            "[overrides]\nsimulation = { duration = 3.0 }\n"
            '[[axes]]\nkey = "load.mass"\nvalues = [0.5, 1.0, 1.5, 2.0]\n'
        )
        out = folder / "out"
        proc = subprocess.Popen(
            [*COOPADAPT, "sweep", str(sweep), "--out", str(out), "--quiet"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        while not list((out / "cases").glob("*.json")):
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)
        start = time.monotonic()
        _, stderr = proc.communicate()
        lines = stderr.strip().splitlines()
        print(
            f"sweep exited {time.monotonic() - start:.2f} s after SIGINT, exit "
            f"{proc.returncode}, {len(lines)} line(s) on stderr: {lines}"
        )


def main() -> None:
    """Parse the command and run it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    killing = commands.add_parser("kill")
    killing.add_argument("--trials", type=int, default=200)
    killing.add_argument("--seed", type=int, default=0)
    killing.add_argument("--after-file", action="store_true", help="kill once the file exists")
    commands.add_parser("memory")
    commands.add_parser("sweep-interrupt")
    args = parser.parse_args()
    if args.command == "kill":
        kill(args.trials, args.seed, args.after_file)
    elif args.command == "memory":
        memory()
    else:
        sweep_interrupt()


if __name__ == "__main__":
    main()
