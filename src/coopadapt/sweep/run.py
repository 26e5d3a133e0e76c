"""Running a sweep: one Dask task per case, each finished case written at once, resumable.

What a sweep folder holds and how a second run on it resumes: :mod:`coopadapt.sweep.store`.
Each case runs on a worker and returns its row (and, with ``keep_runs``, the files of its
run folder), so nothing is left on a worker's disk that the client cannot see: the client
writes ``cases/<id>.json`` and ``runs/<id>/``.

The Dask cluster is kept quiet: its HTTP server (a dashboard even when none is asked for)
is closed once the cluster is up, its logs are shown from ``ERROR`` up (none with
``quiet``), and a Ctrl-C stops the sweep at once: the local workers ignore SIGINT (they are
stopped by the client, not by the terminal's signal) and are killed, finished cases kept.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from coopadapt.errors import CoopAdaptError
from coopadapt.interrupts import shielded
from coopadapt.results.folder import ResultsFolder, check_location, write_atomic
from coopadapt.sweep.plot import write_summary_plot
from coopadapt.sweep.spec import expand_cases
from coopadapt.sweep.store import finished_cases, write_table

__all__ = ["run_case", "run_cases", "run_sweep"]

logger = logging.getLogger("coopadapt.sweep")


def run_case(case: dict, metrics: list[str], keep_run: bool = False) -> tuple[dict, dict]:
    """Run one case; return its row (status ``ok``, ``diverged`` or ``error``) and files.

    The files (name -> bytes) are those of the case's run folder when ``keep_run``, else
    none: the run folder is written in a temporary folder of the worker and sent back.
    """
    import warnings

    warnings.filterwarnings("ignore", category=RuntimeWarning)
    from coopadapt.api import simulate

    row: dict[str, Any] = {"case_id": case["id"]}
    for key, value in case["values"].items():  # tables and lists as JSON text in the table
        scalar = isinstance(value, int | float | str | bool)
        row[f"param:{key}"] = value if scalar else json.dumps(value, sort_keys=True)
    files: dict[str, bytes] = {}
    work = Path(tempfile.mkdtemp(prefix="coopadapt-case-")) if keep_run else None
    start = time.perf_counter()
    try:
        result = simulate(case["scenario"], None if work is None else work / "run", report=False)
        summary = result.summary
        for name in metrics:
            row[name] = summary.get(name)
        for name, claim in summary["claims"].items():
            row[f"claim:{name}"] = claim[
                "status"
            ]  # holds, fails, known_not_to_hold, not_applicable
            row[f"claim:{name}:figure"] = claim["figure"]
        row["status"] = "diverged" if result.failure else "ok"
        row["error"] = result.failure or ""
        if work is not None:
            files = {p.name: p.read_bytes() for p in sorted((work / "run").iterdir())}
    except CoopAdaptError as err:
        row["status"] = "error"
        row["error"] = str(err)
    except Exception as err:  # a bug must not stop the sweep: record it
        row["status"] = "error"
        row["error"] = f"{type(err).__name__}: {err}"
    finally:
        if work is not None:
            shutil.rmtree(work, ignore_errors=True)
    row["wall_time_s"] = time.perf_counter() - start
    return row, files


def run_sweep(
    spec: dict,
    out_dir: str | Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    keep_runs: bool = False,
    progress: Callable[[int, int], None] | None = None,
    quiet: bool = False,
) -> list[dict]:
    """Run every unfinished case on Dask; return the rows of all the sweep's cases.

    The cases are expanded (and so checked) before anything is created. Case files that
    cannot be read are run again; case files of other cases (an earlier definition of the
    sweep) are left where they are and out of the table, with a warning.
    """
    cases = expand_cases(spec)
    rows = run_cases(
        cases,
        out_dir,
        spec["metrics"],
        workers=workers,
        scheduler=scheduler,
        keep_runs=keep_runs,
        progress=progress,
        quiet=quiet,
    )
    write_summary_plot(out_dir, spec, rows)
    return rows


def run_cases(
    cases: list[dict],
    out_dir: str | Path,
    metrics: list[str],
    *,
    workers: int = 2,
    scheduler: str | None = None,
    keep_runs: bool = False,
    progress: Callable[[int, int], None] | None = None,
    quiet: bool = False,
) -> list[dict]:
    """Run the unfinished ``cases`` (``{"id", "values", "scenario"}``) into ``out_dir``.

    What :func:`run_sweep` does after expanding its file, for any list of cases (the
    comparison of controllers builds its own): ``cases.json``, one ``cases/<id>.json`` per
    finished case, resumable, and ``results.parquet``; returns the rows in case order.
    """
    out_dir = Path(out_dir)
    check_location(out_dir)
    (out_dir / "cases").mkdir(parents=True, exist_ok=True)
    ids = [c["id"] for c in cases]
    done, foreign = finished_cases(out_dir, ids)
    if foreign:
        logger.warning(
            f"{foreign} case files in {out_dir / 'cases'} are not cases of this sweep (its "
            "base scenario, overrides or axes changed since they ran): results.parquet "
            "leaves them out"
        )
    todo = [c for c in cases if c["id"] not in done]
    write_atomic(
        out_dir / "cases.json",
        json.dumps(
            [{"id": c["id"], "values": c["values"]} for c in cases], indent=1, default=float
        ),
    )
    if progress:
        progress(len(cases) - len(todo), len(cases))
    if todo:
        for row in _run_on_dask(metrics, todo, out_dir, workers, scheduler, keep_runs, quiet):
            done[row["case_id"]] = row
            if progress:
                progress(len(done), len(cases))
    rows = [done[i] for i in ids if i in done]
    write_table(out_dir, rows)
    return rows


def _run_on_dask(metrics, todo, out_dir, workers, scheduler, keep_runs, quiet) -> Iterator[dict]:
    """Submit the cases; yield each row once its case file (and run folder) is written."""
    from dask.distributed import Client, as_completed

    level = logging.CRITICAL + 1 if quiet else logging.ERROR
    with _dask_logs(level):
        cluster = None if scheduler is not None else _local_cluster(workers, level)
        try:
            client = Client(scheduler if cluster is None else cluster)
            if cluster is not None:
                client.run(_stop_worker_http)
        except BaseException:
            if cluster is not None:
                _close(None, cluster)
            raise
        futures: dict = {}
        try:
            futures = {
                client.submit(
                    run_case, case, metrics, keep_runs, key=f"case-{case['id']}",
                    pure=False,
                ): case
                for case in todo
            }  # fmt: skip
            for future in as_completed(futures):
                case = futures[future]
                if future.status == "finished":
                    row, files = future.result()
                else:  # the task itself failed (its workers died, say): record why
                    error = future.exception()
                    row, files = _error_row(case, f"{type(error).__name__}: {error}"), {}
                with shielded():
                    if files:
                        _write_run(out_dir / "runs" / case["id"], files)
                        row["run_dir"] = f"runs/{case['id']}"
                    write_atomic(
                        out_dir / "cases" / f"{case['id']}.json", json.dumps(row, default=float)
                    )
                yield row
        except KeyboardInterrupt:
            with shielded():
                logging.getLogger("distributed").setLevel(logging.CRITICAL + 1)
                if futures:
                    client.cancel(list(futures))
                _close(client, cluster, kill=True)
            raise
        _close(client, cluster)


def _error_row(case: dict, error: str) -> dict:
    row: dict[str, Any] = {"case_id": case["id"], "status": "error", "error": error}
    for key, value in case["values"].items():
        scalar = isinstance(value, int | float | str | bool)
        row[f"param:{key}"] = value if scalar else json.dumps(value, sort_keys=True)
    return row


def _write_run(folder: Path, files: dict[str, bytes]) -> None:
    """A case's run folder on the client's disk (replacing a partial one of an earlier try)."""
    target = ResultsFolder(folder, force=True)
    with target.writing():
        for name, content in files.items():
            target.write(name, content)


@contextmanager
def _dask_logs(level: int) -> Iterator[None]:
    """Dask's loggers in this process at ``level`` for the duration of the sweep."""
    loggers = [logging.getLogger(name) for name in ("distributed", "tornado", "bokeh")]
    before = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(level)
    try:
        yield
    finally:
        for lg, old in zip(loggers, before, strict=True):
            lg.setLevel(old)


def _local_cluster(workers: int, level: int):
    """A LocalCluster on 127.0.0.1 whose workers ignore SIGINT; its scheduler's HTTP closed.

    The workers are spawned while SIGINT is ignored (a disposition a new process inherits)
    and blocked in this thread (so a Ctrl-C meanwhile waits instead of being lost).
    """
    from dask.distributed import LocalCluster

    main = threading.current_thread() is threading.main_thread()
    if main:
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",  # never 8787; closed below
            silence_logs=level,
        )
    except BaseException:
        if main:
            signal.signal(signal.SIGINT, handler)
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        raise
    if main:
        signal.signal(signal.SIGINT, handler)
    try:
        if main:  # a Ctrl-C that came meanwhile is raised now, with the cluster to close
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        cluster.sync(_stop_http, cluster.scheduler)
    except BaseException:
        with shielded():
            _close(None, cluster, kill=True)
        raise
    return cluster


async def _stop_http(server) -> None:
    server.http_server.stop()  # the scheduler's dashboard and health routes: not wanted


def _stop_worker_http(dask_worker) -> None:
    dask_worker.http_server.stop()  # (runs in the worker's event loop)


def _close(client, cluster, kill: bool = False) -> None:
    """Close the client and the local cluster; ``kill``: its workers at once (an interrupt)."""
    if kill and cluster is not None:
        for nanny in list(cluster.workers.values()):
            pid = getattr(nanny, "pid", None)
            if pid:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
    timeout = 2 if kill else 10
    if client is not None:
        client.close(timeout=timeout)
    if cluster is not None:
        cluster.close(timeout=timeout)
