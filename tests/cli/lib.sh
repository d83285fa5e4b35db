# tests/cli/lib.sh — helpers for the CLI test scripts (sourced).  Each
# check prints `ok - what` or `not ok - what`; tests/run.sh counts them.
# Runs in a fresh temp directory ($TEST_TMP); programs are on PATH.
set -u
TOP=${RQ_TOP:?run through tests/run.sh}
BB=$TOP/samples/roads/belgian_block.crg
failed=0
# make memcheck runs every program through valgrind (wrappers first on
# PATH); with RQ_LIGHT=1 the scripts named in RQ_HEAVY run theirs natively
# (RQ_NATIVE) to keep CI within its budget; the other scripts still run
# every program under valgrind (bad-input.sh all five).
if [ "${RQ_LIGHT:-0}" = 1 ] && [ -n "${RQ_NATIVE:-}" ]; then
	case " ${RQ_HEAVY:-} " in
	*" $(basename "$0" .sh) "*) PATH=$RQ_NATIVE:$PATH ;;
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
