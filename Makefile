# rawsight: the two commands a new user types are `make demo` and `make test`.
# Both set everything up first (idempotent: a second run reuses .venv and takes seconds).

VENV    ?= .venv
PYTHON  ?= python3
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.rawsight-installed
EXTRAS  ?= dev,distributed,onnx
DEMO    ?= datasets/demo

.PHONY: setup llvm demo test bench clean help

help:
	@echo "make demo   set up, then run the pipeline on built-in defaults"
	@echo "make test   set up, then run the test suite"
	@echo "make bench  set up, then run the benchmarks in benchmarks/"

setup: $(STAMP) llvm

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[$(EXTRAS)]'
	@touch $(STAMP)

# Mitsuba's fast CPU variant (llvm_ad_rgb) needs libLLVM >= 16. Install Debian's
# libllvm19 when we are root and apt is there; otherwise say how and go on (the
# renderer then falls back to the slower scalar_rgb variant).
llvm: $(STAMP)
	@if $(PY) -c "import sys; from synth.render.variant import find_libllvm; sys.exit(not find_libllvm())"; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "installing Debian's libllvm19 for Mitsuba's llvm_ad_rgb variant"; \
	  (apt-get install -y -qq libllvm19 >/dev/null 2>&1 || \
	   (apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq libllvm19 >/dev/null 2>&1)) || \
	  echo "could not install libllvm19; rendering uses the slower scalar_rgb variant"; \
	else \
	  echo "note: no libLLVM >= 16 found; 'sudo apt-get install libllvm19' makes rendering ~5x faster."; \
	  echo "      going on with Mitsuba's scalar_rgb variant"; \
	fi

# The whole pipeline on a small default: render one scene, generate a small raw dataset,
# train a CPU-sized raw-cam detector for a few epochs, evaluate it, draw its detections.
# Resumable: a second run reuses the dataset and the trained run.
DEMO_RUN ?= runs/demo
DEMO_GEN ?= --n 16 --captures-per-scene 2 --width 300 --height 200 --spp 16 --seed 0
DEMO_TRAIN ?= --model raw-cam --preset cpu-small --epochs 4 --warmup-iters 8 --seed 0 \
	--device auto

demo: setup
	$(VENV)/bin/synth doctor
	$(VENV)/bin/synth render --seed 0 --out $(DEMO)-render --width 300 --height 200 --spp 16
	$(VENV)/bin/synth generate --out $(DEMO) $(DEMO_GEN)
	$(VENV)/bin/detector stats $(DEMO)
	$(VENV)/bin/detector train --data $(DEMO)#train --val $(DEMO)#test --out $(DEMO_RUN) \
	    $(DEMO_TRAIN) $$(test -f $(DEMO_RUN)/last.pt && echo --resume)
	$(VENV)/bin/detector evaluate --checkpoint $(DEMO_RUN)/best.pt --data $(DEMO)#test \
	    --out $(DEMO_RUN)/eval
	$(VENV)/bin/detector predict --checkpoint $(DEMO_RUN)/best.pt $(DEMO)#test \
	    --out $(DEMO_RUN)/predictions --score-thresh 0.3
	@echo
	@echo "demo done. Pictures to look at:"
	@echo "  rendered scene with its labels:   $(DEMO)-render/preview.png"
	@echo "  dataset statistics:               $(DEMO)/stats.png"
	@echo "  precision-recall curves:          $(DEMO_RUN)/eval/precision_recall.png"
	@echo "  detections drawn on test images:  $(DEMO_RUN)/predictions/*.png"

test: setup
	$(PY) -m pytest -q

bench: setup
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache $(DEMO) $(DEMO)-render $(DEMO_RUN)
