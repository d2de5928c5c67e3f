"""A fixed-size texture atlas (one per BSDF family), refilled for every scene.

The atlas is an ``S x S x 3`` float32 bitmap cut into square cells of :data:`CELL_PX`
texels. Cell 0 (and more when needed) is the **palette**: 4 x 4-texel patches of one
flat colour each, for every part that has no texture; the other cells hold one tile each
(:mod:`synth.render.tiles`), surrounded by a gutter of :data:`GUTTER_PX` replicated edge
texels so that bilinear filtering never reads a neighbour. The size never changes within
a renderer, so refilling it for the next scene replaces a Dr.Jit array by one of the same
shape and compiles no kernel (docs/rendering.md, "Textures").

UVs: a tile's coordinates ``(s, t)`` in [0, 1] map to texel centres of its cell (``s = 0``
the first column's centre, ``s = 1`` the last's); atlas ``u`` is the column / S, ``v`` the
row / S (row 0: ``v = 0``, Mitsuba's convention for a bitmap's first row).

>>> atlas = TextureAtlas(256)
>>> atlas.capacity, atlas.tile_px
(15, 60)
>>> cell = atlas.add_tile(("gray",), lambda n: np.full((n, n, 3), 0.5, np.float32))
>>> uv = atlas.tile_uv(cell, np.array([[0.0, 0.0], [1.0, 1.0]]))
>>> (uv * 256).round(1).tolist()
[[66.5, 2.5], [125.5, 61.5]]
>>> p = atlas.palette_uv((0.25, 0.5, 0.75)); atlas.pixels[int(p[1] * 256), int(p[0] * 256)].tolist()
[0.25, 0.5, 0.75]
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence

import numpy as np

CELL_PX = 64
GUTTER_PX = 2
PATCH_PX = 4
#: Atlas sizes a scene config may ask for (``textures.atlas_size``).
ATLAS_SIZES = (256, 512, 1024, 2048)


class TextureAtlas:
    """One family's atlas: cells handed out in request order (deterministic), a palette of
    flat colours, and the bitmap (:attr:`pixels`, row 0 = ``v = 0``).

    Requests beyond the capacity get no cell (:meth:`add_tile` returns None: the part is
    drawn in its flat colour) and are counted in :attr:`dropped`.
    """

    def __init__(self, size: int):
        if size not in ATLAS_SIZES:
            raise ValueError(f"atlas size {size} is not one of {ATLAS_SIZES}")
        self.size = int(size)
        self.cells_per_side = self.size // CELL_PX
        self.tile_px = CELL_PX - 2 * GUTTER_PX
        self.pixels = np.full((self.size, self.size, 3), 0.5, np.float32)
        self._tiles: dict[Hashable, int] = {}
        self._colours: dict[tuple, tuple[int, int]] = {}
        self._palette_cells: list[int] = []
        self._next_cell = 0
        self.dropped = 0
        self._new_palette_cell()

    @property
    def capacity(self) -> int:
        """Tile cells still free."""
        return self.cells_per_side ** 2 - self._next_cell

    def _take_cell(self) -> int | None:
        if self._next_cell >= self.cells_per_side ** 2:
            return None
        self._next_cell += 1
        return self._next_cell - 1

    def _origin(self, cell: int) -> tuple[int, int]:
        """(row, column) of a cell's first texel."""
        return (cell // self.cells_per_side) * CELL_PX, (cell % self.cells_per_side) * CELL_PX

    def _new_palette_cell(self) -> bool:
        cell = self._take_cell()
        if cell is None:
            return False
        self._palette_cells.append(cell)
        return True

    def add_tile(self, key: Hashable, draw: Callable[[int], np.ndarray]) -> int | None:
        """The cell of tile ``key``; drawn (``draw(tile_px)`` -> tile_px x tile_px x 3)
        and stored on its first request. None when the atlas is full."""
        if key in self._tiles:
            return self._tiles[key]
        cell = self._take_cell()
        if cell is None:
            self.dropped += 1
            return None
        tile = np.asarray(draw(self.tile_px), np.float32)
        if tile.shape != (self.tile_px, self.tile_px, 3):
            raise ValueError(f"tile {key!r}: shape {tile.shape}, expected "
                             f"{(self.tile_px, self.tile_px, 3)}")
        r, c = self._origin(cell)
        padded = np.pad(tile, ((GUTTER_PX, GUTTER_PX), (GUTTER_PX, GUTTER_PX), (0, 0)), mode="edge")
        self.pixels[r:r + CELL_PX, c:c + CELL_PX] = padded
        self._tiles[key] = cell
        return cell

    def tile_uv(self, cell: int, st: np.ndarray) -> np.ndarray:
        """Atlas UVs (N x 2) of tile coordinates ``st`` (N x 2, clipped to [0, 1]) in ``cell``."""
        r, c = self._origin(cell)
        st = np.clip(np.asarray(st, np.float64), 0.0, 1.0)
        span = self.tile_px - 1
        col = c + GUTTER_PX + 0.5 + st[:, 0] * span
        row = r + GUTTER_PX + 0.5 + st[:, 1] * span
        return np.column_stack([col, row]) / self.size

    def palette_uv(self, colour: Sequence[float]) -> np.ndarray:
        """The atlas UV (2,) of a patch of the flat ``colour`` (added on first use; when
        the atlas is full, the nearest colour already in the palette)."""
        key = tuple(float(x) for x in colour)
        if key not in self._colours:
            per_cell = (CELL_PX // PATCH_PX) ** 2
            index = len(self._colours)
            if index >= per_cell * len(self._palette_cells) and not self._new_palette_cell():
                self.dropped += 1
                return self._nearest_uv(key)
            cell = self._palette_cells[index // per_cell]
            k = index % per_cell
            r, c = self._origin(cell)
            r += (k // (CELL_PX // PATCH_PX)) * PATCH_PX
            c += (k % (CELL_PX // PATCH_PX)) * PATCH_PX
            self.pixels[r:r + PATCH_PX, c:c + PATCH_PX] = np.asarray(key, np.float32)
            self._colours[key] = (r, c)
        r, c = self._colours[key]
        return np.array([c + PATCH_PX / 2, r + PATCH_PX / 2]) / self.size

    def _nearest_uv(self, key: tuple) -> np.ndarray:
        known = list(self._colours)
        d = np.sum((np.asarray(known) - np.asarray(key)) ** 2, axis=1)
        r, c = self._colours[known[int(np.argmin(d))]]
        return np.array([c + PATCH_PX / 2, r + PATCH_PX / 2]) / self.size

    def stats(self) -> dict:
        """Cells used (palette and tiles), colours and dropped requests."""
        return {"size": self.size, "tiles": len(self._tiles), "colours": len(self._colours),
                "palette_cells": len(self._palette_cells), "dropped": self.dropped}
