"""Changing a scenario: with_updates, ``run -s KEY=VALUE``, ``show --all`` and the JSON Schema."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import jsonschema
import pytest
import tomli_w

from coopadapt import cli
from coopadapt.scenario import ScenarioError, load_scenario
from coopadapt.scenario.keys import DottedKeyError, parse_assignment, set_key
from coopadapt.scenario.reference import key_reference, scenario_json_schema
from coopadapt.scenario.schema import ImmutableScenarioError, Scenario

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
PLANAR = SCENARIOS / "planar_4r.toml"
SHIPPED = sorted(
    [p for p in SCENARIOS.rglob("*.toml") if "sweeps" not in p.parts]
    + [ROOT / "src" / "coopadapt" / "scenarios" / "default.toml"]
)
SWEEPS = sorted((SCENARIOS / "sweeps").glob("*.toml"))


def test_with_updates_sets_dotted_keys_validates_and_leaves_the_original():
    scenario = load_scenario(PLANAR)
    changed = scenario.with_updates(
        {
            "controller.k_r": 20,
            "controller.k_o": [40, 40, 4],
            "robots[1].base.position": [0.7, 0.0, 0.0],
            "controller": {"weighting": {"kind": "constant"}},  # a table merges key by key
        }
    )
    assert changed.controller.k_r == 20.0 and changed.controller.k_o == [40.0, 40.0, 4.0]
    assert changed.robots[1].base.position == [0.7, 0.0, 0.0]
    assert changed.controller.weighting.kind == "constant"
    assert changed.controller.weighting.w_max == scenario.controller.weighting.w_max
    assert scenario.controller.k_r == 10.0 and scenario.controller.weighting.kind == "capped"
    assert changed.resolved() == load_scenario(changed.resolved()).resolved()


@pytest.mark.parametrize(
    ("updates", "fragment"),
    [
        pytest.param(
            {"controller.k_rr": 1}, "scenario key 'controller.k_rr': unknown key", id="typo"
        ),
        pytest.param(
            {"controller.k_r": -1}, "scenario key 'controller.k_r': expected a number", id="range"
        ),
        pytest.param({"load.mass": "2"}, "scenario key 'load.mass': expected a number", id="type"),
        pytest.param({"robots[5].name": "x"}, "no element 5 in 'robots' (it has 2)", id="index"),
        pytest.param({"load.mass.x": 1}, "'load.mass' is not a table", id="into-a-number"),
        pytest.param({"a..b": 1}, "scenario key 'a..b': expected a dotted key", id="syntax"),
        pytest.param({"simulation.duration": 0.0031}, "whole number", id="model-rule"),
    ],
)
def test_with_updates_refuses_a_bad_key_or_value_naming_it(updates, fragment):
    with pytest.raises(ScenarioError) as err:
        load_scenario(PLANAR).with_updates(updates)
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_assigning_to_a_scenario_says_how_to_change_it():
    scenario = load_scenario(PLANAR)
    with pytest.raises(ImmutableScenarioError) as err:
        scenario.controller.k_r = 20
    text = str(err.value)
    assert "scenario.with_updates({'controller.k_r': 20})" in text and "\n" not in text
    assert isinstance(err.value, AttributeError)  # what assignment to a read-only attribute is
    with pytest.raises(ImmutableScenarioError, match=r"'robots\[i\]\.base\.position'"):
        scenario.robots[0].base.position = [0.0, 0.0, 0.0]


def test_model_copy_with_an_update_is_validated_too():
    scenario = load_scenario(PLANAR)
    assert scenario.model_copy(update={"name": "renamed"}).name == "renamed"
    with pytest.raises(ScenarioError, match="scenario key 'controller.k_r': expected a number"):
        scenario.controller.model_copy(update={"k_r": -5.0})


def test_sweeps_and_overrides_share_the_dotted_key_module():
    import coopadapt.sweep.spec as sweep_spec

    assert sweep_spec.set_key is set_key  # one implementation, not a copy
    data = {"robots": [{"model": "planar"}]}
    set_key(data, "robots[0].base.position", [1.0, 2.0, 3.0])
    assert data == {"robots": [{"model": "planar", "base": {"position": [1.0, 2.0, 3.0]}}]}
    with pytest.raises(DottedKeyError) as err:
        set_key(data, "robots[3].name", "x")
    assert err.value.key == "robots[3].name"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("controller.k_r=20", ("controller.k_r", 20)),
        ("controller.k_o=[40,40,40,4,4,4]", ("controller.k_o", [40, 40, 40, 4, 4, 4])),
        ("trajectory.kind=circle", ("trajectory.kind", "circle")),  # a bare word: a string
        ('name="two arms"', ("name", "two arms")),
        ("outputs.report=false", ("outputs.report", False)),
        ("controller.weighting={kind='constant'}", ("controller.weighting", {"kind": "constant"})),
    ],
)
def test_assignments_are_read_as_toml_values(text, expected):
    assert parse_assignment(text) == expected


def _cli(monkeypatch, capsys, *args):
    monkeypatch.setattr(sys, "argv", ["coopadapt", *map(str, args)])
    code = 0
    try:
        cli.main()
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_run_with_overrides_writes_them_into_the_resolved_scenario(tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    code, stdout, _ = _cli(
        monkeypatch,
        capsys,
        *("run", PLANAR, "--out", out, "--no-report", "-q"),
        *("-s", "controller.k_r=15", "-s", "simulation.duration=0.1"),
        *("-s", "controller.k_o=[40,40,4]"),
    )
    assert code == 0, stdout
    written = tomllib.loads((out / "scenario.toml").read_text())
    assert written["controller"]["k_r"] == 15.0 and written["controller"]["k_o"] == [40.0, 40, 4]
    assert written["simulation"]["duration"] == 0.1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["samples"] == 51  # 0.1 s at 500 Hz, both ends


@pytest.mark.parametrize(
    ("given", "fragment"),
    [
        ("controller.k_rr=1", "-s controller.k_rr=1: scenario key 'controller.k_rr': unknown key"),
        ("load.mass=-1", "-s load.mass=-1: scenario key 'load.mass': expected a number greater"),
        ("load.mass=[1,", "-s load.mass=[1,: the value '[1,' is not a TOML value"),
        ("load.mass", "-s load.mass: expected KEY=VALUE"),
        ("robots[9].name=x", "no element 9 in 'robots'"),
    ],
)
def test_a_bad_override_is_one_line_exit_2_and_writes_nothing(
    tmp_path, monkeypatch, capsys, given, fragment
):
    out = tmp_path / "run"
    code, _, err = _cli(monkeypatch, capsys, "run", PLANAR, "--out", out, "-s", given)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1 and fragment in err, err
    assert not out.exists()


def test_show_all_lists_every_key_with_type_default_unit_and_text(monkeypatch, capsys):
    code, text, _ = _cli(monkeypatch, capsys, "show", "--all")
    assert code == 0
    assert "load.mass  number > 0  required  [kg]" in text
    assert "controller.k_r  number > 0 | list of numbers > 0  default 10.0  [N m s/rad]" in text
    assert "robots[i].initial_guess  list of numbers  optional  [rad, m]" in text
    # every field of every model has a description, and every key is listed
    docs = {d.key: d for d in key_reference()}
    assert all(d.description for d in docs.values()), [
        k for k, d in docs.items() if not d.description
    ]

    def leaves(model, prefix=""):
        from coopadapt.scenario.messages import model_in

        for name, info in model.model_fields.items():
            key = f"{prefix}{name}"
            yield key
            inner = model_in(info.annotation)
            if inner is not None:
                is_list = "list[" in str(info.annotation)
                yield from leaves(inner, f"{key}[i]." if is_list else f"{key}.")

    assert set(leaves(Scenario)) == set(docs)
    for key in docs:
        assert f"\n{key}  " in "\n" + text, key


def _bad(mutate):
    data = tomllib.loads(PLANAR.read_text())
    mutate(data)
    return data


BAD_FILES = [
    pytest.param(_bad(lambda d: d["load"].update(mass=-1.0)), id="negative-mass"),
    pytest.param(_bad(lambda d: d["controller"].update(k_rr=1.0)), id="unknown-key"),
    pytest.param(_bad(lambda d: d["controller"].update(k_r="10")), id="string-gain"),
    pytest.param(_bad(lambda d: d["robots"][0].pop("model")), id="robot-without-model"),
    pytest.param(_bad(lambda d: d["trajectory"].update(kind="spiral")), id="unknown-kind"),
    pytest.param(_bad(lambda d: d["robots"][0]["base"].update(position=[0.0, 1.0])), id="short"),
]


@pytest.fixture(scope="module")
def scenario_validator():
    schema = scenario_json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("path", [pytest.param(p, id=p.name) for p in SHIPPED])
def test_the_json_schema_accepts_every_shipped_scenario(scenario_validator, path):
    data = tomllib.loads(path.read_text())
    assert not list(scenario_validator.iter_errors(data))


@pytest.mark.parametrize("data", BAD_FILES)
def test_the_json_schema_rejects_what_the_loader_refuses(scenario_validator, data):
    assert list(scenario_validator.iter_errors(data))
    with pytest.raises(ScenarioError):
        load_scenario(data)


def test_coopadapt_schema_writes_both_schemas(tmp_path, monkeypatch, capsys):
    target = tmp_path / "scenario.schema.json"
    assert _cli(monkeypatch, capsys, "schema", "--out", target)[0] == 0
    assert json.loads(target.read_text()) == json.loads(json.dumps(scenario_json_schema()))
    code, text, _ = _cli(monkeypatch, capsys, "schema", "sweep")
    assert code == 0
    validator = jsonschema.Draft202012Validator(json.loads(text))
    for path in SWEEPS:
        assert not list(validator.iter_errors(tomllib.loads(path.read_text()))), path
    bad = tomllib.loads(SWEEPS[0].read_text())
    bad["axes"][0]["values"] = []  # an axis without values
    assert list(validator.iter_errors(bad))
    bad = tomllib.loads(SWEEPS[0].read_text()) | {"modes": "grid"}
    assert list(validator.iter_errors(bad))


def test_the_resolved_scenario_round_trips_through_toml():
    scenario = load_scenario(PLANAR).with_updates({"controller.k_r": [9, 9, 9, 9, 8, 8, 8, 8]})
    again = load_scenario(tomllib.loads(tomli_w.dumps(scenario.resolved())))
    assert again == scenario
