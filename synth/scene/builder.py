"""What the object samplers of :func:`synth.scene.sampler.sample_scene` share: the
generator, street, camera, placer and library, the objects so far and the next id
(:class:`SceneBuilder`), and a heading + speed as a velocity (:func:`velocity_m_s`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .data import CameraSpec, Pose, SceneObject, SpotLight, Street
from .mix import LibraryModel, ModelSource, model_params, pick_model
from .placement import Placer

#: Objects are placed within this distance along the street from the camera (m).
PLACEMENT_RANGE_M = 200.0


@dataclass
class SceneBuilder:
    """What the object samplers share: the generator, street, camera and placer, the
    objects and spot lights so far and the next instance id (1-based)."""

    rng: np.random.Generator
    street: Street
    camera: CameraSpec
    placer: Placer
    library: ModelSource | None = None
    library_share: Mapping[str, float] = field(default_factory=dict)
    objects: list[SceneObject] = field(default_factory=list)
    spots: list[SpotLight] = field(default_factory=list)
    next_object_id: int = 1

    def __post_init__(self):
        self.half_road_m = self.street.road_width_m / 2
        self.curb_m = self.street.curb_height_m
        self.camera_position = np.asarray(self.camera.position_m)
        street, camera_z = self.street, self.camera_position[2]
        self.z_min_m = max(street.z_start_m + 5.0, camera_z - PLACEMENT_RANGE_M)
        self.z_max_m = min(street.z_start_m + street.length_m - 5.0,
                           camera_z + PLACEMENT_RANGE_M)

    def new_id(self) -> int:
        object_id = self.next_object_id
        self.next_object_id += 1
        return object_id

    def ground_y(self, x: float) -> float:
        """Ground height at ``x``: the curb's on the sidewalks, 0 on the road."""
        return self.curb_m if abs(x) > self.half_road_m else 0.0

    def pick_model(self, slot: str) -> LibraryModel | None:
        """A library model for the next object of ``slot``, or None (procedural)."""
        return pick_model(self.rng, self.library_share, self.library, slot)

    def library_object(self, model: LibraryModel, cls: str | None, spot, velocity=(0.0, 0.0, 0.0),
                       lights: tuple | None = None, **extra) -> SceneObject:
        """A placed library object (``spot`` = the placer's ``(x, y, z, yaw_deg)``), its
        materials drawn from the generator."""
        x, y, z, yaw = spot
        assert self.library is not None
        return SceneObject(self.new_id(), cls, "library", Pose((x, y, z), yaw), velocity,
                           model_params(model, **extra),
                           self.library.materials(model.asset_id, self.rng, lights))

    def random_z(self) -> float:
        return float(self.rng.uniform(self.z_min_m, self.z_max_m))

    def sidewalk_x(self, side: float, inset_m: float, far_inset_m: float,
                   min_width_m: float) -> float:
        """An ``x`` on the sidewalk of ``side`` (+1 / -1), between ``inset_m`` from the
        curb and ``far_inset_m`` from the sidewalk's outer edge."""
        span_m = max(min_width_m, self.street.sidewalk_width_m - far_inset_m)
        return side * (self.half_road_m + self.rng.uniform(inset_m, span_m))


def velocity_m_s(speed_m_s: float, yaw_deg: float) -> tuple[float, float, float]:
    heading_rad = math.radians(yaw_deg)
    return (speed_m_s * math.sin(heading_rad), 0.0, speed_m_s * math.cos(heading_rad))
