"""Timing helpers of the bench: repeated calls, percentiles, medians with their spread."""

from __future__ import annotations

import gc
import time
from collections.abc import Callable

import numpy as np

__all__ = ["percentiles", "time_calls", "median_spread"]


def percentiles(samples_s: list[float]) -> dict[str, float]:
    """p50, p99 and p999 of timings given in seconds, in microseconds, and their count."""
    us = np.asarray(samples_s) * 1e6
    return {
        "p50": float(np.percentile(us, 50)),
        "p99": float(np.percentile(us, 99)),
        "p999": float(np.percentile(us, 99.9)),
        "n": int(us.size),
    }


def time_calls(fn: Callable[[int], object], n: int) -> list[float]:
    """Wall seconds of ``fn(0) .. fn(n - 1)``, one by one, after a garbage collection.

    ``fn`` gets the call's index (to cycle through prepared inputs).
    """
    gc.collect()
    out = []
    for j in range(n):
        start = time.perf_counter()
        fn(j)
        out.append(time.perf_counter() - start)
    return out


def median_spread(values: list[float]) -> dict[str, float | list[float]]:
    """The median of repeated measurements, their range and the range over the median."""
    arr = np.asarray(values, dtype=float)
    median = float(np.median(arr))
    return {
        "median": median,
        "min": float(arr.min()),
        "max": float(arr.max()),
        "spread": float((arr.max() - arr.min()) / median) if median else 0.0,
        "runs": arr.tolist(),
    }
