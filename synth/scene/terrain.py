"""Sloped streets (the ``context.slope`` config subsection): a street that climbs or falls
along its length at a constant grade.

The ground height is ``y = grade * z`` (world metres; ``z`` along the street, ``z = 0``
near the camera) under every street surface: road, sidewalks, curbs, markings, the cross
street and the ground beyond (:func:`synth.render.street_layout.street_mesh` shears the
flat street mesh by it, which maps each flat surface onto the sloped one exactly). A scene
is sampled flat and then lifted onto the slope by :func:`apply_slope` (the last draw of
the sampler, so a sloped scene is its flat scene on a slope):

- every object's ground contact is raised to the surface height at its ``(x, z)``;
- vehicles on the road (cars, bicycles, riders, library trucks, buses and motorbikes:
  objects standing on the road that are not pedestrians) and bicycles parked on the
  sidewalks or at racks are tilted about their contact point so that their up axis is
  the surface normal (pitched by the grade along their heading, rolled by its cross-fall
  when they are not quite along the street): all their wheels touch the ground; moving
  ones climb with it (``v_y = grade * v_z``); pedestrians, furniture, trees and lamps
  stay upright;
- buildings stand at the height of their centre on a plinth that reaches the sidewalk at
  their downhill end (``params["plinth_m"]``, material ``plinth``: the facade's);
- spot lights are raised with their owners (headlights turned with the car's pitch);
- the camera is raised to the surface under it; a car-mounted camera pitches with the
  road, a handheld one (a person on the sidewalk) stays level.

Labels are unaffected in kind: boxes still come from the id render.

>>> import math
>>> round(pitch_deg(0.1, 0.0), 4), round(pitch_deg(0.1, 180.0), 4), round(pitch_deg(0.1, 90.0), 4)
(5.7106, -5.7106, 0.0)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from .data import CameraSpec, Material, Pose, SceneObject, SpotLight, Street

#: Extra depth (m) of a building's plinth below the sidewalk at its downhill end.
PLINTH_MARGIN_M = 0.05


def sample_grade(rng: np.random.Generator, slope_cfg: Mapping) -> float | None:
    """A grade (rise per metre along ``+z``) with probability ``slope_cfg["probability"]``,
    else None (one uniform draw, then the grade when the street is sloped)."""
    if rng.uniform() >= slope_cfg["probability"]:
        return None
    lo, hi = slope_cfg["grade"]
    return round(float(rng.uniform(lo, hi)), 6)


def street_grade(street: Street) -> float:
    """The street's grade (0 for a flat street)."""
    return float(street.layout.get("grade", 0.0)) if street.layout else 0.0


def surface_height_m(street: Street, z: float) -> float:
    """Height (m) of the street's surfaces at ``z`` above their flat height."""
    return street_grade(street) * float(z)


def surface_tilt_deg(grade: float, yaw_deg: float) -> tuple[float, float]:
    """``(pitch, roll)`` (deg; nose up, left side up) that stand a vehicle heading
    ``yaw_deg`` flat on a street of ``grade``: its up axis along the surface normal, its
    heading in the surface (:func:`synth.render.assets.pose_rotation` composes them)."""
    a = math.radians(yaw_deg)
    forward = np.array([math.sin(a), grade * math.cos(a), math.cos(a)])
    forward /= np.linalg.norm(forward)
    normal = np.array([0.0, 1.0, -grade]) / math.hypot(1.0, grade)
    left = np.cross(normal, forward)
    unturn = np.array([[math.cos(a), 0.0, -math.sin(a)], [0.0, 1.0, 0.0],
                       [math.sin(a), 0.0, math.cos(a)]])  # rot_y(-yaw)
    f_local, x_local = unturn @ forward, unturn @ left
    pitch = math.asin(float(np.clip(f_local[1], -1.0, 1.0)))
    roll = math.atan2(float(x_local[1]) / math.cos(pitch), float(x_local[0]))
    return math.degrees(pitch), math.degrees(roll)


def pitch_deg(grade: float, yaw_deg: float) -> float:
    """Nose-up pitch (deg) of a vehicle heading ``yaw_deg`` on a street of ``grade``."""
    return surface_tilt_deg(grade, yaw_deg)[0]


def tilt_matrix(yaw_deg: float, pitch_deg_: float, roll_deg: float) -> np.ndarray:
    """World rotation (3 x 3) that tilts an object of heading ``yaw_deg`` by its pitch and
    roll: ``rot_y(yaw) @ rot_x(-pitch) @ rot_z(roll) @ rot_y(-yaw)``."""
    a, p, r = (math.radians(v) for v in (yaw_deg, pitch_deg_, roll_deg))
    ry = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
    rx = np.array([[1, 0, 0], [0, math.cos(p), math.sin(p)], [0, -math.sin(p), math.cos(p)]])
    rz = np.array([[math.cos(r), -math.sin(r), 0], [math.sin(r), math.cos(r), 0], [0, 0, 1]])
    return ry @ rx @ rz @ ry.T


def _tilted(obj: SceneObject, street: Street) -> bool:
    """Whether an object stands tilted onto the slope: a vehicle on the road (at road
    level, inside the curbs, not a pedestrian; a rider sits on its bicycle) or a bicycle
    anywhere (parked on a sidewalk or at a rack, both wheels on the ground)."""
    if obj.cls == "bicycle" or obj.asset == "bicycle":
        return True
    x, y, _ = obj.pose.position_m
    pedestrian = (obj.cls == "person" or obj.asset == "person") and obj.rides is None
    return abs(y) < 1e-9 and abs(x) < street.road_width_m / 2 and not pedestrian \
        and obj.asset not in ("building", "furniture", "street_lamp")


def _lift_object(obj: SceneObject, street: Street, grade: float) -> SceneObject:
    x, y, z = obj.pose.position_m
    pose = Pose((x, y + grade * z, z), obj.pose.yaw_deg)
    velocity = obj.velocity_m_s
    if _tilted(obj, street):
        pitch, roll = surface_tilt_deg(grade, obj.pose.yaw_deg)
        pose = dataclasses.replace(pose, pitch_deg=pitch, roll_deg=roll)
        velocity = (velocity[0], grade * velocity[2], velocity[2])
    elif abs(velocity[2]) > 0.0:  # walking along the sloped sidewalk
        velocity = (velocity[0], grade * velocity[2], velocity[2])
    if obj.asset != "building":
        return dataclasses.replace(obj, pose=pose, velocity_m_s=velocity)
    plinth_m = abs(grade) * obj.params["width_m"] / 2 + PLINTH_MARGIN_M
    facade = obj.materials["facade"]
    return dataclasses.replace(obj, pose=pose, params={**obj.params, "plinth_m": plinth_m},
                               materials={**obj.materials,
                                          "plinth": Material(facade.kind, facade.color)})


def _lift_spot(spot: SpotLight, grade: float, pitched: Mapping[int, SceneObject]) -> SpotLight:
    x, y, z = spot.position_m
    direction = spot.direction
    owner = pitched.get(spot.owner_id) if spot.owner_id is not None else None
    if owner is not None:
        rot = tilt_matrix(owner.pose.yaw_deg, owner.pose.pitch_deg, owner.pose.roll_deg)
        direction = tuple(float(v) for v in rot @ np.asarray(direction, np.float64))
    return dataclasses.replace(spot, position_m=(x, y + grade * z, z), direction=direction)


def _lift_camera(camera: CameraSpec, grade: float) -> CameraSpec:
    p, at = camera.position_m, camera.look_at_m
    rise_m = grade * p[2]
    at_rise_m = grade * at[2] if camera.mode == "car_mounted" else rise_m
    return dataclasses.replace(camera, position_m=(p[0], p[1] + rise_m, p[2]),
                               look_at_m=(at[0], at[1] + at_rise_m, at[2]))


def apply_slope(objects: tuple, spots: tuple, camera: CameraSpec, street: Street,
                grade: float) -> tuple[tuple, tuple, CameraSpec, Street]:
    """``(objects, spots, camera, street)`` of a flat scene lifted onto a street of
    ``grade`` (see the module docstring); the street records it as ``layout["grade"]``."""
    lifted = tuple(_lift_object(o, street, grade) for o in objects)
    pitched = {o.id: o for o in lifted if o.pose.pitch_deg != 0.0}
    spots = tuple(_lift_spot(s, grade, pitched) for s in spots)
    street = dataclasses.replace(street, layout={**street.layout, "grade": float(grade)})
    return lifted, spots, _lift_camera(camera, grade), street
