"""Lean floors written on the libraries alone: Pinocchio, coal, numpy, math, qpsolvers and daqp.

A floor here receives one :class:`inputs.LeanInputs` (plain arrays and the library's own model
objects, filled by ``redbench.perf.plain.lean_inputs``) and calls nothing of the suite: no robot,
manifold, method, toolkit or harness code. Its algebra is written out (the closed-form manifolds on
floats in ``closed_forms.py``, the numeric manifold's Levenberg–Marquardt, the GPM's projector, the
QP), so a method / floor ratio measures the suite's framework and never hides it.

May import: pinocchio, coal, numpy, math, qpsolvers and the standard library's typing and
dataclasses; nothing of ``redbench`` outside this folder (``tests/test_layout.py`` checks it).
"""
