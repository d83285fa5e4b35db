# Faults: a road grid truncated in the middle of a pipe fails the
# downstream program with exit 1, a message naming the stream and the
# truncation, and no -o file; a full disk under -o (a 64 KiB tmpfs
# mounted here, as root; skipped otherwise) is reported with exit 1 and
# leaves neither the output nor its temporary file, for every program and
# every file option that writes (-o, grf-fit --table, ens-stats
# --per-run and --state); standard output on a full disk is an error too.
. "$RQ_TOP/tests/cli/lib.sh"
V=$TOP/samples/vehicles/hmmwv.ini
M=$TOP/samples/mechanisms

# --- inputs: a model, 4 posterior roads (2 frames ~70 KiB each), 2 runs ---
road-to-rgr -R 730/740/-1.2/1.2 -I 0.05/1.2 -f xyz -o measured.csv "$BB" 2> /dev/null
grf-fit --mean const -o model.grf measured.csv 2> /dev/null
grf-sample -m model.grf -R 722/742/-1.2/1.2 -I 0.025/0.05 -n 4 -o roads.rgrd
for k in 0 1; do
	sed "s/^t_end = 10$/t_end = 2/" "$M/pendulum.ini" > p$k.ini
	mbd-run -m p$k.ini -c angle,energy -o run$k.csv
done
check "inputs made (model, 4 roads, 2 runs)" \
    test -s model.grf -a -s roads.rgrd -a -s run0.csv -a -s run1.csv
size=$(wc -c < roads.rgrd)

# --- a road grid truncated mid-pipe ------------------------------------------
# the upstream dies after half the stream: frame 3 (the last) is cut
for cut in $((size / 2)) $((size - 100)) 200; do
	( head -c $cut roads.rgrd; exit 1 ) |
	    mbd-run -V "$V" -i 3 --start 726 --distance 1 -c fl_tire_fz -o never.csv 2> cut.err
	rc=$?
	check "mbd-run: a grid cut at byte $cut of $size mid-pipe: exit 1 naming <stdin> and the truncation ($(head -c 160 cut.err))" \
	    sh -c "test $rc -eq 1 && grep -q '<stdin>' cut.err && grep -qi 'trunc\|ends\|short\|end of' cut.err"
	check "mbd-run: no -o file after the cut at $cut" sh -c "! ls -A | grep -q never"
done
head -c $((size / 2)) roads.rgrd | mbd-run -V "$V" -i 3 --start 726 --distance 1 -c fl_tire_fz > so.csv 2> /dev/null
rc=$?
check "mbd-run: a cut grid on standard output: exit 1, nothing written (exit $rc)" \
    sh -c "test $rc -eq 1 && test ! -s so.csv"
head -c $((size / 2)) roads.rgrd | road-to-rgr -i all -o never.rgrd 2> cut.err
rc=$?
check "road-to-rgr: a grid cut mid-pipe: exit 1, no -o file (exit $rc: $(head -c 120 cut.err))" \
    sh -c "test $rc -eq 1 && ! ls -A | grep -q never"
head -c $((size / 2)) roads.rgrd | road-to-rgr -i all -f xyz -o never.csv 2> cut.err
rc=$?
check "road-to-rgr -f xyz: a grid cut mid-pipe: exit 1, no -o file (exit $rc)" \
    sh -c "test $rc -eq 1 && ! ls -A | grep -q never"

# --- a full disk under -o ---------------------------------------------------
if [ "$(id -u)" != 0 ]; then
	skip "full disk: not root (mounting a small tmpfs needs root)"
	finish
fi
mkdir full
if ! mount -t tmpfs -o size=64k tmpfs full 2> mount.err; then
	skip "full disk: mount -t tmpfs failed ($(head -c 120 mount.err))"
	finish
fi
on_exit="umount '$TEST_TMP/full'; $on_exit"
# all 64 KiB taken: a temporary file can still be made (an inode), no
# byte written to it
dd if=/dev/zero of=full/fill bs=4096 count=16 2> /dev/null
# full NAME WANT_STATUS command...: the command writing into full/ fails
# with exit 1 and a message naming the file and the cause; afterwards
# full/ holds the filler alone (no output, no temporary file)
full() {
	name=$1; shift
	"$@" > full.out 2> full.err
	rc=$?
	left=$(ls -A full | grep -v '^fill$' | tr '\n' ' ')
	check "full disk: $name: exit 1, reported ($(grep -v warning: full.err | head -c 150))${left:+; left behind: $left}" \
	    sh -c "test $rc -eq 1 && grep -q 'full/.*No space left on device' full.err && test -z '$left'"
}
full "road-to-rgr -o" road-to-rgr -o full/bb.rgrd "$BB"
full "road-to-rgr -f crg -o" road-to-rgr -f crg -o full/bb.crg roads.rgrd
full "grf-fit -o" grf-fit --mean const -o full/m.grf measured.csv
road-to-rgr -R 730/732/-1.2/1.2 -I 0.1/1.2 -f xyz -o small.csv "$BB" 2> /dev/null
full "grf-fit --table" grf-fit -k all --restarts 1 --profile no --mean const \
    --table full/t.csv -o m.grf small.csv
full "grf-sample -o" grf-sample -m model.grf -R 722/742/-1.2/1.2 -I 0.025/0.05 -n 2 -o full/r.rgrd
full "mbd-run -m -o" mbd-run -m p0.ini -o full/p.csv
full "mbd-run -V -o" mbd-run -V "$V" -r roads.rgrd -i 1 --start 726 --distance 0.5 -o full/v.csv
full "ens-stats -o" ens-stats -o full/b.csv run0.csv run1.csv
full "ens-stats --per-run" ens-stats --per-run full/pr.csv -o b.csv run0.csv run1.csv
full "ens-stats --state" ens-stats --state full/s.state run0.csv run1.csv
# standard output on the full disk: the checked close reports it
grf-sample -m model.grf -R 722/742/-1.2/1.2 -I 0.025/0.05 -n 2 > full/so.rgrd 2> full.err
rc=$?
check "full disk: grf-sample > file: exit 1, reported ($(head -c 120 full.err))" \
    sh -c "test $rc -eq 1 && grep -q 'No space left on device' full.err"
rm -f full/so.rgrd
finish
