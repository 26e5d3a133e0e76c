"""A seeded generator of bad scenario and sweep files, for the bad-input corpus test.

Each shipped scenario (``scenarios/*.toml``, ``scenarios/faults/*.toml``) is read with every
default filled in; each of its key paths gets the bad values of its kind (non-finite numbers,
wrong types, strings, booleans, empty and wrong-length lists, huge numbers, negative values
where the physics needs a positive one, 100 000-character strings, misspelt names, unknown
keys), and a seeded sample of those is kept. Whole-file faults (not UTF-8, not TOML),
physically impossible bodies, robots that do not take a key, build-time failures (wrong
lengths, unreachable or singular starts) and malformed sweep files are added by hand, each
with the key its message must name. The expectations are written from the physics and the
documented schema, never read from the code under test.
"""

from __future__ import annotations

import copy
import datetime
import math
import random
import sys
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import tomli_w

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
SCENARIO_FILES = sorted(SCENARIOS.glob("*.toml")) + sorted((SCENARIOS / "faults").glob("*.toml"))
SWEEP_FILES = sorted((SCENARIOS / "sweeps").glob("*.toml"))
MAIN = "input.toml"  # the file a case hands to the command
BASE = "base.toml"  # a sweep's base scenario, beside it
LONG = "x" * 100_000

# Keys whose value must be a positive number (kg, m, s, Hz, gains), by their last name.
POSITIVE = {
    "mass",
    "masses",
    "lengths",
    "length",
    "radius",
    "size",
    "duration",
    "control_rate",
    "plant_step",
    "period",
    "gamma",
    "k_r",
    "k_o",
    "weight",
    "torque_limit_scale",
    "torque_limits",
}
# Keys whose value must not be negative (times, rates, standard deviations, frictions).
NON_NEGATIVE = {
    "time",
    "ramp",
    "rate",
    "k_f",
    "adaptation_robot",
    "adaptation_load",
    "null_space_gain",
    "box_margin",
    "sigma",
    "dead_zone",
    "viscous_friction",
    "coulomb_friction",
    "external_wrench_frequency",
    "joint_position_std",
    "joint_velocity_std",
    "wrench_std",
    "load_pose_std",
    "load_twist_std",
    "parameter_error",
    "seed",
    "measurement_delay",
}
# String keys that take one of a fixed set of names.
NAMED = {"kind", "shape", "axis", "plane", "backend", "variant", "task", "projection", "model"}


@dataclass(frozen=True)
class BadInput:
    """One bad input: the files of a case, the command, the keys its message may name."""

    id: str
    command: str  # "run", "show" or "sweep"
    files: dict[str, bytes]
    keys: tuple[str, ...]  # the message must quote one of them
    existing_out: bool = False  # --out holds an earlier run, which must stay as it was
    extra: dict = field(default_factory=dict, compare=False)


def _resolved(path: Path) -> dict:
    """A shipped scenario as data, with every documented default written out."""
    from coopadapt.scenario import load_scenario

    return load_scenario(path).resolved()


def _short(data: dict) -> dict:
    """The scenario with a 0.1 s run: a bad input that slips through costs little."""
    data = copy.deepcopy(data)
    data.setdefault("simulation", {})["duration"] = 0.1
    data.setdefault("outputs", {})["report"] = False
    return data


def _dump(data: dict) -> bytes:
    return tomli_w.dumps(data).encode()


def _leaves(node, prefix=""):
    """(path, value) of every value in a nested dict/list, tables and lists included."""
    if isinstance(node, dict):
        for key, value in node.items():
            path = f"{prefix}.{key}" if prefix else key
            yield path, value
            yield from _leaves(value, path)
    elif isinstance(node, list):
        for i, value in enumerate(node):
            path = f"{prefix}[{i}]"
            yield path, value
            yield from _leaves(value, path)


def _parse(path: str) -> list:
    parts: list = []
    for name in path.split("."):
        head, *indices = name.split("[")
        parts.append(head)
        parts.extend(int(i.rstrip("]")) for i in indices)
    return parts


def _set(data, path: str, value) -> None:
    parts = _parse(path)
    node = data
    for part in parts[:-1]:
        node = node[part]
    node[parts[-1]] = value


def _name(path: str) -> str:
    """The last key name of a path (``robots[0].masses[2]`` -> ``masses``)."""
    return path.rsplit(".", 1)[-1].split("[")[0]


def _parents(path: str) -> tuple[str, ...]:
    """The path, and the list it is an element of (a message may name either)."""
    out = [path]
    while out[-1].endswith("]"):
        out.append(out[-1][: out[-1].rindex("[")])
    return tuple(out)


# list keys that also take one number for every row (gains, the baselines' per-row tables)
SCALAR_OR_LIST = {"k_r", "k_o", "mass", "damping", "stiffness", "kp", "kd"}


def _bad_values(path: str, value) -> list[tuple[str, object]]:
    """Bad replacements of one value, by its kind and what its key means."""
    name = _name(path)
    out: list[tuple[str, object]] = []
    if isinstance(value, bool):
        return [("yes", "yes"), ("one", 1), ("nan", math.nan)]
    if isinstance(value, int | float):
        out += [("nan", math.nan), ("inf", math.inf), ("-inf", -math.inf)]
        out += [("string", str(value)), ("bool", True), ("list", [value]), ("table", {"v": 1})]
        out.append(("date", datetime.date(1979, 5, 27)))
        if isinstance(value, int):
            out.append(("fraction", 1.5))
        else:
            out.append(("huge", 1e308))
        if name in POSITIVE:
            out += [("negative", -1.0), ("zero", 0.0)]
        elif name in NON_NEGATIVE:
            out.append(("negative", -1))
        if name == "parameter_error":
            out.append(("one", 1.0))
        if name == "w_max":
            out.append(("below-one", 0.5))
        return out
    if isinstance(value, str):
        out += [("int", 7), ("bool", True), ("list", [value])]
        if name in NAMED:
            out.append(("misspelt", value + "x"))
        if name in ("name", "description", "model", "grasp_frame"):
            out.append(("100k-chars", LONG))
        if name == "name":
            out.append(("newline", "left\nright"))
        return out
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        out += [("scalar", 3), ("table", dict(value[0])), ("numbers", [1, 2])]
        if name == "robots":
            out.append(("empty", []))
        return out
    if isinstance(value, list):
        numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        if not numbers or not value:
            return []
        if name not in SCALAR_OR_LIST:  # one number for every row is valid there
            out.append(("scalar", value[0]))
        out += [("nested", [value]), ("strings", [str(v) for v in value])]
        out += [("one-more", value + [value[-1]]), ("one-fewer", value[:-1]), ("empty", [])]
        return out
    if isinstance(value, dict):
        return [("unknown-key", None), ("scalar", 3), ("list", [1, 2])]
    return []


def _leaf_cases(rng: random.Random, per_file: int) -> list[BadInput]:
    cases = []
    for source in SCENARIO_FILES:
        base = _short(_resolved(source))
        universe = []
        for path, value in _leaves(base):
            for label, bad in _bad_values(path, value):
                universe.append((path, label, bad))
        for path, label, bad in rng.sample(universe, min(per_file, len(universe))):
            data = copy.deepcopy(base)
            if label == "unknown-key":
                _set(data, f"{path}.colour", "red")
                keys: tuple[str, ...] = (f"{path}.colour",)
            else:
                _set(data, path, bad)
                keys = _parents(path)
                sibling = {"lengths": "masses", "masses": "lengths"}.get(_name(path))
                if sibling and label in ("one-more", "one-fewer", "empty"):
                    keys += (path.rsplit(".", 1)[0] + "." + sibling,)  # counts must agree
            stem = source.relative_to(SCENARIOS).with_suffix("").as_posix()
            command = "show" if rng.random() < 0.2 else "run"
            existing = command == "run" and rng.random() < 0.25
            cases.append(
                BadInput(
                    f"{stem}:{path}={label}:{command}",
                    command,
                    {MAIN: _dump(data)},
                    keys,
                    existing_out=existing,
                )
            )
    return cases


def _edit(source: str, **changes):
    """A shipped scenario (resolved, short run) with dotted-path edits applied."""
    data = _short(_resolved(SCENARIOS / source))
    for path, value in changes.items():
        _set(data, path.replace("__", "."), value)
    return data


def _scenario(case_id: str, data, keys, command="run", raw: bytes | None = None) -> BadInput:
    keys = (keys,) if isinstance(keys, str) else tuple(keys)
    return BadInput(case_id, command, {MAIN: raw if raw is not None else _dump(data)}, keys)


def _curated_scenarios() -> list[BadInput]:
    """Whole-file faults, impossible bodies and build-time failures, each with its key."""
    planar = _short(_resolved(SCENARIOS / "planar_4r.toml"))
    panda = _short(_resolved(SCENARIOS / "default.toml"))
    ppp = _short(_resolved(SCENARIOS / "figure1_ppp.toml"))
    text = _dump(planar)
    out = []
    for command in ("run", "show"):
        out += [
            _scenario(f"not-utf8-latin1:{command}", None, MAIN, command,
                      text.replace(b'"two planar', b'"tw\xf6 planar')),
            _scenario(f"not-utf8-utf16:{command}", None, MAIN, command,
                      tomli_w.dumps(planar).encode("utf-16")),
            _scenario(f"not-toml:{command}", None, MAIN, command, b"[simulation\nduration = 1\n"),
            _scenario(f"binary:{command}", None, MAIN, command, bytes(range(256))),
            _scenario(f"empty-file:{command}", None, "robots", command, b""),
            _scenario(f"duplicate-key:{command}", None, MAIN, command,
                      text.replace(b"[load]\n", b"[load]\nmass = 3.0\n", 1)),
            _scenario(f"quoted-unknown-key:{command}", None, "load.m ass", command,
                      text.replace(b"[load]\n", b'[load]\n"m ass" = 3.0\n', 1)),
        ]  # fmt: skip
    robots = planar["robots"]
    single = copy.deepcopy(planar)
    single["robots"] = robots[:1]
    same_names = copy.deepcopy(planar)
    same_names["robots"][1]["name"] = same_names["robots"][0]["name"]
    default_clash = copy.deepcopy(planar)  # an explicit name equal to another's default name
    default_clash["robots"][0].pop("name")
    default_clash["robots"][1]["name"] = "robot0"
    box = planar["load"]["size"]
    custom = {"shape": "custom", "mass": 1.0}
    out += [
        _scenario("single-robot", single, "robots"),
        _scenario("duplicate-robot-names", same_names, "robots[1].name"),
        _scenario("name-equals-a-default-name", default_clash, "robots[1].name"),
        _scenario("locked-joints-on-panda",
                  _edit("default.toml", **{"robots[0].locked_joints": ["panda_joint7"]}),
                  "robots[0].locked_joints"),
        _scenario("locked-joints-on-planar",
                  _edit("planar_4r.toml", **{"robots[1].locked_joints": ["joint1"]}),
                  "robots[1].locked_joints"),
        _scenario("lengths-on-ppp",
                  _edit("figure1_ppp.toml", **{"robots[0].lengths": [0.3, 0.3, 0.3]}),
                  "robots[0].lengths"),
        _scenario("lengths-on-panda",
                  _edit("default.toml", **{"robots[1].lengths": [0.3] * 7}), "robots[1].lengths"),
        _scenario("masses-on-panda",
                  _edit("default.toml", **{"robots[0].masses": [1.0] * 7}), "robots[0].masses"),
        _scenario("ppp-two-masses",
                  _edit("figure1_ppp.toml", **{"robots[0].masses": [1.0, 2.0]}),
                  "robots[0].masses"),
        _scenario("planar-masses-count",
                  _edit("planar_4r.toml", **{"robots[0].masses": [1.0, 2.0, 3.0]}),
                  "robots[0].masses"),
        _scenario("seed-negative", _edit("planar_4r.toml", **{"sensors.seed": -1}),
                  "sensors.seed"),
        _scenario("delay-longer-than-run",
                  _edit("planar_4r.toml", **{"faults.measurement_delay": 10**12}),
                  "faults.measurement_delay"),
        _scenario("com-outside-box",
                  _edit("planar_4r.toml", **{"load.com": [5.0, 0.0, 0.0]}), "load.com"),
        _scenario("com-outside-box-estimate",
                  _edit("planar_4r.toml", **{"load.estimate.com": [0.0, 3.0, 0.0]}),
                  "load.estimate.com"),
        _scenario("com-outside-cylinder",
                  _edit("three_arms_plate.toml", **{"load.com": [0.0, 0.0, 0.5]}), "load.com"),
        _scenario("inertia-triangle",
                  _edit("planar_4r.toml", load={**custom, "inertia": [
                      [0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.05]]}), "load.inertia"),
        _scenario("inertia-negative",
                  _edit("planar_4r.toml", load={**custom, "inertia": [
                      [0.01, 0.0, 0.0], [0.0, -0.01, 0.0], [0.0, 0.0, 0.01]]}), "load.inertia"),
        _scenario("inertia-zero",
                  _edit("planar_4r.toml", load={**custom, "inertia": [[0.0] * 3] * 3}),
                  "load.inertia"),
        _scenario("inertia-asymmetric",
                  _edit("planar_4r.toml", load={**custom, "inertia": [
                      [0.01, 0.005, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]}), "load.inertia"),
        _scenario("inertia-2x2",
                  _edit("planar_4r.toml", load={**custom, "inertia": [[0.01, 0.0], [0.0, 0.01]]}),
                  "load.inertia"),
        _scenario("custom-com-far",
                  _edit("planar_4r.toml", load={**custom, "com": [10.0, 0.0, 0.0], "inertia": [
                      [0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]}), "load.com"),
        _scenario("box-without-size",
                  _edit("planar_4r.toml", load={"shape": "box", "mass": 1.0}), "load.size"),
        _scenario("cylinder-without-radius",
                  _edit("planar_4r.toml", load={"shape": "cylinder", "mass": 1.0, "length": 0.1}),
                  "load.radius"),
        _scenario("box-flat", _edit("planar_4r.toml", **{"load.size": [box[0], 0.0, box[2]]}),
                  ("load.size[1]", "load.size")),
        _scenario("waypoints-without-waypoints",
                  _edit("default.toml", **{"trajectory.waypoints": []}), "trajectory.waypoints"),
        _scenario("waypoint-times-decrease",
                  _edit("default.toml", **{"trajectory.waypoints[1].time": 2.0}),
                  "trajectory.waypoints[1].time"),
        _scenario("plant-step-does-not-divide",
                  _edit("planar_4r.toml", **{"simulation.plant_step": 0.0015}),
                  "simulation.plant_step"),
        _scenario("plant-step-tiny",
                  _edit("planar_4r.toml", **{"simulation.plant_step": 1e-300}),
                  "simulation.plant_step"),
        _scenario("duration-not-whole-periods",
                  _edit("planar_4r.toml", **{"simulation.duration": 0.1003}),
                  "simulation.duration"),
        _scenario("control-rate-huge",
                  _edit("planar_4r.toml", **{"simulation.control_rate": 1e12}),
                  "simulation.control_rate"),
        # build-time failures: they need the robot models
        _scenario("guess-too-short",
                  _edit("default.toml", **{"robots[1].initial_guess": [0.0] * 6}),
                  "robots[1].initial_guess"),
        _scenario("guess-too-long",
                  _edit("planar_4r.toml", **{"robots[0].initial_guess": [0.0] * 5}),
                  "robots[0].initial_guess"),
        _scenario("torque-limits-count",
                  _edit("planar_4r.toml", **{"faults.torque_limits": [10.0] * 3}),
                  "faults.torque_limits"),
        _scenario("k_r-count", _edit("planar_4r.toml", **{"controller.k_r": [1.0, 2.0]}),
                  "controller.k_r"),
        _scenario("k_o-count", _edit("default.toml", **{"controller.k_o": [1.0, 2.0]}),
                  "controller.k_o"),
        _scenario("q_c-count",
                  _edit("figure1_ppp.toml", **{"controller.costs[0].q_c": [0.3, -0.2]}),
                  "controller.costs[0].q_c"),
        _scenario("unknown-grasp-frame",
                  _edit("default.toml", **{"robots[1].grasp_frame": "panda_hand_tpc"}),
                  "robots[1].grasp_frame"),
        _scenario("unknown-grasp-frame-100k",
                  _edit("default.toml", **{"robots[1].grasp_frame": LONG}),
                  "robots[1].grasp_frame"),
        _scenario("missing-urdf", _edit("default.toml", **{"robots[0].model": "arm.urdf"}),
                  "robots[0].model"),
        _scenario("unknown-model-100k", _edit("planar_4r.toml", **{"robots[0].model": LONG}),
                  "robots[0].model"),
        _scenario("mixed-task-spaces",
                  {**panda, "robots": [panda["robots"][0], ppp["robots"][1]]}, "robots[1].model"),
        _scenario("task-mismatch", _edit("planar_4r.toml", task="spatial"), "task"),
        _scenario("unreachable-load-pose",
                  _edit("planar_4r.toml", **{"load.pose": {"position": [0.0, 3.0, 0.0]}},
                        **{"robots[0].grasp_on_load": {"position": [-0.25, 0.0, 0.0]},
                           "robots[1].grasp_on_load": {"position": [0.25, 0.0, 0.0]}}),
                  ("robots[0]", "robots[1]", "load.pose")),
        _scenario("unreachable-base",
                  _edit("planar_4r.toml", **{"load.pose": {"position": [0.0, 0.5, 0.0]}},
                        **{"robots[0].grasp_on_load": {"position": [-0.25, 0.0, 0.0]},
                           "robots[1].grasp_on_load": {"position": [0.25, 0.0, 0.0]},
                           "robots[0].base.position": [-5.0, 0.0, 0.0]}),
                  ("robots[0]", "robots[0].base")),
        _scenario("singular-start",
                  _edit("planar_4r.toml", **{"load.pose": {"position": [0.0, 1.4, 0.0]}},
                        **{"robots[0].grasp_on_load": {"position": [-0.6, 0.0, 0.0],
                                                       "rpy": [0.0, 0.0, 1.5707963267948966]},
                           "robots[1].grasp_on_load": {"position": [0.6, 0.0, 0.0],
                                                       "rpy": [0.0, 0.0, 1.5707963267948966]},
                           "robots[0].initial_guess": [1.5707963267948966, 0.0, 0.0, 0.0],
                           "robots[1].initial_guess": [-1.5707963267948966, 0.0, 0.0, 0.0]}),
                  ("robots[0]", "robots[1]", "load.pose")),
        _scenario("load-change-negative",
                  _edit("payload_change.toml", **{"load.change.mass": -1.0}),
                  "load.change.mass"),
    ]  # fmt: skip
    urdf = copy.deepcopy(panda)
    urdf["robots"][0] = {"model": "arm.urdf", "grasp_frame": "tool", "name": "left"}
    for label, content in (("not-xml", b"garbage <robot"), ("empty", b""),
                           ("not-utf8", b"\xff<robot/>")):  # fmt: skip
        out.append(
            BadInput(
                f"urdf-{label}", "run", {MAIN: _dump(urdf), "arm.urdf": content}, ("robots[0]",)
            )  # fmt: skip
        )
    return out


def _sweep(case_id: str, spec: dict | None, keys, base: bytes | None = None, raw=None):
    files = {MAIN: raw if raw is not None else tomli_w.dumps(spec).encode()}
    files[BASE] = (
        base if base is not None else _dump(_short(_resolved(SCENARIOS / "planar_4r.toml")))
    )
    keys = (keys,) if isinstance(keys, str) else tuple(keys)
    existing = zlib.crc32(case_id.encode()) % 4 == 0  # a quarter resume an earlier sweep
    return BadInput(case_id, "sweep", files, keys, existing_out=existing)


def _sweep_spec(source: Path) -> dict:
    spec = tomllib.loads(source.read_text())
    spec["base"] = BASE
    return spec


def _curated_sweeps() -> list[BadInput]:
    """Malformed sweep files (issue 12, class 7), each with the key its message must name."""
    out = []
    for source in SWEEP_FILES:
        s = _sweep_spec(source)
        stem = source.stem
        axis = s["axes"][0]

        def edit(**changes):
            spec = copy.deepcopy(s)  # noqa: B023 - used at once
            for path, value in changes.items():
                if value is None:
                    parts = _parse(path.replace("__", "."))
                    node = spec
                    for part in parts[:-1]:
                        node = node[part]
                    del node[parts[-1]]
                else:
                    _set(spec, path.replace("__", "."), value)
            return spec

        rng_axis = {"key": axis["key"], "range": {"start": 0.5, "stop": 2.0, "num": 3}}
        out += [
            _sweep(f"{stem}:values-scalar", edit(**{"axes[0].values": 1.0}), "axes[0].values"),
            _sweep(f"{stem}:values-empty", edit(**{"axes[0].values": []}), "axes[0].values"),
            _sweep(f"{stem}:values-duplicate",
                   edit(**{"axes[0].values": [0.5, 0.5]}), "axes[0].values"),
            _sweep(f"{stem}:axes-numbers", edit(axes=[1, 2]), "axes[0]"),
            _sweep(f"{stem}:axes-empty", edit(axes=[]), "axes"),
            _sweep(f"{stem}:axes-a-table", edit(axes=dict(axis)), "axes"),
            _sweep(f"{stem}:axes-missing", edit(axes=None), "axes"),
            _sweep(f"{stem}:axis-unknown-key", edit(**{"axes[0].colour": "red"}),
                   "axes[0].colour"),
            _sweep(f"{stem}:axis-without-key", edit(**{"axes[0].key": None}), "axes[0].key"),
            _sweep(f"{stem}:axis-without-values",
                   edit(**{"axes[0]": {"key": axis["key"]}}), "axes[0]"),
            _sweep(f"{stem}:axis-values-and-range",
                   edit(**{"axes[0]": {**rng_axis, "values": [1.0]}}), "axes[0]"),
            _sweep(f"{stem}:range-without-num",
                   edit(**{"axes[0]": {"key": "load.mass", "range": {"start": 0.5, "stop": 2.0}}}),
                   "axes[0].range.num"),
            _sweep(f"{stem}:range-num-zero",
                   edit(**{"axes[0]": {**rng_axis, "range": {**rng_axis["range"], "num": 0}}}),
                   "axes[0].range.num"),
            _sweep(f"{stem}:range-num-fraction",
                   edit(**{"axes[0]": {**rng_axis, "range": {**rng_axis["range"], "num": 2.5}}}),
                   "axes[0].range.num"),
            _sweep(f"{stem}:range-num-huge",
                   edit(**{"axes[0]": {**rng_axis, "range": {**rng_axis["range"], "num": 10**12}}}),
                   "axes[0].range.num"),
            _sweep(f"{stem}:range-start-nan",
                   edit(**{"axes[0]": {**rng_axis,
                                       "range": {**rng_axis["range"], "start": math.nan}}}),
                   "axes[0].range.start"),
            _sweep(f"{stem}:range-is-a-list", edit(**{"axes[0]": {**rng_axis, "range": [1, 2]}}),
                   "axes[0].range"),
            _sweep(f"{stem}:random-in-grid-mode",
                   edit(**{"axes[0]": {"key": "load.mass",
                                       "random": {"low": 0.5, "high": 2.0}}}),
                   ("axes[0].random", "mode")),
            _sweep(f"{stem}:random-without-high",
                   edit(mode="random", **{"axes[0]": {"key": "load.mass",
                                                      "random": {"low": 0.5}}}),
                   "axes[0].random.high"),
            _sweep(f"{stem}:random-low-above-high",
                   edit(mode="random", **{"axes[0]": {"key": "load.mass",
                                                      "random": {"low": 2.0, "high": 0.5}}}),
                   "axes[0].random"),
            _sweep(f"{stem}:samples-negative", edit(mode="random", samples=-1), "samples"),
            _sweep(f"{stem}:samples-zero", edit(mode="random", samples=0), "samples"),
            _sweep(f"{stem}:samples-string", edit(mode="random", samples="3"), "samples"),
            _sweep(f"{stem}:samples-fraction", edit(mode="random", samples=2.5), "samples"),
            _sweep(f"{stem}:samples-huge", edit(mode="random", samples=10**12), "samples"),
            _sweep(f"{stem}:seed-negative", edit(mode="random", samples=2, seed=-1), "seed"),
            _sweep(f"{stem}:seed-string", edit(seed="one"), "seed"),
            _sweep(f"{stem}:mode-misspelt", edit(mode="grd"), "mode"),
            _sweep(f"{stem}:mode-number", edit(mode=1), "mode"),
            _sweep(f"{stem}:two-axes-one-key",
                   edit(axes=[axis, {"key": axis["key"], "values": [1.0]}]), "axes[1].key"),
            _sweep(f"{stem}:nested-axes-keys",
                   edit(axes=[{"key": "controller.weighting.kind", "values": ["capped"]},
                              {"key": "controller.weighting", "values": [{"kind": "constant"}]}]),
                   ("axes[1].key", "axes[0].key")),
            _sweep(f"{stem}:axis-key-unknown",
                   edit(**{"axes[0].key": "load.mas"}), ("load.mas", "axes[0].key")),
            _sweep(f"{stem}:axis-key-unknown-table",
                   edit(**{"axes[0].key": "simulaton.duration"}),
                   ("simulaton", "simulaton.duration", "axes[0].key")),
            _sweep(f"{stem}:axis-key-malformed", edit(**{"axes[0].key": "load..mass"}),
                   "axes[0].key"),
            _sweep(f"{stem}:axis-key-empty", edit(**{"axes[0].key": ""}), "axes[0].key"),
            _sweep(f"{stem}:axis-key-number", edit(**{"axes[0].key": 3}), "axes[0].key"),
            _sweep(f"{stem}:axis-key-bad-index",
                   edit(**{"axes[0].key": "robots[5].parameter_error"}),
                   ("axes[0].key", "robots[5].parameter_error")),
            _sweep(f"{stem}:axis-key-through-number",
                   edit(**{"axes[0].key": "load.mass.value"}),
                   ("axes[0].key", "load.mass", "load.mass.value")),
            _sweep(f"{stem}:axis-value-negative-mass",
                   edit(**{"axes[0]": {"key": "load.mass", "values": [1.0, -1.0]}}),
                   "load.mass"),
            _sweep(f"{stem}:axis-value-string",
                   edit(**{"axes[0]": {"key": "load.mass", "values": [1.0, "heavy"]}}),
                   "load.mass"),
            _sweep(f"{stem}:axis-value-nan",
                   edit(**{"axes[0]": {"key": "load.mass", "values": [math.nan]}}), "load.mass"),
            _sweep(f"{stem}:metrics-unknown", edit(metrics=["final_eror"]), "metrics[0]"),
            _sweep(f"{stem}:metrics-string", edit(metrics="final_error"), "metrics"),
            _sweep(f"{stem}:metrics-empty", edit(metrics=[]), "metrics"),
            _sweep(f"{stem}:metrics-number", edit(metrics=[1]), "metrics[0]"),
            _sweep(f"{stem}:name-number", edit(name=7), "name"),
            _sweep(f"{stem}:name-100k", edit(name=LONG), "name"),
            _sweep(f"{stem}:unknown-top-key", edit(modes="grid"), "modes"),
            _sweep(f"{stem}:overrides-bad-value",
                   edit(overrides={"simulation": {"duration": -1.0}}),
                   ("overrides.simulation.duration", "simulation.duration")),
            _sweep(f"{stem}:overrides-unknown-key", edit(overrides={"colour": "red"}),
                   ("overrides.colour", "colour")),
            _sweep(f"{stem}:overrides-scalar", edit(overrides=3), "overrides"),
            _sweep(f"{stem}:base-missing", edit(base="missing.toml"), "base"),
            _sweep(f"{stem}:base-number", edit(base=3), "base"),
            _sweep(f"{stem}:base-100k", edit(base=LONG), "base"),
            _sweep(f"{stem}:base-absent", edit(base=None), "base"),
        ]  # fmt: skip
        spec = copy.deepcopy(s)
        planar = _short(_resolved(SCENARIOS / "planar_4r.toml"))
        out += [
            _sweep(f"{stem}:base-not-utf8", spec, (BASE, "base"),
                   base=_dump(planar).replace(b'"two planar', b'"tw\xf6 planar')),
            _sweep(f"{stem}:base-not-toml", spec, (BASE, "base"), base=b"[load\nmass = 1\n"),
            _sweep(f"{stem}:base-invalid-scenario", spec, "load.size",
                   base=_dump({**planar, "load": {**planar["load"], "size": [0.5, math.inf, 1]}})),
            _sweep(f"{stem}:not-utf8", None, MAIN,
                   raw=tomli_w.dumps(spec).encode().replace(b"name = ", b"name = \xff", 1)),
            _sweep(f"{stem}:not-toml", None, MAIN, raw=b"[[axes]\nkey = 1\n"),
        ]  # fmt: skip
    return out


def corpus(seed: int = 12, per_file: int = 22) -> list[BadInput]:
    """The whole corpus: a seeded sample of per-key mutations and the curated cases."""
    rng = random.Random(seed)
    return _leaf_cases(rng, per_file) + _curated_scenarios() + _curated_sweeps()
