"""``Result``: a run's recorded signals, summary and claims, from ``simulate`` or a folder.

:func:`coopadapt.simulate` returns one; :func:`load_results` reads the same from a results
folder written earlier. A ``Result`` is a read-only mapping from the per-sample datasets
of ``trajectory.h5`` to arrays (``result["e"]``, ``result.keys()``), read from the file
when asked; the file's attributes are :attr:`Result.attrs`, the headline figures of
``summary.json`` :attr:`Result.summary`, and the verdicts :attr:`Result.claims`
(:class:`~coopadapt.analysis.Claim` objects, of which ``summary["claims"]`` holds the
dicts). In a notebook it shows as a small table; :meth:`Result.plot` draws the report's
panels into a matplotlib figure.
"""

from __future__ import annotations

import html
import json
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from coopadapt.analysis.claims import Claim
from coopadapt.errors import CoopAdaptError
from coopadapt.results.folder import write_atomic
from coopadapt.results.trajectory_data import TrajectoryData

__all__ = ["Result", "load_results", "summary_text"]

_STATUS_WORDS = {
    "holds": "holds",
    "fails": "FAILS",
    "known_not_to_hold": "known not to hold",
    "not_applicable": "n/a",
}


def summary_text(summary: dict) -> str:
    """The text of ``summary.json``."""
    return json.dumps(summary, indent=2, allow_nan=True) + "\n"


class Result(Mapping):
    """A finished (or stopped) run: its datasets by name, summary, claims and folder.

    Attributes
    ----------
    data : TrajectoryData
        The file's reader (datasets on access; ``data["attrs"]`` is :attr:`attrs`).
    summary : dict
        ``summary.json``: the headline figures and ``"claims"``, the dicts of :attr:`claims`.
    claims : dict of str to Claim
        The paper's claims judged on the run (empty without samples).
    out_dir : Path or None
        The results folder (None when ``simulate`` wrote to a temporary one).
    failure : str or None
        Why the run stopped early (a divergence), or None.
    scenario : Scenario or None
        The scenario that ran (None if a folder's ``scenario.toml`` no longer validates).
    """

    def __init__(
        self,
        data: TrajectoryData,
        summary: dict,
        out_dir: Path | None = None,
        failure: str | None = None,
        claims: Mapping[str, Claim] | None = None,
        scenario=None,
    ):
        self.data = data
        self.claims = dict(claims or {})
        self.summary = {**summary, "claims": {n: c.as_dict() for n, c in self.claims.items()}}
        self.out_dir = None if out_dir is None else Path(out_dir)
        self.failure = failure
        self.scenario = scenario

    # -- the mapping: per-sample datasets and the others of trajectory.h5 ----------------------
    def __getitem__(self, name: str) -> np.ndarray:
        if name == "attrs":
            raise KeyError("'attrs' is not a dataset: the file's attributes are result.attrs")
        return np.asarray(self.data[name])

    def __iter__(self) -> Iterator[str]:
        return (name for name in self.data if name != "attrs")

    def __len__(self) -> int:
        return len(self.data) - 1

    def __contains__(self, name: object) -> bool:
        return name != "attrs" and any(name == n for n in self.data)  # reads no dataset

    __eq__ = object.__eq__  # a run is itself (Mapping would compare every array)
    __hash__ = object.__hash__

    @property
    def attrs(self) -> dict:
        """The attributes of ``trajectory.h5`` (robot names, joints, task, conditions, ...)."""
        return self.data.attrs

    @property
    def name(self) -> str:
        """The scenario's name (or the folder's, when its scenario is unknown)."""
        if self.scenario is not None:
            return self.scenario.name
        return self.out_dir.name if self.out_dir is not None else "run"

    @property
    def status(self) -> str:
        """``complete``, ``diverged``, ``interrupted`` or ``unfinished`` (never closed)."""
        if self.attrs.get("complete", False):
            return "complete"
        failure = str(self.attrs.get("failure", "") or self.failure or "")
        from coopadapt.results.trajectory_file import INTERRUPTED, UNFINISHED

        if failure == INTERRUPTED:
            return "interrupted"
        return "diverged" if failure and failure != UNFINISHED else "unfinished"

    def write_summary(self, path: Path) -> None:
        """Write summary.json (whole or not at all)."""
        write_atomic(path, summary_text(self.summary))

    # -- showing it ----------------------------------------------------------------------------
    def _headline(self) -> list[tuple[str, str]]:
        s = self.summary
        if not s.get("samples"):
            return []
        rows = [
            ("final tracking error", f"{s['final_error']:.3g} m, rad"),
            ("peak tracking error", f"{s['peak_error']:.3g} m, rad"),
            ("final internal-force error", f"{s['final_internal_force_error_N']:.3g} N"),
            (
                "load mass estimate / truth",
                f"{s['final_load_mass_estimate_kg']:.3g} / {s['load_mass_kg']:.3g} kg",
            ),
            ("max grasp residual", f"{s['max_grasp_residual']:.2g} m, rad"),
        ]
        if s.get("real_time_factor"):
            rows.append(("real-time factor", f"{s['real_time_factor']:.2f}"))
        return rows

    def _where(self) -> str:
        return f"{self.out_dir}" if self.out_dir is not None else "a temporary folder"

    def __repr__(self) -> str:
        s = self.summary
        head = (
            f"<Result {self.name!r}: {s.get('duration_s', 0.0):.4g} s simulated, "
            f"{s.get('samples', 0)} samples, {self.status}"
            + (f" ({self.failure})" if self.failure else "")
            + f", in {self._where()}"
        )
        lines = [head]
        figures = "; ".join(f"{label} {value}" for label, value in self._headline())
        if figures:
            lines.append(f"  {figures}")
        if self.claims:
            lines.append(
                "  claims: "
                + ", ".join(f"{n} {_STATUS_WORDS[c.status]}" for n, c in self.claims.items())
            )
        return "\n".join(lines) + ">"

    def _repr_html_(self) -> str:
        e = html.escape
        s = self.summary
        rows = [
            ("simulated", f"{s.get('duration_s', 0.0):.4g} s, {s.get('samples', 0)} samples"),
            ("status", self.status + (f": {self.failure}" if self.failure else "")),
            ("folder", self._where()),
            *self._headline(),
            *((name, f"{_STATUS_WORDS[c.status]}: {c.detail}") for name, c in self.claims.items()),
        ]
        body = "".join(f"<tr><th>{e(a)}</th><td>{e(str(b))}</td></tr>" for a, b in rows)
        return (
            f"<table><caption>coopadapt result: {e(self.name)}</caption>"
            f"<tbody style='text-align:left'>{body}</tbody></table>"
        )

    def plot(self, target=None, panels: Sequence[str] | None = None):
        """Draw the report's panels into a matplotlib figure or axes; returns the axes drawn.

        ``target``: None (a new pyplot figure, shown inline in a notebook), a ``Figure``
        (a grid of subplots is added), or one ``Axes`` or a sequence of them (one per
        panel). ``panels``: names from :data:`coopadapt.report.panels.PANELS` (default: the
        six of the report's first rows). Torque limits are not drawn (they need the built
        robots; ``report.png`` has them).
        """
        from coopadapt.report.panels import draw_panels, run_data
        from coopadapt.results.summary import quiet_numerics

        with quiet_numerics():
            return draw_panels(target, run_data(self.data), panels)


def _claims_from(recorded: Mapping[str, dict]) -> dict[str, Claim]:
    """The Claim objects of a ``summary.json`` (older ones without ``status`` too)."""
    out = {}
    for name, d in recorded.items():
        status = d.get("status") or {True: "holds", False: "fails"}.get(
            d.get("passed"), "not_applicable"
        )
        out[name] = Claim(
            name,
            status,
            float(d.get("figure", float("nan"))),
            d.get("tolerance"),
            str(d.get("detail", "")),
            d.get("reason"),
            d.get("doc"),
        )
    return out


def load_results(folder: str | Path) -> Result:
    """The :class:`Result` of a results folder, as :func:`coopadapt.simulate` returned it.

    Reads ``trajectory.h5`` (on access), ``summary.json`` and ``scenario.toml``; where
    ``summary.json`` is missing or unreadable (a run killed before it was written), the
    summary and claims are computed again from the file. A partial file (diverged,
    interrupted, killed) reads like any other.
    """
    from coopadapt.results.summary import judge, quiet_numerics, summarize
    from coopadapt.scenario import ScenarioError, load_scenario

    folder = Path(folder)
    if not folder.is_dir():
        raise CoopAdaptError(f"no results folder at {str(folder)!r}; give a run's output folder")
    data = TrajectoryData(folder / "trajectory.h5")
    summary = None
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        pass
    if isinstance(summary, dict) and isinstance(summary.get("claims"), dict):
        claims = _claims_from(summary["claims"])
    else:
        with quiet_numerics():
            claims = judge(data) if data.n_samples else {}
            summary = summarize(data, claims=claims)
    try:
        scenario = load_scenario(folder / "scenario.toml")
    except ScenarioError:
        scenario = None
    failure = str(data.attrs.get("failure", "") or "") or None
    return Result(data, summary, folder, failure, claims, scenario)
