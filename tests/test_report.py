"""The report: honest axes, torque limits, faults in the title, claims, Figure 1's minimiser."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

import coopadapt as ca  # noqa: E402
from coopadapt.report import panels, write_report  # noqa: E402
from coopadapt.report.figure1 import minimiser  # noqa: E402
from coopadapt.report.labels import claim_lines, claim_status, fault_names, torque_limits  # noqa: E402
from coopadapt.scenario import build, load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _run_data(n_i=(3, 3), samples=50, limits=None) -> panels.RunData:
    t = np.linspace(0.0, 1.0, samples)
    p_r_true = np.ones(10 * sum(n_i))
    p_r_hat = np.tile(1.3 * p_r_true, (samples, 1))
    p_r_hat[:, 0] += 0.001 * t  # a 0.1 % drift on a 30 % error
    p_o_true = np.tile(np.array([2.0, 0, 0, 0, 0.1, 0, 0.1, 0, 0, 0.1]), (samples, 1))
    tau = np.sin(np.outer(t, np.arange(1, sum(n_i) + 1)))
    data = {
        "t": t,
        "P_r_hat": p_r_hat,
        "P_r_true": p_r_true,
        "P_o_hat": 0.5 * p_o_true,
        "P_o_true": p_o_true,
        "tau": 3.0 * tau,
        "tau_applied": np.clip(3.0 * tau, -2.0, 2.0),
    }
    return panels.RunData(data, ["left", "right"], list(n_i), ["C0", "C1"], limits)


def test_estimate_errors_start_at_zero_so_a_small_drift_stays_flat():
    fig, ax = plt.subplots()
    panels.estimates_panel(ax, _run_data())
    bottom, top = ax.get_ylim()
    plt.close(fig)
    # the load mass is off by 50 %, the robots by 30 %: the axis spans 0 to 55 %, so the
    # 0.1 % drift is 0.2 % of the axis (an auto-zoomed axis made it fill the panel)
    assert bottom == 0.0
    assert top == pytest.approx(1.1 * 50.0)


def test_torque_panel_draws_the_limits_and_the_applied_torque():
    limits = np.full(6, 2.0)
    fig, ax = plt.subplots()
    panels.torque_panel(ax, _run_data(limits=limits), 1)
    levels = sorted(
        {
            round(float(line.get_ydata()[0]), 9)
            for line in ax.lines
            if len(set(line.get_ydata())) == 1
        }
    )
    dotted = [line for line in ax.lines if line.get_linestyle() == ":"]
    plt.close(fig)
    assert -2.0 in levels and 2.0 in levels
    assert len(dotted) >= 3  # one applied-torque curve a joint
    assert all(
        np.max(np.abs(line.get_ydata())) <= 2.0 + 1e-12 for line in dotted if len(line.get_ydata())
    )


def test_fault_scenario_names_its_fault_and_its_limits():
    scenario = load_scenario(ROOT / "scenarios" / "faults" / "torque_limits.toml")
    names = fault_names(scenario)
    assert any(n.startswith("torque limits") for n in names)
    robots = build(scenario).system.robots
    limits = torque_limits(scenario, robots)
    expected = (
        np.concatenate([r.effort_limits for r in robots]) * scenario.faults.torque_limit_scale
    )
    assert np.allclose(limits, expected)
    assert fault_names(load_scenario(ROOT / "scenarios" / "default.toml")) == []


@pytest.mark.parametrize(
    "claim, status",
    [
        (
            {"status": "known_not_to_hold", "passed": None, "detail": "d", "reason": "r"},
            "known_not_to_hold",
        ),
        ({"status": "holds", "passed": True, "detail": "d", "reason": None}, "holds"),
        ({"passed": False, "detail": "d"}, "fails"),
        ({"passed": None, "detail": "d"}, "not_applicable"),
    ],
    ids=["contract-known", "contract-holds", "old-fail", "old-na"],
)
def test_claims_read_contract_one_and_the_older_form(claim, status):
    assert claim_status(claim) == status
    ((word, line),) = claim_lines({"claims": {"theorem2": claim}})
    assert word == status and line.startswith("theorem2")


def test_figure1_minimiser_is_the_constrained_minimum():
    robot = ca.load_robot("ppp")
    q_final, centre = np.array([0.2, 0.1, 0.1]), np.array([0.3, -0.2, 0.4])
    data = robot.create_data()
    target = robot.grasp_pose(data, q_final).translation[:2]
    independent = minimize(  # SLSQP on the kinematics, not the closed form
        lambda q: 0.5 * np.sum((q - centre) ** 2),
        q_final,
        constraints={
            "type": "eq",
            "fun": lambda q: robot.grasp_pose(data, q).translation[:2] - target,
        },
        method="SLSQP",
        options={"ftol": 1e-14},
    )
    # measured agreement 1e-9 m; a wrong projector (A^+ without q_c) is off by 0.1 m
    assert np.allclose(minimiser(robot, q_final, centre), independent.x, atol=1e-6)


def test_ppp_report_page_has_the_figure1_row(tmp_path):
    data = load_scenario(ROOT / "scenarios" / "figure1_ppp.toml").resolved()
    data["simulation"]["duration"] = 0.1
    data["outputs"] = {"report": False, "animate": False}
    scenario = load_scenario(data)
    result = ca.simulate(scenario)
    robots = build(scenario).system.robots
    plain, with_figure = tmp_path / "plain.png", tmp_path / "figure1.png"
    write_report(result.data, result.summary, plain, title="t")
    write_report(
        result.data, result.summary, with_figure, title="t", scenario=scenario, robots=robots
    )
    with Image.open(plain) as a, Image.open(with_figure) as b:
        assert b.size[0] == a.size[0] and b.size[1] > a.size[1] * 1.2  # one more, taller row
