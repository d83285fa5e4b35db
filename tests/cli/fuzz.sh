# A short, deterministic libFuzzer run (fixed seed, fixed number of runs)
# over every road reader and writer, from the seed corpus in
# tests/fuzz/corpus: no crash, leak or sanitizer report.  `make fuzz`
# runs it for longer.  Skipped without clang.
. "$RQ_TOP/tests/cli/lib.sh"
F=${RQ_FUZZ:-}/fuzz_road
if [ ! -x "$F" ]; then
	skip "fuzz_road not built (needs clang)"
	finish
fi
mkdir corpus && cp "$TOP"/tests/fuzz/corpus/* corpus/
if "$F" -seed=1 -runs=30000 -max_len=4096 corpus > fuzz.log 2>&1; then
	ok "30000 fuzzed inputs: no crash ($(grep -o 'Done [0-9]* runs.*' fuzz.log))"
else
	rc=$?
	# a sanitizer report if there is one, else the end of the log (a
	# failure seen once under heavy load left no ERROR line)
	if grep -q 'ERROR' fuzz.log; then
		notok "fuzzer found a problem (exit $rc): $(grep -m1 -A12 'ERROR' fuzz.log)"
	else
		notok "fuzzer exited $rc: $(tail -n 15 fuzz.log)"
	fi
fi
finish
