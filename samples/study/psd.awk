# psd.awk — the displacement power spectral density of road profiles, for
# the ISO 8608 classes: awk -F, -f psd.awk track.csv... reads x,y,z grids
# (road-to-rgr -f xyz, x-major), takes each lateral line of each file as a
# profile z(x) at the spacing dx, removes its least-squares line, applies
# a Hann window w and writes n,G: spatial frequency n = k / (N dx)
# (cycles/m) and the one-sided PSD G(n) = 2 dx |sum_j w_j z_j
# exp(-2 pi i j k / N)|^2 / sum_j w_j^2 (m^3), averaged over the profiles
# (a direct DFT: N is a few hundred; Welch 1967 for the normalisation,
# scipy.signal.periodogram its peer in tests/cli/study.sh,
# ISO 8608:2016 for the one-sided displacement PSD).
FNR == 1 { f++ }
/^#/ || $1 == "x" { next }
{
	p = f SUBSEP $2
	if (!(p in len)) { np++; prof[np] = p }
	z[p, len[p]++] = $3
	if (len[p] == 1) x0[p] = $1; else if (len[p] == 2) dx = $1 - x0[p]
}
END {
	if (np == 0 || dx <= 0) { print "psd.awk: no profile" > "/dev/stderr"; exit 1 }
	pi = atan2(0, -1)
	N = len[prof[1]]
	for (q = 1; q <= np; q++) {
		p = prof[q]
		if (len[p] != N) { print "psd.awk: profiles of different lengths" > "/dev/stderr"; exit 1 }
		# least-squares line in j
		sj = sz = sjj = sjz = 0
		for (j = 0; j < N; j++) { sj += j; sz += z[p, j]; sjj += j * j; sjz += j * z[p, j] }
		b = (N * sjz - sj * sz) / (N * sjj - sj * sj); a = (sz - b * sj) / N
		sw = 0
		for (j = 0; j < N; j++) {
			w = 0.5 - 0.5 * cos(2 * pi * j / (N - 1)); sw += w * w
			u[j] = w * (z[p, j] - a - b * j)
		}
		for (k = 1; k <= int(N / 2); k++) {
			re = im = 0
			for (j = 0; j < N; j++) { t = 2 * pi * j * k / N; re += u[j] * cos(t); im -= u[j] * sin(t) }
			G[k] += 2 * dx * (re * re + im * im) / sw
		}
	}
	print "n,G"
	for (k = 1; k <= int(N / 2); k++) printf "%.6g,%.6g\n", k / (N * dx), G[k] / np
}
