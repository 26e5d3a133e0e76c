"""The Python API of the main job: ``simulate(scenario) -> Result``, optionally writing a folder.

The results folder holds ``scenario.toml`` (the resolved scenario, defaults filled in),
``trajectory.h5`` (see :mod:`coopadapt.results.trajectory_file`), ``summary.json``,
``report.png`` and, on request, ``animation.mp4`` (both written by
:func:`coopadapt.report.write_run_pictures`); every file in it comes from one run (the
rules: :mod:`coopadapt.results.folder`). The samples stream to the file as the run goes and
the summary is computed from the file, so the loop's memory does not grow with the duration
(judging the claims reads whole datasets); without a folder the file lives in a temporary
folder that goes away with the ``Result``.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
import time
import weakref
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import tomli_w

from coopadapt.interrupts import orderly_interrupts, shielded
from coopadapt.progress import RunProgress
from coopadapt.results import (
    Result,
    ResultsFolder,
    ResultsFolderError,
    TrajectoryData,
    TrajectoryWriter,
    judge,
    summarize,
)
from coopadapt.results.result import summary_text
from coopadapt.results.summary import quiet_numerics
from coopadapt.results.trajectory_file import INTERRUPTED
from coopadapt.scenario import Scenario, build, load_scenario

__all__ = ["simulate", "REPORT_SAMPLES"]

_log = logging.getLogger("coopadapt.api")

REPORT_SAMPLES = 10000  # pictures of a longer run draw every k-th sample (and the last)


def simulate(
    scenario: Scenario | str | Path | Mapping[str, Any],
    out: str | Path | None = None,
    *,
    force: bool = False,
    progress: bool | Callable[[float], None] | None = None,
    report: bool | None = None,
    animate: bool | None = None,
) -> Result:
    """Run a scenario; write the results folder ``out`` if given.

    ``out`` must not hold files unless ``force`` (then it is replaced as a whole when the
    run ends). ``progress=True`` shows a progress bar (``tqdm.auto``: a widget in a
    notebook), the kernels' first compilation as a phase of its own; a function is called
    with the simulated time (s) after each control period instead (see
    :mod:`coopadapt.progress`). A divergence stops the run and keeps the data so far
    (``Result.failure``); an interrupt (KeyboardInterrupt) closes the partial
    ``trajectory.h5`` cleanly, keeps the folder and propagates (in the main thread a second
    Ctrl-C waits until the file is closed). A folder that cannot be written raises
    :class:`ResultsFolderError` and keeps nothing of the run.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    bars = RunProgress(progress, scenario.simulation.duration, scenario.name)
    with orderly_interrupts():
        with shielded(give_up_after=3):  # a Ctrl-C while Numba loads its kernels waits
            built = build(scenario)  # the input is refused first, then the folder
            folder = None if out is None else ResultsFolder(out, force=force)  # creates nothing
            with bars.loading_kernels():
                built.warm_up()  # loads the kernels, before anything is written or timed
        if folder is not None:
            return _run(built, folder, bars, report, animate)
        work = Path(tempfile.mkdtemp(prefix="coopadapt-run-"))
        try:
            result = _run(built, ResultsFolder(work), bars, False, False)
        except BaseException:
            shutil.rmtree(work, ignore_errors=True)
            raise
        weakref.finalize(result.data, shutil.rmtree, work, True)  # goes with the Result
        result.out_dir = None
        return result


def _run(built, folder: ResultsFolder, bars: RunProgress, report, animate) -> Result:
    """The closed loop streamed into ``folder``, then the summary and pictures from the file."""
    from coopadapt.sim import SimulationLog

    scenario = built.scenario
    try:
        with folder.writing():
            try:
                folder.write("scenario.toml", tomli_w.dumps(scenario.resolved()))
                writer = TrajectoryWriter(folder.file("trajectory.h5"), built)
            except KeyboardInterrupt:  # before the first sample: nothing worth keeping
                folder.discard()
                raise
            start = time.perf_counter()
            bars.start()
            try:
                log = built.run(
                    progress=bars.callback,
                    on_sample=writer.append,
                    log=SimulationLog(keep_rows=False),
                )
            except KeyboardInterrupt:
                writer.close(failure=INTERRUPTED)
                raise
            except BaseException:
                writer.discard()
                raise
            finally:
                bars.close()
            wall = time.perf_counter() - start
            _log.debug("ran %d samples in %.2f s", log.count, wall)
            writer.close(failure=log.failure, complete=log.failure is None)
            with TrajectoryData(folder.file("trajectory.h5")) as data, quiet_numerics():
                claims = judge(data) if data.n_samples else {}
                summary = summarize(data, wall_time=wall, claims=claims)
                folder.write("summary.json", summary_text(summary))
                report = scenario.outputs.report if report is None else report
                animate = scenario.outputs.animate if animate is None else animate
                if data.n_samples >= 2 and (report or animate):  # a picture needs two samples
                    from coopadapt.report import write_run_pictures

                    with data.decimated(REPORT_SAMPLES) as shown:
                        write_run_pictures(
                            folder.work, built, shown, summary, report=report, animate=animate
                        )
    except OSError as err:
        raise ResultsFolderError.from_os_error(folder.path, err) from err
    _log.debug("wrote %s", folder.path)
    data = TrajectoryData(folder.path / "trajectory.h5")
    return Result(data, summary, folder.path, log.failure, claims, scenario)
