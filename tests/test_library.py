"""The asset library (synth.library): catalog and OBJ parsing, the asset frame, the install
from a .deb, the cache; on a tiny .sh3f-shaped zip made here, and on the real library when
it is installed (under CI=true, `make test`'s setup has installed it, so it must be there)."""

from __future__ import annotations

import hashlib
import io
import os
import tarfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml

from synth.errors import InputError
from synth.library.cache import library_dir, library_status, load_asset
from synth.library.catalog import catalog_items, parse_mtl, parse_properties
from synth.library.install import install
from synth.library.manifest import load_manifest
from synth.library.meshes import read_obj, to_asset_frame

# A 2 x 1 x 4 (model units) box, off centre and below y = 0: the bottom half "paint", the top face "glass" with UVs.
BOX_OBJ = """mtllib box.mtl
v 4 -3 -1
v 6 -3 -1
v 6 -3 3
v 4 -3 3
v 4 -2 -1
v 6 -2 -1
v 6 -2 3
v 4 -2 3
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 1 0
usemtl paint
f 1 2 3
f 1 3 4
f 1 5 6
f 1 6 2
f 2 6 7
f 2 7 3
f 3 7 8
f 3 8 4
f 4 8 5
f 4 5 1
usemtl glass
f 5/1/1 8/4/1 7/3/1
f 5/1/1 7/3/1 6/2/1
"""
BOX_MTL = """newmtl paint
Kd 0.6 0.1 0.1
Ns 90
newmtl glass
Kd 1 1 1
d 0.4
map_Kd tex.png
"""
CATALOG = "id#1=Tiny#box\\\nwithcontinuation\nname#1=Box \\u00e9\nmodel#1=/tiny/box/box.obj\n" \
          "width#1=50\ndepth#1=100\nheight#1=25\ncreator#1=Test\n"


def _png() -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (4, 4), (10, 200, 30)).save(buf, format="PNG")
    return buf.getvalue()


def _box_files() -> dict[str, bytes]:
    return {"box.obj": BOX_OBJ.encode(), "box.mtl": BOX_MTL.encode(), "tex.png": _png()}


def _sh3f() -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("PluginFurnitureCatalog.properties", CATALOG)
        for name, data in _box_files().items():
            z.writestr(f"tiny/box/{name}", data)
    return buf.getvalue()


def _deb(path: Path, sh3f: bytes) -> Path:
    """A minimal Debian package (ar archive with data.tar.xz) holding Tiny.sh3f."""
    tar_buf = io.BytesIO()
    with tarfile.open(fileobj=tar_buf, mode="w:xz") as tar:
        info = tarfile.TarInfo("./usr/share/sweethome3d/furniture/Tiny.sh3f")
        info.size = len(sh3f)
        tar.addfile(info, io.BytesIO(sh3f))
    members = [("debian-binary", b"2.0\n"), ("data.tar.xz", tar_buf.getvalue())]
    out = bytearray(b"!<arch>\n")
    for name, data in members:
        out += f"{name + '/':<16}{0:<12}{0:<6}{0:<6}{100644:<8}{len(data):<10}`\n".encode()
        out += data + (b"\n" if len(data) % 2 else b"")
    path.write_bytes(bytes(out))
    return path


def _manifest(path: Path, deb: Path, **change) -> Path:
    asset = {
        "id": "sh3d/tiny/box", "name": "Box", "class": "car", "kind": "sedan",
        "archive": "Tiny.sh3f", "model": "tiny/box/box.obj", "catalog_id": "Tiny#box",
        "creator": "Test", "licence": "CC0-1.0", "attribution": "Box by Test",
        "size_m": [0.5, 0.25, 1.0], "rotation": None, "mesh_extent": [2.0, 1.0, 4.0],
        "faces": 12,
        "parts": {"paint": {"role": "body", "kind": "paint", "color": [0.6, 0.1, 0.1]},
                  "glass": {"role": "glass", "kind": "glass", "color": [1, 1, 1],
                            "texture": True}},
    }
    asset.update(change)
    doc = {"package": {"name": "tiny", "version": "1", "deb": deb.name,
                       "sha256": hashlib.sha256(deb.read_bytes()).hexdigest()},
           "licences": {"CC0-1.0": {"name": "CC0", "url": "x"}}, "assets": [asset]}
    path.write_text(yaml.safe_dump(doc))
    return path


def test_catalog_and_mtl_parsing():
    items = catalog_items(parse_properties(CATALOG))
    assert list(items) == ["Tiny#boxwithcontinuation"]
    item = items["Tiny#boxwithcontinuation"]
    assert item["name"] == "Box \u00e9" and item["width"] == "50"
    mats = parse_mtl(BOX_MTL)
    assert mats["glass"]["d"] == 0.4 and mats["glass"]["map_Kd"] == "tex.png"
    assert mats["paint"]["Kd"] == [0.6, 0.1, 0.1] and mats["paint"]["map_Kd"] is None
    with pytest.raises(InputError, match="expected 3 numbers"):
        parse_mtl("newmtl a\nKd 0.5 x 1\n", "a.mtl")


def test_read_obj_and_asset_frame():
    parts, images = read_obj(_box_files(), "box.obj", "tiny")
    assert sorted(parts) == ["glass", "paint"]
    assert len(parts["paint"].faces) == 10 and len(parts["glass"].faces) == 2
    assert parts["glass"].uv is not None and parts["glass"].texture in images
    assert parts["paint"].uv is None and parts["paint"].texture is None
    moved, extent = to_asset_frame(parts, size_m=(0.5, 0.25, 1.0))
    np.testing.assert_allclose(extent, [2.0, 1.0, 4.0])
    v = np.concatenate([p.vertices for p in moved.values()])
    np.testing.assert_allclose(v.min(axis=0), [-0.25, 0.0, -0.5], atol=1e-6)
    np.testing.assert_allclose(v.max(axis=0), [0.25, 0.25, 0.5], atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(moved["paint"].normals, axis=1), 1.0, atol=1e-5)
    # A half turn about y (a catalog modelRotation) swaps front and back.
    turned, _ = to_asset_frame(parts, (0.5, 0.25, 1.0), rotation=(-1, 0, 0, 0, 1, 0, 0, 0, -1))
    np.testing.assert_allclose(turned["glass"].vertices[:, 0], -moved["glass"].vertices[:, 0],
                               atol=1e-6)
    with pytest.raises(InputError, match="no file"):
        read_obj(_box_files(), "missing.obj", "tiny")


def test_install_from_deb_is_idempotent_and_checks_the_hash(tmp_path):
    deb = _deb(tmp_path / "tiny_1_all.deb", _sh3f())
    manifest = load_manifest(_manifest(tmp_path / "m.yaml", deb))
    root = tmp_path / "lib"
    first = install(manifest, root, deb=deb, log=lambda s: None)
    assert first["status"] == "installed" and first["assets"] == 1
    parts = load_asset(root, "sh3d/tiny/box")
    assert sorted(parts) == ["glass", "paint"]
    v = np.concatenate([p.vertices for p in parts.values()])
    np.testing.assert_allclose(v.max(axis=0) - v.min(axis=0), [0.5, 0.25, 1.0], atol=1e-6)
    assert (root / "sh3d" / "tiny" / "box" / parts["glass"].texture).is_file()
    assert install(manifest, root, log=lambda s: None)["status"] == "current"  # no .deb needed
    status = library_status(root, manifest)
    assert status["current"] and status["counts"] == {"car": 1}
    other = tmp_path / "other.deb"
    other.write_bytes(deb.read_bytes() + b"x")
    with pytest.raises(InputError, match="sha256"):
        install(manifest, tmp_path / "lib2", deb=other, log=lambda s: None)


def test_install_checks_the_model_against_the_manifest(tmp_path):
    deb = _deb(tmp_path / "tiny_1_all.deb", _sh3f())
    wrong = load_manifest(_manifest(tmp_path / "m.yaml", deb, mesh_extent=[2.0, 1.0, 5.0]))
    with pytest.raises(InputError, match="extent"):
        install(wrong, tmp_path / "lib", deb=deb, log=lambda s: None)
    parts = {"paint": {"role": "body", "kind": "paint", "color": [0.5, 0.5, 0.5]}}
    fewer = load_manifest(_manifest(tmp_path / "m2.yaml", deb, parts=parts))
    with pytest.raises(InputError, match="materials"):
        install(fewer, tmp_path / "lib", deb=deb, log=lambda s: None)


@pytest.mark.parametrize("change, message", [
    ({"model": "../../etc/passwd"}, "relative"),
    ({"archive": "../x.sh3f"}, "plain file name"),
    ({"class": "spaceship"}, "class"),
    ({"licence": "GPL"}, "licence"),
    ({"parts": {"paint": {"role": "wing", "kind": "paint", "color": [0, 0, 0]}}}, "role"),
])
def test_manifest_rejects_bad_entries(tmp_path, change, message):
    deb = _deb(tmp_path / "tiny_1_all.deb", _sh3f())
    with pytest.raises(InputError, match=message):
        load_manifest(_manifest(tmp_path / "m.yaml", deb, **change))


def test_committed_manifest_is_licence_clean():
    m = load_manifest()
    assert set(m.licences) <= {"CC-BY-3.0", "CC-BY-3.0-US", "CC0-1.0"}
    counts = m.by_class()
    assert counts["car"] >= 10 and counts["person"] >= 12 and counts["bicycle"] >= 2
    for a in m.assets:
        if m.licences[a.licence]["attribution"]:
            assert a.creator and a.attribution
        assert any(p.role == "body" for p in a.parts.values()) or a.cls != "car", a.id


def _installed_library():
    manifest = load_manifest()
    root = library_dir()
    if not library_status(root, manifest)["current"]:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but no current asset library in {root}: `make test`'s "
                        "setup runs `synth assets install`")
        pytest.skip(f"no asset library in {root} (run `synth assets install`)")
    return manifest, root


def test_real_assets_stand_on_the_ground_in_metres_facing_plus_z():
    manifest, root = _installed_library()
    for asset_id in ("sh3d/katorlegaz/concept-sedan-01v1", "sh3d/scopia/peugeot-308"):
        spec = manifest.asset(asset_id)
        parts = load_asset(root, asset_id)
        v = np.concatenate([p.vertices for p in parts.values()])
        np.testing.assert_allclose(v.max(axis=0) - v.min(axis=0), spec.size_m, rtol=1e-5)
        assert abs(v[:, 1].min()) < 1e-6
        np.testing.assert_allclose((v.max(axis=0) + v.min(axis=0))[[0, 2]], 0.0, atol=1e-5)
        z = {role: np.concatenate([p.vertices[:, 2] for n, p in parts.items()
                                   if spec.parts[n].role == role]).mean()
             for role in ("headlight", "taillight")}
        assert z["taillight"] < -1.0 < 1.0 < z["headlight"], (asset_id, z)


def test_scene_summary_and_credits_name_the_library_assets():
    from synth.library.credits import credits_text, library_asset_ids
    from synth.library.objects import library_materials
    from synth.scene import CameraSpec, Pose, Scene, SceneObject, make_daylight, make_street

    m = load_manifest()
    objs = []
    for oid, asset_id in enumerate(("sh3d/scopia/suv", "sh3d/blendswap-cc-0/bench",
                                    "sh3d/scopia/suv"), start=1):
        spec = m.asset(asset_id)
        objs.append(SceneObject(oid, spec.cls if spec.target else None, "library",
                                Pose((0.0, 0.0, 10.0 * oid)), params={"asset_id": asset_id},
                                materials=library_materials(spec, np.random.default_rng(oid))))
    scene = Scene(tuple(objs), make_street(), make_daylight(), CameraSpec(focal_length_mm=35.0))
    assert Scene.from_dict(scene.to_dict()) == scene
    ids = ["sh3d/blendswap-cc-0/bench", "sh3d/scopia/suv"]
    assert scene.summary()["library_assets"] == library_asset_ids(scene) == ids
    plain = Scene((), make_street(), make_daylight(), CameraSpec(focal_length_mm=35.0))
    assert "library_assets" not in plain.summary()  # procedural scenes' meta is unchanged
    text = credits_text(m, library_asset_ids(scene))
    attribution, courtesy = text.split("## Public domain")
    assert m.asset("sh3d/scopia/suv").attribution in attribution
    assert m.asset("sh3d/blendswap-cc-0/bench").attribution in courtesy
    # A car's paint is drawn per object (randomisable); its fixed parts keep the model's.
    a, b = (library_materials(m.asset("sh3d/scopia/suv"), np.random.default_rng(s)) for s in (1, 2))
    assert a["firstcolor"] != b["firstcolor"] and a["chromes"] == b["chromes"]
