"""The problem room: what a method is handed.

A scene file (``scene.py``, ``named_files.py``) becomes a :class:`~redbench.problem.problem.Problem`
(``problem.py``): the robot, its path (``path.py``), the obstacles as coal shapes (``obstacles.py``),
the distances and their gradients (``distances.py``) and the paper's criterion, Eq. 5
(``criterion.py``), all in SI units.

May import: ``redbench.errors`` and ``redbench.robots``. Knows nothing of methods, runs, stores or
reports.
"""
