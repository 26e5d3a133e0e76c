"""Numeric cores compiled with Numba: the controller's and the plant's per-step arithmetic.

Pinocchio does the kinematics and dynamics; what is left of a step (the reference signals
of Eqs. 33-42, the regressor products and update laws of Eqs. 43-46, the closed-chain KKT
solve) is a few hundred small matrix operations. As NumPy calls they cost some 2 us each in
interpreter overhead, several times the arithmetic; these kernels run them as one compiled
call. Each kernel is a pure function of arrays and is checked against finite differences,
Pinocchio or MuJoCo in the tests. Numba caches the compiled code on disk (``cache=True``), so
only the first run on a machine pays the compilation (a few seconds).

Why Numba: it compiles plain NumPy-style Python, so the kernels stay readable beside the
paper's equations, installs from PyPI wheels with no compiler, and is widely used and kept.
"""
