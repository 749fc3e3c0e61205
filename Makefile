# bedsim: everything a fresh machine needs, through a local virtualenv.
#   make demo   build the shipped demo bed and run it
#   make test   run the test suite (all of it, the slow tests included)
#   make test-fast  the suite less the tests marked slow (under a minute on a
#               warm kernel cache)
#   make lint   ruff over bedsim, tests and scripts (configured in pyproject.toml)
#   make bench  write the benchmark reports under benchmarks/ (among them the
#               size of run files against output.compression: output_size.md)
#   make bench-dt  speed against error of the time step (benchmarks/dt.md;
#               8 members, 2 at a time: about 35 minutes on two cores)
#   make bench-long  a 60 s run of the paper bed with each engine for moving
#               contacts: does transport hold up? (benchmarks/long_run.md;
#               over an hour per engine on one core, resumable by engine)
#   make sweep-scale SCALES="1.0 1.2 1.4"  one run per velocity scale factor on
#               one bed, then analyze them together; `make -j2 sweep-scale ...`
#               runs two at a time (CASE=... picks the case, configs/demo.yaml)
#   make fig8, make fig13  the paper's Fig. 8 (both beds) and Fig. 13 as sweeps
#               (bedsim sweep --jobs $(JOBS), then analyze into docs/figures/)
#   make paper-figures  the paper's mixed bed: 5 s of turbulent flow, 2 s of
#               still water, tilt tests before and after, analysis into
#               docs/figures/paper_mixed_large (the paper's 1.00 x 0.10 m bed,
#               11,000 grains: about 9 minutes on one core), the same on the
#               shipped 0.20 x 0.05 m bed into docs/figures/paper_mixed, and
#               the tilt test of a dynamically built bed (about 4 minutes)
#   make validate-saltation  one grain saltating over a fixed bed against
#               Sklar & Dietrich (2004), every combination of forcing.profile,
#               physics.lift and collisions.law (benchmarks/saltation.md; about
#               5 minutes, resumable)

PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
BEDSIM  = $(VENV)/bin/bedsim
OUT    ?= out

PAPER   = $(OUT)/paper_mixed
FIGS   ?= docs/figures/paper_mixed

.PHONY: demo test test-fast lint bench bench-compile bench-dt bench-long env clean paper-figures render-deps \
        sweep-scale fig8 fig13 validate-saltation

$(VENV)/.installed: pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

env: $(VENV)/.installed

demo: env
	mkdir -p $(OUT)
	$(BEDSIM) build-bed configs/demo.yaml -o $(OUT)/demo_bed.nc
	$(BEDSIM) run configs/demo.yaml --bed $(OUT)/demo_bed.nc -o $(OUT)/demo_run.nc
	$(BEDSIM) tilt-test $(OUT)/demo_bed.nc -o $(OUT)/demo_tilt.nc
	$(BEDSIM) analyze $(OUT)/demo_run.nc --tilt-before $(OUT)/demo_tilt.nc -o $(OUT)/demo_analysis
	$(BEDSIM) render $(OUT)/demo_run.nc --frames -1 -o $(OUT)/demo_render
	@echo "demo outputs: $(abspath $(OUT))/demo_bed.nc (the bed), $(abspath $(OUT))/demo_run.nc (0.2 s run),"
	@echo "  $(abspath $(OUT))/demo_tilt.nc (pocket angles of the bed), $(abspath $(OUT))/demo_analysis/ (table and figures),"
	@echo "  $(abspath $(OUT))/demo_render/ (a picture of the last frame)"

# OVITO for `bedsim render` (optional): its Python package and, on Debian, the
# software Vulkan driver it needs even for its Tachyon ray tracer (root)
render-deps: env
	apt-get install -y -q libvulkan1 mesa-vulkan-drivers
	$(PY) -m pip install --quiet -e '.[render]'

test: env
	$(PY) -m pytest -q

test-fast: env
	$(PY) -m pytest -q -m "not slow"

lint: env
	$(VENV)/bin/ruff check bedsim tests scripts

bench: env
	$(PY) scripts/bench_build.py --out benchmarks/build_bed.md
	$(PY) scripts/bench_run.py --out benchmarks/run.md
	$(PY) scripts/compare_bed_methods.py --out benchmarks/bed_methods.md
	$(PY) scripts/bench_output_size.py --out benchmarks/output_size.md

# Compile and warm run time beside an older checkout: make bench-compile OLD=../old
bench-compile: env
	$(PY) scripts/bench_compile.py --out benchmarks/compile.md $(OLD) .

bench-dt: env
	$(PY) scripts/bench_dt.py --dts 1e-4,5e-4,1e-3,2e-3 --members 8 --jobs 2 --out benchmarks/dt.md

bench-long: env
	$(PY) scripts/long_run.py --duration 60 --engines cluster-step-end,binary -o benchmarks/long_run.md

# The paper's pocket-angle experiment ("Hiding and pocket friction angles"):
# the bed under the turbulent series, then still water until every grain rests.
# First on the paper's own 1.00 x 0.10 m bed (11,000 grains, the figures in
# docs/figures/paper_mixed_large), then on the shipped 0.20 x 0.05 m one.
# The dynamic bed drops its grains at dt = 0.1 ms, the step its builder was
# compared with the geometric one at (benchmarks/bed_methods.md).
LARGE       = $(OUT)/paper_mixed_large
FIGS_LARGE ?= docs/figures/paper_mixed_large

paper-figures: env
	mkdir -p $(LARGE) $(FIGS_LARGE)
	$(BEDSIM) build-bed configs/paper_mixed_large.yaml -o $(LARGE)/bed.nc
	$(BEDSIM) run configs/paper_mixed_large.yaml --bed $(LARGE)/bed.nc -o $(LARGE)/run.nc
	$(BEDSIM) run configs/paper_mixed_large.yaml --bed $(LARGE)/run.nc -o $(LARGE)/settle.nc \
	    --set forcing.mean=0 --set time.duration=2.0 --set time.output_interval=0.1
	$(BEDSIM) tilt-test $(LARGE)/bed.nc -o $(LARGE)/tilt_before.nc
	$(BEDSIM) tilt-test $(LARGE)/settle.nc -o $(LARGE)/tilt_after.nc
	$(BEDSIM) analyze $(LARGE)/run.nc --tilt-before $(LARGE)/tilt_before.nc \
	    --tilt-after $(LARGE)/tilt_after.nc -o $(FIGS_LARGE)
	mkdir -p $(PAPER) $(FIGS)
	$(BEDSIM) build-bed configs/paper_mixed.yaml -o $(PAPER)/bed.nc
	$(BEDSIM) run configs/paper_mixed.yaml --bed $(PAPER)/bed.nc -o $(PAPER)/run.nc \
	    --set time.output_interval=0.05
	$(BEDSIM) run configs/paper_mixed.yaml --bed $(PAPER)/run.nc -o $(PAPER)/settle.nc \
	    --set forcing.mean=0 --set time.duration=2.0 --set time.output_interval=0.1
	$(BEDSIM) tilt-test $(PAPER)/bed.nc -o $(PAPER)/tilt_before.nc
	$(BEDSIM) tilt-test $(PAPER)/settle.nc -o $(PAPER)/tilt_after.nc
	$(BEDSIM) build-bed configs/paper_mixed.yaml --set bed.method=dynamic --set time.dt=1.0e-4 \
	    -o $(PAPER)/bed_dynamic.nc
	$(BEDSIM) tilt-test $(PAPER)/bed_dynamic.nc -o $(PAPER)/tilt_dynamic.nc
	$(BEDSIM) analyze $(PAPER)/run.nc --tilt-before $(PAPER)/tilt_before.nc \
	    --tilt-after $(PAPER)/tilt_after.nc -o $(FIGS)

# A Makefile sweep over velocity scale factors: one target per run file, so
# that `make -j N` runs N at a time; all of them start from one bed.
SCALES ?= 1.0 1.2 1.4
CASE   ?= configs/demo.yaml
SCALE_OUT = $(OUT)/scale
SCALE_RUNS = $(foreach s,$(SCALES),$(SCALE_OUT)/run_s$(s).nc)

sweep-scale: $(SCALE_RUNS)
	$(BEDSIM) analyze $(SCALE_RUNS) -o $(SCALE_OUT)/analysis

$(SCALE_OUT)/bed.nc: $(CASE) | env
	mkdir -p $(SCALE_OUT)
	$(BEDSIM) build-bed $(CASE) -o $@ --quiet

$(SCALE_OUT)/run_s%.nc: $(SCALE_OUT)/bed.nc
	$(BEDSIM) run $(CASE) --bed $< -o $@ --set forcing.scale=$* --quiet

# The paper's Fig. 8 and Fig. 13 as sweeps (configs/sweeps/), JOBS at a time
JOBS ?= 2
fig8: env
	$(BEDSIM) sweep configs/sweeps/fig8_mixed.yaml --jobs $(JOBS)
	$(BEDSIM) analyze configs/sweeps/fig8_mixed.yaml -o docs/figures/fig8_mixed
	$(BEDSIM) sweep configs/sweeps/fig8_mixed_recommended.yaml --jobs $(JOBS)
	$(BEDSIM) analyze configs/sweeps/fig8_mixed_recommended.yaml \
	    -o docs/figures/fig8_mixed_recommended
	$(BEDSIM) sweep configs/sweeps/fig8_uniform.yaml --jobs $(JOBS)
	$(BEDSIM) analyze configs/sweeps/fig8_uniform.yaml -o docs/figures/fig8_uniform

fig13: env
	$(BEDSIM) sweep configs/sweeps/fig13_uniform.yaml --jobs $(JOBS)
	$(BEDSIM) analyze configs/sweeps/fig13_uniform.yaml -o docs/figures/fig13_uniform

# Single-grain saltation against Sklar & Dietrich (2004) for every shipped
# combination of forcing.profile, physics.lift and collisions.law (resumable:
# finished stages are kept under benchmarks/saltation), and the e(St) laws
validate-saltation: env
	$(PY) scripts/validate_saltation.py --hops 100
	$(PY) scripts/plot_restitution.py docs/figures/restitution.png

clean:
	rm -rf $(OUT) .pytest_cache
