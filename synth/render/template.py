"""The Mitsuba scene template of :class:`synth.render.renderer.Renderer`: one mesh slot per
BSDF family, emitter slots, a sun, a sky map and spot-light slots, loaded once and refilled
per scene (:class:`Template`), and the thin-lens and pinhole sensors of one image size
(:class:`Sensors`). In a textured template the glossy and diffuse BSDFs read their albedo
from a fixed-size bitmap (the atlas, :mod:`synth.render.atlas`) at the meshes' texture
coordinates instead of per-vertex colours.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .buffers import (
    EMPTY_FACES,
    EMPTY_VERTICES,
    GLOSSY_ATTRS,
    SKY_TEXELS,
    SLOTS,
    TEXTURED_SLOTS,
    vertex_normals,
)


@dataclass
class Sensors:
    """Thin-lens (shading) and pinhole (ids) sensors of one image size."""

    sensor: object
    sensor_params: object
    id_sensor: object
    id_sensor_params: object
    size: tuple[int, int]  # (height, width)


@dataclass
class Template:
    """A loaded Mitsuba scene of fixed structure (any image size)."""

    spot_slots: int
    emitter_slots: int
    mi_scene: object
    params: object
    id_scene: object  # one merged mesh of everything, no BSDF
    id_params: object
    atlas_size: int | None = None  # textured template: the atlases' size; None: flat colours
    key: str | None = None  # scene currently filled in
    face_object: np.ndarray | None = None  # id-mesh triangle -> SceneObject.id (0: street)
    moving: list = field(default_factory=list)  # (param key, base positions, velocities)
    meshes: dict = field(default_factory=dict)  # object id -> [(V, F)] at mid-exposure
    triangles: int = 0
    atlas_stats: dict | None = None  # what the atlases of the scene filled in hold



#: Byte alignment of every host buffer handed to Dr.Jit (:func:`jit_aligned`).
JIT_ALIGN_BYTES = 64


def jit_aligned(a: np.ndarray, align_bytes: int = JIT_ALIGN_BYTES) -> np.ndarray:
    """A C-contiguous copy of ``a`` (same shape and dtype) whose data starts on an
    ``align_bytes`` boundary.

    On the LLVM backend ``mi.Float(array)`` / ``mi.TensorXf(array)`` map the NumPy memory
    without copying, and Dr.Jit marks a mapped buffer *unaligned* when its address is not a
    multiple of the vector width times the item size (float32: 32 bytes on AVX2, 64 on
    AVX-512); gathers from an unaligned buffer are emitted as separate loads instead of
    packet loads (``dr.gather`` of a ``Point2f``: the meshes' texture coordinates). The
    kernel's code, and so its hash, then depends on where ``malloc`` happened to put each
    buffer, and a scene refilled into the template would compile a new kernel by chance
    (issue 22). Aligned buffers always give the packet form (the same floats: renders keep
    their bytes).

    >>> b = jit_aligned(np.arange(5, dtype=np.float32)[1:])
    >>> b.ctypes.data % JIT_ALIGN_BYTES, b.tolist(), b.flags.c_contiguous
    (0, [1.0, 2.0, 3.0, 4.0], True)
    """
    a = np.asarray(a)
    raw = np.empty(a.nbytes + align_bytes, np.uint8)
    start = -raw.ctypes.data % align_bytes
    out = raw[start:start + a.nbytes].view(a.dtype).reshape(a.shape)
    out[...] = a
    return out


def emitter_name(k: int) -> str:
    return f"emitter{k:02d}"


class MitsubaTemplates:
    """What :class:`synth.render.renderer.Renderer` builds its fixed-structure Mitsuba scene
    from (see that module's docstring): variant buffers, the shared BSDFs (flat: per-vertex
    colours; textured: an atlas bitmap per family), mesh slots, sensors and the template.
    Expects ``self.mi``, ``self.dr``, ``self.variant`` and ``self._bsdfs`` (a dict)."""

    # ------------------------------------------------------------------ mitsuba helpers
    def _activate(self) -> None:
        if self.mi.variant() != self.variant:
            self.mi.set_variant(self.variant)

    def _floats(self, a) -> object:
        """A flat float buffer of the active variant (``mi.Float`` / ``ArrayXf``; JIT
        variants: on a 64-byte boundary, :func:`jit_aligned`)."""
        a = np.asarray(a, np.float32).ravel()
        if self.variant.startswith("scalar"):
            return self.dr.scalar.ArrayXf(np.ascontiguousarray(a))
        return self.mi.Float(jit_aligned(a))

    def _uints(self, a) -> object:
        """A flat uint32 buffer of the active variant (as :meth:`_floats`)."""
        a = np.asarray(a, np.uint32).ravel()
        if self.variant.startswith("scalar"):
            return self.dr.scalar.ArrayXu(np.ascontiguousarray(a))
        return self.mi.UInt32(jit_aligned(a))

    def _tensor(self, a) -> object:
        """A float32 ``mi.TensorXf`` of ``a``'s shape (JIT variants: aligned as
        :meth:`_floats`)."""
        a = np.asarray(a, np.float32)
        if self.variant.startswith("scalar"):
            return self.mi.TensorXf(np.ascontiguousarray(a))
        return self.mi.TensorXf(jit_aligned(a))

    def _opaque(self, value: float):
        if self.variant.startswith("scalar"):
            return float(value)
        return self.dr.opaque(self.mi.Float, float(value))

    def _bsdf(self, family: str, atlas_size: int | None = None):
        """The shared BSDF of a family (``glossy``, ``diffuse``, ``glass``); with
        ``atlas_size``, its albedo is a bitmap of that size (the atlas, refilled per scene)
        read at the mesh's UVs instead of the per-vertex colour."""
        key = (family, atlas_size if family in TEXTURED_SLOTS else None)
        if key in self._bsdfs:
            return self._bsdfs[key]

        def attr(name):
            if atlas_size is not None and name == "vertex_color":
                grey = np.full((atlas_size, atlas_size, 3), 0.5, np.float32)
                return {"type": "bitmap", "bitmap": self.mi.Bitmap(grey), "raw": True,
                        "filter_type": "bilinear", "wrap_mode": "clamp"}
            return {"type": "mesh_attribute", "name": name}

        if family == "glass":
            bsdf = self.mi.load_dict({"type": "thindielectric", "int_ior": 1.5, "ext_ior": 1.0})
        elif family == "diffuse":
            bsdf = self.mi.load_dict({"type": "twosided", "bsdf": {
                "type": "diffuse", "reflectance": attr("vertex_color")}})
        else:
            bsdf = self.mi.load_dict({"type": "twosided", "bsdf": {
                "type": "principled", "base_color": attr("vertex_color"),
                "roughness": attr("vertex_roughness"), "metallic": attr("vertex_metallic"),
                "clearcoat": attr("vertex_clearcoat"), "clearcoat_gloss": 0.9, "specular": 0.5}})
        self._bsdfs[key] = bsdf
        return bsdf

    def _mesh(self, shape_id: str, v: np.ndarray, f: np.ndarray, *, kind: str | None = None,
              emitter: bool = False, atlas_size: int | None = None):
        """A Mitsuba mesh with a ``vertex_color`` attribute (and an area emitter); with
        ``atlas_size``, texture coordinates instead, read by the family's atlas BSDF."""
        mi = self.mi
        props = mi.Properties()
        textured = atlas_size is not None
        if kind is not None:
            props["bsdf"] = self._bsdf(kind, atlas_size)
        if emitter:
            props["emitter"] = mi.load_dict({
                "type": "area", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]},
                "sampling_weight": 1.0,
            })
        mesh = mi.Mesh(shape_id, len(v), len(f), props=props, has_vertex_normals=kind is not None,
                       has_vertex_texcoords=textured)
        mesh.set_id(shape_id)
        if kind is not None and not textured:
            mesh.add_attribute("vertex_color", 3, self._floats(np.zeros(3 * len(v))))
        if kind == "glossy":
            for name in GLOSSY_ATTRS:
                mesh.add_attribute(name, 1, self._floats(np.zeros(len(v))))
        params = mi.traverse(mesh)
        params["vertex_positions"] = self._floats(v)
        params["faces"] = self._uints(f)
        if kind is not None:
            params["vertex_normals"] = self._floats(vertex_normals(v, f))
        if textured:
            params["vertex_texcoords"] = self._floats(np.zeros(2 * len(v)))
        params.update()
        return mesh

    def _sensor_dict(self, width: int, height: int, *, pinhole: bool) -> dict:
        d = {
            "type": "perspective" if pinhole else "thinlens",
            "fov": 40.0, "fov_axis": "x",
            "to_world": self.mi.ScalarTransform4f().look_at(origin=[0, 1, 0], target=[0, 1, 1], up=[0, 1, 0]),
            "near_clip": 0.01, "far_clip": 1e5,
            "film": {"type": "hdrfilm", "width": width, "height": height,
                     "rfilter": {"type": "box"}, "sample_border": False},
        }
        if pinhole:
            d["sampler"] = {"type": "stratified", "sample_count": 1, "jitter": False}
        else:
            d["aperture_radius"] = 0.001
            d["focus_distance"] = 10.0
            d["sampler"] = {"type": self.sampler}
        return d

    def _make_template(self, spot_slots: int, emitter_slots: int,
                       atlas_size: int | None = None) -> Template:
        mi = self.mi
        d: dict = {"type": "scene"}
        for kind in SLOTS:
            d[kind] = self._mesh(kind, EMPTY_VERTICES, EMPTY_FACES, kind=kind,
                                 atlas_size=atlas_size if kind in TEXTURED_SLOTS else None)
        for k in range(emitter_slots):
            name = emitter_name(k)
            d[name] = self._mesh(name, EMPTY_VERTICES, EMPTY_FACES, kind="diffuse", emitter=True)
        d["sun"] = {"type": "directional", "direction": [0.0, -1.0, 0.0],
                    "irradiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}
        sky = np.full((SKY_TEXELS[0], SKY_TEXELS[1], 3), 1e-3, np.float32)
        d["sky"] = {"type": "envmap", "bitmap": mi.Bitmap(sky)}
        for k in range(spot_slots):
            d[f"spot{k:03d}"] = {
                "type": "spot", "intensity": {"type": "rgb", "value": [1.0, 1.0, 1.0]},
                "cutoff_angle": 35.0, "beam_width": 20.0,
                "to_world": mi.ScalarTransform4f().look_at(origin=[0, -1e4, 0], target=[0, -1e4, 1], up=[0, 1, 0]),
            }
        mi_scene = mi.load_dict(d)
        id_scene = mi.load_dict({"type": "scene", "ids": self._mesh("ids", EMPTY_VERTICES, EMPTY_FACES)})
        return Template(spot_slots, int(emitter_slots), mi_scene, mi.traverse(mi_scene),
                         id_scene, mi.traverse(id_scene), atlas_size)

    def _sensors_for(self, width: int, height: int) -> Sensors:
        key = (width, height)
        if key not in self._sensors:
            if len(self._sensors) >= 4:  # bounded
                self._sensors.pop(next(iter(self._sensors)))
            mi = self.mi
            sensor = mi.load_dict(self._sensor_dict(width, height, pinhole=False))
            id_sensor = mi.load_dict(self._sensor_dict(width, height, pinhole=True))
            self._sensors[key] = Sensors(sensor, mi.traverse(sensor), id_sensor,
                                          mi.traverse(id_sensor), (height, width))
        return self._sensors[key]

