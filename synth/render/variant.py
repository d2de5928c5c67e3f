"""Choose the Mitsuba 3 variant the renderer runs on, and say why.

One function decides, :func:`choose_variant`; the renderer, ``synth doctor`` and the
benchmarks all call it. Order of preference:

1. ``RAWSIGHT_VARIANT`` (environment) when set: used as given, after checking the name.
2. ``cuda_ad_rgb`` when a CUDA GPU is usable (``nvidia-smi``-free check: libcuda loads).
3. ``llvm_ad_rgb`` when a libLLVM of version 16 or newer is found (Dr.Jit's LLVM
   backend crashes on LLVM 15 with "Cannot select ... fminimum").
4. ``scalar_rgb`` otherwise (always available, several times slower).

Choosing a variant also sets ``DRJIT_LIBLLVM_PATH`` for Dr.Jit, in the returned
:class:`VariantChoice` (the caller applies it with :meth:`VariantChoice.apply`), so no
global state is changed behind the caller's back.
"""

from __future__ import annotations

import ctypes
import glob
import os
import re
from dataclasses import dataclass, field

from ..errors import InputError

KNOWN_VARIANTS = (
    "scalar_rgb",
    "scalar_spectral",
    "llvm_ad_rgb",
    "llvm_ad_spectral",
    "cuda_ad_rgb",
    "cuda_ad_spectral",
)
MIN_LLVM_MAJOR = 16

# Where distributions put libLLVM; searched newest version first.
LLVM_SEARCH_GLOBS = (
    "/usr/lib/x86_64-linux-gnu/libLLVM.so.*",
    "/usr/lib/x86_64-linux-gnu/libLLVM-*.so*",
    "/usr/lib/aarch64-linux-gnu/libLLVM.so.*",
    "/usr/lib/aarch64-linux-gnu/libLLVM-*.so*",
    "/usr/lib/llvm-*/lib/libLLVM*.so*",
    "/usr/local/lib/libLLVM*.so*",
    "/opt/homebrew/opt/llvm/lib/libLLVM.dylib",
    "/usr/local/opt/llvm/lib/libLLVM.dylib",
)


@dataclass(frozen=True)
class VariantChoice:
    """The chosen Mitsuba variant, the reason, and the environment it needs."""

    variant: str
    reason: str
    llvm_path: str | None = None
    env: dict[str, str] = field(default_factory=dict)

    def apply(self) -> None:
        """Export the environment Dr.Jit needs (call before ``import mitsuba``)."""
        os.environ.update(self.env)


def llvm_major_version(path: str) -> int | None:
    """Major version of a libLLVM shared library, from its file name (None if unknown)."""
    name = os.path.basename(path)
    m = re.search(r"libLLVM[-.]?(?:so\.)?(\d+)", name)
    if m:
        return int(m.group(1))
    return None


def find_libllvm(search_globs: tuple[str, ...] = LLVM_SEARCH_GLOBS,
                 min_major: int = MIN_LLVM_MAJOR) -> str | None:
    """Path of the newest libLLVM with major version >= ``min_major``, or None.

    ``DRJIT_LIBLLVM_PATH``, when set and pointing at a file, is tried first.
    """
    candidates: list[tuple[int, str]] = []
    env_path = os.environ.get("DRJIT_LIBLLVM_PATH")
    if env_path and os.path.isfile(env_path):
        major = llvm_major_version(env_path)
        if major is None or major >= min_major:
            return env_path
    for pattern in search_globs:
        for path in glob.glob(pattern):
            major = llvm_major_version(path)
            if major is not None and major >= min_major and os.path.isfile(path):
                candidates.append((major, path))
    if not candidates:
        return None
    candidates.sort(key=lambda t: (-t[0], len(t[1])))
    return candidates[0][1]


def cuda_usable() -> bool:
    """True when the CUDA driver library loads and reports at least one device."""
    for name in ("libcuda.so.1", "libcuda.so", "nvcuda.dll"):
        try:
            lib = ctypes.CDLL(name)
        except OSError:
            continue
        try:
            if lib.cuInit(0) != 0:
                return False
            count = ctypes.c_int(0)
            if lib.cuDeviceGetCount(ctypes.byref(count)) != 0:
                return False
            return count.value > 0
        except AttributeError:
            return False
    return False


def choose_variant(
    override: str | None = None,
    *,
    llvm_path: str | None | bool = True,
    cuda: bool | None = None,
) -> VariantChoice:
    """Pick the Mitsuba variant.

    Args:
        override: a variant name; defaults to ``$RAWSIGHT_VARIANT``. Unknown names raise
            :class:`InputError`.
        llvm_path: ``True`` searches for libLLVM >= 16; a string uses that path; ``None``
            or ``False`` means "no libLLVM available" (for tests).
        cuda: force the CUDA check's answer (None: detect).

    >>> choose_variant(override="scalar_rgb").variant
    'scalar_rgb'
    """
    if override is None:
        override = os.environ.get("RAWSIGHT_VARIANT") or None
    if override is not None:
        if override not in KNOWN_VARIANTS:
            raise InputError(
                f"RAWSIGHT_VARIANT={override!r} is not a Mitsuba variant rawsight knows; "
                f"choose one of {', '.join(KNOWN_VARIANTS)}"
            )
        env: dict[str, str] = {}
        path = None
        if override.startswith("llvm_"):
            path = find_libllvm() if llvm_path is True else (llvm_path or None)
            if path:
                env["DRJIT_LIBLLVM_PATH"] = path
        return VariantChoice(override, "set by RAWSIGHT_VARIANT", path, env)

    if cuda is None:
        cuda = cuda_usable()
    if cuda:
        return VariantChoice("cuda_ad_rgb", "a CUDA GPU is usable")

    path = find_libllvm() if llvm_path is True else (llvm_path or None)
    if path:
        major = llvm_major_version(path)
        return VariantChoice(
            "llvm_ad_rgb",
            f"libLLVM {major if major else '?'} (>= {MIN_LLVM_MAJOR}) found at {path}",
            path,
            {"DRJIT_LIBLLVM_PATH": path},
        )
    return VariantChoice(
        "scalar_rgb",
        f"no libLLVM >= {MIN_LLVM_MAJOR} found (install Debian's libllvm19 for the ~5x "
        "faster llvm_ad_rgb variant); using the scalar CPU variant",
    )


def load_mitsuba(choice: VariantChoice | None = None):
    """Apply the choice, import Mitsuba, set its variant; return the ``mitsuba`` module.

    Falls back to ``scalar_rgb`` (with a reason) when the chosen JIT variant fails to
    initialise. Returns ``(mi, choice)`` with the choice that actually runs.
    """
    choice = choice or choose_variant()
    choice.apply()
    import mitsuba as mi

    try:
        mi.set_variant(choice.variant)
    except (ImportError, AttributeError, RuntimeError) as exc:
        if choice.variant == "scalar_rgb":
            raise
        fallback = VariantChoice(
            "scalar_rgb", f"{choice.variant} failed to start ({exc}); using scalar_rgb"
        )
        mi.set_variant("scalar_rgb")
        return mi, fallback
    return mi, choice
