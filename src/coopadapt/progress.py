"""A run's progress: the kernels' compilation as a phase of its own, then the simulated time.

:func:`coopadapt.simulate` with ``progress=True`` shows a tqdm bar (``tqdm.auto``: a
widget in a notebook, text on a terminal, on stderr). The first run after installing
compiles the numeric kernels (half a minute to a minute on 2 cores); that phase has its own line
(its elapsed time only), so the run's bar, started once the kernels are loaded, gives an
ETA of the run alone. ``progress`` may also be a function, called with the simulated time
(s) after each control period, as before.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

__all__ = ["RunProgress", "announce_compilation"]

_log = logging.getLogger("coopadapt.progress")

_RUN_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} s [{elapsed}<{remaining}]"


def announce_compilation() -> bool:
    """Log a notice when the kernels are about to be compiled (once per installation).

    Returns whether they will be (their compiled code is not in Numba's cache).
    """
    from coopadapt.kernels import compiled_cache_present

    if compiled_cache_present():
        return False
    _log.info(
        "compiling its numeric kernels (first run after installing: half a minute to a "
        "minute on 2 cores; cached afterwards)"
    )
    return True


class RunProgress:
    """The progress shown for one run: ``progress`` as :func:`coopadapt.simulate` takes it.

    ``None`` or ``False``: nothing; ``True``: tqdm bars; a function: called with the
    simulated time after each control period (no bars).
    """

    def __init__(self, progress, duration: float, name: str = "run"):
        self.duration = float(duration)
        self.name = name
        self._callback = progress if callable(progress) else None
        self._bars = progress is True
        self._bar = None
        self._last = 0.0

    @contextmanager
    def loading_kernels(self) -> Iterator[None]:
        """The kernels' loading: a phase of its own when they are compiled (first run)."""
        compiling = announce_compilation()
        start = time.perf_counter()
        with self._phase("compiling the numeric kernels" if compiling else None):
            yield
        _log.debug(
            "kernels %s in %.1f s",
            "compiled" if compiling else "loaded",
            time.perf_counter() - start,
        )

    @contextmanager
    def _phase(self, text: str | None) -> Iterator[None]:
        """A line showing ``text`` and its elapsed time, ticking each second (bars only)."""
        if not (self._bars and text):
            yield
            return
        from tqdm.auto import tqdm

        bar = tqdm(total=None, desc=text, bar_format="{desc}: {elapsed}", leave=True)
        done = threading.Event()

        def tick() -> None:
            while not done.wait(1.0):
                bar.refresh()

        ticker = threading.Thread(target=tick, name="coopadapt-progress", daemon=True)
        ticker.start()
        try:
            yield
        finally:
            done.set()
            ticker.join()
            bar.close()

    def start(self) -> None:
        """Start the run's bar (after the kernels are loaded: its ETA is the run's)."""
        if self._bars:
            from tqdm.auto import tqdm

            self._bar = tqdm(
                total=self.duration, desc=self.name, unit="s sim", bar_format=_RUN_FORMAT
            )

    def __call__(self, t: float) -> None:
        """The run reached simulated time ``t`` (s)."""
        if self._callback is not None:
            self._callback(t)
        if self._bar is not None:
            t = min(t, self.duration)  # the last period can overshoot the total by round-off
            self._bar.update(t - self._last)
            self._last = t

    @property
    def callback(self) -> Callable[[float], None] | None:
        """What the loop calls after each period, or None when nothing is shown."""
        return self if (self._callback is not None or self._bars) else None

    def close(self) -> None:
        """Close the bar (where the run stopped, if it stopped early)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
