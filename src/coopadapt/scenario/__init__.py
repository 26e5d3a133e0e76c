"""Scenario files (TOML): a validated description of one cooperative-manipulation run.

The schema is written with pydantic (a well-kept validation library): every key is typed,
unknown keys are refused, and an error names the key path, what was expected and what was
found. :func:`load_scenario` validates a file or a dict; :func:`build` turns a scenario into
the objects of a run (robots, system, true load, plant, controller, initial state, initial
estimates). Units: m, rad, kg, s, N, N m everywhere; rotations as roll-pitch-yaw (rad).

=============== =============================================================
module          what it holds
=============== =============================================================
``schema``      the pydantic models of a scenario file, ``ScenarioError``, ``with_updates``
``loading``     ``load_scenario``: a file or a dict to a validated ``Scenario``
``keys``        dotted keys (``controller.k_r``), shared by sweeps, ``with_updates``, ``-s``
``reference``   the JSON Schema of a scenario file and every key's type, unit and text
``build``       ``build``: a ``Scenario`` to the objects of a run (``Built``)
=============== =============================================================
"""

from coopadapt.scenario.build import Built, build
from coopadapt.scenario.loading import DEFAULT_SCENARIO, load_scenario
from coopadapt.scenario.schema import Scenario, ScenarioError

__all__ = ["Scenario", "ScenarioError", "load_scenario", "build", "Built", "DEFAULT_SCENARIO"]
