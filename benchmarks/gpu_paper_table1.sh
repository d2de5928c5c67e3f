#!/usr/bin/env bash
# A first GPU figure for issue 10: the paper-sized raw and raw-cam models (ResNet-50 + FPN
# on the full mosaic, batch 4, SGD lr 0.002: `--preset paper`) trained on the synthetic
# benchmark, evaluated on its test split, one seed each. NOT YET RUN: written on the 2-core
# CPU-only machine; the first session lent a GPU runs it and records what it printed.
#
#   bash benchmarks/gpu_paper_table1.sh        (from the repository root)
#
# EPOCHS (default 10) replaces the paper's 500 to fit a short GPU lease: 10 epochs of the
# 640 benchmark images are 1,600 steps per model. The benchmark (170 MB, more than a device
# call carries) is generated first with the command of results/README.md when DATA does not
# hold it; Mitsuba then renders with cuda_ad_rgb where a CUDA GPU is present.
# Outputs: $OUT/table1-paper-gpu/{table1.md,table1.png,table1-runs.csv,summary.json} and
# each run's metrics.csv / eval/metrics.json.
set -euo pipefail
PY=${PY:-python}
OUT=${OUT:-$(mktemp -d)}
DATA=${DATA:-datasets/bench}
EPOCHS=${EPOCHS:-10}
export PYTHONPATH=$PWD
echo "== environment"; nvidia-smi --query-gpu=name,memory.total --format=csv,noheader
$PY -c "import torch; print('torch', torch.__version__, 'cuda', torch.cuda.is_available())"
if [ ! -f "$DATA/manifest.json" ]; then
    echo "== generating the benchmark into $DATA"
    time $PY -m synth.cli generate --config datasets/bench.yaml \
        --sensor datasets/bench-camera.yaml --n 200 --captures-per-scene 4 --seed 0 \
        --width 300 --height 200 --spp 32 --out "$DATA" --quiet
fi
echo "== paper-sized raw and raw-cam, $EPOCHS epochs each, --device cuda"
time $PY -m detector experiment table1 --train "$DATA#train" --test "$DATA#test" \
    --preset paper --kinds raw,raw-cam --seeds 1 --set "epochs=$EPOCHS" --device cuda \
    --quiet --out "$OUT/table1-paper-gpu"
cat "$OUT/table1-paper-gpu/table1.md"
echo "gpu_paper_table1: done; outputs in $OUT/table1-paper-gpu"
