"""``synth assets install``: the pinned Debian package -> the asset library folder.

1. The ``.deb`` (``manifest.package``): a file given with ``--deb``, else ``apt-get download
   NAME=VERSION`` into a temporary folder (no root needed when apt's lists are there;
   as root, ``apt-get update`` is run once if the download fails).
2. Its sha256 must equal the manifest's.
3. Only the ``.sh3f`` archives the manifest uses are read from the package (a ``.deb`` is an
   ``ar`` archive holding ``data.tar.*``), and from them only the manifest's models.
4. Each model: read (:func:`synth.library.meshes.read_obj`), checked against the manifest
   (its materials are the manifest's parts, its extent is ``mesh_extent``), moved to the
   asset frame and saved (:func:`synth.library.cache.save_asset`).
5. ``index.json`` is written last. A second run finds it current and returns at once.
"""

from __future__ import annotations

import hashlib
import io
import os
import shutil
import subprocess
import tarfile
import tempfile
import time
import zipfile
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from ..errors import InputError
from .cache import asset_folder, is_current, save_asset, write_index
from .manifest import AssetSpec, Manifest, PackageSpec
from .meshes import read_obj, to_asset_frame

DATA_PREFIX = "usr/share/sweethome3d/furniture/"
EXTENT_RTOL = 1e-3  # model extent vs the manifest's mesh_extent (a different model fails)


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def fetch_deb(package: PackageSpec, folder: Path, log: Callable[[str], None] = print) -> Path:
    """``apt-get download`` the pinned package into ``folder``; returns the ``.deb``.

    Raises :class:`InputError` (one sentence) when apt is missing or the download fails.
    """
    if shutil.which("apt-get") is None:
        raise InputError("apt-get is not available: cannot fetch the asset package "
                         f"{package.name} {package.version} (give a .deb with --deb)")
    cmd = ["apt-get", "download", "-qq", f"{package.name}={package.version}"]
    log(f"downloading {package.name} {package.version} with apt-get")
    ok = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, check=False)
    if ok.returncode != 0 and hasattr(os, "geteuid") and os.geteuid() == 0:
        subprocess.run(["apt-get", "update", "-qq"], capture_output=True, text=True, check=False)
        ok = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, check=False)
    deb = folder / package.deb
    if ok.returncode != 0 or not deb.is_file():
        last = (ok.stderr or ok.stdout or "").strip().splitlines()[-1:] or ["no output"]
        raise InputError(f"apt-get download {package.name}={package.version} failed: {last[0]}")
    return deb


def check_hash(deb: Path, package: PackageSpec) -> None:
    got = sha256_of(deb)
    if got != package.sha256:
        raise InputError(f"{deb}: sha256 {got} is not the pinned {package.sha256} of "
                         f"{package.name} {package.version}")


def deb_members(deb: Path, wanted: Iterable[str], out_dir: Path) -> dict[str, Path]:
    """Extract the files ``DATA_PREFIX + name`` for each name in ``wanted`` from the
    ``.deb``'s data archive into ``out_dir``; returns name -> extracted path."""
    wanted = set(wanted)
    found: dict[str, Path] = {}
    try:
        with open(deb, "rb") as fh:
            if fh.read(8) != b"!<arch>\n":
                raise InputError(f"{deb}: not a Debian package (no ar header)")
            while len(found) < len(wanted):
                header = fh.read(60)
                if len(header) < 60:
                    break
                name = header[:16].decode("ascii", "replace").strip().rstrip("/")
                size = int(header[48:58].decode("ascii").strip())
                start = fh.tell()
                if name.startswith("data.tar"):
                    _extract_from_tar(io.BufferedReader(_Window(fh, size)), wanted, out_dir, found)
                fh.seek(start + size + (size & 1))
    except (OSError, ValueError, tarfile.TarError) as exc:
        raise InputError(f"{deb}: cannot read the package ({type(exc).__name__}: {exc})")
    missing = sorted(wanted - set(found))
    if missing:
        raise InputError(f"{deb}: the package holds no {', '.join(missing)}")
    return found


class _Window(io.RawIOBase):
    """``size`` bytes of ``fh`` from its current position, as a readable stream."""

    def __init__(self, fh, size: int):
        self.fh, self.left = fh, size

    def readable(self) -> bool:
        return True

    def readinto(self, b) -> int:
        data = self.fh.read(min(len(b), self.left))
        self.left -= len(data)
        b[:len(data)] = data
        return len(data)


def _extract_from_tar(stream, wanted: set, out_dir: Path, found: dict) -> None:
    with tarfile.open(fileobj=stream, mode="r|*") as tar:
        for member in tar:
            name = member.name.removeprefix("./")
            if not member.isfile() or not name.startswith(DATA_PREFIX):
                continue
            short = name[len(DATA_PREFIX):]
            if short in wanted:
                target = out_dir / short  # a plain file name (checked by the manifest)
                with tar.extractfile(member) as src, open(target, "wb") as dst:
                    shutil.copyfileobj(src, dst)
                found[short] = target


def model_files(archive: zipfile.ZipFile, model: str, where: str) -> dict[str, bytes]:
    """The files of the model's folder in a ``.sh3f`` zip, by name within the folder."""
    folder = model.rsplit("/", 1)[0] + "/"
    files = {n[len(folder):]: archive.read(n) for n in archive.namelist()
             if n.startswith(folder) and not n.endswith("/") and "/" not in n[len(folder):]}
    if not files:
        raise InputError(f"{where}: no folder {folder!r} in the archive")
    return files


def build_asset(spec: AssetSpec, files: dict[str, bytes], where: str):
    """One model in the asset frame, checked against its manifest entry."""
    parts, images = read_obj(files, spec.model.rsplit("/", 1)[1], where)
    if set(parts) != set(spec.parts):
        raise InputError(f"{where}: materials {sorted(parts)} are not the manifest's parts "
                         f"{sorted(spec.parts)}")
    moved, extent = to_asset_frame(parts, spec.size_m, spec.rotation)
    if not np.allclose(extent, spec.mesh_extent, rtol=EXTENT_RTOL):
        raise InputError(f"{where}: extent {extent.round(3).tolist()} is not the manifest's "
                         f"{list(spec.mesh_extent)}")
    return moved, images


def install(manifest: Manifest, root: Path, *, deb: Path | None = None, force: bool = False,
            log: Callable[[str], None] = print) -> dict:
    """Install the manifest's assets into ``root`` (see the module docstring). Returns
    ``{"status": "current" | "installed", "assets": n, "seconds": s}``."""
    t0 = time.perf_counter()
    if not force and is_current(root, manifest):
        return {"status": "current", "assets": len(manifest.assets),
                "seconds": time.perf_counter() - t0}
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".install-", dir=root) as tmp:
        tmp_dir = Path(tmp)
        deb_path = Path(deb) if deb is not None else fetch_deb(manifest.package, tmp_dir, log)
        check_hash(deb_path, manifest.package)
        archives = deb_members(deb_path, {a.archive for a in manifest.assets}, tmp_dir)
        index_assets = {}
        for name, path in sorted(archives.items()):
            with zipfile.ZipFile(path) as z:
                for spec in (a for a in manifest.assets if a.archive == name):
                    where = f"{manifest.package.deb}: {name}: {spec.model}"
                    parts, images = build_asset(spec, model_files(z, spec.model, where), where)
                    files = save_asset(asset_folder(root, spec.id), parts, images)
                    index_assets[spec.id] = {"class": spec.cls, "files": files}
            log(f"  {name}: {sum(a.archive == name for a in manifest.assets)} assets")
    write_index(root, {
        "package": manifest.package.name, "version": manifest.package.version,
        "package_sha256": manifest.package.sha256, "manifest_digest": manifest.digest,
        "assets": index_assets,
    })
    return {"status": "installed", "assets": len(index_assets),
            "seconds": time.perf_counter() - t0}
