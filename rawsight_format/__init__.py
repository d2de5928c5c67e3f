"""The canonical dataset format: the one contract ``synth`` and ``detector`` share.

``synth`` writes datasets, ``detector prepare`` converts PASCAL RAW into one, and
``detector.data`` reads them, all through this package (``docs/dataset-format.md``).
It imports neither ``synth`` nor ``detector`` (and they do not import each other):

- :mod:`~rawsight_format.camera`: the camera-settings schema, its validated type and the
  one value parser (``"1/500"``);
- :mod:`~rawsight_format.schema`: format name and version, classes, item ids, paths;
- :mod:`~rawsight_format.voc`, :mod:`~rawsight_format.coco`,
  :mod:`~rawsight_format.manifest`: the label, index and split files;
- :mod:`~rawsight_format.digest`: the manifest's SHA-256 digests of every file and of the
  whole dataset;
- :mod:`~rawsight_format.folder`: one dataset folder, its items and their commit order;
- :mod:`~rawsight_format.rawmeta`: camera metadata of raw files;
- :mod:`~rawsight_format.atomic`, :mod:`~rawsight_format.jsonio`: atomic writes, JSON;
- :mod:`~rawsight_format.version`: the rawsight version recorded in files.
"""
