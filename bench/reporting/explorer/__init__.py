"""``redbench explore DIR``: a static results explorer (HTML, JavaScript, data files) built from a store.

``payload`` turns the store into JSON-able data (cells, series, summaries per family or scene, a
comparison with a baseline store); ``site`` writes the site: ``index.html`` and ``assets/`` (the
page, its script and the Vega-Lite bundle) and ``data/`` (``cells.js``, ``compare.js``, one
``series/<id>.js`` per cell with a stored series, loaded on demand by a script tag so the site
works from a file and from any static host).
"""
