"""The same scenes, another camera: a subset of a dataset's scenes, captured by another sensor.

Two options of ``synth generate`` that together re-capture a benchmark's scenes with
another sensor profile (``datasets/README.md``, "Another sensor"):

- ``--scenes FILE|split:NAME`` (:func:`scene_subset`): render only some of the ``--n``
  scenes, by their index, so every scene is sampled from exactly the seed it has in the
  full dataset. ``FILE`` lists ids one a line (scene ids ``000012`` or capture ids
  ``000012_c2``, e.g. a built dataset's ``splits/test.txt``); ``split:NAME`` takes the
  scenes of split ``NAME`` of the full dataset, computed by the one split rule
  (:func:`rawsight_format.manifest.split_ids`) without building it. The subset keeps the
  full dataset's splits (:func:`subset_splits`): a test scene stays a test scene.
- ``--scene-sensor PROFILE`` (:class:`synth.dataset.scene_camera.SceneCamera`): scenes are sampled for PROFILE's
  sensor (the camera's sensor size is part of the scene config, and object placement
  looks through it), then the capturing camera (``--sensor``) takes them at the same
  field of view: its focal length is the sampled one times the ratio of the sensor widths
  (an 18 mm lens on the D3200's 23.2 mm becomes 3.72 mm on the AR0132's 4.8 mm). The
  pose, focus distance and objects are the sampled ones; the F-number, exposure time and
  ISO come from the exposure program run with the capturing profile, so depth of field,
  motion blur and noise are the capturing camera's.

"""

from __future__ import annotations

import os
import re
from typing import Sequence

from rawsight_format.manifest import read_id_list, split_ids

from ..errors import InputError

__all__ = ["scene_subset", "subset_splits"]

#: A scene id (``000012``) or a capture id (``000012_c2``) of ``synth generate``.
SCENE_OR_CAPTURE_ID = re.compile(r"(\d{6})(?:_c(\d+))?")


def _scene_index(item: str, where: str) -> int:
    m = SCENE_OR_CAPTURE_ID.fullmatch(item)
    if m is None:
        raise InputError(f"{where}: {item!r} is not a scene id (000012) or a capture id "
                         "(000012_c2) of synth generate")
    return int(m.group(1))


def scene_subset(spec: str, n: int, captures_per_scene: int, seed: int) -> list[int]:
    """The sorted scene indices that ``--scenes spec`` names among ``n`` scenes.

    ``spec``: ``split:NAME`` (``train`` or ``test`` of the full ``n``-scene dataset of
    ``seed``, split by scene as ``synth generate`` splits it) or a path to an id list.

    >>> len(scene_subset("split:test", 200, 4, 0)), scene_subset("split:test", 10, 1, 0)
    (40, [0, 4])
    """
    from .captures import dataset_ids
    from .item import item_id

    if spec.startswith("split:"):
        name = spec[len("split:"):]
        entries = dataset_ids(n, captures_per_scene)
        splits = split_ids([e[0] for e in entries], seed, groups=[item_id(e[1]) for e in entries])
        if name not in splits:
            raise InputError(f"--scenes {spec}: no split {name!r}; known: {', '.join(splits)}")
        indices = {int(i.split("_")[0]) for i in splits[name]}
    else:
        if not os.path.isfile(spec):
            raise InputError(f"--scenes {spec}: no such id list (a file of scene or capture "
                             "ids, one a line, or split:NAME)")
        indices = {_scene_index(i, spec) for i in read_id_list(spec, "scene id list")}
    if not indices:
        raise InputError(f"--scenes {spec}: names no scene")
    beyond = sorted(i for i in indices if i >= n)
    if beyond:
        raise InputError(f"--scenes {spec}: scene {beyond[0]:06d} is beyond --n {n} "
                         f"(scenes 000000..{n - 1:06d})")
    return sorted(indices)


def subset_splits(ids: Sequence[str], all_ids: Sequence[str], all_groups: Sequence[str],
                  seed: int) -> dict[str, list[str]]:
    """The full dataset's seeded splits (over ``all_ids``, grouped by scene) restricted
    to ``ids``: every item stays in the split it has in the full dataset.

    >>> ten = [f"{i:02d}" for i in range(10)]
    >>> subset_splits(["00", "04", "05"], ten, ten, 0)
    {'train': ['05'], 'test': ['00', '04']}
    """
    keep = set(ids)
    full = split_ids(all_ids, seed, groups=all_groups)
    return {name: [i for i in members if i in keep] for name, members in full.items()}
