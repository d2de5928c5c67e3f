"""``detector view``: a static page to look at a canonical dataset and its detections.

:mod:`~detector.view.collect` reads the dataset and ``detector predict``'s records and
matches them; :mod:`~detector.view.page` writes ``index.html`` (template:
``template.html``, package data) and its pictures.
"""
