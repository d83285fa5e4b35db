# grf-sample end to end: rgrd frames that road-to-rgr reads, the
# determinism promises byte for byte (-n against --index, -j 1 against
# -j 2, realization 7 whatever -n), the metadata, the model on standard
# input (grf-fit | grf-sample), the kriging map at the data, and the
# failure paths: bad usage (2), bad data (1), refusals with the reason,
# no partial -o file, /dev/full.  (The numerics are checked against
# references in tests/unit/t_grf_sample.c.)
. "$RQ_TOP/tests/cli/lib.sh"
S=grf-sample
R=road-to-rgr
# splits DESC N ARGS...: grf-sample ARGS -n N = N calls --index 0..N-1
# -n 1 = -n N -j 2, byte for byte (the -n N frames left in split.rgrd)
splits() {
	sd=$1 sn=$2; shift 2
	$S "$@" -n "$sn" -o split.rgrd
	: > split1.rgrd
	si=0
	while [ $si -lt "$sn" ]; do
		$S "$@" -n 1 --index $si >> split1.rgrd
		si=$((si + 1))
	done
	$S "$@" -n "$sn" -j 2 -o splitj.rgrd
	check "$sd: -n $sn = --index 0..$((sn - 1)) = -j 2, byte for byte" sh -c "cmp -s split.rgrd split1.rgrd && cmp -s split.rgrd splitj.rgrd"
}
# same_mean DESC A B ARGS...: --mean by method A (auto when empty) = by
# method B at every node, to float precision
same_mean() {
	sd=$1 sa=$2 sb=$3; shift 3
	$S "$@" --mean ${sa:+--method $sa} | $R -f xyz | grep -v '^#' > mean.a.csv
	$S "$@" --mean --method "$sb" | $R -f xyz | grep -v '^#' > mean.b.csv
	check "$sd: --mean (${sa:-fft}) = --mean ($sb) to float precision (2e-7 relative)" sh -c "paste -d, mean.a.csv mean.b.csv | awk -F, 'NR > 1 { d = \$3 - \$6; if (d < 0) d = -d; if (d > 2e-7 * (\$6 < 0 ? -\$6 : \$6) + 1e-12) bad++ } END { exit bad || NR < 200 }'"
}

# a 2-D se model with a constant mean and six data on the 0.1 m lattice
cat > se.grf <<'EOF'
# format = grf-model 1
# kernel = se
# dims = 2
# mean = const
# beta = 0.5
# sigma2 = 0.04
# ell = 0.3,0.2
# nugget = 1e-6
x,y,z
0.2,0,0.61
0.5,0.1,0.42
0.9,-0.2,0.55
1.3,0.2,0.3
1.6,0,0.48
1.9,-0.1,0.7
EOF
sed -e 's/kernel = se/kernel = nn/' -e 's/^# ell = .*/# nn_sigma = 0.5,0.4,0.3/' se.grf > nn.grf
sed -e 's/kernel = se/kernel = ou/' se.grf > ou.grf
G="-R 0/2/-0.3/0.3 -I 0.1/0.05"   # 21 x 13 nodes

# --- output --------------------------------------------------------------
check "draws: 3 frames" $S -m se.grf $G -n 3 -s 4 -o a.rgrd
$R -i all -f xyz a.rgrd > a.csv
check "road-to-rgr reads them: 3 x 21 x 13 nodes" test "$(grep -vc '^#\|^frame' a.csv)" -eq $((3 * 21 * 13))
$R -i 2 -f xyz a.rgrd > a2.csv
for k in 'seed = 4' 'index = 2' 'method = fft' 'model_digest = [0-9a-f]{16}' 'method_reason = fft: stationary se kernel' 'content = posterior draw' 'embedding = '; do
	check "metadata: $k" grep -Eq "^# $k" a2.csv
done
check "the header carries index and seed" sh -c "$R -i 2 -f xyz a.rgrd | grep -q '^# index = 2'"
$S -v -m se.grf $G -o /dev/null 2> v.txt
check "-v says the method and why" grep -q 'method fft (fft: stationary se kernel with the data on the grid lattice' v.txt

# --- determinism ---------------------------------------------------------
for m in fft dense stream; do
	$S -m ou.grf $G -n 10 -s 77 --method $m -o n10.$m.rgrd
	: > one.$m.rgrd
	for i in 0 1 2 3 4 5 6 7 8 9; do
		$S -m ou.grf $G -n 1 --index $i -s 77 --method $m >> one.$m.rgrd
	done
	check "$m: -n 10 = ten calls --index 0..9 -n 1, byte for byte" cmp -s n10.$m.rgrd one.$m.rgrd
	$S -m ou.grf $G -n 10 -s 77 --method $m -j 2 -o j2.$m.rgrd
	check "$m: -j 2 = -j 1, byte for byte" cmp -s n10.$m.rgrd j2.$m.rgrd
	$S -m ou.grf $G -n 14 -s 77 --method $m -j 2 | $R -i 7 -f rgrd > r7a.rgrd
	$R -i 7 -f rgrd n10.$m.rgrd > r7b.rgrd
	check "$m: realization 7 does not change when -n grows" cmp -s r7a.rgrd r7b.rgrd
done
# a road 100 correlation lengths long: the embedding is truncated at the
# kernel's reach (embedding = n + reach along x), prior (the lattice is
# the grid) and conditional (the data widen the lattice across y)
L="-R 0/30/-0.5/0.5 -I 0.02/0.05"
for p in --prior ""; do
	splits "long road ${p:-conditional}" 4 -m se.grf $L $p -s 5
	cp split.rgrd long4.rgrd
done
# the same road with matern52, whose 2-D embedding is not separable: a
# cross-track circle per x frequency, its padding noise drawn in the
# frequency domain (counters from 6 * 2^48)
sed -e 's/kernel = se/kernel = matern52/' se.grf > m52.grf
for p in --prior ""; do
	splits "matern52 long road ${p:-conditional}" 4 -m m52.grf $L $p -s 5
	cp split.rgrd m4.rgrd
done
check "matern52: embedding = mx x a..b, a circle per x frequency" sh -c "$R -f xyz m4.rgrd | grep -Eq '^# embedding = [0-9]+ x [0-9]+[.][.][0-9]+ \(a cross-track circle per x frequency'"
check "long road: embedding 1680 x 21 along x (1501 nodes + a reach of 129, FFTW-fast; not 3000)" sh -c "$R -f xyz long4.rgrd | grep -q '^# embedding = 1680 x 21\$'"
# data off the grid lattice but on it refined: x at 0.25 (half a 0.1 m
# cell), y at thirds of the 0.06 m cells; and the data on their 10 cm
# measurement lattice under a 4 cm grid (the common lattice: 2 cm)
sed -e 's/^0.2,0,0.61/0.25,0,0.61/' se.grf > half.grf
H="-R 0/2/-0.3/0.3 -I 0.1/0.06"   # 21 x 11 nodes
$S -v -m half.grf $H -o /dev/null 2> vh.txt
check "refined: -v says fft with the data on the lattice refined 2 x 3" grep -q 'method fft (fft: stationary se kernel with the data on the lattice refined 2 x 3, circulant embedding' vh.txt
splits "refined" 4 -m half.grf $H -s 6
check "refined: metadata lattice_refinement = 2 x 3" sh -c "$R -f xyz split.rgrd | grep -q '^# lattice_refinement = 2 x 3\$'"
same_mean "refined" "" dense -m half.grf $H
check "data every 10 cm, grid at 4 cm: fft refined 2 x 1" sh -c "$S -v -m se.grf -R 0/2/-0.3/0.3 -I 0.04/0.05 -o /dev/null 2>&1 | grep -q 'with the data on the lattice refined 2 x 1,'"
sed -e 's/^0.2,0,0.61/0.2058823529411765,0,0.61/' se.grf > scat.grf   # 0.2 + dx/17
check "a datum at 1/17 of a cell: auto is fft off the lattice, with its error bound" sh -c "$S -v -m scat.grf $H -o /dev/null 2>&1 | grep -q 'method fft (fft: stationary se kernel with the data off the lattice (the draw.s interpolant, error bound'"
check "... and the frame records conditioning_error_bound" sh -c "$S -m scat.grf $H | $R -f xyz | grep -q '^# conditioning_error_bound = covariance .* sigma2, mean .* sigma'"
same_mean "se off the lattice" "" dense -m scat.grf $H
splits "se off the lattice" 4 -m scat.grf $H -s 6
sed -e 's/kernel = se/kernel = ou/' scat.grf > scatou.grf
check "ou off the lattice, --method fft: x by the kernel's Markov bridge, exact" sh -c "$S -v -m scatou.grf $H --method fft -o /dev/null 2>&1 | grep -q 'data off the lattice (the kernel.s Markov bridge along x, exact, error bound'"
same_mean "ou off the lattice" fft stream -m scatou.grf $H
splits "ou off the lattice, --method fft" 3 -m scatou.grf $H --method fft -s 6
check "ou off the lattice: auto is stream" sh -c "$S -v -m scatou.grf $H -o /dev/null 2>&1 | grep -q 'method stream'"
# a 2-D Euclidean Matern off the lattice: the interpolant's spectral
# tail falls too slowly, the lattice's kriging plus its exact residual
# takes it (counters from 8 * 2^48)
sed -e 's/kernel = se/kernel = matern32/' scat.grf > scatm.grf
check "matern32 off the lattice: auto is fft by the lattice's kriging, with its bound" sh -c "$S -v -m scatm.grf $H -o /dev/null 2>&1 | grep -q 'method fft (fft: stationary matern32 kernel with the data off the lattice (the lattice.s kriging at the data plus its exact residual: [0-9]* position classes, .* error bound'"
same_mean "matern32 off the lattice" "" dense -m scatm.grf $H
splits "matern32 off the lattice" 4 -m scatm.grf $H -s 6
# ... on real data: the shipped Belgian block measured on the paper's
# layout (0.0762 m x 1.2192 m, off the 2 cm x 5 cm lattice), its matern32
# fit; 200 draws against --mean and --std at all 4949 nodes: the draws'
# mean within 6 standard errors everywhere, their variance over the
# posterior's 1 within 0.1 on average (seed fixed: deterministic); under
# make memcheck the 200 draws run natively (the lines above cover the
# same code under valgrind)
$R -R 731/733/-1.2192/1.2192 -I 0.0762/1.2192 -f xyz -o bm.csv "$BB"
grf-fit -k matern32 --mean const --profile no -o bm.grf bm.csv 2> /dev/null
Q="-R 731/733/-1.2/1.2 -I 0.02/0.05"
$S -m bm.grf $Q --mean --std | $R -f xyz | grep -v '^#' > bms.csv
"${RQ_NATIVE:+$RQ_NATIVE/}$S" -m bm.grf $Q -n 200 -s 9 -o bm.rgrd
$R -i all -f xyz bm.rgrd | grep -v '^#' > bmd.csv
check "real road, matern32 off the lattice: 200 draws match --mean (max |z| <= 6) and --std (variance ratio 1 +- 0.1)" awk -F, 'NR == FNR { if (FNR > 1) { m[$1 "," $2] = $3; s[$1 "," $2] = $4 } next }
	FNR > 1 { k = $2 "," $3; a[k] += $4; b[k] += $4 * $4; c[k]++ }
	END { for (k in m) { n = c[k]; mu = a[k] / n; v = (b[k] / n - mu * mu) * n / (n - 1)
		z = (mu - m[k]) / (s[k] / sqrt(n)); if (z < 0) z = -z; if (z > zm) zm = z; r += v / (s[k] * s[k]); nk++ }
		exit !(nk == 4949 && n == 200 && zm <= 6 && r / nk > 0.9 && r / nk < 1.1) }' bms.csv bmd.csv
$S -m se.grf $G -s 78 -o other.rgrd
check "another seed, another road" sh -c "! cmp -s other.rgrd one.fft.rgrd"

# --- the model on standard input ----------------------------------------
check "model on standard input" sh -c "$S $G < se.grf | $R -f xyz | grep -q '^0,-0.3,'"
$R -R 730/732/-1.2/1.2 -I 0.1/1.2 -f xyz -o meas.csv "$BB"
check "grf-fit m.csv | grf-sample -R ... -I ..." sh -c "grf-fit --mean const meas.csv 2>/dev/null | $S -R 730/732/-1.2/1.2 -I 0.05/0.1 -n 2 | $R -i 1 -f xyz | grep -q '^# index = 1'"

# --- kriging map: at a datum the mean is the datum (nugget 1e-6), the std
# about sqrt(nugget); far from the data the std is sigma = 0.2 ---------
$S -m se.grf $G --mean | $R -f xyz | grep -v '^#' > mean.csv
$S -m se.grf $G --std | $R -f xyz | grep -v '^#' > std.csv
check "--mean at the datum (0.9,-0.2) is its value 0.55 (to 1e-4)" \
	awk -F, 'function a(v) { return v < 0 ? -v : v } a($1 - 0.9) < 1e-9 && a($2 + 0.2) < 1e-9 { found = 1; if (a($3 - 0.55) > 1e-4) exit 1 } END { exit !found }' mean.csv
check "--std at the datum (0.9,-0.2) is below 1e-3" \
	awk -F, 'function a(v) { return v < 0 ? -v : v } a($1 - 0.9) < 1e-9 && a($2 + 0.2) < 1e-9 { found = 1; if ($3 > 1e-3) exit 1 } END { exit !found }' std.csv
check "--std with --prior is sigma = 0.2 everywhere" sh -c "$S -m se.grf $G --std --prior | $R -f xyz | grep -v '^#' | awk -F, 'NR > 1 && (\$3 < 0.19999 || \$3 > 0.20001) { exit 1 }'"
check "--mean --std: one frame, layers z,std" sh -c "$S -m se.grf $G --mean --std | grep -aq 'layers = z,std'"

# --- methods -------------------------------------------------------------
check "ou: auto is stream" sh -c "$S -v -m ou.grf $G -o /dev/null 2>&1 | grep -q 'method stream (stream: the ou kernel is Markov along x'"
expect 2 'not Markov along x' "--method stream with se: exit 2 with the reason" $S -m se.grf $G --method stream
check "nn: auto is dense" sh -c "$S -v -m nn.grf $G -o /dev/null 2>&1 | grep -q 'method dense (dense: the nn kernel is nonstationary)'"
expect 2 'not stationary' "--method fft with nn: exit 2 with the reason" $S -m nn.grf $G --method fft
expect 2 "more than the dense method's limit of 6000" "nn past the dense limit: exit 2 with the limit" $S -m nn.grf -R 0/10/0/1 -I 0.05/0.02 -o big.rgrd
check "... and no partial -o file" test ! -e big.rgrd
expect 1 'MiB, more than the limit of 1 MiB' "--max-mem refuses with the estimate" $S -m se.grf -R 0/50/-2/2 -I 0.01 --max-mem 1M -o big.rgrd
check "... and no partial -o file" test ! -e big.rgrd
check "--with-noise" $S -m se.grf $G --with-noise -o noisy.rgrd

# --- bad usage and bad data ----------------------------------------------
expect 2 '-R xmin/xmax/ymin/ymax is required' "no -R: exit 2" $S -m se.grf -I 0.1
expect 2 '-I dx\[/dy\] is required' "no -I: exit 2" $S -m se.grf -R 0/1/0/1
expect 2 '-I: expected dx or dx/dy' "bad -I: exit 2" $S -m se.grf -R 0/1/0/1 -I 0
expect 2 '--method: expected auto, dense, fft or stream' "bad --method: exit 2" $S -m se.grf $G --method magic
expect 2 '-n: expected a positive' "-n 0: exit 2" $S -m se.grf $G -n 0
expect 2 '-j: expected' "-j 0: exit 2" $S -m se.grf $G -j 0
expect 2 '--max-mem: expected a size' "bad --max-mem: exit 2" $S -m se.grf $G --max-mem lots
expect 1 'nope.grf' "missing model: exit 1" $S -m nope.grf $G
sed 's/kernel = se/kernel = wobbly/' se.grf > bad.grf
kl=$(grep -n '^# kernel = ' bad.grf | cut -d: -f1)
expect 1 "bad.grf:$kl: unknown kernel 'wobbly'" "bad kernel: exit 1 naming the file and the key's line ($kl)" $S -m bad.grf $G -o bad.rgrd
check "... and no partial -o file" test ! -e bad.rgrd
head -c 60 se.grf > trunc.grf
expect 1 'trunc.grf' "truncated model: exit 1 naming the file" $S -m trunc.grf $G -o bad.rgrd
check "... and no partial -o file" test ! -e bad.rgrd
if [ -w /dev/full ]; then
	expect 1 'No space left' "/dev/full: exit 1" $S -m se.grf $G -n 20 -o /dev/full
else
	skip "/dev/full not available"
fi
finish
