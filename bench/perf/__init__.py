"""The perf room: ``redbench perf``, each method's per-step time against its lean floor.

``floors.py`` holds the lean floor of each built-in method family (the same Pinocchio and coal
calls, nothing around them); ``timing.py`` checks each floor does the same work (its trajectory
equals the method's to 1e-9) and times methods and floors interleaved, in one process.

May import: every lower room (the problem, the method interface and registry, the running
room's harness and store). Never imports a built-in method's module (methods come from the
registry), and nothing below imports it.
"""
