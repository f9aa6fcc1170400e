"""Write tests/reference/trajectories.npz: every built-in method's configurations on every built-in
scene it can run, at its defaults. Run once before a change meant to leave trajectories alone
(an optimisation), under the suite's fixed BLAS kernel family (``redbench.arithmetic``);
tests/test_reference_trajectories.py then holds the code to them to 1e-12 under that family, and under another
family to the tolerance derived there from the measured spread.

    .venv/bin/python tests/reference/make_trajectories.py
"""

import redbench  # isort: skip  (first: the suite's BLAS kernel family is fixed before numpy loads)

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from redbench.method.registry import discover_methods, make_method  # noqa: E402
from redbench.problem.scene import scene_names  # noqa: E402

BUILT_IN = ("stepwise", "gpm", "gpm-adaptive", "gpm-improved", "qp")
# the QP IK's references were written with its sub-steps before the corrected rule became its default: they hold the
# fixed rule's step to the old code (the corrected rule is checked against the harness in tests/test_methods.py)
PARAMS = {"qp": {"substep_rule": "fixed"}}
OUT = Path(__file__).with_name("trajectories.npz")


def reference_trajectories() -> dict[str, np.ndarray]:
    methods, _ = discover_methods()
    found = {}
    for scene in scene_names():
        problem = redbench.load_problem(scene)
        for name in BUILT_IN:
            if methods[name].cannot_run(problem) is None:
                method = make_method(name, problem, **PARAMS.get(name, {}))
                found[f"{scene}/{name}"] = redbench.simulate(problem, method).q
    return found


if __name__ == "__main__":
    np.savez_compressed(OUT, **reference_trajectories())
    print(f"wrote {OUT}")
