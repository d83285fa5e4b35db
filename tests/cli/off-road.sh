# The road's extent (mbd-run(1), The road's extent; issue 17): a tire
# whose contact leaves the road grid ahead, behind or to the side is an
# error naming the time, the corner and the position (exit 1, no -o file,
# nothing on standard output when it is found before the first row),
# found on the nominal path before the run and in the simulated state at
# every row; --off-road flat drives on over the flat extension, warns
# once and records it in the metadata; the default --start puts the rear
# tires on the grid although the settle runs before it; road-to-rgr
# refuses a region beyond its road on every side.
. "$RQ_TOP/tests/cli/lib.sh"
V=$TOP/samples/vehicles/hmmwv.ini
command -v python3 > /dev/null || { skip "python3 not installed"; finish; }

# grid X1 NX Y0 NY DY > CSV: a gentle road x = 0 .. X1 (NX nodes), y from Y0
grid() {
	python3 -c "
import math
x1, nx, y0, ny, dy = $1, $2, $3, $4, $5
print('x,y,z')
for i in range(nx):
    x = x1 * i / (nx - 1)
    for j in range(ny):
        print('%r,%r,%r' % (x, y0 + j * dy, 0.01 * math.sin(x)))"
}
meta() { sed -n "s/^# $2 = //p" "$1"; }
grid 30 301 -1.2 25 0.1 > r30.csv && road-to-rgr -o r30.rgrd r30.csv
# 1.8 m wide: the tires' contact (y up to +-1.02 m) is off its sides
grid 30 301 -0.9 19 0.1 > narrow.csv && road-to-rgr -o narrow.rgrd narrow.csv
# ends 2.4 mm past the front tire's contact at the end of the nominal path
# of --start 5 --distance 2 (5 - 0.040386 + 0.25 + 2 = 7.209614): the
# simulated contact runs 0.7 cm ahead of the design wheel centre, so only
# the check of the rows finds it leave
grid 7.212 602 -1.2 25 0.1 > r7.csv && road-to-rgr -o r7.rgrd r7.csv

# --- the case: a road ending at x = 30, --start 25 --distance 20 ---
expect 1 'r30.rgrd: on the nominal path, from t = 0.47[0-9]* s on; at t = 2 s, the end, the f[lr] tire.s contact \(x 44\.[0-9]* \.\. 45\.[0-9]* m, y .*\) leaves the road ahead: the grid ends at x = 30 m' \
    "ahead: --start 25 --distance 20 on a road ending at x = 30 is an error naming time, corner and position" \
    mbd-run -V "$V" -r r30.rgrd --start 25 --distance 20 -o never.csv
check "ahead: no -o file" test ! -e never.csv
check "ahead: no temporary file left either" sh -c "! ls -a | grep -q never"
mbd-run -V "$V" -r r30.rgrd --start 25 --distance 20 > so.csv 2> /dev/null
check "ahead: exit 1 and nothing on standard output (found before the first row)" \
    sh -c "test $? -eq 1 && test ! -s so.csv"

# --- behind: the rear tires behind the grid's start when the output starts ---
expect 1 'r30.rgrd: on the nominal path at t = 0, the start, the r[lr] tire.s contact \(x -[0-9.]* \.\. .*\) leaves the road behind: the grid begins at x = 0 m' \
    "behind: --start 2 puts the rear tires 1.6 m before the grid: an error naming the rear corner" \
    mbd-run -V "$V" -r r30.rgrd --start 2 --distance 1 -o never.csv
check "behind: no -o file" test ! -e never.csv

# --- the side: a road narrower than the track ---
expect 1 'narrow.rgrd: on the nominal path at t = 0, the start, the fl tire.s contact \(x .*, y 0\.[0-9]* \.\. 1\.0[0-9]* m\) leaves the road to the left: the grid ends at y = 0\.9 m' \
    "side: a 1.8 m wide road is an error naming the corner and its y" \
    mbd-run -V "$V" -r narrow.rgrd --start 10 -t 0.1 -o never.csv
check "side: no -o file" test ! -e never.csv

# --- the simulated state: rows leave the grid the nominal path kept ---
expect 1 'r7.rgrd: t = 0\.[12][0-9]* s: the f[lr] tire.s contact \(x 6\.[0-9]* \.\. 7\.21[2-9][0-9]* m, .*\) leaves the road ahead: the grid ends at x = 7\.212 m' \
    "rows: a wheel leaving the grid in the simulation (not on the nominal path) is an error at its row's time" \
    mbd-run -V "$V" -r r7.rgrd --start 5 --distance 2 -c fl_tire_fz -o never.csv
check "rows: no -o file" test ! -e never.csv
mbd-run -V "$V" -r r7.rgrd --start 5 --distance 2 -c fl_tire_fz > so7.csv 2> /dev/null
rc=$?
r=$(grep -v '^#' so7.csv | tail -n 1 | cut -d, -f1)
check "rows: on standard output the rows before the error, without the closing metadata (exit $rc, last t = $r)" \
    sh -c "test $rc -eq 1 && grep -q '^t,fl_tire_fz' so7.csv && ! grep -q '^# steps' so7.csv &&
        python3 -c 'import sys; sys.exit(not 0.1 < $r < 0.2)'"

# --- --off-road flat: the extension asked for, warned once, recorded ---
mbd-run -V "$V" -r r30.rgrd --start 25 --distance 20 --off-road flat -c fl_tire_fz \
    -o flat.csv 2> flat.err
rc=$?
check "--off-road flat: the issue's case runs (exit $rc)" test $rc -eq 0
check "--off-road flat: one warning, naming the flat extension ($(wc -l < flat.err) lines)" \
    sh -c "test \$(wc -l < flat.err) -eq 1 && grep -q 'warning: .*r30.rgrd: on the nominal path.*leaves the road ahead.*flat extension (--off-road flat)' flat.err"
n=$(meta flat.csv off_road_rows) t1=$(meta flat.csv off_road_first_t)
rows=$(grep -vc '^#\|^t,' flat.csv)
# the front contact's 0.25 m lead passes x = 30 when the wheel centre
# (0.04 m behind the axle) is at 29.75: t = (29.75 - 24.96) / 10 = 0.479 s
check "--off-road flat: metadata off_road = flat, off_road_rows = $n of $rows from off_road_first_t = $t1 s (0.479 +- 0.01)" \
    python3 -c "
import sys
ok = '$(meta flat.csv off_road)' == 'flat' and $rows == 2001 and abs($t1 - 0.479) < 0.01
sys.exit(not (ok and abs($n - (2 - $t1) * 1000 - 1) <= 1))"
mbd-run -V "$V" -r r7.rgrd --start 5 --distance 2 --off-road flat -c fl_tire_fz -o flat7.csv 2> flat7.err
check "--off-road flat: leaving in the rows warns once with the row's time ($(meta flat7.csv off_road_rows) rows off)" \
    sh -c "test \$(wc -l < flat7.err) -eq 1 && grep -q 'r7.rgrd: t = 0\.[12][0-9]* s: the f[lr] tire' flat7.err &&
        test \$(sed -n 's/^# off_road_rows = //p' flat7.csv) -ge 1"

# --- the default start: the rear tires on the grid, the settle before it ---
mbd-run -V "$V" -r r30.rgrd -t 0.2 -c 'rl_tire_cpx,rr_tire_cpx' -o def.csv 2> def.err
rc=$?
s0=$(meta def.csv start) cp=$(grep -v '^#\|^t,' def.csv | head -n 1 | cut -d, -f2)
check "default --start: runs without a word (exit $rc), start = $s0 m (3.342 + 0.25 + 0.05), off_road = error" \
    python3 -c "
import sys
sys.exit(not ($rc == 0 and abs($s0 - 3.64237) < 1e-6 and '$(meta def.csv off_road)' == 'error'
    and open('def.err').read() == ''))"
check "default --start: the rear contact patch (centre $cp m, half-length 0.25 m) begins on the grid at t = 0" \
    python3 -c "import sys; sys.exit(not 0 < $cp - 0.25 < 0.1)"
check "a flat road has no extent (--flat --start 1000)" \
    mbd-run -V "$V" --flat --start 1000 -t 0.01 -c cg_x -o flat-road.csv
check "and records no off_road key" sh -c "! grep -q off_road flat-road.csv"

# --- usage ---
expect 2 "--off-road: expected error or flat, not 'wide'" "--off-road with a bad mode" \
    mbd-run -V "$V" -r r30.rgrd --off-road wide
expect 2 "need -V VEHICLE" "--off-road needs a vehicle" \
    mbd-run -m "$TOP/samples/mechanisms/pendulum.ini" --off-road flat

# --- road-to-rgr: a region beyond its road on any side is refused ---
for r in -1/30/-1.2/1.2 0/30.5/-1.2/1.2 0/30/-1.5/1.2 0/30/-1.2/1.3; do
	expect 2 "region $r reaches outside the road \(x 0\.\.30, y -1\.2\.\.1\.2\)" \
	    "road-to-rgr -R $r beyond the road: refused" road-to-rgr -R $r -o never.rgrd r30.rgrd
	check "road-to-rgr -R $r: no -o file" test ! -e never.rgrd
done
check "road-to-rgr -R on the road's own edges is inside" road-to-rgr -R 0/30/-1.2/1.2 -I 0.5/0.3 -o edge.rgrd r30.rgrd
finish
