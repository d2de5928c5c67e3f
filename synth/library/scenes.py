"""The asset library as the scene sampler's model source (:class:`synth.scene.mix.ModelSource`).

:func:`scene_library` is what every caller of :func:`synth.scene.sample_scene` passes as
``library``: None for a procedural config (no ``assets`` section, or every share 0), else
a :class:`SceneLibrary` over the committed manifest, after checking that the library is
installed and current; a config that asks for library objects on a machine without them
is refused in one sentence, before anything is written (so a seed never gives another
scene on another machine).

Slots (``assets.library_share`` and ``assets.vehicles``) and the manifest classes that fill
them: :data:`SLOT_CLASSES`.

>>> from synth.scene import validate_config
>>> scene_library(validate_config({}), "bench.yaml") is None
True
>>> lib = SceneLibrary(load_manifest())
>>> [m.asset_id for m in lib.models("bicycle")]
['sh3d/blendswap-cc-by/bike', 'sh3d/scopia/bicycle']
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..scene.config import DEFAULT_CONFIG_PATH, library_requested
from ..scene.data import Material
from ..scene.mix import LibraryModel
from .cache import library_dir, library_status
from .manifest import Manifest, load_manifest
from .objects import library_materials

#: Manifest classes per sampler slot (street lamps stay procedural: theirs emit light).
SLOT_CLASSES: dict[str, tuple[str, ...]] = {
    "car": ("car",),
    "person": ("person",),
    "bicycle": ("bicycle",),
    "prop": ("bench", "bin", "hydrant", "mailbox", "railing", "fence", "planter", "rock",
             "cone"),
    "vegetation": ("tree", "hedge"),
    "vehicle": ("truck", "bus", "motorbike"),
}


class SceneLibrary:
    """The manifest's models per slot (manifest order) and their materials."""

    def __init__(self, manifest: Manifest):
        self.manifest = manifest
        self._models = {slot: tuple(LibraryModel(a.id, a.size_m) for a in manifest.assets
                                    if a.cls in classes)
                        for slot, classes in SLOT_CLASSES.items()}

    def models(self, slot: str) -> tuple[LibraryModel, ...]:
        return self._models.get(slot, ())

    def materials(self, asset_id: str, rng: np.random.Generator,
                  lights: tuple | None = None) -> dict[str, Material]:
        return library_materials(self.manifest.asset(asset_id), rng, lights)


def scene_library(config: Mapping, source: str, root: str | os.PathLike | None = None,
                  manifest: Manifest | None = None) -> SceneLibrary | None:
    """The model source for ``config`` (validated), or None when it is procedural.

    Raises :class:`InputError` naming ``source`` when the config asks for library objects
    and the library folder (``root``, else :func:`synth.library.cache.library_dir`) holds
    no current library.
    """
    if not library_requested(config):
        return None
    manifest = manifest if manifest is not None else load_manifest()
    folder = library_dir(root)
    status = library_status(folder, manifest)
    if not status["current"]:
        what = "an out-of-date asset library" if status["installed"] else "no asset library"
        raise InputError(f"{source} asks for library objects (its assets section) but "
                         f"{folder} holds {what}; run 'synth assets install' (or use a "
                         "config without an assets section for procedural scenes)")
    return SceneLibrary(manifest)


#: The scene config used without ``--config`` when the asset library is installed.
LIBRARY_CONFIG_PATH = DEFAULT_CONFIG_PATH.parent / "street-library.yaml"


def default_scene_config(root: str | os.PathLike | None = None,
                         manifest: Manifest | None = None) -> tuple[Path, bool]:
    """The scene config ``synth generate`` / ``sweep`` / ``render`` use without
    ``--config``: ``(scenes/street-library.yaml, True)`` when the library folder (``root``,
    else :func:`synth.library.cache.library_dir`) holds a current asset library, else
    ``(scenes/street.yaml, False)`` (procedural). An unreadable library counts as none."""
    try:
        manifest = manifest if manifest is not None else load_manifest()
        current = bool(library_status(library_dir(root), manifest)["current"])
    except (InputError, OSError, ValueError):
        current = False
    if current and LIBRARY_CONFIG_PATH.is_file():
        return LIBRARY_CONFIG_PATH, True
    return DEFAULT_CONFIG_PATH, False


def shown_path(path: Path) -> str:
    """``path`` relative to the working folder when it lies inside it (what a manifest
    records: ``scenes/street-library.yaml`` from the repository), else absolute."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def default_config_note(path: Path, library: bool) -> str:
    """The one line a command prints when it chose its scene config itself."""
    if library:
        return f"scene config: {shown_path(path)} (the asset library is installed; --config picks another)"
    return (f"scene config: {shown_path(path)}, procedural (no current asset library; "
            "'synth assets install' adds it, and then scenes/street-library.yaml is the default)")


def asset_line(scene) -> str:
    """One line saying which assets a sampled scene uses (``synth render``)."""
    ids = sorted({str(o.params["asset_id"]) for o in scene.objects if o.asset == "library"})
    n = sum(1 for o in scene.objects if o.asset == "library")
    if not ids:
        return "assets: procedural only"
    return f"assets: {n} library object(s) of {len(ids)} model(s) ({', '.join(ids)})"
