# The two commands of the README's quick start: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test fuzz bench falsify clean experiments e1 e1-latency e1-model e2 e2-laser e3

# The virtual environment is (re)installed when pyproject.toml changes.
$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/krlgen build samples/cell.yaml -o KRC/
	$(BIN)/krlgen check KRC/
	$(BIN)/krlgen run KRC/R1/Program/PICK_DLO.src --cell samples/cell.yaml
	$(BIN)/krlgen verify KRC/ --seed 1
	$(BIN)/krlgen verify KRC/ --seed 1 --commissioning

test: $(STAMP)
	$(BIN)/python -m pytest

# The property tests long and random: new examples on every run, FUZZ times as many as in
# `make test` (which draws the same ones every time); failures are kept in .hypothesis/.
FUZZ ?= 20
fuzz: $(STAMP)
	KRLGEN_FUZZ=$(FUZZ) $(BIN)/python -m pytest -p no:cacheprovider --timeout 3600 \
		tests/test_build_properties.py tests/verifier/test_parser_properties.py \
		tests/verifier/test_syntax_errors.py tests/verifier/test_verify_properties.py \
		tests/verifier/test_check_sees_run_errors.py

# `krlgen falsify` on every sample cell (docs/falsify.md): BUDGET trials each, the counterexamples
# in build/falsify/<cell>/. A property broken is a finding (exit 1), not a reason to stop.
BUDGET ?= 500
falsify: $(STAMP)
	@for cell in samples/*.yaml; do \
		name=$$(basename $$cell .yaml); \
		$(BIN)/krlgen build $$cell -o build/falsify/$$name/KRC > /dev/null || exit 2; \
		echo "== $$cell"; \
		$(BIN)/krlgen falsify build/falsify/$$name/KRC --budget $(BUDGET) --seed 1 \
			--report build/falsify/$$name; test $$? -le 1 || exit 2; \
	done

bench: $(STAMP)
	$(BIN)/python bench/build_time.py
	$(BIN)/python bench/check_throughput.py
	$(BIN)/python bench/run_ticks.py
	$(BIN)/python bench/verify_trial.py
	$(BIN)/python bench/sweep.py

# The paper's experiments (docs/experiments.md): 100 seeded trials per condition each. A sweep
# exits 1 when a trial failed silently or crashed; that is a finding of the experiment, written
# into its table, not a reason to stop the others.
TRIALS ?= 100
SPEEDS := skill.v_scan=0.2,0.4,0.6,0.8
# The paper's skill: without the slow pass over a line the fast scan saw empty, which krlgen's
# skill adds before stepping closer (docs/generated-program.md). e1-recheck runs it with it.
PAPER := --vary skill.recheck_empty_scan=false
OUT := docs/experiments
define experiment
	mkdir -p $(OUT)/$(1)
	$(BIN)/krlgen build $(2) -o build/experiments/$(1) > /dev/null
	$(BIN)/krlgen verify build/experiments/$(1) --trials $(TRIALS) --seed 1 $(3) \
		--report $(OUT)/$(1) > $(OUT)/$(1)/table.txt; test $$? -le 1
	cat $(OUT)/$(1)/table.txt
endef

experiments: e1 e1-latency e1-model e1-recheck e2 e2-laser e3

e1: $(STAMP)
	$(call experiment,e1,samples/cell.yaml,--vary $(SPEEDS) $(PAPER))

e1-latency: $(STAMP)
	$(call experiment,e1-latency,samples/cell.yaml,--vary $(SPEEDS) --vary skill.latency_compensation=true $(PAPER))

# E1 with the model's uncertain parameters drawn per trial (docs/cell-file.md): how much of the
# prediction is the model's, not the trials'.
e1-model: $(STAMP)
	$(call experiment,e1-model,samples/cell.yaml,--vary $(SPEEDS) --model-uncertainty $(PAPER))

e1-recheck: $(STAMP)
	$(call experiment,e1-recheck,samples/cell.yaml,--vary $(SPEEDS))

e2: $(STAMP)
	$(call experiment,e2-a-white,samples/cable_a_white.yaml,--vary $(SPEEDS) $(PAPER))
	$(call experiment,e2-c,samples/cable_c.yaml,--vary $(SPEEDS) $(PAPER))

# Cable form C with a laser B1 instead of the infrared one (not in the paper, which expects
# that a laser's small spot can slip between the bundle's wires).
e2-laser: $(STAMP)
	$(call experiment,e2-c-laser,samples/cable_c_laser.yaml,--vary $(SPEEDS) $(PAPER))

e3: $(STAMP)
	$(call experiment,e3-d080,samples/cable_c.yaml,--vary skill.v_scan=0.6 $(PAPER))
	$(call experiment,e3-d100,samples/cable_c_d100.yaml,--vary skill.v_scan=0.6 $(PAPER))

clean:
	rm -rf $(VENV) KRC build *.egg-info
