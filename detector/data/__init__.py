"""Data for the detector: the canonical dataset format, camera parameters, Bayer tools.

The format itself (classes, ids, files) is :mod:`rawsight_format`; ``CATEGORIES`` and
``CATEGORY_IDS`` are its stable category ids (0 is background in the models).
"""

from rawsight_format.schema import CATEGORIES, CATEGORY_IDS

__all__ = ["CATEGORIES", "CATEGORY_IDS"]
