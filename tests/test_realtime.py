"""The fixed-rate loop: the interface loses nothing, the link fails loudly, nothing leaks.

No timing assertions: the figures are the bench's (``coopadapt bench``, ``realtime_1khz``).
"""

from __future__ import annotations

import gc
import os
import signal
import subprocess
import sys
import threading
import time
from multiprocessing import shared_memory
from pathlib import Path

import numpy as np
import pytest

from coopadapt.bench.realtime import describe
from coopadapt.errors import ParameterError
from coopadapt.plant.sensors import Measurement
from coopadapt.realtime import (
    Layout,
    LoopReport,
    RobotInterface,
    RobotLinkError,
    SharedBlock,
    SimulatedRobot,
    at_rate,
    run_fixed_rate,
    run_simulated,
)
from coopadapt.realtime.shm import SEGMENT_PREFIX
from coopadapt.realtime.simulated import FIFO_SPIN_SHARE
from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario

SHM = Path("/dev/shm")


def _segments() -> set[str]:
    return {p.name for p in SHM.glob(f"{SEGMENT_PREFIX}*")} if SHM.is_dir() else set()


def _scenario(duration: float, **updates):
    base = at_rate(load_scenario(DEFAULT_SCENARIO), 1000.0)
    return base.with_updates({"simulation.duration": duration, **updates})


def _measurement(rng, n, m, k) -> Measurement:
    return Measurement(
        t=float(rng.uniform(0, 100)),
        q=rng.standard_normal(n),
        qdot=rng.standard_normal(n),
        load_position=rng.standard_normal(3),
        load_rotation=rng.standard_normal((3, 3)),
        load_twist=rng.standard_normal(m),
        wrenches=rng.standard_normal(m * k),
    )


# -- the shared-memory layout ----------------------------------------------------------------
@pytest.mark.parametrize(
    "dims", [(14, 6, 2), (3, 3, 2), (28, 6, 4)], ids=["2pandas", "planar", "4pandas"]
)
def test_layout_fields_are_disjoint_and_in_bounds(dims):
    layout = Layout(*dims)
    spans = sorted(
        (offset, offset + np.dtype(dtype).itemsize * int(np.prod(shape)), name)
        for name, (offset, dtype, shape) in layout.fields.items()
    )
    for (_, end, name), (start, _, following) in zip(spans, spans[1:], strict=False):
        assert end <= start, (name, following)  # no two fields share a byte
    assert spans[-1][1] <= layout.size
    for offset, _, name in spans:
        assert offset % 8 == 0, name  # every field aligned: whole 8-byte stores
    # the two sides' groups on different cache lines
    assert layout.fields["tau_lock"][0] // 64 != layout.fields["wrenches"][0] // 64


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_shared_block_round_trips_a_sample_and_a_torque_through_a_second_mapping(seed):
    rng = np.random.default_rng(seed)
    n, m, k = 14, 6, 2
    block = SharedBlock.create(Layout(n, m, k), 1e-3, lockstep=False)
    try:
        other = SharedBlock.attach(block.name)  # a second mapping, as the robot process has
        try:
            assert other.layout.fields == block.layout.fields
            meas = _measurement(rng, n, m, k)
            assert other.read_sample(-1) is None  # nothing published yet
            other.publish(7, meas, deadline=123.5)
            sample = block.read_sample(-1)
            assert sample.index == 7 and sample.deadline == 123.5
            for name in Measurement._fields:  # bit for bit
                assert np.array_equal(getattr(sample.measurement, name), getattr(meas, name))
            assert block.read_sample(7) is None  # not newer than what was read
            tau = rng.standard_normal(n)
            block.write_torque(7, tau)
            index, got = other.read_torque()
            assert index == 7 and np.array_equal(got, tau)
            other.set_error("plant\nfailed: é")
            assert block.error() == "plant failed: é"
        finally:
            other.close()
    finally:
        block.close()
    assert block.name not in _segments()


def test_a_sample_being_written_is_never_read():
    block = SharedBlock.create(Layout(3, 3, 2), 1e-3, lockstep=False)
    try:
        block.publish(0, _measurement(np.random.default_rng(0), 3, 3, 2), 1.0)
        block.v["meas_lock"][0] += 1  # the writer stopped half-way (odd lock)
        block.v["meas_index"][0] = 1
        assert block.read_sample(0) is None
        block.v["meas_lock"][0] += 1
        assert block.read_sample(0).index == 1
    finally:
        block.close()


def test_a_torque_left_half_written_reads_as_none_not_a_hang():
    block = SharedBlock.create(Layout(3, 3, 2), 1e-3, lockstep=False)
    try:
        block.write_torque(4, np.ones(3))
        block.v["tau_lock"][0] += 1  # the runner died mid-write
        assert block.read_torque()[0] == -1  # the robot holds its last torque
    finally:
        block.close()


def test_bad_dims_and_foreign_segments_are_refused():
    with pytest.raises(ParameterError, match="dims"):
        Layout(14, 0, 2)
    foreign = shared_memory.SharedMemory(
        name=f"{SEGMENT_PREFIX}foreign-{os.getpid()}", create=True, size=4096
    )
    try:
        with pytest.raises(RobotLinkError, match="not a coopadapt robot link"):
            SharedBlock.attach(foreign.name)
    finally:
        foreign.close()
        foreign.unlink()


# -- the loop against the offline closed loop --------------------------------------------
LOCKSTEP_CASES = {
    "default": {},
    # the sensors' noise (its seeded stream), their delay, friction and a payload change:
    # the robot process must reproduce each where the offline loop applies it
    "noise-delay-payload": {
        "sensors.joint_velocity_std": 0.01,
        "sensors.wrench_std": 0.5,
        "sensors.seed": 3,
        "faults.measurement_delay": 2,
        "faults.viscous_friction": 0.2,
        "load.change": {"time": 0.1, "mass": 3.0},
    },
}


@pytest.mark.parametrize("case", list(LOCKSTEP_CASES), ids=list(LOCKSTEP_CASES))
def test_lockstep_loop_reproduces_the_offline_closed_loop_bit_for_bit(case):
    scenario = _scenario(0.25, **LOCKSTEP_CASES[case])
    log = build(scenario).run(record_lyapunov=False)
    cycles = len(log)  # 251 samples, t = 0 ... 0.25 s
    report = run_simulated(scenario, cycles, lockstep=True, record=True, pin=False)
    assert report.failure is None and log.failure is None
    assert report.cycles == cycles and report.late == report.skipped == 0
    # measured: 0.0 difference in every torque, joint position and time stamp (the same
    # arithmetic in two processes), so the tolerance is exact equality; an off-by-one in
    # the torque the robot latches, a sample measured under the new torque, a lost sensor
    # delay or payload change, or a skipped estimate update each shows as a difference
    assert np.array_equal(report.t, log.array("t"))
    assert np.array_equal(report.q, log.array("q"))
    assert np.array_equal(report.tau, log.array("tau"))
    # the robot latched every torque, the last one too (its tick after the last sample)
    assert report.robot["ticks"] == cycles and report.robot["held"] == 0


# -- failures and clean-up ---------------------------------------------------------------
class _Interrupting:
    """The scenario's controller, raising KeyboardInterrupt at its ``at``-th call."""

    def __init__(self, controller, at: int):
        self.controller, self.at, self.calls = controller, at, 0

    def compute(self, meas, state):
        self.calls += 1
        if self.calls == self.at:
            raise KeyboardInterrupt
        return self.controller.compute(meas, state)

    def project(self, state):
        return self.controller.project(state)


@pytest.fixture(scope="module")
def built():
    scenario = _scenario(1.0)
    out = build(scenario)
    out.warm_up()
    return out


@pytest.mark.parametrize(
    ("spin_s", "priority", "expected_share"),
    [(None, None, 1.0), (None, 50, FIFO_SPIN_SHARE), (3e-4, 50, None)],
    ids=["ordinary-spins-the-period", "fifo-sleeps-a-fifth", "given-spin-kept"],
)
def test_robot_spin_default_leaves_a_fifo_robot_asleep_part_of_each_period(
    built, spin_s, priority, expected_share
):
    # a FIFO robot that never slept would starve its CPU's kernel workers (docs/realtime.md)
    robot = SimulatedRobot(built, spin_s=spin_s, priority=priority)  # no process started yet
    expected = spin_s if expected_share is None else expected_share * built.control_period
    assert robot.spin_s == expected
    assert robot.pid is None


def test_killed_robot_process_is_one_line_error_not_a_hang(built):
    before = _segments()
    robot = SimulatedRobot(built)
    assert isinstance(robot, RobotInterface)
    with robot:
        killer = threading.Timer(0.3, os.kill, (robot.pid, signal.SIGKILL))
        killer.start()
        start = time.monotonic()
        with pytest.raises(RobotLinkError) as caught:
            run_fixed_rate(robot, built.controller, built.estimates, 100_000, link_timeout_s=5.0)
        killer.join()
    message = str(caught.value)
    assert "killed by SIGKILL" in message and "\n" not in message, message
    assert time.monotonic() - start < 5.0  # found by the link check (10 ms), not the timeout
    assert _segments() == before
    assert gc.isenabled()  # the paused collector is back


def test_an_exception_in_the_loop_stops_the_robot_and_frees_the_segment(built):
    before = _segments()
    cpus = os.sched_getaffinity(0)
    with pytest.raises(KeyboardInterrupt):
        with SimulatedRobot(built) as robot:
            pid, name = robot.pid, robot.name
            assert name in _segments()
            # the 10th call: the loop has run, and a runner starved by other jobs (the
            # robot holds its last torque meanwhile) has little time to make it diverge
            # first, as it did once at the 50th call, at t = 0.094 s, with two jobs on the CPUs
            run_fixed_rate(
                robot, _Interrupting(built.controller, 10), built.estimates, 1000, cpu=min(cpus)
            )
    assert _segments() == before
    with pytest.raises(ProcessLookupError):  # ended and reaped
        os.kill(pid, 0)
    assert os.sched_getaffinity(0) == cpus and gc.isenabled()


def test_ctrl_c_on_the_command_ends_with_130_and_leaves_nothing(tmp_path):
    before = _segments()
    command = [sys.executable, "-m", "coopadapt", "realtime", "--cycles", "1000000", "--no-pin"]
    process = subprocess.Popen(command, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        for line in process.stderr:  # wait until the loop runs
            if "running 1000000 periods" in line:
                robot_pid = int(line.split("pid ")[1].rstrip(")\n").split(";")[0])
                break
        else:
            pytest.fail(f"the command did not start: {process.wait()}")
        time.sleep(0.3)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=20)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 130, err
    assert err.strip().splitlines()[-1] == "interrupted"
    assert _segments() == before
    with pytest.raises(ProcessLookupError):
        os.kill(robot_pid, 0)


# -- the figures' definitions ------------------------------------------------------------
def test_missed_deadlines_count_late_writes_and_skipped_samples():
    # 6 samples handled out of indices 10 ... 17: 11 and 14 skipped, two written late
    report = LoopReport(
        period_s=1e-3,
        indices=np.array([10, 12, 13, 15, 16, 17]),
        latency_us=np.array([50.0, 60.0, 70.0, 80.0, 90.0, 1000.0]),
        response_us=np.array([300.0, 400.0, 1200.0, 500.0, 600.0, 1500.0]),
        slack_us=np.array([700.0, 600.0, -200.0, 500.0, 400.0, -500.0]),
        cycles=6,
    )
    figures = report.figures()
    assert (figures["late"], figures["skipped"], figures["missed"]) == (2, 2, 4)
    assert figures["read_late"] == 1  # the third: read 1130 us into a 1000 us period
    assert figures["missed_fraction"] == 4 / 8
    assert figures["p50_us"] == 75.0 and figures["max_us"] == 1000.0
    lines = describe({"realtime_1khz": figures})
    assert "50.000 % (2 late, 2 skipped)" in lines[0] and "not met" in lines[0]
