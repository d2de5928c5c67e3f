"""The sensor: radiance -> photons -> electrons -> a 12-bit raw mosaic, and what a DNG says of it.

- :mod:`.profiles`: sensor profiles (YAML, checked and sourced); :mod:`.model`: the physical
  chain (``SensorModel``) and its analytic noise (``SiteNoise``); :mod:`.photosites`: means of
  several digitised photosites; :mod:`.exposure`: auto-exposure and metering;
- :mod:`.dng`: DNG files; :mod:`.isp`: the sRGB rendition; :mod:`.flatfield`: EMVA 1288
  style flat-field frames and their photon-transfer analysis.

Pure numpy: this package imports nothing of :mod:`synth.scene`, :mod:`synth.render` or
:mod:`synth.dataset` (``tests/test_import_rule.py``).
"""
