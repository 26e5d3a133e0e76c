"""The bench's record of its host: the CPU, the Python build, the probe, what else ran."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import sysconfig

import pytest

from coopadapt.bench import machine, stats

TWO_PROCESSORS = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 25
model\t\t: 1
model name\t: AMD EPYC 7B13
cpu MHz\t\t: 2445.412

processor\t: 1
vendor_id\t: AuthenticAMD
cpu family\t: 26
model\t\t: 17
model name\t: another CPU
cpu MHz\t\t: 3000.000
"""


def test_cpuinfo_reads_the_first_processor_block():
    info = machine.parse_cpuinfo(TWO_PROCESSORS)
    assert info == {
        "cpu_model": "AMD EPYC 7B13",
        "cpu_family": 25,
        "cpu_model_number": 1,
        "cpu_mhz": 2445.412,
    }


@pytest.mark.parametrize(
    "text",
    ["", "processor\t: 0\ncpu MHz\t\t: fast\n"],
    ids=["no-cpuinfo", "unreadable-clock"],
)
def test_cpuinfo_fields_it_cannot_read_are_none(text):
    info = machine.parse_cpuinfo(text)
    assert info["cpu_model"] is None and info["cpu_family"] is None
    assert info["cpu_mhz"] is None


@pytest.mark.parametrize(
    ("config_args", "expected"),
    [
        ("'--prefix=/x' '--enable-shared'", {"pgo": False, "lto": False}),
        ("'--enable-optimizations' '--with-lto'", {"pgo": True, "lto": True}),
        ("'--enable-optimizations'", {"pgo": True, "lto": False}),
        (None, {"pgo": None, "lto": None}),
    ],
    ids=["plain", "pgo-lto", "pgo-only", "no-configure-line"],
)
def test_python_build_flags_come_from_the_configure_line(config_args, expected):
    assert machine.python_build(config_args) == expected


def test_probe_reports_a_median_within_its_rounds():
    probe = machine.python_probe(rounds=5, iterations=200)
    assert len(probe["runs"]) == 5
    assert probe["min"] <= probe["median"] <= probe["max"]
    assert probe["min"] > 0.0


def test_section_names_this_interpreter_and_its_build():
    section = machine.measure(quick=True)["machine"]
    assert section["python_build"] == machine.python_build(sysconfig.get_config_var("CONFIG_ARGS"))
    assert section["cpus"] >= 1
    line = machine.describe({"machine": section})
    assert len(line) == 1 and f"Python {section['python']}" in line[0]


def test_host_steal_is_the_steal_ticks_gained_over_the_block(monkeypatch):
    tick = os.sysconf("SC_CLK_TCK")
    readings = iter([[5, 0, 3, 90, 0, 0, 0, 40], [9, 0, 4, 95, 0, 0, 0, 40 + 7]])
    monkeypatch.setattr(stats, "_cpu_ticks", lambda: next(readings))
    with stats.HostSteal() as steal:
        pass
    assert steal.seconds == pytest.approx(7 / tick)


def test_host_steal_is_none_without_a_steal_count(monkeypatch):
    monkeypatch.setattr(stats, "_cpu_ticks", lambda: None)
    with stats.HostSteal() as steal:
        pass
    assert steal.seconds is None


def _write_tasks(proc, tasks):
    """A fake /proc: ``tasks`` maps pid to (name, parent pid, start, utime, stime ticks)."""
    for entry in proc.iterdir():
        (entry / "stat").unlink()
        entry.rmdir()
    for pid, (name, parent, start, utime, stime) in tasks.items():
        (proc / str(pid)).mkdir()
        fields = ["S", parent, *[0] * 9, utime, stime, 0, 0, 20, 0, 1, 0, start, 4096]
        (proc / str(pid) / "stat").write_text(f"{pid} ({name}) " + " ".join(map(str, fields)))


def test_task_times_reads_names_with_spaces_and_parentheses(tmp_path):
    _write_tasks(tmp_path, {7: ("odd) (name", 1, 80, 30, 12), 9: ("kdamond.0", 2, 3, 0, 5)})
    (tmp_path / "self").mkdir()  # not a task
    assert stats.task_times(str(tmp_path)) == {
        7: ("odd) (name", 1, 80, 42),
        9: ("kdamond.0", 2, 3, 5),
    }


def test_other_tasks_count_what_others_gained_and_leave_this_process_out(tmp_path, monkeypatch):
    tick = os.sysconf("SC_CLK_TCK")
    own = 500  # this process, as the class sees it: no other fake pid is 500 or 501
    monkeypatch.setattr(stats.os, "getpid", lambda: own)
    before = {
        own: ("pytest", 1, 50, 100, 0),  # this process: left out
        own + 1: ("robot", own, 60, 50, 0),  # its child (the simulated robot): left out
        3: ("kdamond.0", 2, 1, 40, 10),  # gains 30 ticks
        4: ("ended", 1, 1, 9, 9),  # gone at the end: not counted
        5: ("reused", 1, 1, 500, 0),  # its pid taken by a later task: that one from zero
        6: ("kworker/1:1-events", 2, 1, 300, 0),  # renamed, the same task: gains 3
    }
    after = {
        own: ("pytest", 1, 50, 900, 0),
        own + 1: ("robot", own, 60, 950, 0),
        3: ("kdamond.0", 2, 1, 60, 20),
        5: ("newcomer", 1, 70, 2, 0),
        6: ("kworker/1:1-mm_percpu_wq", 2, 1, 303, 0),
        8: ("kworker/0:1", 2, 70, 0, 4),  # started during the block: from zero
        10: ("kworker/0:1", 2, 75, 0, 1),  # a second task of that name: summed
    }
    _write_tasks(tmp_path, before)
    with stats.OtherTasks(keep=2, proc=str(tmp_path)) as others:
        _write_tasks(tmp_path, after)
    assert others.seconds == pytest.approx((30 + 2 + 3 + 5) / tick)
    assert others.top == [["kdamond.0", 30 / tick], ["kworker/0:1", 5 / tick]]


def test_other_tasks_keep_a_single_tick_and_give_none_without_a_first_reading(tmp_path):
    tick = os.sysconf("SC_CLK_TCK")
    _write_tasks(tmp_path, {3: ("kworker/1:1", 2, 1, 7, 3)})
    with stats.OtherTasks(proc=str(tmp_path)) as others:
        _write_tasks(tmp_path, {3: ("kworker/1:1", 2, 1, 7, 4)})  # one tick: 10 ms
    assert others.top == [["kworker/1:1", 1 / tick]]
    missing = tmp_path / "missing"
    with stats.OtherTasks(proc=str(missing)) as blind:
        missing.mkdir()  # /proc appears only after the block began: no difference to take
        _write_tasks(missing, {3: ("kworker/1:1", 2, 1, 7, 4)})
    assert blind.seconds is None and blind.top == []


def test_other_tasks_find_a_grandchild_at_the_cpu_time_it_reports(tmp_path):
    # a task of this machine's own, not the child a 1 kHz run starts: it burns CPU, prints
    # its process_time and stays alive (a task that ends before the block does is missed)
    burner = (
        "import sys, time\n"
        "open('/proc/self/comm', 'w').write('ca-burner')\n"
        "t = time.process_time()\n"
        "while time.process_time() - t < 0.3: pass\n"
        "print(time.process_time(), flush=True)\n"
        "time.sleep(60)\n"
    )
    if not os.path.exists("/proc/self/stat"):
        pytest.skip("no /proc on this system")
    script = tmp_path / "burn.py"
    script.write_text(burner)
    with stats.OtherTasks(keep=50) as others:  # through sh: a grandchild of this process
        shell = subprocess.Popen(
            ["sh", "-c", f'"{sys.executable}" "{script}" & wait'],
            stdout=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        try:
            burned = float(shell.stdout.readline())
        except ValueError:
            os.killpg(shell.pid, signal.SIGKILL)
            raise
    os.killpg(shell.pid, signal.SIGKILL)
    shell.wait()
    shell.stdout.close()
    used = dict(others.top)
    tick = 1.0 / os.sysconf("SC_CLK_TCK")
    assert used["ca-burner"] == pytest.approx(burned, abs=2 * tick)  # utime, stime: a tick each
    assert others.seconds >= used["ca-burner"]
