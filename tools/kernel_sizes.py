"""The machine code of the default loop's compiled calls: instructions by call and function.

Not run by pytest. Numba shows no assembly for code it loaded from its cache, so this
points ``NUMBA_CACHE_DIR`` at an empty temporary folder before Numba is imported, runs the
default scenario for 0.1 s (every kernel of the loop compiled afresh: two minutes or so),
then counts, in each call's assembly (``inspect_asm``), the instructions of each function
it holds (its own, and its callees' that LLVM did not inline). A function compiled twice in
one call's code (two specialisations, e.g. a literal argument) shows twice. Run it alone:

    .venv/bin/python tools/kernel_sizes.py [FUNCTIONS_SHOWN]
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from collections import Counter

_FUNCTION = re.compile(r"^([A-Za-z_$.][\w$.]*):")
_NAME = re.compile(r"^_ZN(?:7cpython)?((?:\d+[A-Za-z_]\w*?)+?)B\d")


def _readable(symbol: str) -> str:
    """``module.function`` from a Numba symbol (its Itanium-mangled qualified name)."""
    match = _NAME.match(symbol)
    if match is None:
        return symbol[:60]
    parts, text = [], match.group(1)
    while text:
        found = re.match(r"\d+", text)
        if found is None:  # a tail the pattern did not split: kept as it is
            parts.append(text)
            break
        digits = found.group()
        size = int(digits)
        parts.append(text[len(digits) : len(digits) + size])
        text = text[len(digits) + size :]
    wrapper = " (its CPython wrapper)" if symbol.startswith("_ZN7cpython") else ""
    return ".".join(parts[-2:]) + wrapper


def instructions(assembly: str) -> Counter:
    """Instructions of each function symbol in an assembly listing."""
    counts: Counter = Counter()
    current = None
    for line in assembly.splitlines():
        match = _FUNCTION.match(line)
        if match and not match.group(1).startswith(".L"):
            current = match.group(1)
        elif current and line.startswith("\t") and not line.startswith("\t."):
            counts[current] += 1
    return counts


def main(shown: int) -> None:
    """Print each call's instruction count and its largest functions."""
    with tempfile.TemporaryDirectory() as folder:
        os.environ["NUMBA_CACHE_DIR"] = folder
        import coopadapt.kernels.control_step as control_step
        import coopadapt.kernels.inner_stages as inner_stages
        import coopadapt.kernels.kkt_factors as kkt_factors
        import coopadapt.kernels.lyapunov as lyapunov
        from coopadapt.scenario import DEFAULT_SCENARIO, build, load_scenario

        built = build(load_scenario(DEFAULT_SCENARIO).with_updates({"simulation.duration": 0.1}))
        built.run()
        for kernel in (control_step.control_step, inner_stages.rk4_step_checked,
                       kkt_factors.chain_solve, kkt_factors.chain_resolve,
                       lyapunov.lyapunov_value):  # fmt: skip
            for signature in kernel.signatures:
                counts = instructions(kernel.inspect_asm(signature))
                print(f"{kernel.__name__}: {sum(counts.values())} instructions, "
                      f"{len(counts)} functions")  # fmt: skip
                for symbol, count in counts.most_common(shown):
                    print(f"  {count:6d}  {_readable(symbol)}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 8)
