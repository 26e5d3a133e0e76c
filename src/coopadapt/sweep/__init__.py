"""Parameter studies on Dask: a base scenario, axes over any key, one task per case.

A sweep file (TOML)::

    base = "../planar_4r.toml"        # a scenario file, relative to the sweep file
    mode = "grid"                     # or "random" (then: samples = N, seed = S)
    metrics = ["final_error", "final_internal_force_error_N"]   # keys of summary.json
    [overrides]                       # set on the base before the axes
    simulation = { duration = 2.0 }
    [[axes]]
    key = "load.mass"                 # dotted path; lists by index: robots[0].parameter_error
    values = [0.5, 1.0, 2.0]          # or range = {start, stop, num}, or
                                      # random = {low, high} (random mode)

Each case runs as a Dask task (a LocalCluster bound to 127.0.0.1 by default, or an
existing scheduler). Every finished case is written at once to ``cases/<id>.json`` (the
id is a hash of the case's values), so a second invocation on the same folder skips the
finished cases and an interruption loses nothing written; ``results.parquet`` (one row a
case: its values, metrics, each claim's verdict, wall time, status and error text) and
``summary.png`` are rebuilt from those files. A case that diverges or is invalid is
recorded with its error; the others go on. The command line validates the sweep file and
every case's scenario first (:func:`check_cases`) and refuses a bad one before it creates
the folder.
"""

from coopadapt.sweep.run import run_case, run_cases, run_sweep
from coopadapt.sweep.spec import (
    DEFAULT_METRICS,
    METRICS,
    SweepError,
    case_id,
    check_cases,
    expand_cases,
    load_sweep,
    set_key,
)
from coopadapt.sweep.store import collect, finished_cases, read_case, write_table

__all__ = [
    "SweepError",
    "DEFAULT_METRICS",
    "METRICS",
    "load_sweep",
    "check_cases",
    "set_key",
    "case_id",
    "expand_cases",
    "run_case",
    "run_cases",
    "run_sweep",
    "collect",
    "finished_cases",
    "read_case",
    "write_table",
]
