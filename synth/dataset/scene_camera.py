"""Scenes sampled for one sensor, captured by another at the same field of view
(``synth generate --scene-sensor PROFILE``; :mod:`synth.dataset.subset` for the rest of
re-capturing a benchmark's scenes with another sensor).

>>> cam = SceneCamera("nikon-d3200", 23.16, 15.44, 4.8, 3.2)
>>> round(cam.focal_length_scale * 18.0, 3)
3.731
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["SceneCamera"]


@dataclass(frozen=True)
class SceneCamera:
    """Scenes sampled for one sensor (``sampled_*``), captured by another at the same
    horizontal field of view. Sizes in mm; heights follow the output aspect."""

    sampled_profile: str
    sampled_sensor_width_mm: float
    sampled_sensor_height_mm: float
    sensor_width_mm: float
    sensor_height_mm: float

    @property
    def focal_length_scale(self) -> float:
        """Capturing focal length / sampled focal length (the ratio of sensor widths)."""
        return self.sensor_width_mm / self.sampled_sensor_width_mm

    def capture(self, scene):
        """``scene`` (sampled for the ``sampled_*`` sensor) as the capturing camera sees it:
        the same field of view, the capturing sensor's size."""
        return scene.with_camera(
            focal_length_mm=scene.camera.focal_length_mm * self.focal_length_scale,
            sensor_width_mm=self.sensor_width_mm, sensor_height_mm=self.sensor_height_mm)

    def to_dict(self) -> dict[str, Any]:
        return {"sampled_for": self.sampled_profile,
                "sampled_sensor_mm": [self.sampled_sensor_width_mm, self.sampled_sensor_height_mm],
                "sensor_mm": [self.sensor_width_mm, self.sensor_height_mm],
                "focal_length_scale": round(self.focal_length_scale, 9),
                "rule": "same field of view: focal length x capturing / sampled sensor width"}
