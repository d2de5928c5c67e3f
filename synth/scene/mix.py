"""Library models in sampled scenes: the mix per object slot (``assets.library_share``).

:func:`synth.scene.sampler.sample_scene` decides per object whether it is a procedural one
(:mod:`synth.scene.objects`) or a library model. This room knows no library (the import
rule: ``synth.scene`` sits below ``synth.library``), so the caller passes a
:class:`ModelSource`, which :func:`synth.library.scenes.scene_library` builds from the
committed manifest: the models per slot (:class:`LibraryModel`: asset id and size) and
their materials. Every choice is drawn from the scene's generator: one ``uniform`` per
object of a slot whose share is above 0 (none when it is 0, so a procedural config draws
exactly what it drew before the library), then the model, uniformly among the slot's.

>>> import numpy as np
>>> class Two:
...     def models(self, slot):
...         return (LibraryModel("a", (1.9, 1.5, 4.4)), LibraryModel("b", (1.7, 1.5, 2.5)))
>>> rng = np.random.default_rng(0)
>>> [pick_model(rng, {"car": 1.0}, Two(), "car").asset_id for _ in range(4)]
['b', 'a', 'a', 'b']
>>> pick_model(rng, {"car": 0.0}, Two(), "car") is None
True
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .data import Material


@dataclass(frozen=True)
class LibraryModel:
    """One library model as the sampler sees it: its asset id and its size in metres
    (``x`` width, ``y`` height, ``z`` length; the asset frame: standing on ``y = 0``,
    centred in ``x`` and ``z``, front towards ``+z``)."""

    asset_id: str
    size_m: tuple[float, float, float]

    @property
    def width_m(self) -> float:
        return float(self.size_m[0])

    @property
    def height_m(self) -> float:
        return float(self.size_m[1])

    @property
    def length_m(self) -> float:
        return float(self.size_m[2])


class ModelSource(Protocol):
    """What the sampler needs from an asset library (:mod:`synth.library.scenes`)."""

    def models(self, slot: str) -> Sequence[LibraryModel]:
        """The models of ``slot`` (``car``, ``person``, ``bicycle``, ``prop``,
        ``vegetation``, ``vehicle``), in a fixed order."""

    def materials(self, asset_id: str, rng: np.random.Generator,
                  lights: tuple | None = None) -> dict[str, Material]:
        """Materials of every part of ``asset_id`` (role parts drawn from ``rng``)."""


def pick_model(rng: np.random.Generator, shares: Mapping[str, float],
               library: ModelSource | None, slot: str) -> LibraryModel | None:
    """A library model for one object of ``slot``, or None (procedural): with probability
    ``shares[slot]`` (no draw when it is 0 or absent), uniformly among the slot's models."""
    share = float(shares.get(slot, 0.0))
    if share <= 0.0 or library is None:
        return None
    if rng.uniform() >= share:
        return None
    models = library.models(slot)
    if not models:
        return None
    return models[int(rng.integers(len(models)))]


def model_params(model: LibraryModel, **extra) -> dict:
    """The :class:`synth.scene.SceneObject` params of a library object: its asset id and
    size (``length_m``, ``width_m``, ``height_m``, read by the placer, the focus choice and
    the headlights), plus ``extra``."""
    return {"asset_id": model.asset_id, "length_m": model.length_m,
            "width_m": model.width_m, "height_m": model.height_m, **extra}


def footprint_half_m(model: LibraryModel, tree_above_m: float = 3.0) -> tuple[float, float]:
    """``(half length, half width)`` of a model's footprint on the ground (m): its
    bounding box, except for trees (taller than ``tree_above_m``), which stand on a trunk
    under a canopy that may overhang: a 1 m square."""
    if model.height_m > tree_above_m:
        return 0.5, 0.5
    return model.length_m / 2, model.width_m / 2


def prop_yaw_deg(rng: np.random.Generator, model: LibraryModel, side: float) -> float:
    """A street prop's heading: long, thin props (railings, fences, benches: width over
    1.5 x depth) run along the street with their front to the road (``side`` is the
    sidewalk, +1 at ``x > 0``); others turn at random."""
    if model.width_m > 1.5 * model.length_m:
        return (-90.0 if side > 0 else 90.0) + float(rng.normal(0.0, 3.0))
    return float(rng.uniform(-180.0, 180.0))

