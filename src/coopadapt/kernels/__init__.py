"""Numeric cores compiled with Numba: the controller's and the plant's per-step arithmetic.

Pinocchio does the kinematics and dynamics; what is left of a step (the reference signals
of Eqs. 33-42, the regressor products and update laws of Eqs. 43-46, the closed-chain KKT
solve) is a few hundred small matrix operations. As NumPy calls they cost some 2 us each in
interpreter overhead, several times the arithmetic; these kernels run them as one compiled
call. Each kernel is a pure function of arrays and is checked against finite differences,
Pinocchio or MuJoCo in the tests. Numba caches the compiled code on disk (``cache=True``,
beside these files, or in Numba's user cache where that is read-only), so only the first run
after installing pays the compilation: about a minute on a 2-core machine; later processes
load it in about a second.

Why Numba: it compiles plain NumPy-style Python, so the kernels stay readable beside the
paper's equations, installs from PyPI wheels with no compiler, and is widely used and kept.
"""

from __future__ import annotations

import os

__all__ = ["compiled_cache_present"]


def compiled_cache_present() -> bool:
    """Whether the kernels' compiled code is cached on this machine (False on a first run).

    Checks the on-disk index of a kernel that every run compiles (the controller's); if
    Numba's cache layout cannot be read, answers True (no warning rather than a wrong one).
    """
    from coopadapt.kernels.control import torques_and_rates

    try:
        return os.path.exists(torques_and_rates._cache._cache_file._index_path)
    except AttributeError:
        return True
