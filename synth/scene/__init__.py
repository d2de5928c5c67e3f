"""Street scenes: the config schema, the plain scene data and the seeded sampler.

- :mod:`synth.scene.config`: the scene config's schema, defaults, validation and loading
  (:func:`load_scene_config`, :func:`validate_config`);
- :mod:`synth.scene.data`: a :class:`Scene` as plain, JSON-able data (objects, street,
  lighting, camera; no Mitsuba), what a render backend (:class:`synth.render.backend.RenderBackend`)
  reads;
- :mod:`synth.scene.sampler`: :func:`sample_scene`, which draws a scene from a config with
  ONE seeded ``numpy.random.Generator`` (helped by :mod:`synth.scene.objects`, each
  object's shape and materials, :mod:`synth.scene.placement`, where objects stand,
  :mod:`synth.scene.builder` and :mod:`synth.scene.distractors`, and
  :mod:`synth.scene.mix`, the mix of library models and procedural objects per slot).

This package re-exports their public names, so ``from synth.scene import Scene,
sample_scene`` works.

>>> import numpy as np
>>> cfg = load_scene_config()
>>> a = sample_scene(cfg, np.random.default_rng(7), seed=7)
>>> b = sample_scene(cfg, np.random.default_rng(7), seed=7)
>>> a == b and Scene.from_dict(a.to_dict()) == a
True
"""

from __future__ import annotations

from ..units import K_LUMINANCE
from .config import (
                     DEFAULT_CONFIG_PATH,
                     OWN_SECTIONS,
                     SCHEMA,
                     default_config,
                     load_scene_config,
                     validate_config,
)
from .data import (
                     CAMERA_MODES,
                     CAR_STYLES,
                     CLASSES,
                     LIGHTING_KINDS,
                     MATERIAL_KINDS,
                     CameraSpec,
                     Lighting,
                     Material,
                     Pose,
                     Scene,
                     SceneObject,
                     SpotLight,
                     Street,
                     make_daylight,
                     make_street,
)
from .objects import srgb_to_linear
from .sampler import sample_scene

__all__ = [
    "CAMERA_MODES",
    "CAR_STYLES",
    "CLASSES",
    "DEFAULT_CONFIG_PATH",
    "K_LUMINANCE",
    "LIGHTING_KINDS",
    "MATERIAL_KINDS",
    "OWN_SECTIONS",
    "SCHEMA",
    "CameraSpec",
    "Lighting",
    "Material",
    "Pose",
    "Scene",
    "SceneObject",
    "SpotLight",
    "Street",
    "default_config",
    "load_scene_config",
    "make_daylight",
    "make_street",
    "sample_scene",
    "srgb_to_linear",
    "validate_config",
]
