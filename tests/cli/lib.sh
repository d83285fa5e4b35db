# tests/cli/lib.sh — helpers for the CLI test scripts (sourced).  Each
# check prints `ok - what` or `not ok - what`; tests/run.sh counts them.
# Runs in a fresh temp directory ($TEST_TMP, made and removed by
# tests/run.sh, or here when a script is run by hand); programs are on PATH.
# A test writes only there: tests/run.sh fails a test that changes the tree.
set -u
TOP=${RQ_TOP:?run through tests/run.sh}
export PYTHONDONTWRITEBYTECODE=1   # no __pycache__ in tests/peer
# on_exit: shell commands a test adds to run when it exits (an unmount)
on_exit= own_tmp=
if [ -z "${TEST_TMP:-}" ]; then
	TEST_TMP=$(mktemp -d "${TMPDIR:-/tmp}/roaduq-test.XXXXXX") || exit 1
	own_tmp=1
fi
trap 'eval "$on_exit"; [ -z "$own_tmp" ] || rm -rf "$TEST_TMP"' EXIT
trap 'exit 1' INT TERM
cd "$TEST_TMP" || exit 1
BB=$TOP/samples/roads/belgian_block.crg
failed=0
# make memcheck runs every program through valgrind (wrappers first on
# PATH and in RQ_BIN); with RQ_LIGHT=1 the scripts named in RQ_HEAVY run
# theirs natively (RQ_NATIVE, on PATH and as RQ_BIN, which study.sh hands
# to the study's Makefile) to keep CI within its budget; the other
# scripts still run every program under valgrind (bad-input.sh all five).
if [ "${RQ_LIGHT:-0}" = 1 ] && [ -n "${RQ_NATIVE:-}" ]; then
	case " ${RQ_HEAVY:-} " in
	*" $(basename "$0" .sh) "*) PATH=$RQ_NATIVE:$PATH RQ_BIN=$RQ_NATIVE ;;
	esac
fi

ok() { echo "ok - $*"; }
notok() { echo "not ok - $*"; failed=1; }
skip() { echo "skip - $*"; }
check() { # description command...
	d=$1; shift
	if "$@"; then ok "$d"; else notok "$d"; fi
}
# expect STATUS PATTERN description command... — runs the command, checks
# its exit status and that stderr matches the extended regex PATTERN.
expect() {
	want=$1 pat=$2 d=$3; shift 3
	"$@" > out.stdout 2> out.stderr
	got=$?
	if [ "$got" -eq "$want" ] && grep -Eq -- "$pat" out.stderr; then
		ok "$d"
	else
		notok "$d (status $got, want $want; stderr: $(head -c 300 out.stderr))"
	fi
}
finish() { exit $failed; }
