#!/usr/bin/env bash
# GPU checks for issue 13, for a machine with one CUDA GPU. NOT YET RUN: written on a
# CPU-only machine; the first session with a GPU runs it and records what it printed.
#
#   bash benchmarks/gpu_check.sh            (from the repository root; ~5 minutes)
#
# 1. `detector train --device cuda` on the generator fixture (float32), 2. the same with
# --amp (float16 autocast + GradScaler + channels_last), with the step times and the AMP
# speed ratio from benchmarks/bench_model.py --only amp, 3. `synth render` with Mitsuba's
# cuda_ad_rgb variant. Stops at the first failure.
set -euo pipefail
PY=${PY:-python}
OUT=${OUT:-$(mktemp -d)}
export PYTHONPATH=$PWD
echo "== environment"; nvidia-smi --query-gpu=name,memory.total --format=csv,noheader
$PY -c "import torch; print('torch', torch.__version__, 'cuda', torch.cuda.is_available())"
COMMON=(--data datasets/fixtures/synth8 --val datasets/fixtures/synth8 --model raw-cam
        --backbone resnet18 --epochs 3 --warmup-iters 2 --box-batch-size 64
        --box-head-width 256 --rpn-batch-size 64 --device cuda --quiet)
echo "== 1. train --device cuda (float32)"
time $PY -m detector train "${COMMON[@]}" --out "$OUT/cuda-fp32"
echo "== 2. train --device cuda --amp (float16 + GradScaler + channels_last)"
time $PY -m detector train "${COMMON[@]}" --amp --out "$OUT/cuda-amp"
$PY - "$OUT" <<'PYEOF'
import csv, sys
for run in ("cuda-fp32", "cuda-amp"):
    rows = list(csv.DictReader(open(f"{sys.argv[1]}/{run}/metrics.csv")))
    print(run, [(r["epoch"], round(float(r["loss"]), 4), r["val_map_50"], r["seconds"]) for r in rows])
PYEOF
$PY benchmarks/bench_model.py --only amp --device cuda --repeats 5
echo "== 3. synth render with cuda_ad_rgb"
time $PY -m synth.cli render --seed 0 --out "$OUT/render" --width 300 --height 200 --spp 16 \
    --variant cuda_ad_rgb
ls -l "$OUT/render"
echo "gpu_check: all three checks ran; outputs in $OUT"
