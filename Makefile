# invman: every target does its own set-up on a fresh machine (venv, torch first, Vulkan driver).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
TASK ?= pushcube

.PHONY: setup test test-fast demo bench reproduce train report lint clean

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/setup_vulkan.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e '.[dev,fast-downward,distributed]'
	bash scripts/setup_vulkan.sh $(PY)
	# byte-compile the sources once: where PYTHONDONTWRITEBYTECODE is set, every command would
	# otherwise compile its modules anew, most of a short invman plan (results/NOTES.md)
	$(PY) -m compileall -q invman grounding
	touch $(STAMP)

# ruff, mypy and the layer contract (import-linter, pyproject.toml [tool.importlinter])
lint: setup
	$(VENV)/bin/ruff check invman grounding tests bench analyses sweeps
	$(VENV)/bin/ruff format --check invman grounding tests bench analyses sweeps
	$(VENV)/bin/mypy
	$(VENV)/bin/lint-imports

test: lint
	$(PY) -m pytest -q

test-fast: setup
	$(PY) -m pytest -q -m "not sim"

demo: setup
	bash scripts/demo.sh $(TASK)

# minutes: the micro-benchmarks, each printing its figures
bench: setup
	$(PY) bench/bench_primitives.py --seeds 0:100
	$(PY) bench/bench_prefix.py --task $(TASK) --seeds 0:100
	$(PY) bench/bench_planners.py --suite tests/fixtures/ipc
	$(PY) bench/bench_symbolic.py --task $(TASK)
	$(PY) bench/bench_training.py --task $(TASK)
	$(PY) bench/bench_training.py --task $(TASK) --steps 6000 --method sweeps/pushcube.toml:reward_alone
	$(PY) bench/bench_step_costs.py --task $(TASK)
	$(PY) bench/bench_eval_scale.py --task $(TASK)

# hours: every trained row of the reports (3 training seeds x every trained method), the critics'
# values, then the reports
reproduce: setup
	$(VENV)/bin/invman sweep sweeps/pushcube.toml --workers auto
	$(VENV)/bin/invman sweep sweeps/pullcube.toml --workers auto
	$(VENV)/bin/invman sweep sweeps/pickcube.toml --workers auto
	$(VENV)/bin/invman sweep sweeps/stackcube.toml --workers auto
	$(VENV)/bin/invman sweep sweeps/stackpyramid.toml --workers auto
	$(VENV)/bin/invman sweep sweeps/turncube.toml --workers auto
	$(PY) analyses/critic_values.py --write $(foreach m,ours two_sided unbounded reward_alone two_sided_alone unbounded_alone,$(foreach k,0 1 2,results/train/$(m)-seed$(k)))
	for task in pullcube pickcube stackcube stackpyramid; do $(VENV)/bin/invman report results/$$task; done
	$(VENV)/bin/invman report results

# the shipped policies: this command made domains/<task>/policy.zip from the best of seeds 0-2 on
# validation episodes from the training handoffs (invman select; see results/NOTES.md)
# seeds 1 and 2 and the selection read seed 0's handoff pool: a copied pool trains as a made one
train: setup
	for seed in 0 1 2; do \
	  out=runs/$(TASK)/ours-seed$$seed; \
	  if [ $$seed -gt 0 ] && [ ! -f $$out/handoffs.pt ]; then mkdir -p $$out && cp runs/$(TASK)/ours-seed0/handoffs.pt $$out/; fi; \
	  $(VENV)/bin/invman train --task $(TASK) --steps 20000 --seed $$seed --out $$out || exit 1; \
	done
	$(VENV)/bin/invman select --task $(TASK) --policies runs/$(TASK)/ours-seed*/policy.zip \
	  --handoffs runs/$(TASK)/ours-seed0/handoffs.pt --copy-to runs/$(TASK)/selected.zip
	# invman never writes into a task folder: shipping the chosen policy is the maintainer's own copy
	cp runs/$(TASK)/selected.zip domains/$(TASK)/policy.zip

report: setup
	$(VENV)/bin/invman report results

clean:
	rm -rf $(VENV) runs .pytest_cache
