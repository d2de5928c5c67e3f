# rawsight: the two commands a new user types are `make demo` and `make test`.
# Both set everything up first (idempotent: a second run reuses .venv and takes seconds).

VENV    ?= .venv
PYTHON  ?= python3
PY      := $(VENV)/bin/python
STAMP   := $(VENV)/.rawsight-installed
EXTRAS  ?= dev,distributed,onnx
DEMO    ?= datasets/demo

.PHONY: setup llvm assets chromium demo test bench clean help

help:
	@echo "make demo   set up, then run the pipeline on built-in defaults"
	@echo "make test   set up, then run the test suite"
	@echo "make bench  set up, then run the benchmarks in benchmarks/"

setup: $(STAMP) llvm assets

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

# The browser test of `detector view` (tests/test_view.py) drives Debian's chromium through
# chromium-driver (Selenium); a browser download at run time is not possible. Install them
# when we are root and apt is there; otherwise say how (the test then skips, or fails
# under CI=true).
chromium:
	@if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "installing Debian's chromium and chromium-driver for detector view's browser test"; \
	  (apt-get install -y -qq chromium chromium-driver >/dev/null 2>&1 || \
	   (apt-get update -qq >/dev/null 2>&1 && \
	    apt-get install -y -qq chromium chromium-driver >/dev/null 2>&1)) || \
	  echo "could not install chromium; detector view's browser test will not run"; \
	else \
	  echo "note: 'sudo apt-get install chromium chromium-driver' runs detector view's browser test"; \
	fi

# The asset library (CC-BY / CC0 models from Debian's sweethome3d-furniture, pinned and
# sha256-checked; see docs/assets.md): `synth assets install` fetches it with apt-get and
# caches what scenes/assets/sweethome3d.yaml uses (a second run takes a second). Without
# apt (or its download), say so and go on: scenes then use the procedural assets only.
assets: $(STAMP)
	@$(VENV)/bin/synth assets install || \
	  echo "note: no asset library (needs apt-get and Debian's sweethome3d-furniture); going on with procedural assets"

# The whole pipeline on a small default: render one scene, generate a small raw dataset,
# train a CPU-sized raw-cam detector for a few epochs, evaluate it, draw its detections,
# and write a page to look at the dataset and the detections.
# Resumable: a second run reuses the dataset and the trained run.
DEMO_RUN ?= runs/demo
DEMO_GEN ?= --n 16 --captures-per-scene 2 --width 300 --height 200 --spp 16 --seed 0
DEMO_TRAIN ?= --model raw-cam --preset cpu-small --epochs 4 --warmup-iters 8 --seed 0 \
	--device auto

# Without --config, synth render / generate use scenes/street-library.yaml (library models,
# textures, street context, clouds, slopes) when the asset library is installed, else the
# procedural scenes/street.yaml (and say so in one line); `synth doctor` says which.
DEMO_CONFIG ?=

demo: setup
	$(VENV)/bin/synth doctor
	$(VENV)/bin/synth render --seed 0 --out $(DEMO)-render --width 300 --height 200 --spp 16 $(DEMO_CONFIG)
	$(VENV)/bin/synth generate --out $(DEMO) $(DEMO_GEN) $(DEMO_CONFIG)
	$(VENV)/bin/detector stats $(DEMO)
	$(VENV)/bin/detector train --data $(DEMO)#train --val $(DEMO)#test --out $(DEMO_RUN) \
	    $(DEMO_TRAIN) $$(test -f $(DEMO_RUN)/last.pt && echo --resume)
	$(VENV)/bin/detector evaluate --checkpoint $(DEMO_RUN)/best.pt --data $(DEMO)#test \
	    --out $(DEMO_RUN)/eval
	$(VENV)/bin/detector predict --checkpoint $(DEMO_RUN)/best.pt $(DEMO)#test \
	    --out $(DEMO_RUN)/predictions --score-thresh 0.3
	$(VENV)/bin/detector view $(DEMO) --predictions $(DEMO_RUN) --out $(DEMO_RUN)/view --quiet
	@echo
	@echo "demo done. Pictures to look at:"
	@echo "  rendered scene with its labels:   $(DEMO)-render/preview.png"
	@echo "  dataset statistics:               $(DEMO)/stats.png"
	@echo "  precision-recall curves:          $(DEMO_RUN)/eval/precision_recall.png"
	@echo "  detections drawn on test images:  $(DEMO_RUN)/predictions/*.png"
	@echo "  dataset and detections, one page: $(DEMO_RUN)/view/index.html"

test: setup chromium
	$(PY) -m pytest -q

bench: setup
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache $(DEMO) $(DEMO)-render $(DEMO_RUN)
