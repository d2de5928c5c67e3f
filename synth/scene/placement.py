"""Where objects stand: a rejection sampler for ground spots that are in view, not too
close to fill the frame, and free of every object placed before (oriented footprints).

>>> from synth.scene.data import CameraSpec
>>> cam = CameraSpec(focal_length_mm=35.0, position_m=(0, 1.5, 0), look_at_m=(0, 1.5, 10))
>>> placer = Placer(cam, tries=10, margin=0.05, max_fraction=0.8)
>>> placer.reserve(0.0, 10.0, 1.0, 1.0, 0.0), placer.reserve(0.5, 10.5, 1.0, 1.0, 0.0)
(True, False)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .data import CameraSpec


@dataclass
class Footprint:
    """Oriented rectangle on the ground (x, z in metres; for non-overlap tests)."""

    x: float
    z: float
    half_len: float
    half_wid: float
    yaw_deg: float

    def corners(self) -> np.ndarray:
        """The 4 corners (4 x 2, ``[x, z]``), in order around the rectangle."""
        yaw_rad = math.radians(self.yaw_deg)
        forward = np.array([math.sin(yaw_rad), math.cos(yaw_rad)])
        side = np.array([math.cos(yaw_rad), -math.sin(yaw_rad)])
        centre = np.array([self.x, self.z])
        return np.array([centre + along * self.half_len * forward + across * self.half_wid * side
                         for along, across in ((1, 1), (1, -1), (-1, -1), (-1, 1))])

    def overlaps(self, other: Footprint) -> bool:
        """Separating-axis test of two oriented rectangles."""
        mine, theirs = self.corners(), other.corners()
        for polygon in (mine, theirs):
            for i in range(4):
                edge = polygon[(i + 1) % 4] - polygon[i]
                axis = np.array([-edge[1], edge[0]])
                on_mine, on_theirs = mine @ axis, theirs @ axis
                if on_mine.max() < on_theirs.min() or on_theirs.max() < on_mine.min():
                    return False
        return True


class Placer:
    """Rejection sampler for ground positions that are in view and do not overlap.

    ``tries``: attempts per object; ``margin``: fraction of the frame an object's centre
    keeps from the border; ``max_fraction``: the largest share of the frame's height an
    object may fill (1.25 times that of its width).
    """

    def __init__(self, camera: CameraSpec, tries: int, margin: float, max_fraction: float):
        self.camera = camera
        self.tries = tries
        self.margin = margin
        self.max_fraction = max_fraction
        self.forward = camera.frame()[0]
        #: Optional ``surface(x, z, y, reach_m) -> y or None``: the ground height at a
        #: candidate given the height its object asked for and how far its footprint
        #: reaches from its centre, None where it may not stand (a street layout's cross
        #: street under a sidewalk object; :mod:`synth.scene.context`).
        self.surface: Callable[[float, float, float, float], float | None] | None = None
        self.taken: list[Footprint] = []
        camera_position = np.asarray(camera.position_m)
        # room for the camera
        self.taken.append(Footprint(camera_position[0], camera_position[2], 1.2, 1.2, 0.0))

    def place(self, sample_xz: Callable[[], tuple[float, float]], half_len: float,
              half_wid: float, sample_yaw: Callable[[], float], height_m: float,
              ground_y: Callable[[float], float], distance_m: Sequence[float],
              ) -> tuple[float, float, float, float] | None:
        """A free, in-view ground spot ``(x, y, z, yaw_deg)`` or None.

        ``sample_xz`` draws a candidate ``(x, z)``, ``sample_yaw`` its heading (drawn only
        for candidates in view at an allowed distance ``[min, max]`` from the camera),
        ``ground_y`` gives the ground height at ``x``. Objects whose height (or length)
        would exceed ``max_fraction`` of the frame's height (width) are moved further away.
        """
        camera_position = np.asarray(self.camera.position_m)
        for _ in range(self.tries):
            x, z = sample_xz()
            distance = math.hypot(x - camera_position[0], z - camera_position[2])
            if not distance_m[0] <= distance <= distance_m[1]:
                continue
            y = ground_y(x)
            if self.surface is not None:
                y = self.surface(x, z, y, max(half_len, half_wid))
                if y is None:
                    continue
            centre = np.array([x, y + 0.5 * height_m, z])
            if not self.camera.in_view(centre, self.margin):
                continue
            depth = float((centre - camera_position) @ self.forward)
            focal_mm = self.camera.focal_length_mm
            height_fraction = height_m / depth * focal_mm / self.camera.sensor_height_mm
            width_fraction = (2.0 * max(half_len, half_wid) / depth * focal_mm
                              / self.camera.sensor_width_mm)
            if height_fraction > self.max_fraction \
                    or width_fraction > 1.25 * self.max_fraction:  # fills the frame
                continue
            yaw = sample_yaw()
            footprint = Footprint(x, z, half_len, half_wid, yaw)
            if any(footprint.overlaps(other) for other in self.taken):
                continue
            self.taken.append(footprint)
            return x, y, z, yaw
        return None

    def reserve(self, x: float, z: float, half_len: float, half_wid: float,
                yaw_deg: float) -> bool:
        """Take a given footprint if it is free (True), else leave it (False)."""
        footprint = Footprint(x, z, half_len, half_wid, yaw_deg)
        if any(footprint.overlaps(other) for other in self.taken):
            return False
        self.taken.append(footprint)
        return True
