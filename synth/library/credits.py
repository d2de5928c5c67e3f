"""The ``CREDITS`` text a dataset ships: the attributions its images need.

CC-BY models must be credited wherever images showing them are published; CC0 models
need no credit but are listed too (courtesy, and so a reader can trace every asset).

>>> from synth.library.manifest import load_manifest
>>> text = credits_text(load_manifest(), ["sh3d/scopia/suv", "sh3d/scopia/suv"])
>>> text.count("SUV"), "Creative Commons Attribution 3.0" in text
(1, True)
>>> credits_text(load_manifest(), []).splitlines()[-1]
'No library models were used: every object is procedural (synth.render.assets).'
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

from rawsight_format.atomic import atomic_write_text

from .manifest import Manifest, load_manifest


def library_asset_ids(scene) -> list[str]:
    """Sorted, distinct library asset ids of a :class:`synth.scene.Scene`'s objects."""
    return sorted({str(o.params["asset_id"]) for o in scene.objects if o.asset == "library"})


def credits_text(manifest: Manifest, asset_ids: Iterable[str]) -> str:
    """Markdown credits for the distinct ``asset_ids`` (each must be in ``manifest``)."""
    ids = sorted(set(asset_ids))
    lines = ["# Credits", "",
             "The synthetic images of this dataset were rendered by rawsight.", ""]
    if not ids:
        none = "No library models were used: every object is procedural (synth.render.assets)."
        return "\n".join([*lines, none]) + "\n"
    specs = [manifest.asset(i) for i in ids]
    needed = [s for s in specs if manifest.licences[s.licence].get("attribution", True)]
    courtesy = [s for s in specs if s not in needed]
    source = (f"They show 3D models from Sweet Home 3D's furniture library (Debian package "
              f"{manifest.package.name} {manifest.package.version}).")
    lines += [source, ""]
    if needed:
        lines += ["## Attribution required (Creative Commons Attribution)", ""]
        lines += [f"- `{s.id}`: {s.attribution}" for s in needed] + [""]
    if courtesy:
        lines += ["## Public domain (CC0; credit not required)", ""]
        lines += [f"- `{s.id}`: {s.attribution}" for s in courtesy] + [""]
    return "\n".join(lines)


CREDITS_NAME = "CREDITS.md"


def write_dataset_credits(folder, metas: Iterable[Mapping], manifest: Manifest | None = None
                          ) -> list[str]:
    """Write ``folder/CREDITS.md`` (atomically) for the items whose ``meta/ID.json`` dicts
    are ``metas``: the distinct ``scene.library_assets`` of all of them. Returns the ids."""
    ids = sorted({str(a) for m in metas for a in (m.get("scene") or {}).get("library_assets", ())})
    manifest = manifest if manifest is not None else load_manifest()
    atomic_write_text(Path(folder) / CREDITS_NAME, credits_text(manifest, ids))
    return ids
