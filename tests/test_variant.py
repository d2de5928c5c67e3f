"""The Mitsuba variant chooser."""

from __future__ import annotations

import subprocess
import sys

import pytest

from synth.errors import InputError
from synth.render.variant import choose_variant, find_libllvm, llvm_major_version


def test_no_llvm_picks_scalar(monkeypatch):
    monkeypatch.delenv("RAWSIGHT_VARIANT", raising=False)
    choice = choose_variant(llvm_path=None, cuda=False)
    assert choice.variant == "scalar_rgb"
    assert "libLLVM" in choice.reason


def test_llvm_found_picks_llvm(monkeypatch):
    monkeypatch.delenv("RAWSIGHT_VARIANT", raising=False)
    choice = choose_variant(llvm_path="/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1", cuda=False)
    assert choice.variant == "llvm_ad_rgb"
    assert choice.env["DRJIT_LIBLLVM_PATH"].endswith("libLLVM.so.19.1")


def test_cuda_preferred(monkeypatch):
    monkeypatch.delenv("RAWSIGHT_VARIANT", raising=False)
    assert choose_variant(llvm_path=None, cuda=True).variant == "cuda_ad_rgb"


def test_override(monkeypatch):
    monkeypatch.setenv("RAWSIGHT_VARIANT", "scalar_rgb")
    choice = choose_variant(llvm_path="/x/libLLVM.so.19.1", cuda=True)
    assert choice.variant == "scalar_rgb" and "RAWSIGHT_VARIANT" in choice.reason


def test_bad_override(monkeypatch):
    monkeypatch.setenv("RAWSIGHT_VARIANT", "gpu_fast")
    with pytest.raises(InputError, match="gpu_fast"):
        choose_variant()


def test_bad_override_cli_is_clear(monkeypatch):
    env = {"RAWSIGHT_VARIANT": "gpu_fast", "PATH": "/usr/bin:/bin"}
    proc = subprocess.run([sys.executable, "-m", "synth.cli", "doctor"], capture_output=True,
                          text=True, env=env)
    assert proc.returncode == 2
    assert "gpu_fast" in proc.stderr and "Traceback" not in proc.stderr


def test_llvm_versions_from_names(tmp_path, monkeypatch):
    monkeypatch.delenv("DRJIT_LIBLLVM_PATH", raising=False)
    assert llvm_major_version("/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1") == 19
    assert llvm_major_version("/usr/lib/x86_64-linux-gnu/libLLVM-15.so.1") == 15
    (tmp_path / "libLLVM-15.so.1").write_bytes(b"")
    (tmp_path / "libLLVM.so.18.1").write_bytes(b"")
    assert find_libllvm((str(tmp_path / "libLLVM*"),)) == str(tmp_path / "libLLVM.so.18.1")
    (tmp_path / "libLLVM.so.18.1").unlink()
    assert find_libllvm((str(tmp_path / "libLLVM*"),)) is None


def test_doctor_reports(monkeypatch):
    proc = subprocess.run([sys.executable, "-m", "synth.cli", "doctor"], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for word in ("python", "torch", "torchvision", "mitsuba", "drjit", "rawpy", "numpy",
                 "variant", "cpu threads"):
        assert word in proc.stdout
