"""The render backend interface (``synth.render.backend``): the Mitsuba renderer declares and
satisfies it, a second backend makes a dataset through it, and a backend that breaks the
contract gets one sentence per item."""

from __future__ import annotations

import inspect
import json
from dataclasses import dataclass

import numpy as np
import pytest

from synth import units
from synth.dataset.generate import generate_dataset
from synth.dataset.item import build_job
from synth.errors import InputError
from synth.render.backend import RenderBackend, RenderOutput, check_render_output
from synth.render.renderer import Renderer, RenderResult
from synth.scene import CameraSpec, Scene, make_daylight, make_street


@dataclass
class FlatOutput:
    radiance: np.ndarray
    instances: np.ndarray
    labels: list
    stats: dict


class FlatBackend:
    """A second backend: a grey world lit as the scene's sun and sky light it (no
    geometry), the same bytes for the same seed; it does not subclass RenderBackend."""

    def __init__(self, shape_error: bool = False):
        self.shape_error = shape_error

    def render(self, scene, *, width, height, spp, seed):
        luminance = 0.18 * max(scene.lighting.illuminance_lux, 1.0) / np.pi
        grain = 1.0 + 0.01 * np.random.default_rng(seed).standard_normal((height, width, 1))
        radiance = (units.radiance_from_luminance(luminance) * grain).astype(np.float32)
        if self.shape_error:
            radiance = radiance[:, :-1]
        return FlatOutput(radiance, np.zeros((height, width), np.uint16), [],
                          {"variant": "flat", "spp": spp})


class NoFieldsBackend:
    def render(self, scene, *, width, height, spp, seed):
        return {"radiance": np.zeros((height, width, 3), np.float32)}


def test_mitsuba_renderer_declares_the_protocol_with_the_same_signature():
    assert issubclass(Renderer, RenderBackend)
    declared = inspect.signature(RenderBackend.render).parameters
    mitsuba = inspect.signature(Renderer.render).parameters
    assert [(p.name, p.kind) for p in mitsuba.values()] == \
        [(p.name, p.kind) for p in declared.values()]
    assert all(p.default is inspect.Parameter.empty for p in mitsuba.values())


def test_mitsuba_renderer_satisfies_the_protocol_at_runtime():
    renderer = Renderer(denoise=False)
    camera = CameraSpec(focal_length_mm=35.0, position_m=(0.0, 1.4, 0.0),
                        look_at_m=(0.0, 1.2, 10.0))
    scene = Scene(objects=(), street=make_street(), lighting=make_daylight(), camera=camera,
                  seed=0)
    assert isinstance(renderer, RenderBackend)
    out = renderer.render(scene, width=16, height=12, spp=1, seed=0)
    assert isinstance(out, RenderResult) and isinstance(out, RenderOutput)
    assert check_render_output(out, 16, 12) is out
    assert out.radiance.dtype == np.float32 and out.instances.dtype == np.uint16
    assert (out.radiance > 0).any() and out.labels == []


def test_a_second_backend_makes_a_complete_dataset(tmp_path):
    backend = FlatBackend()
    assert isinstance(backend, RenderBackend) and not isinstance(backend, Renderer)
    job = build_job(width=32, height=24, spp=2, seed=4)
    report = generate_dataset(job, tmp_path / "flat", 2, renderer=backend, progress=False)
    assert report["failed"] == {} and report["made"] == ["000000", "000001"]
    manifest = json.loads((tmp_path / "flat" / "manifest.json").read_text())
    assert manifest["ids"] == ["000000", "000001"]
    again = generate_dataset(job, tmp_path / "again", 2, renderer=FlatBackend(), progress=False)
    assert again["failed"] == {}
    for name in ("raw/000000.dng", "raw/000001.dng"):  # same seed, same bytes
        assert (tmp_path / "flat" / name).read_bytes() == (tmp_path / "again" / name).read_bytes()


@pytest.mark.parametrize("backend, sentence", [
    (FlatBackend(shape_error=True), "returned radiance of shape (24, 31, 3), expected (24, 32, 3)"),
    (NoFieldsBackend(), "returned a dict without radiance, instances, labels, stats"),
])
def test_a_backend_breaking_the_contract_fails_each_item_in_one_sentence(tmp_path, backend,
                                                                        sentence):
    job = build_job(width=32, height=24, spp=2, seed=4)
    report = generate_dataset(job, tmp_path / "bad", 2, renderer=backend, progress=False)
    assert sorted(report["failed"]) == ["000000", "000001"] and report["manifest"] is None
    for item, reason in report["failed"].items():
        assert f"item {item}: the renderer {sentence}" in reason
        assert "Traceback" not in reason and "\n" not in reason.strip()


def test_check_render_output_names_the_wrong_field():
    good = FlatOutput(np.zeros((4, 6, 3), np.float32), np.zeros((4, 6), np.uint16), [], {})
    assert check_render_output(good, 6, 4) is good
    bad = FlatOutput(good.radiance, np.zeros((4, 5), np.uint16), [], {})
    with pytest.raises(InputError, match=r"the renderer returned instances of shape \(4, 5\)"):
        check_render_output(bad, 6, 4)
