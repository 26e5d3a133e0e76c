"""Sweeps at their edges: broken or stale case files, all cases failing, a quiet and prompt
Dask, runs brought back from the workers, and a real cluster losing a worker mid-sweep."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from coopadapt.sweep import expand_cases, load_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]
PLANAR = ROOT / "scenarios" / "planar_4r.toml"
ENV = dict(os.environ, PYTHONUNBUFFERED="1")


def _sweep_file(tmp_path, values, duration=0.1, name="sweep.toml", key="load.mass") -> Path:
    path = tmp_path / name
    path.write_text(f'''
name = "edges"
base = "{PLANAR}"
metrics = ["final_error"]
[overrides]
simulation = {{ duration = {duration} }}
[[axes]]
key = "{key}"
values = {values}
''')
    return path


@pytest.fixture(scope="module")
def scheduler():
    """A Dask scheduler with one in-process worker thread (quick to start; the tests below
    of the cluster's processes start their own)."""
    from dask.distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address="127.0.0.1:0"
    ) as cluster:
        yield cluster.scheduler_address


def test_case_ids_cover_the_whole_scenario_not_only_the_axis_values(tmp_path):
    a = expand_cases(load_sweep(_sweep_file(tmp_path, [1.0, 2.0], duration=0.1)))
    again = expand_cases(load_sweep(_sweep_file(tmp_path, [1.0, 2.0], duration=0.1)))
    assert [c["id"] for c in a] == [c["id"] for c in again]  # stable
    b = expand_cases(load_sweep(_sweep_file(tmp_path, [1.0, 2.0], duration=0.2)))
    assert [c["values"] for c in a] == [c["values"] for c in b]
    assert not {c["id"] for c in a} & {c["id"] for c in b}  # other overrides: other cases
    edited = load_sweep(_sweep_file(tmp_path, [1.0, 2.0], duration=0.1))
    edited["base"]["controller"]["squeeze"] = 3.0  # the base scenario's file edited
    assert not {c["id"] for c in expand_cases(edited)} & {c["id"] for c in a}


def test_unreadable_and_foreign_case_files_do_not_count_as_finished(tmp_path):
    from coopadapt.sweep import finished_cases

    cases = tmp_path / "cases"
    cases.mkdir()
    (cases / "aaa.json").write_text('{"case_id": "aaa", "status": "ok", "final_er')  # cut short
    (cases / "bbb.json").write_text(json.dumps({"case_id": "bbb", "status": "ok"}))
    (cases / "ccc.json").write_text(json.dumps({"case_id": "zzz", "status": "ok"}))  # wrong id
    (cases / "old.json").write_text(json.dumps({"case_id": "old", "status": "ok"}))
    done, foreign = finished_cases(tmp_path, ["aaa", "bbb", "ccc"])
    assert set(done) == {"bbb"} and foreign == 1


def test_a_truncated_case_file_is_run_again_and_stale_cases_are_left_out(
    tmp_path, caplog, scheduler
):
    out = tmp_path / "out"
    path = _sweep_file(tmp_path, [1.0, 2.0])
    first = {r["case_id"]: r for r in run_sweep(load_sweep(path), out, scheduler=scheduler)}
    victim, other = sorted(first)
    text = (out / "cases" / f"{victim}.json").read_text()
    (out / "cases" / f"{victim}.json").write_text(text[: len(text) // 2])  # a crash mid-write
    kept = (out / "cases" / f"{other}.json").read_text()
    rows = run_sweep(
        load_sweep(path), out, scheduler=scheduler
    )  # main: JSONDecodeError, every time
    assert sorted(r["case_id"] for r in rows) == sorted(first)
    assert json.loads((out / "cases" / f"{victim}.json").read_text())["status"] == "ok"
    assert (out / "cases" / f"{other}.json").read_text() == kept  # not run again
    # the overrides change: every case is another one; the old files stay out of the table
    path = _sweep_file(tmp_path, [1.0, 2.0], duration=0.12)
    with caplog.at_level("WARNING", logger="coopadapt.sweep"):
        rows = run_sweep(load_sweep(path), out, scheduler=scheduler)
    assert "2 case files" in caplog.text and "not cases of this sweep" in caplog.text
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 2 and not set(table["case_id"]) & set(first)
    assert {r["case_id"] for r in rows} == set(table["case_id"])


def test_a_sweep_whose_every_case_fails_still_writes_its_table(tmp_path, scheduler):
    out = tmp_path / "out"
    rows = run_sweep(load_sweep(_sweep_file(tmp_path, [-1.0, -2.0])), out, scheduler=scheduler)
    assert [r["status"] for r in rows] == ["error", "error"]
    assert all("load.mass" in r["error"] for r in rows)
    assert len(pd.read_parquet(out / "results.parquet")) == 2
    assert not (out / "summary.png").exists()  # nothing to draw


def _listening_ports(pids: set[int]) -> set[int]:
    """TCP ports in LISTEN state owned by ``pids`` (from /proc: no ss or psutil needed)."""
    inodes = set()
    for pid in pids:
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                link = os.readlink(f"/proc/{pid}/fd/{fd}")
                if link.startswith("socket:["):
                    inodes.add(link[8:-1])
        except OSError:
            continue
    ports = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                ports.add(int(fields[1].rsplit(":", 1)[1], 16))
    return ports


def _group_pids(pgid: int) -> set[int]:
    pids = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                if os.getpgid(int(entry)) == pgid:
                    pids.add(int(entry))
            except OSError:
                continue
    return pids


def _answers_http(port: int) -> bool:
    with socket.create_connection(("127.0.0.1", port), timeout=2) as sock:
        sock.settimeout(2)
        sock.sendall(b"GET /health HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n")
        try:
            return sock.recv(16).startswith(b"HTTP/")
        except TimeoutError:
            return False


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="reads /proc (Linux)")
def test_a_sweep_serves_no_http_and_a_terminal_ctrl_c_is_one_line(tmp_path):
    path = _sweep_file(tmp_path, [0.5, 1.0, 1.5, 2.0], duration=3.0)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "coopadapt", "sweep", str(path), "--out", str(out), "--quiet"],
        cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,  # its own process group: what a terminal's Ctrl-C reaches
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list((out / "cases").glob("*.json")):
        time.sleep(0.1)
    ports = _listening_ports(_group_pids(proc.pid))
    assert ports and 8787 not in ports  # the scheduler, nannies and workers: Dask comms
    assert not [p for p in ports if _answers_http(p)], ports
    os.killpg(proc.pid, signal.SIGINT)
    started = time.monotonic()
    _, stderr = proc.communicate(timeout=60)
    took = time.monotonic() - started  # measured 0.2-0.3 s (main: 4-8 s, 45 lines)
    assert proc.returncode == 130, stderr
    assert stderr.strip().splitlines() == [
        f"interrupted: finished cases are kept in {out}/cases; run again to resume"
    ], (took, stderr)
    deadline = time.monotonic() + 20  # (multiprocessing's resource tracker exits after it)
    while time.monotonic() < deadline and _group_pids(proc.pid):
        time.sleep(0.1)
    assert not _group_pids(proc.pid), "processes of the sweep left running"


def _start(*args, env=None, cwd=None) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "dask", *args], env=env or ENV, cwd=cwd,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip


def test_a_cluster_that_loses_a_worker_runs_every_case_once_and_brings_runs_back(tmp_path):
    # A real cluster shape: a `dask scheduler` and two `dask worker` processes (no nanny,
    # so killing one kills that worker), each worker with its own temporary folder.
    info = tmp_path / "scheduler.json"
    scheduler = _start("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                       "--scheduler-file", str(info))  # fmt: skip
    workers, tmpdirs = [], []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not info.exists():
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        for name in ("w1", "w2"):
            tmpdir = tmp_path / f"tmp-{name}"
            tmpdir.mkdir()
            tmpdirs.append(tmpdir)
            workers.append(_start(
                "worker", address, "--name", name, "--nthreads", "1", "--no-nanny",
                "--no-dashboard", "--host", "127.0.0.1",
                env=dict(ENV, TMPDIR=str(tmpdir)), cwd=tmpdir,
            ))  # fmt: skip
        path = _sweep_file(tmp_path, [0.6, 0.8, 1.0, 1.2, 1.4, 1.6], duration=2.0)
        out = tmp_path / "out"
        sweep = subprocess.Popen(
            [sys.executable, "-m", "coopadapt", "sweep", str(path), "--out", str(out),
             "--scheduler", address, "--keep-runs", "--quiet"],
            cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and not list((out / "cases").glob("*.json")):
            time.sleep(0.05)
        assert len(list((out / "cases").glob("*.json"))) < 6
        workers[0].kill()  # mid-sweep: its case is lost with it and must run elsewhere
        stdout, stderr = sweep.communicate(timeout=300)
        assert sweep.returncode == 0, stderr
        assert "6 cases" in stdout and "6 ok" in stdout, stdout
        table = pd.read_parquet(out / "results.parquet")
        ids = [c["id"] for c in expand_cases(load_sweep(path))]
        assert sorted(table["case_id"]) == sorted(ids)  # every case, exactly once
        assert set(table["status"]) == {"ok"}
        for case in ids:  # the kept runs are on the client's side, whole
            run = out / "runs" / case
            assert sorted(os.listdir(run)) == ["scenario.toml", "summary.json", "trajectory.h5"]
        assert not os.listdir(tmpdirs[1]) or all(  # the surviving worker left nothing behind
            not p.name.startswith("coopadapt-case-") for p in tmpdirs[1].iterdir()
        )
    finally:
        for proc in (*workers, scheduler):
            proc.kill()
            proc.wait()
