"""The CPU that Dr.Jit's LLVM backend compiles kernels for: read it, or pin it (opt-in).

Dr.Jit compiles every kernel for the host (``-march=native``: on the development machine
LLVM target ``znver3``, vector width 8). libdrjit-core exports
``jit_llvm_set_target(cpu, features, vector_width)`` and the matching getters as C++
symbols that Dr.Jit 1.5's Python API does not expose; they are reached here through
``ctypes``. Pinning is opt-in, through the environment variable :data:`ENV_VAR`
(``RAWSIGHT_LLVM_TARGET=x86-64-v3:8``: LLVM CPU name, vector width), read when a
:class:`synth.render.renderer.Renderer` is made; it must act before any kernel is
compiled, and it changes the kernels' code, so it is process-wide (worker processes
inherit the variable). The CPU must be one the host can run: LLVM takes any name it
knows (``x86-64-v4`` on an AVX2-only host compiles AVX-512 code that stops the process
with an illegal instruction). What it does and does not change is measured in
docs/rendering.md ("Across machines").
"""

from __future__ import annotations

import ctypes
import os
import re
from collections.abc import Mapping
from pathlib import Path

from ..errors import InputError

#: Environment variable that pins the LLVM target: ``CPU:WIDTH`` (e.g. ``x86-64-v3:8``).
ENV_VAR = "RAWSIGHT_LLVM_TARGET"

# Itanium-mangled names of libdrjit-core's (Dr.Jit 1.5) target functions.
_SET_TARGET = "_Z19jit_llvm_set_targetPKcS0_j"
_TARGET_CPU = "_Z19jit_llvm_target_cpuv"
_TARGET_FEATURES = "_Z24jit_llvm_target_featuresv"
_VECTOR_WIDTH = "_Z21jit_llvm_vector_widthv"


def parse_target(text: str) -> tuple[str, int]:
    """``"CPU:WIDTH"`` as ``(cpu, vector_width)``; the width a power of two in 1..64.

    >>> parse_target("x86-64-v3:8")
    ('x86-64-v3', 8)
    >>> parse_target("haswell:3")
    Traceback (most recent call last):
    ...
    rawsight_format.errors.InputError: RAWSIGHT_LLVM_TARGET = 'haswell:3' is not allowed; allowed: CPU:WIDTH, an LLVM CPU name (e.g. x86-64-v3) and a vector width that is a power of two in 1..64 (e.g. x86-64-v3:8)
    """
    m = re.fullmatch(r"([A-Za-z0-9_.+-]+):([0-9]+)", text.strip())
    width = int(m.group(2)) if m else 0
    if not m or width < 1 or width > 64 or width & (width - 1):
        raise InputError(f"{ENV_VAR} = {text!r} is not allowed; allowed: CPU:WIDTH, an LLVM "
                         "CPU name (e.g. x86-64-v3) and a vector width that is a power of two "
                         "in 1..64 (e.g. x86-64-v3:8)")
    return m.group(1), width


def _core_library(drjit_module) -> ctypes.CDLL:
    """libdrjit-core of the imported Dr.Jit (already loaded: the same handle)."""
    path = Path(drjit_module.__file__).parent / "libdrjit-core.so"
    lib = ctypes.CDLL(str(path))
    getattr(lib, _TARGET_CPU).restype = ctypes.c_char_p
    getattr(lib, _TARGET_FEATURES).restype = ctypes.c_char_p
    getattr(lib, _VECTOR_WIDTH).restype = ctypes.c_uint32
    setter = getattr(lib, _SET_TARGET)
    setter.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_uint32]
    setter.restype = None
    return lib


def llvm_target(drjit_module) -> dict:
    """The LLVM backend's target: ``{"cpu", "features", "vector_width"}`` (None each
    before the LLVM backend has started)."""
    lib = _core_library(drjit_module)
    cpu = getattr(lib, _TARGET_CPU)()
    features = getattr(lib, _TARGET_FEATURES)()
    width = int(getattr(lib, _VECTOR_WIDTH)())
    return {"cpu": cpu.decode() if cpu else None,
            "features": features.decode() if features else None,
            "vector_width": width or None}


def set_llvm_target(drjit_module, cpu: str, vector_width: int,
                    features: str | None = None) -> dict:
    """Compile later kernels for ``cpu`` with ``vector_width`` lanes (``features``: an
    LLVM feature string such as ``+avx2,+fma``, or None for the CPU's own). Returns the
    target read back; :class:`InputError` if the backend did not take it (the LLVM
    backend not started: set the variant first)."""
    lib = _core_library(drjit_module)
    getattr(lib, _SET_TARGET)(cpu.encode(), features.encode() if features else None,
                              int(vector_width))
    now = llvm_target(drjit_module)
    if now["cpu"] != cpu or now["vector_width"] != int(vector_width):
        raise InputError(f"{ENV_VAR}: Dr.Jit's LLVM backend did not take target {cpu}:"
                         f"{vector_width} (it reports {now}); is an llvm_* variant active?")
    return now


def apply_env_target(drjit_module, environ: Mapping[str, str] | None = None) -> dict | None:
    """Pin the target from :data:`ENV_VAR` when it is set (see the module docstring);
    returns the target read back, or None when the variable is unset or empty."""
    text = (os.environ if environ is None else environ).get(ENV_VAR, "").strip()
    if not text:
        return None
    cpu, width = parse_target(text)
    return set_llvm_target(drjit_module, cpu, width)


__all__ = ["ENV_VAR", "apply_env_target", "llvm_target", "parse_target", "set_llvm_target"]
