# A short, deterministic libFuzzer run (fixed seed, fixed number of runs)
# of every parser's target (tests/fuzz/fuzz_<parser>.c) from its seed
# corpus in tests/fuzz/corpus/<parser>: no crash, leak or sanitizer
# report.  The runs are sized for about 15 s of CPU in all (60 s on a
# loaded machine);
# `make fuzz` runs each for longer (TESTING.md).  The inputs fuzzing
# found, minimised, are in tests/data/bad/fuzz_<parser>-<what>: each is
# run once by its target.  Skipped without clang.
. "$RQ_TOP/tests/cli/lib.sh"
# target  runs
while read -r t runs; do
	F=${RQ_FUZZ:-}/fuzz_$t
	if [ ! -x "$F" ]; then
		skip "fuzz_$t not built (needs clang)"
		continue
	fi
	for f in "$TOP/tests/data/bad/fuzz_$t"-*; do
		[ -f "$f" ] || continue
		if "$F" "$f" > "$t.reg.log" 2>&1; then
			ok "fuzz_$t: ${f##*/} (a past finding) passes"
		else
			notok "fuzz_$t: ${f##*/}: $(grep -m1 -A8 'ERROR\|runtime error' "$t.reg.log")"
		fi
	done
	mkdir "corpus.$t" && cp "$TOP/tests/fuzz/corpus/$t"/* "corpus.$t"/
	if "$F" -seed=1 -runs="$runs" -max_len=8192 -timeout=30 "corpus.$t" \
	    > "$t.log" 2>&1; then
		ok "fuzz_$t: $runs fuzzed inputs, no crash ($(grep -o 'Done [0-9]* runs.*' "$t.log"))"
	else
		rc=$?
		# a sanitizer report if there is one, else the end of the log (a
		# failure seen once under heavy load left no ERROR line)
		if grep -q 'ERROR' "$t.log"; then
			notok "fuzz_$t found a problem (exit $rc): $(grep -m1 -A12 'ERROR' "$t.log")"
		else
			notok "fuzz_$t exited $rc: $(tail -n 15 "$t.log")"
		fi
	fi
done <<'TARGETS'
road 20000
csv 20000
grf_model 15000
mbd_model 15000
mbd_vehicle 3000
ens_state 10000
ens_run 3000
TARGETS
finish
