/*
 * mkruns — writes an ensemble of synthetic run files shaped like
 * mbd-run's output, for ens-stats' tests and benchmark:
 *
 *   mkruns DIR NRUNS NSTEPS NCHAN [DT [SEED]]
 *
 * DIR/run-000.csv ... : `# key = value` provenance (program, road_index,
 * seed, a vehicle digest shared by all runs, dt), the header t,<channel>
 * with mbd-run's channel names, and NSTEPS rows at t = i DT (default
 * 0.001 s).  Each channel is a load-like signal: an offset, four sines
 * whose amplitudes and phases vary from run to run, and a first-order
 * autoregressive noise; every number in the shortest form that reads back
 * exactly (as csvio writes).  Deterministic: a counter-based hash of
 * (seed, run, channel, draw).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "csvio.h"

#define PI 3.14159265358979323846
#define NSINES 4

static const char *const names[] = {
	"fl_lca_front_fz", "fl_lca_rear_fz", "fl_uca_front_fz",
	"fl_uca_rear_fz", "fl_spring_f", "fl_shock_f", "fl_tire_fx",
	"fl_tire_fy", "fl_tire_fz", "fl_wheel_travel", "fr_lca_front_fz",
	"fr_lca_rear_fz", "fr_spring_f", "fr_shock_f", "fr_tire_fz",
	"rl_spring_f", "rr_spring_f", "cg_az", "roll", "pitch"
};
#define NNAMES (sizeof names / sizeof names[0])

/* splitmix64 of a counter: uniform in [0, 1) */
static double
u01(uint64_t seed, uint64_t run, uint64_t chan, uint64_t draw)
{
	uint64_t z = seed * 0x9E3779B97F4A7C15u ^ run * 0xBF58476D1CE4E5B9u ^
	    chan * 0x94D049BB133111EBu ^ draw * 0xD6E8FEB86659FD93u;

	z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
	z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
	z ^= z >> 31;
	return (double)(z >> 11) * 0x1.0p-53;
}

int
main(int argc, char **argv)
{
	long nruns, nsteps, nchan, k, i, c;
	double dt = 0.001;
	uint64_t seed = 1;
	char path[4096], num[40], cname[32];

	if (argc < 5 || argc > 7) {
		fputs("usage: mkruns DIR NRUNS NSTEPS NCHAN [DT [SEED]]\n", stderr);
		return 2;
	}
	nruns = atol(argv[2]);
	nsteps = atol(argv[3]);
	nchan = atol(argv[4]);
	if (argc > 5)
		dt = atof(argv[5]);
	if (argc > 6)
		seed = strtoull(argv[6], NULL, 10);
	if (nruns < 1 || nsteps < 1 || nchan < 1 || !(dt > 0)) {
		fputs("mkruns: bad arguments\n", stderr);
		return 2;
	}
	for (k = 0; k < nruns; k++) {
		double *amp = malloc((size_t)(nchan * NSINES) * sizeof *amp);
		double *ph = malloc((size_t)(nchan * NSINES) * sizeof *ph);
		double *fr = malloc((size_t)(nchan * NSINES) * sizeof *fr);
		double *base = malloc((size_t)nchan * sizeof *base);
		double *ar = calloc((size_t)nchan, sizeof *ar);
		FILE *fp;

		if (!amp || !ph || !fr || !base || !ar) {
			fputs("mkruns: out of memory\n", stderr);
			return 1;
		}
		snprintf(path, sizeof path, "%s/run-%03ld.csv", argv[1], k);
		if (!(fp = fopen(path, "w"))) {
			perror(path);
			return 1;
		}
		fprintf(fp, "# program = mkruns (roaduq bench)\n# road_index = "
		    "%ld\n# seed = %llu\n# vehicle_digest = 5f2a9c\n# dt = %g\n",
		    k, (unsigned long long)seed, dt);
		fputs("t", fp);
		for (c = 0; c < nchan; c++) {
			const char *nm = (size_t)c < NNAMES ? names[c] : NULL;
			if (!nm) {
				snprintf(cname, sizeof cname, "ch%ld", c);
				nm = cname;
			}
			fprintf(fp, ",%s", nm);
			/* the channel's character is the same in every run; the
			 * run changes amplitudes and phases */
			base[c] = 1000 * (u01(seed, 0, (uint64_t)c, 1) - 0.3);
			for (i = 0; i < NSINES; i++) {
				size_t j = (size_t)(c * NSINES + i);
				fr[j] = 0.5 + 15 * u01(seed, 0, (uint64_t)c, 10 +
				    (uint64_t)i);
				amp[j] = 300 / (1 + (double)i) * (0.6 + 0.8 *
				    u01(seed, (uint64_t)k + 1, (uint64_t)c,
				    20 + (uint64_t)i));
				ph[j] = 2 * PI * u01(seed, (uint64_t)k + 1,
				    (uint64_t)c, 30 + (uint64_t)i);
			}
		}
		fputc('\n', fp);
		for (i = 0; i < nsteps; i++) {
			double t = (double)i * dt;
			csvio_fmt_double(num, t);
			fputs(num, fp);
			for (c = 0; c < nchan; c++) {
				double x = base[c];
				int s;
				for (s = 0; s < NSINES; s++) {
					size_t j = (size_t)(c * NSINES + s);
					x += amp[j] * sin(2 * PI * fr[j] * t + ph[j]);
				}
				ar[c] = 0.95 * ar[c] + 20 * (u01(seed, (uint64_t)k +
				    1, (uint64_t)c, 1000 + (uint64_t)i) - 0.5);
				x += ar[c];
				if (c == 17)
					x /= 300; /* cg_az: an acceleration, m/s^2 */
				fputc(',', fp);
				csvio_fmt_double(num, x);
				fputs(num, fp);
			}
			fputc('\n', fp);
		}
		if (fclose(fp) != 0) {
			perror(path);
			return 1;
		}
		free(amp);
		free(ph);
		free(fr);
		free(base);
		free(ar);
	}
	return 0;
}
