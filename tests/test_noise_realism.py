"""The D3200 model's noise against real D3200 measurements (darktable's noise profile).

Source of the coefficients (scenes/sensors/reference/darktable-nikon-d3200-noise.json): darktable ``data/noiseprofiles.json``, repository
darktable-org/darktable, commit 0001d6291804c66d63078fa3bc248fa827c48e9e, maker "Nikon",
model "D3200" (comment "nikon d3200 by Aurelien Deharbe"); darktable is GPL-3.0 and so are
its data files. ``variance = a x + b`` with ``x = (v - black) / (white - black)``.

darktable measures ``a, b`` as the HH band of a one-level Haar transform of the
PPG-demosaiced, normalised raw (``tools/noise/noiseprofile.c``), not per photosite: for
white raw noise that band keeps a fraction ``f`` of the photosite variance (0.25 without
demosaicing, ~0.08 for green after PPG), simulated here with the benchmark's PPG
(``benchmarks/bench_noise_realism.py``). Green is compared: darktable normalises white
balance to green, while its R and B slopes also carry the profiling shot's white balance and
light colour (demosaicing couples the channels), which the entry does not record.

Tolerances, from the data:
- shot-noise slope S (green, per photosite): factor 1.3. Measured model / darktable 1.10-1.22.
  Uncertainty of the reference: the white level darktable normalised by (rawspeed 3880 or
  LibRaw 4025: 3.6 %), PPG's channel coupling with the shot's unknown colour (~5 %: the
  benchmark's two comparison routes differ by that), and the entry's own ISO-to-ISO scatter
  (a should double per stop; it deviates by up to 8 %).
- offset O (green, per photosite): factor 2. darktable's b is the intercept of a fit weighted
  to mid-tones; its ISO-to-ISO steps range 1.6x-3.1x and R/G/B disagree by 1.2x-2.7x at one
  ISO, so a single value is uncertain by about that. ISO 200 and ISO 6400 fall outside and
  are marked xfail with the measured ratio (a real difference for the lead to decide on).
- the 300 x 200 benchmark frame's green noise std at 10 % of white: within 15 % (measured
  model 5-13 % above darktable's scaled to the same averaging).
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

# ISO -> (a [R, G, B], b [R, G, B]), darktable's entry as copied into the repository's
# reference data file (source and licence inside it; see the module docstring).
DARKTABLE_D3200 = {int(iso): (v["a_rgb"], v["b_rgb"]) for iso, v in json.loads(
    (ROOT / "scenes/sensors/reference/darktable-nikon-d3200-noise.json").read_text())["iso"].items()}
G = 1
S_FACTOR = 1.3
O_FACTOR = 2.0
STD_TOL = 0.15
EXPOSURE_TIME_S = 0.01


def _bench():
    spec = importlib.util.spec_from_file_location(
        "bench_noise_realism", ROOT / "benchmarks" / "bench_noise_realism.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def setup():
    from synth.sensor.model import SensorModel, load_profile

    bench = _bench()
    model = SensorModel(load_profile("nikon-d3200"))
    f = bench.transfer_factors(np.random.default_rng(1), size=256)
    return bench, model, f


def _profiles(setup, iso):
    bench, model, _ = setup
    single, binned = bench.model_profiles(model, iso, 300, 200, np.random.default_rng(2))
    return single, binned


def test_transfer_factor_of_darktables_measurement(setup):
    _, _, f = setup
    # white noise without demosaicing: 1/4; PPG correlates neighbours and lowers it
    assert 0.06 < f[G] < 0.10
    assert 0.07 < f[0] < 0.12 and 0.07 < f[2] < 0.12


@pytest.mark.parametrize("iso", sorted(DARKTABLE_D3200))
def test_shot_noise_slope_per_photosite(setup, iso):
    _, _, f = setup
    single, _ = _profiles(setup, iso)
    s_dt = DARKTABLE_D3200[iso][0][G] / f[G]
    ratio = single[2 * G] / s_dt
    assert 1 / S_FACTOR < ratio < S_FACTOR, f"ISO {iso}: model S / darktable S = {ratio:.3f}"


_O_XFAIL = {
    200: "model O / darktable O = 0.427 (model read noise 2.9 e- vs darktable-implied 5.4 e-)",
    6400: "model O / darktable O = 2.702 (model read noise 2.0 e- vs darktable-implied 1.5 e-)",
}


@pytest.mark.parametrize("iso", [
    pytest.param(i, marks=pytest.mark.xfail(reason=_O_XFAIL[i], strict=True, raises=AssertionError))
    if i in _O_XFAIL
    else i for i in sorted(DARKTABLE_D3200)])
def test_read_noise_offset_per_photosite(setup, iso):
    _, _, f = setup
    single, _ = _profiles(setup, iso)
    o_dt = DARKTABLE_D3200[iso][1][G] / f[G]
    ratio = single[2 * G + 1] / o_dt
    assert 1 / O_FACTOR < ratio < O_FACTOR, f"ISO {iso}: model O / darktable O = {ratio:.3f}"


@pytest.mark.parametrize("iso", sorted(DARKTABLE_D3200))
def test_benchmark_frame_noise_at_ten_percent(setup, iso):
    """300 x 200, area model: the mean of n green photosites, darktable's per photosite / n."""
    from synth.sensor.photosites import area_photosites

    _, model, f = setup
    p = model.profile
    n = area_photosites(p.width, p.height, 300, 200).counts[G]
    _, binned = _profiles(setup, iso)
    a, b = DARKTABLE_D3200[iso][0][G] / f[G] / n, DARKTABLE_D3200[iso][1][G] / f[G] / n
    x = 0.1
    std_model = math.sqrt(binned[2 * G] * x + binned[2 * G + 1])
    std_dt = math.sqrt(a * x + b)
    assert abs(std_model / std_dt - 1) < STD_TOL, \
        f"ISO {iso}: binned std model / darktable = {std_model / std_dt:.3f}"
