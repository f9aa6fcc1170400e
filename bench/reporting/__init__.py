"""The reporting room: what a reader sees, from the store alone.

``results_view.py`` reads a store (cells, metrics, series) for reports and notebooks;
``report.py`` writes the Markdown/HTML report (``document.py``) with the paper's claims
(``claims.py``), figures (``figures.py``, ``drawing.py``) and shifted geometric means
(``sgm.py``); ``compare.py`` compares two stores; ``show.py`` describes and draws one scene.

May import: every lower room, but of the running room only what reads results (``store``,
``metrics``, ``export``), never the runner or a cell: a report never reruns anything.
"""
