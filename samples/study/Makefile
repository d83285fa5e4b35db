# samples/study/Makefile — the study of Negrut, Datar, Gorsich & Lamb
# (2008) from measured road elevations to the bands of a suspension load:
# a Gaussian-random-field road model per kernel fitted to MEAS (grf-fit),
# RUNS posterior roads drawn from each (grf-sample), the vehicle driven
# over each (mbd-run), the ensemble reduced to bands and per-run damage
# (ens-stats), the figures (gnuplot scripts beside this file) and
# $(OUT)/report.html.
#
# Use: copy this directory next to your data and run
#     make -f study/Makefile MEAS=my-road.csv GRID_R=... START=... DISTANCE=...
# (`make study` in the roaduq tree runs it on the shipped Belgian block).
#
# Invariants.  Every unit of work (a model, a run, a shard, a table, a
# figure) is one rule; each writes into $(TMP) and is renamed into $(OUT)
# when complete, so OUT never holds a partial file, and make -j, GNU
# parallel, a Slurm array, a run killed part-way and its rerun all end in
# the same bytes (a rerun redoes only what is missing).  Realization i of
# every kernel is drawn from the same white noise (grf-sample's common
# random numbers), so the kernels are compared run by run.

STUDY := $(patsubst %/,%,$(dir $(lastword $(MAKEFILE_LIST))))
SELF  := $(lastword $(MAKEFILE_LIST))

## ---- The data --------------------------------------------------------
# the dense road scan the default measurement is taken from (OpenCRG, 1 cm)
ROAD     ?= $(STUDY)/../roads/belgian_block.crg
# measured elevations, CSV x,y,z in metres (default: ROAD at the paper's spacing)
MEAS     ?= $(OUT)/meas.csv
# region of the default MEAS: the 10 m of the block, 132 x 3 points
MEAS_R   ?= 730/739.9822/-1.2192/1.2192
# the paper's spacing: 0.0762 m (0.25 ft) along x, 3 slices 1.2192 m (4 ft) apart
MEAS_I   ?= 0.0762/1.2192
# a dense scan of the measured road for the held-out check (figs 16-17)
SCAN     ?= $(ROAD)

## ---- The road models ----------------------------------------------------
# grf-fit kernels; best = grf-fit -k all, the data's own choice by BIC
KERNELS  ?= se ou best
# grf-fit --mean
MEAN     ?= const
# extra grf-fit options for best (it fits 8 kernels; the dense ones dominate)
FIT_ALL  ?= --restarts 1 --profile no

## ---- The roads ------------------------------------------------------------
# posterior roads (vehicle runs) per kernel
RUNS     ?= 200
# grf-sample's master seed: realization i of every kernel shares its white noise
SEED     ?= 1
# the road grid -R xmin/xmax/ymin/ymax (m).  It covers the whole drive
# (mbd-run refuses a tire off the grid): the rear axle, 3.378 m behind the
# front, less a metre at START (the run starts in static equilibrium, or
# after a settle on the flat extension before the grid), to 1 m past
# START + DISTANCE, and +-1.22 m across.  Its lattice x0 + i dx, y0 + j dy
# contains every datum (x0 = 730 - 174 dx, y0 = -1.2192), since
# grf-sample's fft conditions exactly only on data on the lattice (or on
# it refined by small factors; issue 13).
GRID_R   ?= 725.5804/740.9982/-1.2192/1.2192
# -I dx/dy (m): 0.0762 = 3 dx, 1.2192 = 24 dy, so the data lie on nodes
GRID_I   ?= 0.0254/0.0508

## ---- The drive ------------------------------------------------------------
# the vehicle (mbd-vehicle(5))
VEHICLE  ?= $(STUDY)/../vehicles/hmmwv.ini
# x of the front axle when the output starts (m)
START    ?= 730
# distance driven from START (m)
DISTANCE ?= 10
# forward speed (m/s)
SPEED    ?= 10
# the channels kept (only what the figures and tables use: disk)
CHANNELS ?= fl_lca_front_fz,fl_lca_rear_fz,cg_az
# extra mbd-run options (e.g. --set tire.contact=point --set run.equilibrium=settle)
MBD_OPTS ?=
# the LCA bushing vertical load of the figures (N)
LOAD     ?= fl_lca_front_fz
# the CG vertical acceleration of the figures (m/s^2; ISO 2631 Wk)
ACCEL    ?= cg_az
# rainflow: Basquin slope and equivalent cycles of the damage-equivalent load
RAINFLOW ?= m=5,neq=1e6
# the last part of the run the zoomed figures show (s)
ZOOM     ?= 0.3

## ---- study-density: is the measured grid fine enough? (the paper's 3.5) ----
# the variants: ROAD re-measured along x every 1, 2, 4 times the spacing, and 2 slices
DENSITY   ?= x1 x2 x4 s2
DENSITY_I_x1 ?= 0.0762/1.2192
DENSITY_I_x2 ?= 0.1524/1.2192
DENSITY_I_x4 ?= 0.3048/1.2192
DENSITY_I_s2 ?= 0.0762/2.4384
# the kernel and the runs of each variant
DENSITY_K ?= se
DENSITY_RUNS ?= $(RUNS)

## ---- study-mile: the paper's "up to one mile" (a few roads, bands and damage only) ----
MILE_RUNS ?= 3
MILE_DISTANCE ?= 1609.344
# the grid to 1 m past the mile on the same lattice
MILE_GRID_R ?= 725.5804/2340.3600/-1.2192/1.2192

## ---- Execution --------------------------------------------------------------
# concurrent units of work (make -j JOBS; parallel -j JOBS)
JOBS      ?= $(shell nproc)
# local (make -j), parallel (GNU parallel --joblog --resume) or slurm (sbatch array)
SCHEDULER ?= local
# runs per ens-state shard: the unit of reduction (one Slurm array task)
SHARD     ?= 25
# extra sbatch options (partition, account, time limit)
SBATCH    ?=
# the results
OUT       ?= out/study
# scheduler logs and temporary files, outside OUT
LOG       ?= $(OUT)-log
# the roaduq programs' directory (empty: on PATH)
BIN       ?=

## ---- Derived names (nothing to set below) ------------------------------------
ifneq ($(BIN),)
export PATH := $(abspath $(BIN)):$(PATH)
endif
TMP     := $(abspath $(LOG))/tmp
IDX     := $(shell seq 0 $$(($(RUNS) - 1)))
NSHARD  := $(shell echo $$((($(RUNS) + $(SHARD) - 1) / $(SHARD))))
SIDX    := $(shell seq 0 $$(($(NSHARD) - 1)))
# shard_runs K J: the runs of shard J of kernel K (runs J*SHARD ...)
shard_runs = $(addprefix $(OUT)/runs/$1/,$(addsuffix .csv,$(shell \
    seq $$(($2 * $(SHARD))) $$(( ($2 + 1) * $(SHARD) < $(RUNS) ? ($2 + 1) * $(SHARD) - 1 : $(RUNS) - 1 )))))
RUNFILES = $(foreach k,$(KERNELS),$(addprefix $(OUT)/runs/$k/,$(addsuffix .csv,$(IDX))))
SHARDS   = $(foreach k,$(KERNELS),$(addprefix $(OUT)/shards/$k/,$(addsuffix .state,$(SIDX))))
MODELS   = $(addprefix $(OUT)/model-,$(addsuffix .grf,$(KERNELS)))
STATS    = $(addprefix $(OUT)/stats-,$(addsuffix .csv,$(KERNELS)))
DAMAGE   = $(addprefix $(OUT)/damage-,$(addsuffix .csv,$(KERNELS)))
SUMMARY  = $(addprefix $(OUT)/summary-,$(addsuffix .csv,$(KERNELS)))
PAIRED   = $(if $(and $(filter se,$(KERNELS)),$(filter ou,$(KERNELS))),yes)
# figures: the paper's 5-12, then the kernel of the data (13), the paired
# SE-OU difference (14), the damage-equivalent loads (15), the model
# against the scan (16: held out, 17: PSD)
FIGS     = fig5 fig6 $(if $(filter se,$(KERNELS)),fig7 fig8 fig9) \
           $(if $(filter ou,$(KERNELS)),fig10 fig11 fig12) \
           $(if $(filter best,$(KERNELS)),fig13) $(if $(PAIRED),fig14) fig15 \
           $(if $(SCAN),fig16 fig17) $(if $(WITH_DENSITY),fig18)
FIG5K    = $(firstword $(KERNELS))
# tracks K: the first 10 roads of kernel K along the wheel tracks
tracks   = $(addprefix $(OUT)/tracks/$1/,$(addsuffix .csv,$(wordlist 1,10,$(IDX))))
# the held-out region: the measured stretch on the road grid's lattice
HOLD_R   ?= $(MEAS_R)
# the wheel tracks of the PSD (m; on the lattice): y = -+0.9144
TRACK_I  ?= $(firstword $(subst /, ,$(GRID_I)))/1.8288
TRACK_R  ?= $(word 1,$(subst /, ,$(HOLD_R)))/$(word 2,$(subst /, ,$(HOLD_R)))/-0.9144/0.9144

# The pipelines (also printed in the report as the commands that made it)
FIT       = grf-fit -k $1 --mean $(MEAN) -s $(SEED) $(if $(filter all,$1),$(FIT_ALL))
SAMPLE    = grf-sample -m $(OUT)/model-$1.grf -R $(GRID_R) -I $(GRID_I) -s $(SEED) --index $2
DRIVE     = mbd-run -V $(VEHICLE) --start $(START) --distance $(DISTANCE) --speed $(SPEED) -c '$(CHANNELS)' $(MBD_OPTS)
REDUCE    = ens-stats --merge --rainflow $(RAINFLOW) --iso2631 '$(ACCEL)=wk'

.PHONY: all report figures stats runs models shards tracks shard-task study-density study-mile clean
.SECONDEXPANSION:
.DELETE_ON_ERROR:

# The whole study (make -j JOBS) with its progress line on stderr (runs
# done of total, elapsed, ETA).
all:
	@mkdir -p $(OUT)/runs $(TMP)
	+@sh $(STUDY)/progress.sh $(words $(RUNFILES)) $(addprefix $(OUT)/runs/,$(KERNELS)) & p=$$!; \
	  $(MAKE) -s --no-print-directory -j$(JOBS) -f $(SELF) report; s=$$?; kill $$p; wait $$p; exit $$s

report: $(OUT)/report.html
figures: $(addprefix $(OUT)/,$(addsuffix .png,$(FIGS)))
stats: $(STATS) $(DAMAGE) $(SUMMARY)
runs: $(RUNFILES)
models: $(MODELS)
# (named here, so that make keeps them as the study's files, not intermediates)
shards: $(SHARDS)
tracks: $(foreach k,$(KERNELS),$(call tracks,$k))

$(TMP) $(OUT):
	mkdir -p $@

## ---- The measurement and the models ----------------------------------------
$(OUT)/meas.csv: $(ROAD) | $(OUT) $(TMP)
	road-to-rgr -R $(MEAS_R) -I $(MEAS_I) -f xyz -o $(TMP)/$(@F) $(ROAD)
	mv $(TMP)/$(@F) $@

$(OUT)/model-best.grf $(OUT)/rank.csv &: $(MEAS) | $(TMP)
	$(call FIT,all) --table $(TMP)/rank.csv -o $(TMP)/model-best.grf $(MEAS) 2> $(TMP)/fit-best.log
	mv $(TMP)/rank.csv $(OUT)/rank.csv; mv $(TMP)/model-best.grf $(OUT)/model-best.grf

$(OUT)/model-%.grf: $(MEAS) | $(TMP)
	$(call FIT,$*) -o $(TMP)/$(@F) $(MEAS) 2> $(TMP)/fit-$*.log
	mv $(TMP)/$(@F) $@

## ---- One run: a posterior road through the vehicle -----------------------------
# runs/K/I.csv, road I of kernel K, never stored (a pipe).
# Under SCHEDULER=parallel or slurm the scheduler's makes (SCHEDULER=local)
# make the runs along with the stats; this make only waits for them, so
# that the figures and paired differences that read runs never make one
# beside the scheduler's (two writers of one temporary file).
ifeq ($(SCHEDULER),local)
$(OUT)/runs/%.csv: $(OUT)/model-$$(*D).grf $(VEHICLE) | $(TMP)
	@mkdir -p $(@D)
	$(call SAMPLE,$(*D),$(*F)) | $(DRIVE) -o $(TMP)/$(*D)-$(*F).csv
	mv $(TMP)/$(*D)-$(*F).csv $@
else
$(RUNFILES): $(STATS) ;
endif

## ---- Reduction: shards of SHARD runs, merged per kernel ------------------------
# shards/K/J.state: ens-state(5) of runs J*SHARD.. (names relative to OUT)
$(OUT)/shards/%.state: $$(call shard_runs,$$(*D),$$(*F)) | $(TMP)
	@mkdir -p $(@D)
	cd $(OUT) && ens-stats --state $(TMP)/$(*D)-$(*F).state $(patsubst $(OUT)/%,%,$^)
	mv $(TMP)/$(*D)-$(*F).state $@

ifeq ($(SCHEDULER),local)
$(OUT)/stats-%.csv $(OUT)/damage-%.csv $(OUT)/summary-%.csv: $$(addprefix $(OUT)/shards/$$*/,$$(addsuffix .state,$(SIDX))) | $(TMP)
	$(REDUCE) --per-run $(TMP)/damage-$*.csv --summary $(TMP)/summary-$*.csv -o $(TMP)/stats-$*.csv $^
	mv $(TMP)/damage-$*.csv $(OUT)/damage-$*.csv; mv $(TMP)/summary-$*.csv $(OUT)/summary-$*.csv
	mv $(TMP)/stats-$*.csv $(OUT)/stats-$*.csv
else ifeq ($(SCHEDULER),parallel)
# GNU parallel runs the runs (a job per run, resumable from its joblog),
# then make merges the shards.
$(STATS) $(DAMAGE) $(SUMMARY) &: $(MODELS) | $(TMP)
	+parallel --joblog $(LOG)/parallel.joblog --resume -j $(JOBS) \
	    $(MAKE) --no-print-directory -s -f $(SELF) SCHEDULER=local {} ::: $(RUNFILES)
	+$(MAKE) --no-print-directory -f $(SELF) SCHEDULER=local $(STATS) $(DAMAGE) $(SUMMARY)
else ifeq ($(SCHEDULER),slurm)
# A job array, task J making shard J (its runs one after another), then a
# job merging the shards once every task succeeded; sbatch --wait returns
# when it is done.  (MAKE_COMMAND, not MAKE: make -n must not submit.)
$(STATS) $(DAMAGE) $(SUMMARY) &: $(MODELS) | $(TMP)
	@mkdir -p $(LOG)/slurm
	j=$$(sbatch --parsable $(SBATCH) -J roaduq-study --array=1-$(words $(SHARDS)) \
	    -o $(LOG)/slurm/task-%a.out --wrap '$(MAKE_COMMAND) -f $(SELF) SCHEDULER=local shard-task ID=$$SLURM_ARRAY_TASK_ID') && \
	sbatch --parsable --wait $(SBATCH) -J roaduq-merge --dependency=afterok:$$j --kill-on-invalid-dep=yes \
	    -o $(LOG)/slurm/merge.out --wrap '$(MAKE_COMMAND) -f $(SELF) SCHEDULER=local $(STATS) $(DAMAGE) $(SUMMARY)'
else
$(error SCHEDULER = $(SCHEDULER): local, parallel or slurm)
endif

# one Slurm array task: shard ID (1-based) of the list SHARDS
shard-task: $$(if $$(ID),$$(word $$(ID),$$(SHARDS)))

## ---- SE against OU run by run (common random numbers) ---------------------------
# stats-diff.csv: the bands of the SE run I minus the OU run I, channel by
# channel at each step (ens-stats --paired: the SE runs, then the OU runs)
$(OUT)/stats-diff.csv: $(foreach k,se ou,$(addprefix $(OUT)/runs/$k/,$(addsuffix .csv,$(IDX)))) | $(TMP)
	cd $(OUT) && ens-stats --paired -c '$(LOAD),$(ACCEL)' -o $(TMP)/$(@F) $(patsubst $(OUT)/%,%,$^)
	mv $(TMP)/$(@F) $@

## ---- The model against the scan --------------------------------------------------
# scan.csv: the dense scan on the study's lattice over the measured stretch
$(OUT)/scan.csv: $(SCAN) | $(TMP)
	road-to-rgr -R $(HOLD_R) -I $(GRID_I) -f xyz -o $(TMP)/$(@F) $(SCAN)
	mv $(TMP)/$(@F) $@

# krige-K.csv: x,y,scan,mean,sd: the posterior mean and predictive sd of y
$(OUT)/krige-%.csv: $(STUDY)/krige.awk $(OUT)/model-%.grf $(OUT)/scan.csv $(MEAS) | $(TMP)
	grf-sample -m $(OUT)/model-$*.grf -R $(HOLD_R) -I $(GRID_I) --mean --std --with-noise | road-to-rgr -f xyz -o $(TMP)/$*.post
	awk -F, -f $(STUDY)/krige.awk $(MEAS) $(TMP)/$*.post $(OUT)/scan.csv > $(TMP)/$(@F)
	mv $(TMP)/$(@F) $@; rm -f $(TMP)/$*.post

# tracks/K/I.csv: road I of kernel K along the wheel tracks (the PSD's profiles)
$(OUT)/tracks/%.csv: $(OUT)/model-$$(*D).grf | $(TMP)
	@mkdir -p $(@D)
	$(call SAMPLE,$(*D),$(*F)) | road-to-rgr -R $(TRACK_R) -I $(TRACK_I) -f xyz -o $(TMP)/track-$(*D)-$(*F).csv
	mv $(TMP)/track-$(*D)-$(*F).csv $@

$(OUT)/tracks/scan.csv: $(SCAN) | $(TMP)
	@mkdir -p $(@D)
	road-to-rgr -R $(TRACK_R) -I $(TRACK_I) -f xyz -o $(TMP)/track-scan.csv $(SCAN)
	mv $(TMP)/track-scan.csv $@

# psd-K.csv: n (cycles/m), G (m^3), the averaged displacement PSD
$(OUT)/psd-scan.csv: $(STUDY)/psd.awk $(OUT)/tracks/scan.csv | $(TMP)
	awk -F, -f $< $(OUT)/tracks/scan.csv > $(TMP)/$(@F)
	mv $(TMP)/$(@F) $@

$(OUT)/psd-%.csv: $(STUDY)/psd.awk $$(call tracks,$$*) | $(TMP)
	awk -F, -f $< $(filter-out $<,$^) > $(TMP)/$(@F)
	mv $(TMP)/$(@F) $@

## ---- Surfaces for fig5 -----------------------------------------------------------
$(OUT)/surface-%.csv: $(OUT)/model-$(FIG5K).grf | $(TMP)
	$(call SAMPLE,$(FIG5K),$*) | road-to-rgr -R $(HOLD_R) -f xyz -o $(TMP)/$(@F)
	mv $(TMP)/$(@F) $@

## ---- Tables ---------------------------------------------------------------------
# numbers.csv: every number of the report (name,value,unit) from the tables above
$(OUT)/numbers.csv: $(STUDY)/numbers.sh $(MODELS) $(STATS) $(DAMAGE) $(SUMMARY) $(if $(PAIRED),$(OUT)/stats-diff.csv) \
    $(if $(SCAN),$(addprefix $(OUT)/krige-,$(addsuffix .csv,$(KERNELS)))) | $(TMP)
	sh $(STUDY)/numbers.sh $(OUT) '$(LOAD)' '$(ACCEL)' '$(KERNELS)' > $(TMP)/$(@F)
	mv $(TMP)/$(@F) $@

## ---- Figures ----------------------------------------------------------------------
# Each figure is samples/study/<GP>.gp, given dir, out and GPVARS.
GP = $(basename $(@F))
GNUPLOT = gnuplot -e "study='$(STUDY)'; dir='$(OUT)'; out='$(TMP)/$(@F)'; load='$(LOAD)'; accel='$(ACCEL)'; kernels='$(KERNELS)'; $(GPVARS)" $(STUDY)/$(GP).gp
$(OUT)/fig5.png: GPVARS = k='$(FIG5K)'; meas='$(MEAS)'
$(OUT)/fig5.png: $(STUDY)/fig5.gp $(OUT)/surface-0.csv $(OUT)/surface-1.csv $(MEAS)
$(OUT)/fig6.png: GPVARS = k='$(FIG5K)'; nshow=$(words $(wordlist 1,10,$(IDX)))
$(OUT)/fig6.png: $(STUDY)/fig6.gp $(addprefix $(OUT)/runs/$(FIG5K)/,$(addsuffix .csv,$(wordlist 1,10,$(IDX))))
# figs 7-13: mean and bands of a channel (band.gp) for a kernel, whole or zoomed
$(OUT)/fig7.png:  GPVARS = fig='7'; ch='$(LOAD)'; k='se'; zoom=0
$(OUT)/fig8.png:  GPVARS = fig='8'; ch='$(LOAD)'; k='se'; zoom=$(ZOOM)
$(OUT)/fig9.png:  GPVARS = fig='9'; ch='$(ACCEL)'; k='se'; zoom=0
$(OUT)/fig10.png: GPVARS = fig='10'; ch='$(LOAD)'; k='ou'; zoom=0
$(OUT)/fig11.png: GPVARS = fig='11'; ch='$(LOAD)'; k='ou'; zoom=$(ZOOM)
$(OUT)/fig12.png: GPVARS = fig='12'; ch='$(ACCEL)'; k='ou'; zoom=0
$(OUT)/fig13.png: GPVARS = fig='13'; ch='$(LOAD)'; k='best'; zoom=0
$(OUT)/fig7.png $(OUT)/fig8.png $(OUT)/fig9.png $(OUT)/fig10.png $(OUT)/fig11.png \
    $(OUT)/fig12.png $(OUT)/fig13.png: GP = band
$(OUT)/fig7.png $(OUT)/fig8.png $(OUT)/fig9.png: $(STUDY)/band.gp $(OUT)/stats-se.csv $(OUT)/model-se.grf
$(OUT)/fig10.png $(OUT)/fig11.png $(OUT)/fig12.png: $(STUDY)/band.gp $(OUT)/stats-ou.csv $(OUT)/model-ou.grf
$(OUT)/fig13.png: $(STUDY)/band.gp $(OUT)/stats-best.csv $(OUT)/model-best.grf
$(OUT)/fig14.png: $(STUDY)/fig14.gp $(OUT)/stats-diff.csv $(OUT)/numbers.csv
$(OUT)/fig15.png: $(STUDY)/fig15.gp $(DAMAGE)
$(OUT)/fig16.png: $(STUDY)/fig16.gp $(OUT)/numbers.csv $(addprefix $(OUT)/krige-,$(addsuffix .csv,$(KERNELS)))
$(OUT)/fig17.png: $(STUDY)/fig17.gp $(OUT)/psd-scan.csv $(addprefix $(OUT)/psd-,$(addsuffix .csv,$(KERNELS)))
$(OUT)/fig%.png: | $(TMP)
	$(GNUPLOT)
	mv $(TMP)/$(@F) $@

## ---- study-density -----------------------------------------------------------------
# Each variant is this study again in OUT/density/V (kernel DENSITY_K, its
# bands only), from ROAD measured at DENSITY_I_V; density.csv and fig18
# compare the mean width of LOAD's band, and the report shows them.
study-density:
	+$(MAKE) --no-print-directory -f $(SELF) WITH_DENSITY=yes all

$(OUT)/density/%/stats-$(DENSITY_K).csv: $(ROAD) $(VEHICLE)
	+$(MAKE) --no-print-directory -f $(SELF) OUT=$(OUT)/density/$* LOG=$(LOG)/density-$* \
	    MEAS=$(OUT)/density/$*/meas.csv MEAS_I=$(DENSITY_I_$*) KERNELS=$(DENSITY_K) \
	    RUNS=$(DENSITY_RUNS) $(OUT)/density/$*/stats-$(DENSITY_K).csv

$(OUT)/density.csv: $(STUDY)/width.awk $(foreach v,$(DENSITY),$(OUT)/density/$v/stats-$(DENSITY_K).csv) | $(TMP)
	echo 'variant,dx_m,slices,width_p,width_ci,unit' > $(TMP)/$(@F)
	$(foreach v,$(DENSITY),awk -F, -v v=$v -v ch='$(LOAD)' -f $(STUDY)/width.awk \
	    $(OUT)/density/$v/stats-$(DENSITY_K).csv $(OUT)/density/$v/meas.csv >> $(TMP)/$(@F);)
	mv $(TMP)/$(@F) $@

$(OUT)/fig18.png: $(STUDY)/fig18.gp $(OUT)/density.csv

## ---- study-mile --------------------------------------------------------------------
# The study's pipeline over a mile (OUT/mile): MILE_RUNS roads of se, the
# LOAD and ACCEL channels only, reduced to bands and damage.
study-mile:
	+$(MAKE) --no-print-directory -f $(SELF) OUT=$(OUT)/mile LOG=$(LOG)/mile KERNELS=se \
	    RUNS=$(MILE_RUNS) DISTANCE=$(MILE_DISTANCE) GRID_R=$(MILE_GRID_R) \
	    CHANNELS='$(LOAD),$(ACCEL)' stats

## ---- The report ---------------------------------------------------------------------
$(OUT)/report.html: $(STUDY)/report.sh $(OUT)/numbers.csv $(addprefix $(OUT)/,$(addsuffix .png,$(FIGS))) \
    $(if $(WITH_DENSITY),$(OUT)/density.csv)
	env RUNS='$(RUNS)' SEED='$(SEED)' KERNELS='$(KERNELS)' FIGS='$(FIGS)' LOAD='$(LOAD)' ACCEL='$(ACCEL)' \
	    MEAS='$(MEAS)' GRID='-R $(GRID_R) -I $(GRID_I)' CMD_FIT='$(call FIT,K) -o model-K.grf $(MEAS)$(if $(filter best,$(KERNELS)),; best: $(call FIT,all) --table rank.csv -o model-best.grf $(MEAS))' \
	    CMD_RUN='$(call SAMPLE,K,I) | $(DRIVE) -o runs/K/I.csv' \
	    CMD_REDUCE='ens-stats --state shards/K/J.state runs/K/...; $(REDUCE) --per-run damage-K.csv --summary summary-K.csv -o stats-K.csv shards/K/*.state' \
	    sh $(STUDY)/report.sh $(OUT) > $(TMP)/$(@F)
	mv $(TMP)/$(@F) $@

clean:
	rm -rf $(OUT) $(LOG)
