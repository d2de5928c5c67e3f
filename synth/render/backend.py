"""What a render backend must do: turn a plain scene and its camera into linear radiance,
an instance-id image and labels.

``synth generate``, ``synth sweep`` and ``synth render`` only call :meth:`RenderBackend.render`
and read the four fields of :class:`RenderOutput`; they type against these protocols, not
against a renderer. :class:`synth.render.renderer.Renderer` (Mitsuba 3) is one backend; a second one
(another path tracer, a rasteriser, a stand-in in the tests) implements the same method
with the same meaning and works with every command.

The contract of ``render(scene, *, width, height, spp, seed)``:

- ``scene``: a :class:`synth.scene.Scene` (plain data; world metres, ``y`` up). The image
  is what ``scene.camera`` (a thin lens of ``focal_length_mm``, ``f_number``,
  ``focus_distance_m`` on a sensor of ``sensor_width_mm``) sees over its
  ``exposure_time_s`` centred on the scene's instant (moving objects blur);
  ``width x height`` pixels cover the whole sensor width, square pixels, origin at the
  top-left corner of the top-left pixel (docs/dataset-format.md);
- ``spp``: Monte Carlo samples per pixel (a backend without sampling may ignore it);
- ``seed``: a non-negative integer (``synth generate`` passes 31-bit seeds,
  :func:`synth.dataset.item.render_seed`); the same scene, size, ``spp`` and ``seed`` give
  the same bytes, whatever the process (``synth generate``'s datasets rely on it);
- returns a :class:`RenderOutput`; bad ``width``, ``height``, ``spp`` or ``seed`` raise
  :class:`synth.errors.InputError`.

>>> import numpy as np
>>> class Flat:  # the smallest backend: a uniform grey sky, nothing labelled
...     def render(self, scene, *, width, height, spp, seed):
...         radiance = np.full((height, width, 3), 0.01, np.float32)
...         return FlatOutput(radiance, np.zeros((height, width), np.uint16), [], {})
>>> from dataclasses import dataclass
>>> @dataclass
... class FlatOutput:
...     radiance: np.ndarray
...     instances: np.ndarray
...     labels: list
...     stats: dict
>>> isinstance(Flat(), RenderBackend)
True
>>> out = Flat().render(None, width=8, height=6, spp=1, seed=0)
>>> isinstance(out, RenderOutput), check_render_output(out, 8, 6) is out
(True, True)
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:
    from ..scene import Scene


@runtime_checkable
class RenderOutput(Protocol):
    """What one render produces.

    - ``radiance``: ``H x W x 3`` float32, linear, finite and >= 0, in
      :data:`synth.units.RADIANCE_UNIT` (W m^-2 sr^-1 nm^-1 averaged over the Rec.709
      R, G, B bands): the sensor model turns it into photons;
    - ``instances``: ``H x W`` uint16, 0 = background (street, sky), else the
      ``SceneObject.id`` seen through the pixel centre;
    - ``labels``: one dict per visible target object, as
      :func:`synth.render.labels.compute_labels` makes them: ``id``, ``class``, ``box``
      ``[x1, y1, x2, y2]`` (pixel edges, x2 / y2 exclusive), ``visible_pixels``,
      ``truncated``, ``occlusion`` (0..1), ``difficult``, ...;
    - ``stats``: a JSON-able dict about the render (``variant``, ``spp``, timings, noise
      floor, ...); the keys in :data:`synth.dataset.item.DETERMINISTIC_STATS` that are present
      go into the dataset's meta files, so they must be functions of the inputs.
    """

    radiance: np.ndarray
    instances: np.ndarray
    labels: list
    stats: dict


@runtime_checkable
class RenderBackend(Protocol):
    """A renderer: see the module docstring for the contract of :meth:`render`."""

    def render(self, scene: Scene, *, width: int, height: int, spp: int,
               seed: int) -> RenderOutput:
        """Render ``scene`` at ``width x height`` pixels with ``spp`` samples per pixel."""
        ...


def check_render_output(output: Any, width: int, height: int,
                        what: str = "the renderer") -> RenderOutput:
    """``output`` if it has the fields and shapes of a :class:`RenderOutput` of
    ``width x height`` pixels, else :class:`synth.errors.InputError` in one sentence
    naming ``what`` and the problem."""
    if not isinstance(output, RenderOutput):
        missing = [name for name in ("radiance", "instances", "labels", "stats")
                   if not hasattr(output, name)]
        raise InputError(f"{what} returned a {type(output).__name__} without "
                         f"{', '.join(missing)}; a render backend returns radiance, "
                         "instances, labels and stats")
    radiance_shape = np.shape(output.radiance)
    if radiance_shape != (height, width, 3):
        raise InputError(f"{what} returned radiance of shape {radiance_shape}, expected "
                         f"{(height, width, 3)}")
    instances_shape = np.shape(output.instances)
    if instances_shape != (height, width):
        raise InputError(f"{what} returned instances of shape {instances_shape}, expected "
                         f"{(height, width)}")
    return output
