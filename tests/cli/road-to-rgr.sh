# road-to-rgr end to end: every output format from the real belgian block,
# round trips through the toolchain, frame selection, crop/resample, and
# the failure paths: atomic -o, /dev/full, bad usage (2), bad data (1),
# a closed pipe.
. "$RQ_TOP/tests/cli/lib.sh"
R=road-to-rgr

# --- conversions of the real measured road -------------------------------
check "belgian_block.crg -> rgrd" $R -o bb.rgrd "$BB" 2> warn.txt
check "curved reference line warned about" grep -q 'reference line is curved' warn.txt
$R -v -f xyz --keep-nan -o all.csv bb.rgrd 2> v.txt
check "-v reports the grid" grep -q '1001 x 341 nodes at 0.01 x 0.01 m.*22228 missing, z 2.03549..2.18303 m' v.txt
check "xyz --keep-nan has 1001*341 rows" test "$(grep -vc '^#' all.csv)" -eq $((1001 * 341 + 1))
$R -f xyz -o some.csv bb.rgrd
check "xyz leaves missing nodes out" test "$(grep -vc '^#' some.csv)" -eq $((1001 * 341 - 22228 + 1))
for f in crg crg-bin rdf obj; do
	check "-f $f" $R -f $f -o bb.$f bb.rgrd
done
grep -v '^#' all.csv > all.body
for f in crg crg-bin; do
	$R -f rgrd bb.$f 2>/dev/null | $R -f xyz --keep-nan | grep -v '^#' > back.$f
	check "$f round trip: every node and every gap identical" cmp -s back.$f all.body
done
$R -f rgrd some.csv | $R -f xyz --keep-nan | grep -v '^#' > back.xyz
check "xyz (gaps left out) round trip restores the full grid" cmp -s back.xyz all.body
check "rdf node count = valid nodes" test "$(sed -n 's/^NUMBER_OF_NODES = //p' bb.rdf)" -eq $((1001 * 341 - 22228))
check "obj vertices = valid nodes" test "$(grep -c '^v ' bb.obj)" -eq $((1001 * 341 - 22228))
check "-o suffix picks the format" sh -c "$R -o s.rdf bb.rgrd && grep -q \"METHOD = '3D'\" s.rdf"
check "input from stdin (pipe)" sh -c "cat '$BB' | $R 2>/dev/null | $R -f xyz | grep -q '^730,'"

# --- crop and resample ----------------------------------------------------
$R -R 732/734/-0.5/0.5 -I 0.05/0.25 -f xyz --keep-nan bb.rgrd > crop.csv
check "-R/-I: 41 x 5 nodes" test "$(grep -vc '^#' crop.csv)" -eq $((41 * 5 + 1))
check "-R/-I: records the source grid" grep -q '^# resampled_from = x 730/740/0.01' crop.csv
# same nodes (coordinates compared to the micrometre: the cropped grid has
# its own origin), same float32 elevations
round='NR>1 {printf "%.6f,%.6f,%s\n", $1, $2, $3}'
$R -R 732/734/-0.5/0.5 -f xyz --keep-nan bb.rgrd | grep -v '^#' | awk -F, "$round" | sort > crop1
grep -v '^#' all.csv | awk -F, "$round" | awk -F, '$1>=731.999 && $1<=734.001 && $2>=-0.5001 && $2<=0.5001' | sort > crop2
check "-R alone copies the nodes exactly (201 x 101)" test "$(wc -l < crop1)" -eq $((201 * 101)) -a -z "$(comm -3 crop1 crop2)"
expect 2 'outside the road' "-R outside the road is a usage error" $R -R 700/734/0/1 "$BB"

# --- several layers: grf-sample --mean --std (z,std) --------------------
$R -R 730/733/-1.2192/1.2192 -I 0.0762/1.2192 -f xyz -o m3.csv bb.rgrd
grf-fit -k se m3.csv -o m3.grf
G="-R 730/733/-1.2/1.2 -I 0.05/0.4"
grf-sample -m m3.grf $G --mean --std | $R -f xyz -o ms.csv
grf-sample -m m3.grf $G --mean | $R -f xyz | grep -v '^#' > mean.body
grf-sample -m m3.grf $G --std | $R -f xyz | grep -v '^#' > std.body
check "xyz of a z,std road: '# layers = z,std', columns x,y,z,std" \
    sh -c "grep -qx '# layers = z,std' ms.csv && grep -v '^#' ms.csv | head -n 1 | grep -qx 'x,y,z,std'"
check "xyz z,std: 61 x 7 rows, z = --mean's and std = --std's, node by node" sh -c \
    "test \$(grep -vc '^#' ms.csv) -eq $((61 * 7 + 1)) &&
     grep -v '^#' ms.csv | cut -d, -f1-3 | cmp -s - mean.body &&
     grep -v '^#' ms.csv | cut -d, -f1,2,4 | sed 1s/std/z/ | cmp -s - std.body"
$R -f rgrd ms.csv | $R -f xyz | grep -v '^#' > back.ms
check "xyz z,std -> rgrd -> xyz keeps both layers" sh -c "grep -v '^#' ms.csv | cmp -s - back.ms"
$R -f crg -o ms.crg ms.csv 2> ms.warn
check "crg of a z,std road: the std layer dropped with a warning" \
    grep -q 'OpenCRG carries elevation only; the std layer is not written' ms.warn

# --- frames ---------------------------------------------------------------
printf 'frame,x,y,z\n3,0,0,1\n3,1,0,2\n3,0,1,3\n3,1,1,4\n8,0,0,5\n8,1,0,6\n8,0,1,7\n8,1,1,8\n' > frames.csv
check "multi-frame csv -> rgrd (-i all)" $R -i all -o frames.rgrd frames.csv
check "-i 8 picks the frame with index 8" sh -c "$R -i 8 -f xyz frames.rgrd | grep -q '^0,0,5$'"
check "-i all -f xyz has a frame column" sh -c "$R -i all -f xyz frames.rgrd | grep -q '^8,1,1,8$'"
expect 1 'no road with realization index 5' "-i 5: absent index" $R -i 5 -f xyz frames.rgrd
expect 2 'holds one road' "-i all with a one-road format" $R -i all -f crg frames.rgrd

# --- usage errors exit 2 --------------------------------------------------
expect 2 "unknown format 'png'" "-f png" $R -f png "$BB"
expect 2 '-R: expected' "-R malformed" $R -R 1/2/3 "$BB"
expect 2 '-I: expected' "-I negative" $R -I -1 "$BB"
expect 2 'at most one input' "two inputs" $R "$BB" "$BB"
expect 2 'say which format' "rgrd input without -f" $R bb.rgrd
expect 2 'unrecognized|invalid option' "unknown option" $R --bogus
check "--help exits 0 and shows the synopsis" sh -c "$R --help | grep -q '^usage: road-to-rgr'"
check "--version" sh -c "$R --version | grep -q '^road-to-rgr (roaduq) '"

# --- bad data exit 1, with file:line ---------------------------------------
printf 'x,y,z\n0,0,1\n1,0\n' > ragged.csv
expect 1 '^road-to-rgr: ragged.csv:3: row has 2 fields, the header has 3$' "ragged CSV row" $R ragged.csv
printf 'x,y,z\n0,0,1\n1,0,abc\n' > nonnum.csv
expect 1 '^road-to-rgr: nonnum.csv:3:3: column "z": expected a number, got "abc"$' "non-numeric CSV" $R nonnum.csv
: > empty.csv
expect 1 'empty input' "empty input" $R empty.csv
# on a lattice of spacing 1 but 1e41 nodes wide (a fuzzer's find: the
# node count overflowed its integer conversion)
printf 'x,y,z\n0,0,1\n1,0,2\n0,1,nan\n1,1e41,3\n' > wide.csv
expect 1 'more than 2\^62 nodes' "a lattice of 1e41 nodes refused" $R wide.csv
head -c 5000 bb.rgrd > trunc.rgrd
expect 1 'truncated in block' "truncated rgrd" $R -f xyz trunc.rgrd
expect 1 'No such file' "missing input file" $R /nonexistent.crg

# --- atomic -o: nothing left behind on failure ------------------------------
echo keep > target.csv
expect 1 'truncated' "failure writing over an existing file" $R -f xyz -o target.csv trunc.rgrd
check "the existing file is untouched" test "$(cat target.csv)" = keep
expect 1 'truncated' "failure writing a new file" $R -f xyz -o new.csv trunc.rgrd
check "no partial file created" test ! -e new.csv
check "no temporary files left" test -z "$(ls -A | grep '\.tmp')"

# --- write errors -----------------------------------------------------------
expect 1 'No space left on device' "stdout on /dev/full" sh -c "$R -f xyz bb.rgrd > /dev/full"
expect 1 'No space left on device' "-o /dev/full" $R -f xyz -o /dev/full bb.rgrd
check "/dev/full is still a device" test -c /dev/full

# --- a closed pipe ends the program quietly -----------------------------------
$R -f xyz bb.rgrd 2> pipe.err | head -n 1 > /dev/null
check "| head: no message" test ! -s pipe.err
sh -c "$R -f xyz bb.rgrd; echo \$? > pipe.rc" 2>/dev/null | head -n 1 > /dev/null
check "| head: exit status 0" test "$(cat pipe.rc)" = 0

finish
