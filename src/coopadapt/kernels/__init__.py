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

A stale cache cannot run: Numba checks a cached kernel against its own file only, so an
edit to a function it calls in another file (``linalg.py`` under ``control.py``) would go
unseen. Importing this package installs cache locators (:func:`install_source_stamp`) whose
source stamp is the file's own plus a SHA-256 of every ``kernels/*.py``: after any edit
there, every cached kernel is recompiled once, whichever cache directory is
used (beside the files, ``NUMBA_CACHE_DIR``, or Numba's user cache).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["compiled_cache_present", "install_source_stamp", "kernels_source_stamp"]

_KERNELS = Path(__file__).resolve().parent


def kernels_source_stamp() -> str:
    """SHA-256 of every ``kernels/*.py`` (names and contents): what a cached kernel depends on."""
    digest = hashlib.sha256()
    for path in sorted(_KERNELS.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def install_source_stamp() -> None:
    """Prepend Numba cache locators for coopadapt's files whose stamp covers all kernels.

    Each wraps one of Numba's own locators (user-provided ``NUMBA_CACHE_DIR``, in-tree
    ``__pycache__``, user-wide) and applies only to functions defined in ``kernels/``;
    other caches are untouched. Idempotent.
    """
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    if any(getattr(c, "_coopadapt_stamp", False) for c in impl._locator_classes):
        return
    stamp = kernels_source_stamp()
    wrapped = []
    for name in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator"):
        base = getattr(caching, name, None) or getattr(caching, "_" + name, None)
        if base is None:
            continue

        def get_source_stamp(self, _base=base):
            return (_base.get_source_stamp(self), stamp)

        def from_function(cls, py_func, py_file, _base=base):
            if not Path(py_file).resolve().is_relative_to(_KERNELS):
                return None
            return _base.from_function.__func__(cls, py_func, py_file)

        wrapped.append(
            type(
                f"Coopadapt{base.__name__.lstrip('_')}",
                (base,),
                {
                    "_coopadapt_stamp": True,
                    "get_source_stamp": get_source_stamp,
                    "from_function": classmethod(from_function),
                },
            )
        )
    impl._locator_classes = [*wrapped, *impl._locator_classes]


install_source_stamp()


def compiled_cache_present() -> bool:
    """Whether the kernels' compiled code is cached on this machine (False on a first run).

    Checks the on-disk index of a kernel that every run compiles (the controller's); if
    Numba's cache layout cannot be read, answers True (no warning rather than a wrong one).
    """
    from coopadapt.kernels.control import control_signals

    try:
        return os.path.exists(control_signals._cache._cache_file._index_path)
    except AttributeError:
        return True
