"""Where the installed asset library lives and how its meshes are stored and loaded.

The library folder is ``$RAWSIGHT_ASSETS_DIR`` when set, else ``~/.cache/rawsight/assets``
(:func:`library_dir`). It holds ``index.json`` (what was installed: package, its sha256,
the manifest's digest, the asset ids and their files; written last, so a folder without it
is not an installed library) and one folder per asset with ``mesh.npz`` (per part ``i``:
``vertices_i`` N x 3 float32 metres, ``faces_i`` M x 3 int32, ``normals_i`` N x 3 float32,
``uv_i`` N x 2 float32 when textured; ``parts`` the part names in order, ``textures`` each
part's texture file or "") and the textures as PNG.

>>> import tempfile, numpy as np
>>> from synth.library.meshes import AssetPart
>>> d = Path(tempfile.mkdtemp())
>>> p = AssetPart(np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.int32),
...               np.zeros((3, 3), np.float32), None, "glass")
>>> _ = save_asset(d / "a", {"glass": p}, {})
>>> load_parts(d / "a")["glass"].faces.tolist()
[[0, 1, 2]]
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from rawsight_format.atomic import atomic_path, atomic_write_bytes, atomic_write_text

from ..errors import InputError
from .manifest import Manifest
from .meshes import AssetPart

ENV_VAR = "RAWSIGHT_ASSETS_DIR"
INDEX_NAME = "index.json"
MESH_NAME = "mesh.npz"


def library_dir(explicit: str | os.PathLike | None = None) -> Path:
    """The library folder: ``explicit``, else ``$RAWSIGHT_ASSETS_DIR``, else
    ``~/.cache/rawsight/assets``."""
    if explicit:
        return Path(explicit)
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env)
    return Path.home() / ".cache" / "rawsight" / "assets"


def asset_folder(root: Path, asset_id: str) -> Path:
    """The folder of one asset under ``root`` (ids are checked by the manifest: no '..')."""
    return root.joinpath(*asset_id.split("/"))


def save_asset(folder: Path, parts: Mapping[str, AssetPart], images: Mapping[str, object]
               ) -> list[str]:
    """Write one asset's ``mesh.npz`` and texture PNGs (each to a temporary name, then
    renamed). Returns the files written, relative to ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, np.ndarray] = {}
    names = list(parts)
    written = []
    for i, name in enumerate(names):
        p = parts[name]
        arrays[f"vertices_{i}"] = p.vertices.astype(np.float32)
        arrays[f"faces_{i}"] = p.faces.astype(np.int32)
        arrays[f"normals_{i}"] = p.normals.astype(np.float32)
        if p.uv is not None:
            arrays[f"uv_{i}"] = p.uv.astype(np.float32)
        if p.texture is not None and p.texture in images:
            with atomic_path(folder / p.texture, suffix=".tmp.png") as tmp:
                images[p.texture].convert("RGBA").save(tmp, format="PNG")
            written.append(p.texture)
    arrays["parts"] = np.array(names)
    arrays["textures"] = np.array([parts[n].texture or "" for n in names])
    buf = io.BytesIO()
    np.savez(buf, **arrays)  # uncompressed: loads fastest
    atomic_write_bytes(folder / MESH_NAME, buf.getvalue())
    return [MESH_NAME, *written]


def load_parts(folder: Path) -> dict[str, AssetPart]:
    """One cached asset's parts (see the module docstring); textures stay as file names
    (``folder / part.texture``)."""
    path = folder / MESH_NAME
    try:
        with np.load(path, allow_pickle=False) as z:
            names = [str(n) for n in z["parts"]]
            textures = [str(t) for t in z["textures"]]
            out = {}
            for i, name in enumerate(names):
                uv = z[f"uv_{i}"] if f"uv_{i}" in z.files else None
                out[name] = AssetPart(z[f"vertices_{i}"], z[f"faces_{i}"], z[f"normals_{i}"],
                                      uv, name, textures[i] or None)
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"{path}: not a readable cached asset ({type(exc).__name__}: {exc}); "
                         "run 'synth assets install' again")
    return out


def read_index(root: Path) -> dict | None:
    """The library's ``index.json``, or None when there is none (not installed)."""
    path = root / INDEX_NAME
    if not path.is_file():
        return None
    try:
        index = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: unreadable ({exc}); run 'synth assets install' again")
    if not isinstance(index, dict) or not isinstance(index.get("assets"), dict):
        raise InputError(f"{path}: not a library index; run 'synth assets install' again")
    return index


def write_index(root: Path, index: Mapping) -> None:
    atomic_write_text(root / INDEX_NAME, json.dumps(index, indent=1, sort_keys=True) + "\n")


def is_current(root: Path, manifest: Manifest) -> bool:
    """Whether ``root`` holds exactly what ``manifest`` asks for (same package hash, same
    manifest digest, every asset's files present)."""
    index = read_index(root)
    if index is None or index.get("manifest_digest") != manifest.digest \
            or index.get("package_sha256") != manifest.package.sha256:
        return False
    for a in manifest.assets:
        files = index["assets"].get(a.id, {}).get("files", [])
        if not files or not all((asset_folder(root, a.id) / f).is_file() for f in files):
            return False
    return True


def library_status(root: Path, manifest: Manifest) -> dict:
    """What the library folder offers: ``{"installed": bool, "current": bool, "dir": str,
    "counts": {class: n}}`` (counts of the installed assets the manifest names)."""
    index = read_index(root)
    if index is None:
        return {"installed": False, "current": False, "dir": str(root), "counts": {}}
    counts: dict[str, int] = {}
    for a in manifest.assets:
        if a.id in index["assets"]:
            counts[a.cls] = counts.get(a.cls, 0) + 1
    return {"installed": True, "current": is_current(root, manifest), "dir": str(root),
            "counts": counts, "package": f"{index.get('package')} {index.get('version')}"}


def load_asset(root: Path, asset_id: str) -> dict[str, AssetPart]:
    """The parts of an installed asset, in the asset frame (:mod:`synth.library`).

    Raises :class:`InputError` when the library has no such asset.
    """
    index = read_index(root)
    if index is None:
        raise InputError(f"no asset library in {root}; run 'synth assets install'")
    if asset_id not in index["assets"]:
        raise InputError(f"the asset library in {root} has no asset {asset_id!r}")
    return load_parts(asset_folder(root, asset_id))
