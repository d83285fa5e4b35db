# Bad input across the five programs, one case a line: the exit status
# (1 bad data, 2 bad usage), the message (an extended regex: the file,
# line and column where there is one, and the cause), that stdout stays
# empty when the error is found before any output, and that the case
# leaves no file behind (no -o target, no temporary beside it).  The
# other scripts test the failure paths of each program's own features;
# these are the malformed files and values a user hands them.
. "$RQ_TOP/tests/cli/lib.sh"
M=$TOP/samples/mechanisms
P=$M/pendulum.ini
V=$TOP/samples/vehicles/hmmwv.ini
W=$TOP/tests/fuzz/corpus/road/wrapped.crg
G="-R 730/731/-1/1 -I 0.1"
export M P V W G BB

# --- the inputs: good files and one fault each ------------------------------
road-to-rgr -R 730/731/-1.2/1.2 -I 0.1/1.2 -f xyz -o m.csv "$BB" &&
grf-fit --mean const --restarts 0 --profile no -o se.grf m.csv 2> /dev/null &&
road-to-rgr -R 730/731/-1/1 -o small.rgrd "$BB" &&
mbd-run -m "$P" -t 0.1 -c angle,energy -o r1.csv || notok "setup"
# the vehicle the -V cases break, run as given (the control)
check "the good vehicle runs" mbd-run -V "$V" --flat --set run.settle=0 \
    -t 0.01 -c fl_tire_fz -o v.csv
printf 'x,z\n0,1\n1,2\n2,3\n3,1\n' > ok.csv
printf 'x,y,z\n' > hdr.csv
printf 'x,x,z\n1,2,3\n' > dupcol.csv
printf 'y,z\n1,2\n' > nox.csv
printf 'x,y,z\n0,0,1\n1,"0,2\n' > quote.csv
printf '# units = furlong\nx,z\n0,1\n1,2\n2,3\n' > furlong.csv
printf 'x,z\n0,1\n1,1e400\n2,3\n' > huge.csv
# 99999 scattered points: a dense covariance of 80 GB
awk 'BEGIN { srand(1); print "x,y,z"; for (i = 0; i < 99999; i++)
	printf "%.6f,%.6f,%.4f\n", 100 * rand(), 3 * rand(), rand() }' > big.csv
sed 's/^# format = grf-model 1/# format = grf-model 2/' se.grf > v2.grf
grep -v '^# sigma2 =' se.grf > nosig.grf
sed 's/^# ell = .*/# ell = -0.3,1/' se.grf > negell.grf
sed 's/^# ell = .*/# ell = 0.3/' se.grf > ell1.grf
awk '/^x,y,z/ { print; getline; print "730.1,0.2,nan"; next } 1' se.grf > nanrow.grf
sed 's/^# dims = 2/# dims = 3/' se.grf > dims3.grf
awk '/^x,y,z/ { print "x,y"; next } 1' se.grf > nozcol.grf
sed 's/^# nugget = .*/# nugget = -1/' se.grf > negnug.grf
sed 's/^# kernel = se/# kernel = matern/' se.grf > nonu.grf
sed 's/Reference_Line_Increment = 0.25/Reference_Line_Increment = -0.25/' "$W" > neginc.crg
head -n 36 "$W" > crgshort.crg
sed 's/D:long section 10,m/D:long section 10,furlong/' "$W" > crgunit.crg
head -c 100 small.rgrd > rg100.rgrd
cp small.rgrd rgflip.rgrd
printf '\377' | dd of=rgflip.rgrd bs=1 seek=20 conv=notrunc 2> /dev/null
printf 'garbage that is no road\n' > garbage.txt
printf 'x,y,z\n0,0,1\n0,0,2\n0.1,0,1\n0,0.1,1\n0.1,0.1,1\n' > rdup.csv
sed 's/^\[joint hinge\]/[jiont hinge]/' "$P" > sect.ini
sed 's/^mass = 1$/mass = -1/' "$P" > negmass.ini
sed 's/^j = bob.pivot$/j = bob.nosuch/' "$P" > marker.ini
sed 's/^\[body bob\]/[body ground]/' "$P" > dupbody.ini
sed 's/^gravity = 0 0 -9.81$/gravity = 0 -9.81/' "$P" > grav.ini
printf '[model]\ntitle = x\n[body b\n' > brack.ini
: > empty.ini
sed 's/^t_end = 10$/t_end = ten/' "$P" > tend.ini
sed 's/^inertia = .*/inertia = 1e-9 1e-9 nan/' "$P" > inan.ini
sed 's/^type = revolute$/type = revolute\ntype = prismatic/' "$P" > dupkey.ini
sed 's/^angle = hinge.angle$/angle = hinge.nosuch/' "$P" > outch.ini
sed 's/^mass = \(.*\)$/mass = -\1/' "$V" > vneg.ini
sed 's/^0.04,/0.04x,/' r1.csv > tnum.csv
sed 's/^t,angle,energy$/t,angle,angle/' r1.csv > dupch.csv
sed 's/^0.06,[^,]*,/0.06,inf,/' r1.csv > rinf.csv
sed 's/^t,angle,energy$/time,angle,energy/' r1.csv > not.csv
sed 's/^0.08,\(.*\)$/0.08,\1,7/' r1.csv > rag.csv
printf 'ENSS\r\n\032\n' > hdr10.state
tail -c +2 "$TOP/tests/data/bad/fuzz_ens_state-huge-counts" > huge.state

# --- the cases ---------------------------------------------------------------
# status | stdout (- empty, + may have begun) | stderr regex | command
n=0
: > out.stdout; : > out.stderr
while IFS='|' read -r want out pat cmd; do
	case $want in ''|'#'*) continue ;; esac
	want=$(echo $want) out=$(echo $out)
	pat=$(echo "$pat" | sed "s/^ *//; s/ *$//") cmd=$(echo "$cmd" | sed "s/^ *//")
	n=$((n + 1))
	before=$(ls -A)
	sh -c "$cmd" > out.stdout 2> out.stderr < /dev/null
	got=$?
	after=$(ls -A)
	why=""
	[ "$got" -eq "$want" ] || why="status $got, want $want;"
	grep -Eq -- "$pat" out.stderr || why="$why stderr does not match;"
	[ "$out" = + ] || [ ! -s out.stdout ] ||
		why="$why $(wc -c < out.stdout) bytes on stdout;"
	[ "$before" = "$after" ] ||
		why="$why left $(echo "$after" | grep -vxF "$before" | tr '\n' ' ');"
	if [ -z "$why" ]; then
		ok "$cmd"
	else
		notok "$cmd: $why stderr: $(head -c 300 out.stderr)"
		for f in $after; do echo "$before" | grep -qxF "$f" || rm -rf "$f"; done
	fi
done <<'CASES'
# grf-fit: measurements
1 | - | ^grf-fit: hdr.csv: no data rows$                               | grf-fit -o out.grf hdr.csv
1 | - | ^grf-fit: dupcol.csv:1:2: duplicate column "x" in header         | grf-fit -o out.grf dupcol.csv
1 | - | ^grf-fit: nox.csv: missing column "x" \(the header has: y, z\)  | grf-fit -o out.grf nox.csv
1 | - | ^grf-fit: quote.csv:3: malformed CSV                            | grf-fit -o out.grf quote.csv
1 | - | ^grf-fit: furlong.csv: units = furlong: only m and ft           | grf-fit -o out.grf furlong.csv
1 | - | ^grf-fit: huge.csv:3:2: column "z": expected a number, got "1e400" | grf-fit -o out.grf huge.csv
1 | - | ^grf-fit: \.: read error: Is a directory                        | grf-fit -o out.grf .
1 | - | ^grf-fit: nodir/m.grf: cannot create a temporary file           | grf-fit --restarts 0 --profile no -o nodir/m.grf ok.csv
2 | - | se: 99999 points on the dense path need about [0-9.]+ GiB, more than the [0-9.]+ GiB of memory | grf-fit -j 1 -o out.grf big.csv
2 | - | --restarts: 0 \.\. 1000, not '-1'                               | grf-fit --restarts -1 ok.csv
2 | - | --units: m or ft, not 'yd'                                      | grf-fit --units yd ok.csv
2 | - | --select: aic, bic or loo, not 'x'                              | grf-fit --select x ok.csv
2 | - | at most one input file                                          | grf-fit ok.csv ok.csv
2 | - | --mean: zero, const or linear, not 'quadratic'                  | grf-fit --mean quadratic ok.csv
2 | - | --profile: yes or no, not 'maybe'                               | grf-fit --profile maybe ok.csv
# grf-sample: models and grids
1 | - | ^grf-sample: v2.grf:[0-9]+: format 'grf-model 2' is not 'grf-model 1'  | grf-sample -m v2.grf $G -o out.rgrd
1 | - | ^grf-sample: nosig.grf: grf-model: missing 'sigma2'             | grf-sample -m nosig.grf $G -o out.rgrd
1 | - | ^grf-sample: negell.grf:[0-9]+: ell must be positive, not '-0.3,1'     | grf-sample -m negell.grf $G -o out.rgrd
1 | - | ^grf-sample: ell1.grf:[0-9]+: ell must be 2 positive numbers, not '0.3' | grf-sample -m ell1.grf $G -o out.rgrd
1 | - | ^grf-sample: nanrow.grf:[0-9]+:3: column "z": expected a number, got "nan" | grf-sample -m nanrow.grf $G -o out.rgrd
1 | - | ^grf-sample: dims3.grf:[0-9]+: dims must be 1 or 2, not '3'     | grf-sample -m dims3.grf $G -o out.rgrd
1 | - | ^grf-sample: nozcol.grf: missing column "z"                     | grf-sample -m nozcol.grf $G -o out.rgrd
1 | - | ^grf-sample: negnug.grf:[0-9]+: nugget must be a number >= 0, not '-1' | grf-sample -m negnug.grf $G -o out.rgrd
1 | - | ^grf-sample: nonu.grf: grf-model: missing 'nu'                  | grf-sample -m nonu.grf $G -o out.rgrd
1 | - | ^grf-sample: <stdin>: empty input                               | grf-sample $G -o out.rgrd
1 | - | ^grf-sample: \.: read error: Is a directory                     | grf-sample -m . $G -o out.rgrd
1 | - | fft: the padded grid [0-9]+ x [0-9]+ needs about [0-9]+ MiB, more than the limit of [0-9]+ MiB | grf-sample -m se.grf -R 0/100000/-2/2 -I 0.001 -o out.rgrd
2 | - | -R: expected xmin/xmax/ymin/ymax with xmin < xmax               | grf-sample -m se.grf -R 731/730/-1/1 -I 0.1
2 | - | -s: seed must be an integer                                     | grf-sample -m se.grf $G -s abc
2 | - | 1000000001 lateral nodes, more than rgrd's 16777216             | grf-sample -m se.grf -R 0/1e7/0/1e6 -I 0.001 -o out.rgrd
2 | - | --index: expected an integer >= 0, not '-1'                     | grf-sample -m se.grf $G --index -1
2 | - | unexpected argument 'extra.csv'                                 | grf-sample -m se.grf $G extra.csv
# road-to-rgr: road files
1 | - | ^road-to-rgr: neginc.crg: increments must be positive           | road-to-rgr -o out.rgrd neginc.crg
1 | - | ^road-to-rgr: crgshort.crg:36: the data end after 3 rows; the header's u range needs 5 | road-to-rgr -o out.rgrd crgshort.crg
1 | - | ^road-to-rgr: crgunit.crg:28: long section unit must be m, not "furlong" | road-to-rgr -o out.rgrd crgunit.crg
1 | - | ^road-to-rgr: rg100.rgrd: frame 0: truncated in the metadata at byte offset 96 | road-to-rgr -f xyz -o out.csv rg100.rgrd
1 | - | ^road-to-rgr: rgflip.rgrd: frame 0: header CRC mismatch        | road-to-rgr -f xyz -o out.csv rgflip.rgrd
1 | - | ^road-to-rgr: garbage.txt: missing column "x"                   | road-to-rgr -o out.rgrd garbage.txt
1 | - | ^road-to-rgr: rdup.csv:3: duplicate node x = 0, y = 0 \(first on line 2\) | road-to-rgr -o out.rgrd rdup.csv
1 | - | ^road-to-rgr: \.: read error: Is a directory                    | road-to-rgr -o out.rgrd .
1 | - | ^road-to-rgr: <stdin>: frame 0: truncated                       | road-to-rgr -f xyz < rg100.rgrd
2 | - | -i: expected a realization index or 'all', not '-1'             | road-to-rgr -i -1 -f xyz small.rgrd
2 | - | -I: expected dx or dx/dy, positive, not '0'                     | road-to-rgr -f xyz -I 0 small.rgrd
# mbd-run: models, vehicles, roads
1 | - | ^mbd-run: sect.ini:[0-9]+: \[jiont hinge\]: unknown section type 'jiont' | mbd-run -m sect.ini -o out.csv
1 | - | ^mbd-run: negmass.ini:[0-9]+: \[body bob\] key 'mass': must be positive, got -1 | mbd-run -m negmass.ini -o out.csv
1 | - | ^mbd-run: marker.ini:[0-9]+: \[joint hinge\] key 'j': no marker 'bob.nosuch' | mbd-run -m marker.ini -o out.csv
1 | - | ^mbd-run: dupbody.ini:[0-9]+: \[body ground\]: the name 'ground' is reserved | mbd-run -m dupbody.ini -o out.csv
1 | - | ^mbd-run: grav.ini:[0-9]+: \[model\] key 'gravity': expected 3 numbers, got '0 -9.81' | mbd-run -m grav.ini -o out.csv
1 | - | ^mbd-run: brack.ini:3: a section header must end with '\]'      | mbd-run -m brack.ini -o out.csv
1 | - | ^mbd-run: empty.ini: the model has no \[body NAME\] section     | mbd-run -m empty.ini -o out.csv
1 | - | ^mbd-run: tend.ini:[0-9]+: \[solver\] key 't_end': expected a number, got 'ten' | mbd-run -m tend.ini -o out.csv
1 | - | ^mbd-run: inan.ini:[0-9]+: \[body bob\] key 'inertia': expected a number, got 'nan' | mbd-run -m inan.ini -o out.csv
1 | - | ^mbd-run: dupkey.ini:[0-9]+: key 'type' repeats line [0-9]+     | mbd-run -m dupkey.ini -o out.csv
1 | - | ^mbd-run: outch.ini:[0-9]+: \[output\] key 'angle': no channel 'hinge.nosuch' | mbd-run -m outch.ini -o out.csv
1 | - | ^mbd-run: empty.ini: missing key 'chassis.mass'                 | mbd-run -V empty.ini --flat -t 0.1 -o out.csv
1 | - | ^mbd-run: vneg.ini: key 'chassis.mass': a mass must be positive, got -2086.52 | mbd-run -V vneg.ini --flat -t 0.1 -o out.csv
1 | - | ^mbd-run: garbage.txt: not an rgrd stream \(bad magic at byte offset 0\) | mbd-run -V "$V" -r garbage.txt -t 0.1 -o out.csv
1 | - | ^mbd-run: rg100.rgrd: frame 0: truncated                        | mbd-run -V "$V" -r rg100.rgrd -t 0.1 -o out.csv
2 | - | --set: expected KEY=VALUE, not 'front.spring.scale'             | mbd-run -V "$V" --flat -t 0.1 --set front.spring.scale
2 | - | --speed: expected a speed >= 0, not '-1'                        | mbd-run -V "$V" --flat --speed -1
2 | - | --dt-out: expected a positive step, not '0'                     | mbd-run -m "$P" --dt-out 0
2 | - | --start: expected a number, not 'nan'                           | mbd-run -V "$V" --flat --start nan
2 | - | --jacobian: expected analytic or fd, not 'exact'                | mbd-run -m "$P" --jacobian exact
2 | - | -i: expected a realization index >= 0, not 'x'                  | mbd-run -V "$V" -r small.rgrd -i x
# ens-stats: runs and states
1 | - | ^ens-stats: tnum.csv:[0-9]+:1: column "t": expected a number, got "0.04x" | ens-stats -o out.csv r1.csv tnum.csv
1 | + | ^ens-stats: rinf.csv:[0-9]+:2: column "angle": expected a number, got "inf" | ens-stats r1.csv rinf.csv
1 | - | ^ens-stats: rinf.csv:[0-9]+:2: column "angle": expected a number, got "inf" | ens-stats -o out.csv r1.csv rinf.csv
1 | - | ^ens-stats: dupch.csv:[0-9]+:3: duplicate column "angle" in header | ens-stats -o out.csv r1.csv dupch.csv
1 | - | ^ens-stats: not.csv: missing column "t" \(the header has: time, angle, energy\) | ens-stats -o out.csv r1.csv not.csv
1 | - | ^ens-stats: rag.csv:[0-9]+: row has 4 fields, the header has 3  | ens-stats -o out.csv r1.csv rag.csv
1 | - | ^ens-stats: tnum.csv:[0-9]+:1: column "t"                       | ens-stats --state out.state r1.csv tnum.csv
1 | - | ^ens-stats: hdr10.state: truncated in the header                | ens-stats --merge -o out.csv hdr10.state
1 | - | ^ens-stats: huge.state: bad header fields                       | ens-stats --merge -o out.csv huge.state
1 | - | ^ens-stats: \.: read error: Is a directory                      | ens-stats -o out.csv r1.csv .
1 | - | ^ens-stats: nodir/x.csv: cannot create a temporary file         | ens-stats --per-run nodir/x.csv -o out.csv r1.csv r1.csv
2 | - | -q: '' is not a probability in \[0, 1\]                         | ens-stats -q '' r1.csv
2 | - | --max-open: expected a count >= 1, not '0'                      | ens-stats --max-open 0 r1.csv r1.csv
2 | - | standard input \(-\) can be one run only                        | ens-stats - -
2 | - | --level: expected a number in \(0, 1\), not '0'                 | ens-stats --level 0 r1.csv
CASES
[ "$n" -ge 40 ] || notok "only $n cases"
finish
