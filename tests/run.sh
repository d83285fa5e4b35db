#!/bin/sh
# tests/run.sh — runs every unit test program and every CLI test script,
# counts their `ok` / `not ok` / `skip` lines and prints the closing line
# `N passed, N failed, N skipped`; exits 1 if anything failed (a test
# program that dies without reporting counts as one failure).
#
# Where git and a .git are there it ends by checking that the tests left
# the working tree as they found it (`git status --porcelain` before and
# after each test): a test that writes, changes or removes a file of the
# tree fails, with the list of what changed.  Tests write only under
# $TEST_TMP (or a mktemp directory they remove).
#
# Environment (set by `make check`): RQ_BIN (programs), RQ_UNIT (unit
# test binaries), RQ_BENCH (bench helpers), RQ_SAN (1 for the sanitizer
# build).
set -u
top=$(cd "$(dirname "$0")/.." && pwd)
RQ_BIN=$(cd "$top" && cd "${RQ_BIN:-bin}" && pwd)
RQ_UNIT=$(cd "$top" && cd "${RQ_UNIT:-build/rel/tests}" && pwd)
RQ_BENCH=$(cd "$top" && cd "${RQ_BENCH:-build/rel/bench}" 2>/dev/null && pwd || echo "")
RQ_MAN=$(cd "$top" && cd "${RQ_MAN:-build/rel/man}" 2>/dev/null && pwd || echo "")
RQ_FUZZ=$(cd "$top" && cd "${RQ_FUZZ:-build/rel/fuzz}" 2>/dev/null && pwd || echo "")
RQ_TOP=$top
export RQ_BIN RQ_UNIT RQ_BENCH RQ_TOP RQ_MAN RQ_FUZZ RQ_SAN
export PATH="$RQ_BIN:$PATH"
export ASAN_OPTIONS="${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export LC_ALL=C
# Python peers imported as modules (tests/peer) would write __pycache__
# into the tree
export PYTHONDONTWRITEBYTECODE=1

work=$(mktemp -d "${TMPDIR:-/tmp}/roaduq-tests.XXXXXX")
trap 'rm -rf "$work"' EXIT INT TERM
pass=0 fail=0 skip=0

# tree_status: the tree's `git status --porcelain`, or nothing without git
tree_status() {
	if [ -e "$top/.git" ] && command -v git > /dev/null 2>&1; then
		git -C "$top" --no-optional-locks status --porcelain 2> /dev/null
	fi
}
tree_before=$(tree_status)
tree_last=$tree_before

run_one() { # name command...
	name=$1; shift
	out="$work/out.txt"
	TEST_TMP="$work/tmp.$name"; mkdir -p "$TEST_TMP"; export TEST_TMP
	t0=$(date +%s)
	( cd "$TEST_TMP" && "$@" ) > "$out" 2>&1
	rc=$?
	dt=$(( $(date +%s) - t0 ))
	p=$(grep -c '^ok ' "$out"); f=$(grep -c '^not ok ' "$out")
	s=$(grep -c '^skip ' "$out")
	if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1
		echo "not ok - $name exited with status $rc" >> "$out"; fi
	pass=$((pass + p)); fail=$((fail + f)); skip=$((skip + s))
	if [ "$f" -gt 0 ]; then
		echo "FAIL: $name ($p passed, $f failed) [${dt}s]"
		grep -v '^ok \|^skip ' "$out" | tail -n 40 | sed 's/^/    /'
	else
		if [ "$s" -gt 0 ]; then echo "PASS: $name ($p passed, $s skipped) [${dt}s]"
		else echo "PASS: $name ($p passed) [${dt}s]"; fi
		grep '^skip ' "$out" | sed 's/^/    /'
	fi
	rm -rf "$TEST_TMP"
	tree_now=$(tree_status)
	if [ "$tree_now" != "$tree_last" ]; then
		echo "FAIL: $name changed the working tree (git status --porcelain):"
		changed "$tree_last" "$tree_now" | sed 's/^/    /'
		tree_last=$tree_now fail=$((fail + 1))
	fi
}
# changed OLD NEW: the status lines of NEW not in OLD, and OLD's gone from NEW
changed() {
	printf '%s\n' "$1" | sort > "$work/st.old"
	printf '%s\n' "$2" | sort > "$work/st.new"
	comm -13 "$work/st.old" "$work/st.new" | sed '/^$/d'
	comm -23 "$work/st.old" "$work/st.new" | sed '/^$/d; s/^/(no longer) /'
}

for t in "$RQ_UNIT"/t_*; do
	[ -x "$t" ] || continue
	run_one "$(basename "$t")" "$t"
done
for t in "$top"/tests/cli/*.sh; do
	[ -f "$t" ] && [ "$(basename "$t")" != lib.sh ] || continue
	run_one "$(basename "$t" .sh)" sh "$t"
done

if [ "$tree_last" != "$tree_before" ]; then
	echo "FAIL: the tests left the working tree changed (git status --porcelain):"
	changed "$tree_before" "$tree_last" | sed 's/^/    /'
fi
echo "$pass passed, $fail failed, $skip skipped"
[ "$fail" -eq 0 ]
