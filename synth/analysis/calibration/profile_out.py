"""Writing the calibrated sensor profile (``synth calibrate --out PROFILE.yaml``).

The base profile's YAML is the starting point: fields the raw files give (resolution, CFA
pattern, black and white level, colour matrix, make and model) and fields the noise fit
estimates (conversion gain, read noise) are replaced, each with ``files`` (how many raw
files it rests on) and ``residual`` (the fit's RMS relative residual; for values read from
the files, their relative spread). Every other field keeps the base's value and source, so
an ``assumption:`` stays marked. Without an explicit ``--base`` the base is a stand-in
(another camera's profile): its copied fields are then all marked ``assumption:``.
A ``calibration`` section keeps the per-ISO noise curves and the points they rest on.
"""

from __future__ import annotations

import copy
import math
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rawsight_format.yamlio import read_yaml

from ...errors import InputError
from ...sensor.profiles import load_profile
from .rawfile import RawImage
from .sensorfit import FittedValue, IsoCurves

ESTIMATED_PREFIX = "estimated by synth calibrate"
#: Fields of the profile that the files or the fit may replace.
MEASURED_FIELDS = ("resolution", "cfa_pattern", "black_level_dn", "white_level_dn",
                   "color_matrix", "adc_bits", "iso")


def profile_name(path: str | os.PathLike) -> str:
    """A profile name from the output file's stem: lowercase, ``[a-z0-9_.-]``."""
    stem = Path(path).stem.lower()
    name = re.sub(r"[^a-z0-9_.-]+", "-", stem).strip("-._") or "calibrated"
    return name if name[0].isalnum() else f"p{name}"


def spread(values: Sequence[float]) -> float:
    """Relative spread (max - min) / |mean| of values from several files (0 when one)."""
    arr = np.asarray(values, dtype=float)
    mean = float(np.abs(arr.mean())) if arr.size else 0.0
    return float((arr.max() - arr.min()) / mean) if arr.size and mean > 0 else 0.0


def file_fields(images: Sequence[RawImage], base_data: Mapping[str, Any]) -> dict[str, dict]:
    """Profile entries read from the raw files (LibRaw): sizes, CFA, levels, colour matrix."""
    n = len(images)
    first = images[0]
    out: dict[str, dict] = {}
    sizes = {(im.mosaic.shape[1], im.mosaic.shape[0]) for im in images}
    if len(sizes) == 1:
        w, h = sizes.pop()
        out["resolution"] = {"value": [int(w), int(h)], "files": n, "residual": 0.0,
                             "source": f"{ESTIMATED_PREFIX}: visible raw size LibRaw reports for "
                                       f"{n} files"}
    patterns = {im.cfa_pattern for im in images}
    if len(patterns) == 1:
        out["cfa_pattern"] = {"value": first.cfa_pattern, "files": n, "residual": 0.0,
                              "source": f"{ESTIMATED_PREFIX}: LibRaw raw_pattern of {n} files"}
    blacks, whites = [im.black_level for im in images], [im.white_level for im in images]
    black, white = round(float(np.median(blacks))), round(float(np.median(whites)))
    out["black_level_dn"] = {"value": black, "files": n, "residual": spread(blacks),
                             "source": f"{ESTIMATED_PREFIX}: median LibRaw black level of {n} files"}
    out["white_level_dn"] = {"value": white, "files": n, "residual": spread(whites),
                             "source": f"{ESTIMATED_PREFIX}: median LibRaw white level of {n} files"}
    bits = max(8, min(16, math.ceil(math.log2(white + 1))))
    base_bits = (base_data.get("adc_bits") or {}).get("value")
    if not isinstance(base_bits, int) or base_bits < bits:
        out["adc_bits"] = {"value": bits, "files": n, "residual": 0.0,
                           "source": f"{ESTIMATED_PREFIX}: smallest bit depth holding the white "
                                     f"level {white}"}
    matrices = [im.color_matrix for im in images if im.color_matrix is not None]
    if matrices:
        cm = np.median(np.asarray(matrices), axis=0)
        if usable_matrix(cm, base_data):
            out["color_matrix"] = {"value": [round(float(v), 4) for v in cm], "files": len(matrices),
                                   "residual": 0.0,
                                   "source": f"{ESTIMATED_PREFIX}: LibRaw rgb_xyz_matrix (XYZ -> "
                                             f"camera) of {len(matrices)} files"}
    return out


def usable_matrix(cm: np.ndarray, base_data: Mapping[str, Any]) -> bool:
    """Whether a file's colour matrix gives the model a physical colour response with the
    base's green QE (else the base's matrix stays: the model cannot use negative QE)."""
    from ...sensor.profiles import colour_response_from_matrix

    if abs(np.linalg.det(cm.reshape(3, 3))) < 1e-9 or "colour_response" in base_data:
        return False
    qe_green = (base_data.get("quantum_efficiency_green") or {}).get("value", 0.38)
    qe = colour_response_from_matrix(cm, float(qe_green))
    return bool((qe >= -1e-9).all() and (qe <= 1).all())


def iso_field(base_data: Mapping[str, Any], isos: Sequence[float], n: int) -> dict | None:
    """The base's ISO range widened to the ISOs seen, or ``None`` if it already holds them."""
    entry = base_data.get("iso") or {}
    value = dict(entry.get("value") or {})
    lo, hi = min(isos), max(isos)
    if value and value.get("min", lo) <= lo and value.get("max", hi) >= hi:
        return None
    value["min"] = min(value.get("min", lo), lo)
    value["max"] = max(value.get("max", hi), hi)
    value.setdefault("base", lo)
    return {"value": value, "files": n, "residual": 0.0,
            "source": f"{ESTIMATED_PREFIX}: range widened to the ISOs of {n} files; base ISO "
                      f"from the base profile ({entry.get('source', 'none')})"}


def fitted_entry(fit: FittedValue) -> dict[str, Any]:
    value = fit.value if not isinstance(fit.value, float) else float(f"{fit.value:.6g}")
    if isinstance(value, dict):
        value = {k: float(f"{v:.6g}") for k, v in value.items()}
    return {"value": value, "files": fit.files, "residual": round(fit.residual, 4),
            "source": f"{ESTIMATED_PREFIX} from {fit.files} raw files: {fit.how}"}


def mark_copied(data: dict[str, Any], base_name: str, replaced: set[str]) -> None:
    """Mark every copied ``{value, source}`` field ``assumption:`` (base was a stand-in)."""
    for key, entry in data.items():
        if key in replaced or not isinstance(entry, dict) or "source" not in entry:
            continue
        src = str(entry["source"]).strip()
        if not src.lower().startswith("assumption"):
            entry["source"] = (f"assumption: copied from the stand-in profile {base_name} "
                               f"(no --base given); its source there: {src}")


def build_profile(images: Sequence[RawImage], curves: Mapping[float, IsoCurves],
                  fits: Mapping[str, FittedValue], base_path: str, *, explicit_base: bool,
                  name: str) -> dict[str, Any]:
    """The profile document (a plain dict ready for YAML)."""
    base_data = read_yaml(base_path, "sensor profile")
    data = copy.deepcopy(base_data)
    replaced: dict[str, dict] = file_fields(images, base_data)
    iso = iso_field(base_data, [c.iso for c in curves.values()], len(images))
    if iso is not None:
        replaced["iso"] = iso
    replaced.update({k: fitted_entry(v) for k, v in fits.items()})
    data.update(replaced)
    if not explicit_base:
        mark_copied(data, str(base_data.get("name", base_path)), set(replaced))
    makes = {im.make for im in images if im.make}
    models = {im.model for im in images if im.model}
    data["name"] = name
    if len(makes) == 1:
        data["make"] = makes.pop()
    if len(models) == 1:
        data["model"] = models.pop()
    data["description"] = (f"calibrated by synth calibrate from {len(images)} raw files at ISO "
                           + ", ".join(f"{c.iso:g}" for c in curves.values())
                           + f"; base profile {base_data.get('name', base_path)}"
                           + ("" if explicit_base else " (stand-in: no --base given)"))
    data["calibration"] = {
        "method": "Foi et al. 2008 style: Haar HH of smooth blocks per CFA plane, clipped "
                  "Poissonian-Gaussian fit var = S x + O (+ P x^2 nuisance), x = (v - black) "
                  "/ (white - black)",
        "files": [os.path.basename(im.path) for im in images],
        "iso": {f"{k:g}": v.to_dict() for k, v in curves.items()},
    }
    return data


def write_profile(path: str | os.PathLike, data: Mapping[str, Any]) -> Path:
    """Write the profile YAML (temporary name, then rename) once the temporary loads."""
    import yaml

    from rawsight_format.atomic import atomic_path

    path = Path(path)
    text = ("# Written by synth calibrate. Fields with 'files' and 'residual' were estimated\n"
            "# from the raw files; the rest come from the base profile with their sources.\n")
    text += yaml.safe_dump(dict(data), sort_keys=False, width=100, allow_unicode=True)
    with atomic_path(path, suffix=".tmp.yaml") as tmp:
        tmp.write_text(text, encoding="utf-8")
        try:
            load_profile(tmp)
        except InputError as exc:
            raise InputError(f"{path}: the calibrated profile would not load ({exc}); "
                             "not written") from None
    return path
