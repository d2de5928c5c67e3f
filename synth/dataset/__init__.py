"""Datasets: scenes, renders and the sensor model put together into canonical dataset folders.

- :mod:`.item`: one item (``Job``, ``capture_item``, ``write_capture``), a function of its seed;
- :mod:`.captures`: several raw captures of one render (``--captures-per-scene``) and the
  per-scene task every runner runs; :mod:`.runner`: in-process, worker processes or Ray;
- :mod:`.generate`: the ``synth generate`` run (folder checks, resume, manifest);
  :mod:`.sweep`: ``synth sweep``; :mod:`.subset`: a subset of the scenes (``--scenes``)
  and scenes sampled for one sensor, captured by another (``--scene-sensor``); :mod:`.writer`: items into the format of
  :mod:`rawsight_format` (``DatasetWriter``).

Above :mod:`synth.scene`, :mod:`synth.render` and :mod:`synth.sensor`; below only the
commands (``tests/test_import_rule.py``).
"""
