"""Per-vertex UVs and tile requests for a textured scene (numpy; no Mitsuba).

A textured scene (``Scene.textures``: ``{"atlas_size", "seed"}``, drawn by the sampler when
the scene config's ``textures.enabled`` is true) is cut into :class:`Piece` s: world-space
triangles with tile coordinates ``st`` in [0, 1] and the tile they show, or no tile (the
part's flat colour, from the atlas palette). What is textured:

- the road: a grid of 4 m cells of asphalt tiles (cracks, patches, manholes, worn
  tracks; each cell a variant and one of the 8 symmetries of the square) on each asphalt
  rectangle of the flat street mesh (a cross street's too); the sidewalks' tops: 2 m
  cells of pavers on each sidewalk box of that mesh;
- building fronts: one cell per bay and storey (framed windows with sills and streaks,
  a doorway, shop fronts on some ground floors), aligned with the window geometry;
- car bodies (procedural and library paint parts): weathering, projected from the side
  over the car's length and height;
- persons' clothing (``top``, ``bottom``; procedural and library role parts): a fabric
  pattern projected from the front over the part's extent;
- library parts with their own texture and UVs (photo-textured persons, trees, props).

Every random draw comes from ONE generator, ``numpy.random.default_rng(scene.textures
["seed"])``, passed down in a fixed order (the street's cells, then the objects in scene
order, each tile drawn when first requested): the same scene gives the same atlas bytes.

>>> from synth.scene import make_street
>>> pieces = street_pieces(make_street(), np.random.default_rng(0))
>>> sorted(pieces), all(p.faces.max() < len(p.vertices) for ps in pieces.values() for p in ps)
(['asphalt', 'curb', 'ground', 'marking', 'sidewalk'], True)
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from . import assets, street_layout, tiles
from .primitives import box, quads_to_tris, vertex_normals

ASPHALT_CELL_M = 4.0
PAVER_CELL_M = 2.0
CURB_CELL_M = 3.0
ASPHALT_ODDS = {"cracks": 0.42, "worn": 0.3, "patch": 0.2, "manhole": 0.08}
CLOTHING_PARTS = ("top", "bottom")
PAINT_KINDS = ("paint", "paint_metallic", "paint_matte")
#: Instances of each street tile (more: less visible repetition, more atlas cells).
STREET_TILE_INSTANCES = 2


@dataclass
class Tile:
    """A tile request: ``key`` (hashable, names it in the atlas) and ``draw(n)``, which
    makes it (``n x n x 3``, :mod:`synth.render.tiles`) when first requested."""

    key: tuple
    draw: Callable[[int], np.ndarray]


@dataclass
class Piece:
    """World-space triangles of one part: ``vertices`` N x 3, ``faces`` M x 3, ``st`` N x 2
    tile coordinates (None with ``tile`` None: the flat colour) and ``normals`` N x 3 when
    they must not be recomputed from ``faces`` (un-indexed library triangles)."""

    vertices: np.ndarray
    faces: np.ndarray
    st: np.ndarray | None = None
    tile: Tile | None = None
    normals: np.ndarray | None = None


# --------------------------------------------------------------------------- grids
def grid_quads(x0: float, x1: float, z0: float, z1: float, y: float, cell_m: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Horizontal quads (facing up) covering ``[x0, x1] x [z0, z1]`` in cells of ``cell_m``
    (edge cells cut). Returns ``(vertices 4K x 3, faces 2K x 3, st 4K x 2)``; each quad's
    ``st`` spans the part of the tile it covers."""
    xs = np.append(np.arange(x0, x1, cell_m), x1)
    zs = np.append(np.arange(z0, z1, cell_m), z1)
    xs, zs = xs[np.concatenate([[True], np.diff(xs) > 1e-6])], zs[np.concatenate([[True], np.diff(zs) > 1e-6])]
    verts, sts = [], []
    for za, zb in itertools.pairwise(zs):
        for xa, xb in itertools.pairwise(xs):
            verts.append([(xa, y, za), (xa, y, zb), (xb, y, zb), (xb, y, za)])
            sb, tb = (xb - xa) / cell_m, (zb - za) / cell_m  # every cell starts a tile
            sts.append([(0.0, 0.0), (0.0, tb), (sb, tb), (sb, 0.0)])
    v = np.asarray(verts, np.float64).reshape(-1, 3)
    quads = np.arange(len(v)).reshape(-1, 4)
    return v, quads_to_tris(quads), np.asarray(sts, np.float64).reshape(-1, 2)


def symmetry(st: np.ndarray, k: int) -> np.ndarray:
    """One of the 8 symmetries of the unit square (``k`` in 0..7) applied to ``st``."""
    s, t = st[:, 0], st[:, 1]
    if k & 1:
        s = 1.0 - s
    if k & 2:
        t = 1.0 - t
    if k & 4:
        s, t = t, s
    return np.column_stack([s, t])


def _cells(v: np.ndarray, f: np.ndarray, st: np.ndarray, pick: Callable[[], tuple[Tile, int]]
           ) -> list[Piece]:
    """One piece per quad of a grid (4 vertices, 2 triangles each), its tile and symmetry
    from ``pick()``."""
    quad_faces = f[[0, len(f) // 2]]  # quads_to_tris: all first halves, then all second
    out = []
    for q in range(len(v) // 4):
        tile, k = pick()
        sl = slice(4 * q, 4 * q + 4)
        out.append(Piece(v[sl], quad_faces, symmetry(st[sl], k), tile))
    return out


# --------------------------------------------------------------------------- street
def _street_tile(kind: str, variant: str, instance: int, tint, rng) -> Tile:
    draws = {"asphalt": lambda n: tiles.asphalt_tile(rng, n, tint, variant),
             "pavers": lambda n: tiles.paver_tile(rng, n, tint, variant),
             "concrete": lambda n: tiles.concrete_tile(rng, n, tint)}
    return Tile((kind, variant, instance), draws[kind])


def _blocks(v: np.ndarray, size: int, part: str) -> np.ndarray:
    """``x/z`` bounds ``[x0, x1, z0, z1]`` (K x 4) of a flat street part made of
    axis-aligned primitives of ``size`` vertices each (:func:`synth.render.street_layout.
    flat_street_mesh`); ValueError when the part is not made that way."""
    if len(v) % size:
        raise ValueError(f"street {part}: {len(v)} vertices are not primitives of {size}")
    blocks = v.reshape(-1, size, 3)[:, :, [0, 2]]
    lo, hi = blocks.min(axis=1), blocks.max(axis=1)
    on_corner = (np.isclose(blocks, lo[:, None]) | np.isclose(blocks, hi[:, None])).all()
    if not on_corner:
        raise ValueError(f"street {part}: a primitive is not an axis-aligned rectangle")
    return np.column_stack([lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1]])


def without_face(v: np.ndarray, f: np.ndarray, axis: int, sign: float) -> np.ndarray:
    """The faces (M' x 3) of a box mesh less the triangles of its side facing ``sign``
    along ``axis`` (0 x, 1 y, 2 z), which a grid of textured cells replaces."""
    centres = v[f].mean(axis=1)[:, axis]
    side = v[:, axis].max() if sign > 0 else v[:, axis].min()
    return f[~np.isclose(centres, side)]


def street_pieces(street, rng: np.random.Generator) -> dict[str, list[Piece]]:
    """The street's meshes (:func:`synth.render.street_layout.street_mesh`) as pieces, the
    asphalt and sidewalk tops in textured grid cells laid over exactly the flat mesh's
    asphalt rectangles and sidewalk boxes (so a cross street's asphalt and sidewalks
    that stop at it are kept), one grid per rectangle starting a cell at its corner.

    Draws, in order: each asphalt rectangle's cells (rectangles in build order, cells
    row by row), the paver pattern, each sidewalk box's cells."""
    flat = street_layout.flat_street_mesh(street)
    out = {part: [Piece(v, f)] for part, (v, f) in flat.items() if part not in ("asphalt", "sidewalk")}
    mats = street.materials
    names, odds = list(ASPHALT_ODDS), np.asarray(list(ASPHALT_ODDS.values()))

    def asphalt():
        variant = names[int(rng.choice(len(names), p=odds / odds.sum()))]
        inst = int(rng.integers(STREET_TILE_INSTANCES))
        return _street_tile("asphalt", variant, inst, mats["asphalt"].color, rng), int(rng.integers(8))

    road_v = flat["asphalt"][0]
    out["asphalt"] = []
    for (x0, x1, z0, z1), y in zip(_blocks(road_v, 4, "asphalt"), road_v[::4, 1], strict=True):
        out["asphalt"] += _cells(*grid_quads(x0, x1, z0, z1, float(y), ASPHALT_CELL_M), asphalt)
    pattern = tiles.PAVER_PATTERNS[int(rng.integers(len(tiles.PAVER_PATTERNS)))]

    def pavers():
        inst = int(rng.integers(STREET_TILE_INSTANCES))
        return _street_tile("pavers", pattern, inst, mats["sidewalk"].color, rng), int(rng.integers(2))

    walk_v = flat["sidewalk"][0]
    sidewalk = []
    for k, (x0, x1, z0, z1) in enumerate(_blocks(walk_v, 24, "sidewalk")):
        y0, y1 = walk_v[24 * k:24 * k + 24, 1].min(), walk_v[24 * k:24 * k + 24, 1].max()
        v, f = box(((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2), (x1 - x0, y1 - y0, z1 - z0))
        sidewalk.append(Piece(v, without_face(v, f, 1, 1.0)))
        sidewalk += _cells(*grid_quads(x0, x1, z0, z1, float(y1), PAVER_CELL_M), pavers)
    out["sidewalk"] = sidewalk
    return {part: [dataclasses.replace(pc, vertices=street_layout.slope_vertices(street, pc.vertices))
                   for pc in pieces] for part, pieces in out.items()}


# --------------------------------------------------------------------------- objects
def side_projection(v: np.ndarray, length_m: float, height_m: float) -> np.ndarray:
    """Tile coordinates of a vehicle seen from the side: ``s`` rear (-z) to front, ``t``
    ground to roof (object frame)."""
    return np.column_stack([v[:, 2] / max(length_m, 1e-6) + 0.5, v[:, 1] / max(height_m, 1e-6)])


def front_projection(v: np.ndarray) -> np.ndarray:
    """Tile coordinates over a part's extent seen from the front: ``s`` along x, ``t`` up."""
    lo, hi = v.min(axis=0), v.max(axis=0)
    span = np.maximum(hi - lo, 1e-6)
    return np.column_stack([(v[:, 0] - lo[0]) / span[0], (v[:, 1] - lo[1]) / span[1]])


def _cloth(obj, part: str, mat, rng) -> Tile:
    pattern = tiles.CLOTH_PATTERNS[int(rng.choice(len(tiles.CLOTH_PATTERNS),
                                                  p=[0.4, 0.25, 0.12, 0.08, 0.15]))]
    return Tile(("cloth", obj.id, part, pattern),
                lambda n: tiles.cloth_tile(rng, n, mat.color, pattern))


def _paint(obj, mat, rng) -> Tile:
    return Tile(("paint", obj.id), lambda n: tiles.paint_tile(rng, n, mat.color))


def _building_pieces(obj, rng) -> dict[str, list[Piece]]:
    """A building's parts with its front (local +z) cut into one cell per bay and storey."""
    p = obj.params
    w, d, h = p["width_m"], p["depth_m"], p["height_m"]
    fh, (wf, hf) = p["floor_height_m"], p["window_frac"]
    bays = max(1, int(w // p["bay_m"]))
    bay_w = w / bays
    tint = obj.materials["facade"].color
    brick = bool(rng.uniform() < 0.4)
    shop = bool(rng.uniform() < 0.6)
    parts = {k: [Piece(v, f)] for k, (v, f) in assets.build_building(p).items() if k != "facade"}
    v, f = box((0.0, h / 2, 0.0), (w, h, d))
    pieces = [Piece(v, without_face(v, f, 2, 1.0))]  # the front (z+): the cells
    tiles_by_storey: dict[tuple, Tile] = {}
    floors_with_windows = max(1, int(h // fh))
    y, fl = 0.0, 0
    while y < h - 1e-6:
        y1 = min(y + fh, h)
        t0 = (fh * (1 - hf) / 2 + (0.2 if fl == 0 else 0.0)) / fh
        has_window = fl < floors_with_windows and (fl * fh + t0 * fh + fh * hf) <= h - 0.3
        for k in range(bays):
            storey = "upper"
            window = ((1 - wf) / 2, (1 + wf) / 2, t0, t0 + hf) if has_window else None
            if fl == 0 and k == bays // 2:
                half = min(1.2, bay_w * wf) / 2 / bay_w
                storey, window = "door", (0.5 - half, 0.5 + half, 0.0, 2.1 / fh)
            elif fl == 0 and shop and has_window:
                storey = "shop"
            key = ("facade", obj.id, storey, window is not None)
            if key not in tiles_by_storey:
                tiles_by_storey[key] = Tile(key, _facade_draw(rng, tint, window, storey, brick))
            xa, xb = -w / 2 + k * bay_w, -w / 2 + (k + 1) * bay_w
            qv = np.array([(xa, y, d / 2), (xb, y, d / 2), (xb, y1, d / 2), (xa, y1, d / 2)])
            st = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, (y1 - y) / fh), (0.0, (y1 - y) / fh)])
            pieces.append(Piece(qv, np.array([[0, 1, 2], [0, 2, 3]]), st, tiles_by_storey[key]))
        y, fl = y1, fl + 1
    parts["facade"] = pieces
    return parts


def _facade_draw(rng, tint, window, storey, brick):
    return lambda n: tiles.facade_tile(rng, n, tint, window, storey, brick)


class LibraryTextures:
    """The asset library as the textured renderer needs it: each model's part roles (from
    the manifest) and its textures as tiles, both cached by the owner (a renderer), since
    reading and resampling an image costs milliseconds. The cache holds files' contents
    only: what a scene renders does not depend on it."""

    def __init__(self, max_images: int = 256):
        self._roles: dict[str, dict[str, str]] = {}
        self._images: dict[tuple, np.ndarray] = {}
        self.max_images = int(max_images)

    def roles(self, asset_id: str) -> dict[str, str]:
        """``{part: role}`` of a model (``fixed`` or a procedural part name)."""
        if not self._roles:
            from ..library.manifest import load_manifest

            for a in load_manifest().assets:
                self._roles[a.id] = {name: part.role for name, part in a.parts.items()}
        return self._roles.get(asset_id, {})

    def tile(self, asset_id: str, texture: str, n: int, mean_color) -> np.ndarray:
        """A library texture as an ``n x n`` tile whose mean is ``mean_color``
        (:func:`synth.render.tiles.image_tile`)."""
        from ..library.objects import texture_rgba

        key = (asset_id, texture, n)
        if key not in self._images:
            if len(self._images) >= self.max_images:
                self._images.pop(next(iter(self._images)))
            self._images[key] = tiles.image_tile(texture_rgba(asset_id, texture), n, (1.0, 1.0, 1.0))
        base = self._images[key]
        scale = np.asarray(mean_color, np.float64) / np.maximum(base.reshape(-1, 3).mean(axis=0), 1e-6)
        return tiles.finish(base * scale)


def _library_pieces(obj, rng, library: LibraryTextures) -> dict[str, list[Piece]]:
    """A library model's parts: its own textures on its UVs; paint and clothing role
    parts projected as the procedural ones are."""
    from ..library.objects import library_parts

    p = obj.params
    roles = library.roles(str(p["asset_id"]))
    out = {}
    for name, part in library_parts(p).items():
        v, f = part.vertices.astype(np.float64), part.faces.astype(np.int64)
        mat = obj.materials[name]
        role = roles.get(name, "fixed")
        if obj.cls == "car" and role == "body" and mat.kind in PAINT_KINDS:
            out[name] = [Piece(v, f, side_projection(v, p["length_m"], p["height_m"]),
                               _paint(obj, mat, rng))]
        elif obj.cls == "person" and role in CLOTHING_PARTS:
            out[name] = [Piece(v, f, front_projection(v), _cloth(obj, name, mat, rng))]
        elif part.texture and part.uv is not None:
            tile = Tile(("library", p["asset_id"], part.texture, mat.color),
                        lambda n, t=part.texture, c=mat.color: library.tile(p["asset_id"], t, n, c))
            out[name] = [_wrapped(v, f, part.uv.astype(np.float64), tile)]
        else:
            out[name] = [Piece(v, f)]
    return out


def _wrapped(v: np.ndarray, f: np.ndarray, uv: np.ndarray, tile: Tile) -> Piece:
    """A piece on a library part's UVs. UVs outside [0, 1] (repeating textures) are
    brought into the tile per triangle (shifted by whole tiles; the rest clamped), which
    un-indexes those triangles; their normals stay the indexed mesh's (smooth)."""
    if uv.min() >= -1e-6 and uv.max() <= 1 + 1e-6:
        return Piece(v, f, uv, tile)

    normals = vertex_normals(v, f)
    tri_uv = uv[f]  # M x 3 x 2
    tri_uv = tri_uv - np.floor(tri_uv.min(axis=1, keepdims=True))
    flat = np.arange(3 * len(f)).reshape(-1, 3)
    return Piece(v[f].reshape(-1, 3), flat, tri_uv.reshape(-1, 2), tile,
                 normals[f].reshape(-1, 3))


def object_pieces(obj, rng: np.random.Generator, library: LibraryTextures
                  ) -> dict[str, list[Piece]]:
    """World-space pieces of a :class:`synth.scene.SceneObject` at mid-exposure
    (``library``: roles and textures of library models)."""
    if obj.asset == "building":
        local = _building_pieces(obj, rng)
    elif obj.asset == "library":
        local = _library_pieces(obj, rng, library)
    else:
        local = {}
        for name, (v, f) in assets.object_parts(obj).items():
            mat = obj.materials[name]
            if obj.asset == "car" and name == "body":
                local[name] = [Piece(v, f, side_projection(v, obj.params["length_m"],
                                                           obj.params["height_m"]),
                                     _paint(obj, mat, rng))]
            elif obj.asset == "person" and name in CLOTHING_PARTS:
                local[name] = [Piece(v, f, front_projection(v), _cloth(obj, name, mat, rng))]
            else:
                local[name] = [Piece(v, f)]
    out = {}
    for name, pieces in local.items():
        if name not in obj.materials:
            raise ValueError(f"object {obj.id} ({obj.asset}): no material for part {name!r}")
        out[name] = [Piece(assets.place(obj, pc.vertices), pc.faces, pc.st, pc.tile,
                           None if pc.normals is None
                           else pc.normals @ assets.pose_rotation(obj.pose).T)
                     for pc in pieces]
    return out


def scene_pieces(scene, library: LibraryTextures) -> tuple[dict, list]:
    """``(street pieces by part, [(object, pieces by part)])`` of a textured scene, every
    draw from one generator seeded with ``scene.textures["seed"]``."""
    rng = np.random.default_rng(int(scene.textures["seed"]))
    street = street_pieces(scene.street, rng)
    return street, [(obj, object_pieces(obj, rng, library)) for obj in scene.objects]


def tile_uv(atlas, piece: Piece, color) -> np.ndarray:
    """Atlas UVs (N x 2) of a piece: its tile's cell, or the palette patch of ``color``
    (no tile, or the atlas is full)."""
    cell = None if piece.tile is None else atlas.add_tile(piece.tile.key, piece.tile.draw)
    if cell is None:
        return np.broadcast_to(atlas.palette_uv(color), (len(piece.vertices), 2))
    return atlas.tile_uv(cell, piece.st)


def describe(atlases: Mapping) -> dict:
    """What the atlases hold (for the render stats)."""
    return {family: atlas.stats() for family, atlas in atlases.items()}
