"""Rendering: a sampled :class:`synth.scene.Scene` -> linear radiance, exact labels, instance ids.

- :mod:`.renderer`: the Mitsuba 3 renderer (``Renderer``), one call per item;
  :mod:`.buffers` (the scene as mesh and emitter buffers), :mod:`.sampling` (sub-frames,
  ``spp`` chunks, denoising), :mod:`.io` (EXR, previews);
- :mod:`.assets`: the parametric meshes; :mod:`.labels`: boxes, visibility and occlusion
  from the instance ids;
- :mod:`.backend`: the ``RenderBackend`` protocol every renderer (and test stand-in)
  follows; :mod:`.determinism` and :mod:`.variant` (the Mitsuba variant and its LLVM).

Below this package: :mod:`synth.scene`; it imports nothing of :mod:`synth.sensor` or
:mod:`synth.dataset` (``tests/test_import_rule.py``). Import the modules themselves:
this file imports nothing, so ``synth.render.backend`` does not load Mitsuba.
"""
