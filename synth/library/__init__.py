"""A real asset library: Sweet Home 3D's furniture models (Debian's ``sweethome3d-furniture``).

- :mod:`synth.library.manifest`: the committed manifest (``scenes/assets/sweethome3d.yaml``):
  which models are used, their class, licence, author, scale and part -> material map;
- :mod:`synth.library.catalog`: the package's own data (``PluginFurnitureCatalog.properties``
  and the models' ``.mtl`` files) parsed into plain dicts;
- :mod:`synth.library.meshes`: one model's OBJ + MTL + textures (a folder of a ``.sh3f`` zip)
  to plain arrays, normalised to the asset frame;
- :mod:`synth.library.cache`: where the installed library lives (``RAWSIGHT_ASSETS_DIR``)
  and how its meshes are saved and loaded (``.npz`` + PNG);
- :mod:`synth.library.install`: ``synth assets install``: fetch the pinned package with
  apt, check its hash, extract what the manifest uses, fill the cache.

The asset frame (every loaded asset): metres, ``+y`` up, standing on ``y = 0`` (its lowest
vertex), centred on its bounding box in ``x`` and ``z``, its front towards ``+z`` (a car's
bonnet, a person's face), which is the procedural assets' frame (:mod:`synth.render.assets`).
"""
