"""The method room: the interface every method implements, and what helps to write one.

``interface.py`` holds :class:`Method`, :class:`Param` and :class:`Requirements`; ``toolkit.py``
the helpers a velocity-level method needs (task error, pseudo-inverse, null-space projector,
criterion gradient, :class:`VelocityMethod`); ``registry.py`` finds methods by entry point
(group ``redbench.methods``) or by file.

May import: ``redbench.errors``, ``redbench.robots`` and ``redbench.problem``. Knows nothing of
runs, stores or reports, so a method (built-in or plugin) never reaches the harness.
"""
