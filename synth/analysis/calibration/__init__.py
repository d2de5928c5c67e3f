"""Sensor calibration from ordinary raw photos (``synth calibrate``) and the raw-data side of
``synth compare``.

- :mod:`.rawfile`: one raw file (rawpy/LibRaw + EXIF) as normalised CFA planes.
- :mod:`.noise`: the noise-level function ``var = S x + O`` of one CFA plane from smooth
  blocks of the images themselves, clipping-aware (Foi et al., IEEE TIP 17(10), 2008).
- :mod:`.frames`, :mod:`.grouping`: what a synth meta file adds, and which frames show one
  scene (``--paired``: synth meta, else the same setting and a difference that is noise).
- :mod:`.sensorfit`: conversion gain against ISO and read noise before / after the gain,
  and the sensor profile ``synth generate --sensor`` accepts.
"""
