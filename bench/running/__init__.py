"""The running room: from a matrix to stored, measured cells.

``simulate.py`` is the harness loop (one method along one path, step times around ``step()``
only); ``cell.py`` runs one cell and measures it with the harness's own FK and distances;
``matrix.py`` expands a matrix file into cells; ``runner.py`` runs them on an executor;
``store.py`` is the SQLite store; ``metrics.py`` computes every metric from a stored series;
``export.py`` writes one row per cell; ``version.py`` is the code version and environment;
``conformance.py`` is the kit plugin authors run in their tests.

May import: ``redbench.errors``, ``redbench.robots``, ``redbench.problem`` and ``redbench.method``.
Knows nothing of reports; never imports a built-in method (methods are found by entry point).
"""
