"""The opt-in LLVM target pin (synth.render.llvm_target): parsing, and that Dr.Jit takes it."""

from __future__ import annotations

import subprocess
import sys

import pytest

from synth.errors import InputError
from synth.render.llvm_target import ENV_VAR, apply_env_target, parse_target


@pytest.mark.parametrize("text", ["x86-64-v3", "x86-64-v3:6", "x86-64-v3:0", ":8", "a b:8",
                                  "x86-64-v3:128"])
def test_bad_target_is_one_clear_sentence(text):
    with pytest.raises(InputError, match=f"{ENV_VAR} = .* is not allowed; allowed: CPU:WIDTH"):
        parse_target(text)


def test_unset_or_empty_variable_pins_nothing():
    assert apply_env_target(None, {}) is None
    assert apply_env_target(None, {ENV_VAR: "  "}) is None


def test_dr_jit_takes_the_target_before_any_kernel():
    """In a fresh process (the pin is process-wide): after the LLVM backend starts, the
    pinned CPU and width are what libdrjit-core reports back."""
    code = (
        "import drjit as dr, drjit.llvm\n"
        "dr.llvm.Float(1.0)\n"
        "from synth.render.llvm_target import apply_env_target, llvm_target\n"
        "before = llvm_target(dr)\n"
        "after = apply_env_target(dr, {'RAWSIGHT_LLVM_TARGET': 'x86-64-v2:4'})\n"
        "print(before['vector_width'] is not None, after['cpu'], after['vector_width'],"
        " llvm_target(dr)['cpu'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.split() == ["True", "x86-64-v2", "4", "x86-64-v2"]
