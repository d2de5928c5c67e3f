"""Textures (issue 22, part 2): tiles inside the albedo bounds, the atlas, UVs, the config
key, v1 unchanged, and renders: textured differs from flat, same bytes for a seed, and a
second scene refills the atlases without compiling a kernel (Dr.Jit's kernel history).

Renders are tiny (96 x 64, 4 spp): the machine is shared."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from synth.errors import InputError
from synth.render import atlas as atlasmod
from synth.render import texturing, tiles
from synth.scene import Scene, load_scene_config, sample_scene, validate_config
from synth.scene.objects import ALBEDO_RANGE

W, H, SPP = 96, 64, 4
TINTS = [(0.002, 0.002, 0.002), (0.08, 0.08, 0.085), (0.5, 0.3, 0.1), (0.92, 0.92, 0.92)]


def in_bounds(a: np.ndarray) -> bool:
    return bool(a.min() >= ALBEDO_RANGE[0] - 1e-7 and a.max() <= ALBEDO_RANGE[1] + 1e-7)


@pytest.mark.parametrize("tint", TINTS)
def test_every_tile_generator_stays_in_the_albedo_bounds_and_varies(tint):
    rng = np.random.default_rng(3)
    made = [tiles.asphalt_tile(rng, 60, tint, v) for v in tiles.ASPHALT_VARIANTS]
    made += [tiles.paver_tile(rng, 60, tint, p) for p in tiles.PAVER_PATTERNS]
    made += [tiles.concrete_tile(rng, 60, tint), tiles.paint_tile(rng, 60, tint)]
    made += [tiles.cloth_tile(rng, 60, tint, p) for p in tiles.CLOTH_PATTERNS]
    made += [tiles.facade_tile(rng, 60, tint, w, s, b) for s in tiles.FACADE_STOREYS
             for w in ((0.2, 0.8, 0.3, 0.8), None) for b in (True, False)]
    made.append(tiles.image_tile(rng.integers(0, 256, (37, 50, 4), dtype=np.uint8), 60, tint))
    for t in made:
        assert t.shape == (60, 60, 3) and t.dtype == np.float32 and in_bounds(t)
    if 0.05 < min(tint) < 0.6:  # away from the clip, every tile has a pattern
        assert all(float(t.std()) > 1e-3 for t in made)


def test_tiles_are_pure_functions_of_the_generator():
    a = tiles.asphalt_tile(np.random.default_rng(5), 32, (0.08,) * 3, "cracks")
    b = tiles.asphalt_tile(np.random.default_rng(5), 32, (0.08,) * 3, "cracks")
    c = tiles.asphalt_tile(np.random.default_rng(6), 32, (0.08,) * 3, "cracks")
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_image_tile_keeps_the_parts_mean_colour_and_fills_cut_outs():
    img = np.zeros((8, 8, 4), np.uint8)
    img[:4, :, :3] = 255  # top half white, bottom half black (PNG rows: top first)
    img[..., 3] = 255
    img[0, 0, 3] = 0
    t = tiles.image_tile(img, 8, (0.3, 0.3, 0.3))
    assert np.allclose(t.reshape(-1, 3).mean(axis=0), 0.3, atol=0.02)
    assert t[-1].mean() > t[0].mean()  # flipped: the image's top is the tile's last row


def test_atlas_cells_gutters_palette_and_overflow():
    atlas = atlasmod.TextureAtlas(256)
    free = atlas.capacity
    cells = [atlas.add_tile(("t", k), lambda n, k=k: np.full((n, n, 3), 0.1 + 0.05 * k,
                                                            np.float32)) for k in range(free + 2)]
    assert cells[:free] == list(range(1, free + 1)) and cells[free:] == [None, None]
    assert atlas.add_tile(("t", 0), lambda n: 1 / 0) == 1  # drawn once
    assert atlas.stats()["dropped"] == 2
    # The UVs of a tile's corners read only its own texels (bilinear: the 2 x 2 around).
    uv = atlas.tile_uv(3, np.array([[0.0, 0.0], [1.0, 1.0], [0.5, 0.5]])) * 256
    r0, c0 = (3 // 4) * 64, (3 % 4) * 64
    assert np.all(uv[:, 0] - 0.5 >= c0 + atlasmod.GUTTER_PX - 1e-9)
    assert np.all(uv[:, 0] + 0.5 <= c0 + 64 - atlasmod.GUTTER_PX + 1e-9)
    assert np.all(uv[:, 1] - 0.5 >= r0 + atlasmod.GUTTER_PX - 1e-9)
    assert np.allclose(atlas.pixels[r0:r0 + 64, c0:c0 + 64], 0.1 + 0.05 * 2)
    p = atlas.palette_uv((0.2, 0.4, 0.6)) * 256
    r, c = int(p[1]), int(p[0])
    assert np.allclose(atlas.pixels[r - 1:r + 1, c - 1:c + 1], (0.2, 0.4, 0.6))


def test_config_key_and_scene_field():
    assert "textures" not in validate_config({})
    cfg = validate_config({"textures": {}})
    assert cfg["textures"] == {"enabled": True, "atlas_size": 1024}
    with pytest.raises(InputError, match=r"textures.atlas_size = 300 .*256, 512, 1024, 2048"):
        validate_config({"textures": {"atlas_size": 300}}, "x.yaml")
    with pytest.raises(InputError, match="scene textures"):
        dataclasses.replace(sample_scene(validate_config({}), np.random.default_rng(0), seed=0),
                            textures={"atlas_size": 100, "seed": 1})
    # A textured scene is its flat scene plus the seed of its tiles, drawn last.
    flat = sample_scene(validate_config({}), np.random.default_rng(4), seed=4)
    tex = sample_scene(cfg, np.random.default_rng(4), seed=4)
    assert "textures" not in flat.to_dict() and tex.textures["atlas_size"] == 1024
    assert dataclasses.replace(tex, textures=None) == flat
    assert Scene.from_dict(tex.to_dict()) == tex
    off = sample_scene(validate_config({"textures": {"enabled": False}}), np.random.default_rng(4),
                       seed=4)
    assert off == flat


def test_configs_turn_textures_on_where_asked():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    assert "textures" not in load_scene_config(root / "datasets" / "bench.yaml")
    assert "textures" not in load_scene_config()
    for name in ("scenes/street-library.yaml", "datasets/bench-v2.yaml"):
        assert load_scene_config(root / name)["textures"]["enabled"] is True


def test_street_and_building_pieces_have_uvs_on_their_tiles():
    cfg = validate_config({"textures": {}})
    scene = sample_scene(cfg, np.random.default_rng(4), seed=4)
    street, objects = texturing.scene_pieces(scene, texturing.LibraryTextures())
    asphalt = street["asphalt"]
    assert len(asphalt) > 20 and all(p.tile is not None and p.tile.key[0] == "asphalt" for p in asphalt)
    st = np.concatenate([p.st for p in asphalt])
    assert st.min() >= 0.0 and st.max() <= 1.0 + 1e-9
    variants = {p.tile.key[1] for p in asphalt}
    assert len(variants) >= 3
    # The asphalt cells cover the road exactly (area of the flat road).
    area = sum(float(np.ptp(p.vertices[:, 0]) * np.ptp(p.vertices[:, 2])) for p in asphalt)
    assert area == pytest.approx(scene.street.road_width_m * scene.street.length_m, rel=1e-9)
    buildings = [(o, parts) for o, parts in objects if o.asset == "building"]
    assert buildings
    for obj, parts in buildings:
        keys = {p.tile.key[2] for p in parts["facade"] if p.tile is not None}
        assert "door" in keys and keys <= set(tiles.FACADE_STOREYS)
    cars = [parts for o, parts in objects if o.asset == "car"]
    for parts in cars:
        st = parts["body"][0].st
        assert st.min() > -0.05 and st.max() < 1.05


# --------------------------------------------------------------------------- renders
@pytest.fixture(scope="module")
def scenes():
    cfg = validate_config({"textures": {"atlas_size": 512}})
    return [sample_scene(cfg, np.random.default_rng(s), seed=s) for s in (4, 0)]


def test_every_texel_of_a_scenes_atlases_is_in_the_albedo_bounds(scenes):
    from synth.render.buffers import gather_textured

    for scene in scenes:
        shading, _, _, _, atlases = gather_textured(scene, texturing.LibraryTextures())
        assert set(atlases) == {"glossy", "diffuse"}
        assert atlases["diffuse"].stats()["tiles"] > 10
        for family, atlas in atlases.items():
            assert atlas.pixels.shape == (512, 512, 3) and in_bounds(atlas.pixels), family
            uv = np.concatenate([it[4] for it in shading[family]])
            assert uv.min() > 0.0 and uv.max() < 1.0


@pytest.fixture(scope="module")
def renders(scenes):
    """Flat and textured renders of one scene, then the same scene with other textures (a
    new tiles' seed: other atlas contents and UVs, the same geometry) with Dr.Jit's kernel
    history on, then the first again in a new renderer."""
    import drjit as dr

    from synth.render.renderer import Renderer

    a = scenes[0]
    b = dataclasses.replace(a, textures={"atlas_size": 512, "seed": a.textures["seed"] + 1})
    r = Renderer(denoise=False)
    out = {"flat": r.render(dataclasses.replace(a, textures=None), width=W, height=H, spp=SPP,
                            seed=1)}

    def with_history(scene):
        dr.kernel_history_clear()
        with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
            res = r.render(scene, width=W, height=H, spp=SPP, seed=1)
            dr.sync_thread()
            return res, dr.kernel_history([dr.KernelType.JIT])

    out["a"], out["a_kernels"] = with_history(a)
    out["b"], out["b_kernels"] = with_history(b)
    out["a_again"] = Renderer(denoise=False).render(a, width=W, height=H, spp=SPP, seed=1)
    return out


def test_textured_render_differs_from_flat_and_is_deterministic(renders):
    flat, tex = renders["flat"], renders["a"]
    assert np.array_equal(flat.instances, tex.instances)  # the same geometry, subdivided
    assert [lab["box"] for lab in flat.labels] == [lab["box"] for lab in tex.labels]
    assert not np.array_equal(flat.radiance, tex.radiance)
    assert tex.stats["textures"]["diffuse"]["tiles"] > 10 and "textures" not in flat.stats
    assert renders["a_again"].radiance.tobytes() == tex.radiance.tobytes()


def test_new_textures_refill_the_atlases_without_compiling(renders):
    """Every kernel of the second scene is one the first compiled, found in memory. (Before
    the buffers were aligned it failed in 2 of 9 runs here: the path kernel's code
    depended on whether each family's texture-coordinate buffer happened to sit on a 32-byte
    boundary, see :func:`synth.render.template.jit_aligned`.)"""
    seen = {k["hash"] for k in renders["a_kernels"]}
    launched = renders["b_kernels"]
    assert launched, "no kernel history: Dr.Jit's KernelHistory flag had no effect"
    new = [k for k in launched if k["hash"] not in seen or not k["cache_hit"] or k["cache_disk"]]
    assert not new, f"{len(new)} of {len(launched)} kernels were not in memory already"
    assert renders["b"].stats["reused_scene"] is False
    assert not np.array_equal(renders["b"].radiance, renders["a"].radiance)


def test_buffers_handed_to_drjit_start_on_a_64_byte_boundary():
    """Dr.Jit maps the renderer's NumPy buffers without copying and marks one that is off a
    vector-width boundary *unaligned* (then it gathers texture coordinates with separate
    loads: another kernel). Whatever offset the source has, the buffer Dr.Jit reads from is
    aligned, and it holds the values."""
    import mitsuba as mi

    from synth.render.renderer import Renderer
    from synth.render.template import JIT_ALIGN_BYTES

    r = Renderer(denoise=False)
    if r.variant.startswith("scalar"):
        pytest.skip("scalar variants copy into their own arrays")
    base = np.arange(64, dtype=np.float32)
    for offset in range(8):  # 4-byte steps: every residue of a 32-byte boundary
        src = base[offset:offset + 24]
        for buf in (r._floats(src), r._uints(src), r._tensor(src.reshape(4, 6)).array):
            seen = np.asarray(buf)
            assert seen.ctypes.data % JIT_ALIGN_BYTES == 0, (offset, type(buf))
            assert np.array_equal(seen, src.astype(seen.dtype))
    assert isinstance(r._tensor(base.reshape(8, 8)), mi.TensorXf)


def test_a_sunlit_textured_road_shows_its_texels_within_the_albedo_bounds():
    """Direct sunlight only (no sky, one bounce): a road pixel's radiance is albedo x
    E cos / pi with no Monte Carlo noise but the pixel footprint's, so the render's
    albedo (radiance / (E cos / pi)) is the texture's: it varies where the flat road does
    not, and stays inside the bounds."""
    from synth.render.renderer import Renderer
    from synth.scene import CameraSpec, make_daylight, make_street
    from synth.units import K_LUMINANCE, luminance_cd_m2

    light = make_daylight(sun_elevation_deg=60.0, sky=False)
    cam = CameraSpec(focal_length_mm=30.0, position_m=(0.0, 6.0, 0.0), look_at_m=(0.0, 0.0, 6.0))
    flat = Scene(objects=(), street=make_street(), lighting=light, camera=cam, seed=1)
    tex = dataclasses.replace(flat, textures={"atlas_size": 256, "seed": 3})
    r = Renderer(denoise=False, max_depth=2)
    e = luminance_cd_m2(np.asarray(light.sun_irradiance)) * np.sin(np.radians(60.0))
    albedo = {}
    for name, scene in (("flat", flat), ("tex", tex)):
        res = r.render(scene, width=48, height=32, spp=SPP, seed=1)
        albedo[name] = luminance_cd_m2(res.radiance) / (e / np.pi)
    asphalt = luminance_cd_m2(np.asarray(flat.street.materials["asphalt"].color)) / K_LUMINANCE
    road = np.abs(albedo["flat"] - asphalt) < 0.005  # asphalt, not markings, curbs, ground
    assert road.sum() > 200
    assert albedo["flat"][road].std() < 0.003  # one colour: only the footprint blurs it
    assert albedo["tex"][road].std() > 0.006  # cracks, patches, speckle, manholes
    lit = albedo["tex"][road]  # sunlit asphalt (no sky: elsewhere shadows read as black)
    assert lit.min() >= ALBEDO_RANGE[0] * 0.9 and lit.max() <= ALBEDO_RANGE[1] * 1.03
