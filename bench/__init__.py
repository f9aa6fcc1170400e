"""redbench: a benchmark suite for redundancy resolution of redundant manipulators.

The public API is the names in ``__all__``, imported from here (``from redbench import Method``);
module paths below ``redbench`` are internal and may move. Names load on first use, so
``import redbench`` is cheap and the ``redbench`` command starts fast.

Rooms, lowest first (a room imports only rooms below it):

* ``redbench.errors``: the exceptions;
* ``redbench.robots`` (``robots/``): robot models, analytic self-motion manifolds, scene files;
* ``redbench.problem``: a scene file read into a ``Problem``;
* ``redbench.method``: the method interface, its helpers and the method registry;
* ``redbench.methods`` (``methods/``): the built-in methods, and ``redbench.running``: the
  harness, runner and store (neither imports the other);
* ``redbench.reporting``: reports, figures, claims and comparisons, from the store alone;
* ``redbench.cli``: the ``redbench`` command.
"""

from __future__ import annotations

import importlib

from redbench.arithmetic import fix_kernel_family

fix_kernel_family()  # before anything of the suite imports numpy: one BLAS kernel family on every x86-64 machine

__version__ = "0.1.0"

# public name -> the module that defines it
_PUBLIC = {
    # writing a method
    "Method": "redbench.method.interface",
    "Param": "redbench.method.interface",
    "Requirements": "redbench.method.interface",
    "PERIOD_PARAM": "redbench.method.interface",
    "VelocityMethod": "redbench.method.toolkit",
    "task_error": "redbench.method.toolkit",
    "task_difference": "redbench.method.toolkit",
    "criterion_gradient": "redbench.method.toolkit",
    "clip_to_limits": "redbench.method.toolkit",
    "interpolate_target": "redbench.method.toolkit",
    "right_pseudo_inverse": "redbench.method.toolkit",
    "null_projector": "redbench.method.toolkit",
    # errors
    "RedbenchError": "redbench.errors",
    "MethodFailure": "redbench.errors",
    "ParameterError": "redbench.errors",
    # problems and robots
    "Problem": "redbench.problem.problem",
    "load_problem": "redbench.problem.catalog",
    "Robot": "redbench.robots.base",
    "Manifold": "redbench.robots.base",
    "ManifoldPoint": "redbench.robots.base",
    "Interval": "redbench.robots.base",
    "self_motion_coordinate": "redbench.robots.base",
    "self_motion_bounds": "redbench.robots.base",
    "self_motion_dimension": "redbench.robots.base",
    "load_robot": "redbench.robots.registry",
    # finding, checking and running methods
    "discover_methods": "redbench.method.registry",
    "load_plugin_file": "redbench.method.registry",
    "make_method": "redbench.method.registry",
    "check_method": "redbench.running.conformance",
    "check_method_everywhere": "redbench.running.conformance",
    "simulate": "redbench.running.simulate",
    "Trajectory": "redbench.running.simulate",
    # reading results (notebooks)
    "ResultsView": "redbench.reporting.results_view",
    "cells_frame": "redbench.running.export",
}

__all__ = sorted(_PUBLIC) + ["__version__"]


def __getattr__(name: str):
    """Import a public name on first use (PEP 562)."""
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'redbench' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
