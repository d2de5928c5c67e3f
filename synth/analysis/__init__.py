"""Analysis of raw files: sensor calibration from photos and real-vs-synthetic noise comparison.

- :mod:`.calibration`: ``synth calibrate`` (a sensor profile from raw photos);
- :mod:`.compare`: ``synth compare`` (noise statistics of two datasets) and
  :mod:`.compare_report` (its plots).

Reads files and uses :mod:`synth.sensor`; imports nothing of :mod:`synth.scene` or
:mod:`synth.render` (``tests/test_import_rule.py``).
"""
