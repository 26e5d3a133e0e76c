"""The bench's record of its host: the CPU, the Python build, the probe, the host's steal."""

from __future__ import annotations

import os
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
