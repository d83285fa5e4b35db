/*
 * t_mbd_model.c — the model file: every kind of error names file, line,
 * section and key; bodies placed relative to markers of other bodies;
 * markers shifted to the centre of mass; curves inline and from CSV;
 * defaults; channel names, aliases and selection; assembly from an
 * approximate pose, a model that cannot assemble, redundant rows; the
 * assembly's minimum-norm least squares (mbd_ic_lsq) against LAPACK's
 * dgelsd.
 */
#include <lapacke.h>
#include <stdio.h>
#include <stdlib.h>

#include "mbd_int.h"
#include "rng.h"
#include "tap.h"

static const char base[] =
    "[ground]\n"
    "marker.o = 0 0 0\n"
    "[body arm]\n"
    "mass = 2\n"
    "inertia = 0.1 0.2 0.3\n"
    "cm = 0.5 0 0\n"
    "orientation = z 0.5\n"
    "marker.o = 0 0 0\n"
    "marker.tip = 1 0 0\n"
    "[body hand]\n"
    "relative_to = arm.tip\n"
    "position = 0.2 0 0\n"
    "orientation = zdeg 90\n"
    "mass = 1\n"
    "inertia = 0.01 0.01 0.01\n"
    "marker.w = -0.2 0 0\n"
    "[joint shoulder]\n"
    "type = revolute\n"
    "i = ground.o\n"
    "j = arm.o\n"
    "[joint wrist]\n"
    "type = revolute\n"
    "i = arm.tip\n"
    "j = hand.w\n";

/* Parses base with `extra` appended; returns the status, message in e. */
static int
parse(const char *extra, mbd_system **s, rq_err *e)
{
	size_t n = strlen(base) + strlen(extra) + 1;
	char *t = malloc(n);
	int rc;

	snprintf(t, n, "%s%s", base, extra);
	rq_err_clear(e);
	rc = mbd_model_parse(s, t, strlen(t), "m.ini", NULL, e);
	free(t);
	return rc;
}

static void
bad(const char *extra, const char *want, const char *what)
{
	mbd_system *s;
	rq_err e;
	int rc = parse(extra, &s, &e);

	OK(rc == RQ_EDATA && strstr(e.msg, want), "%s: \"%s\"", what, e.msg);
	mbd_system_free(s);
}

static void
test_errors(void)
{
	bad("[joint x]\ntype = revolut\ni = ground.o\nj = arm.o\n",
	    "m.ini:26: [joint x] key 'type': unknown joint type 'revolut'",
	    "bad joint type names file, line, section, key");
	bad("[body b]\nmas = 1\n", "m.ini:26: [body b] key 'mas': unknown key",
	    "unknown key");
	bad("[body b]\nmass = 1kg\ninertia = 1 1 1\n",
	    "m.ini:26: [body b] key 'mass': expected a number, got '1kg'",
	    "malformed number");
	bad("[body b]\ninertia = 1 1 1\n", "m.ini:25: [body b]: missing key "
	    "'mass'", "missing key names the section's line");
	bad("[body b]\nmass = -1\ninertia = 1 1 1\n", "must be positive",
	    "negative mass");
	bad("[body b]\nmass = 1\ninertia = 1 1 -1\n", "positive definite",
	    "inertia not positive definite");
	bad("[body b]\nmass = 1\ninertia = 0.03 0.03 0.06276\n",
	    "m.ini:27: [body b] key 'inertia': no mass distribution has this "
	    "inertia: its principal moments 0.03 0.03 0.06276 break the "
	    "triangle inequality", "Chrono's UCA inertia (Ixx + Iyy < Izz)");
	/* principal moments 1, 2, 3.1 turned by the products below: the
	 * eigenvalues decide, not the diagonal (1.6 2 2.5 meets it) */
	bad("[body b]\nmass = 1\ninertia = 1.6 2 2.5 0 0.94868329805051377 0\n",
	    "principal moments 1 2 3.1 break", "a turned tensor that breaks "
	    "the triangle inequality");
	bad("[body b]\nmass = 1\ninertia = 1 1\n", "expected Ixx Iyy Izz",
	    "inertia with 2 numbers");
	bad("[body b]\nmass = 1\nmass = 2\n", "m.ini:27: key 'mass' repeats "
	    "line 26", "repeated key");
	bad("[body arm]\n", "repeats the section of line 3", "repeated section");
	bad("[thing x]\n", "m.ini:25: [thing x]: unknown section type 'thing'",
	    "unknown section");
	bad("[body]\n", "needs a name", "body without a name");
	bad("[model x]\n", "takes no name", "named [model]");
	bad("key = 1\n[", "a section header must end with ']'", "bad header");
	bad("just words\n", "m.ini:25: expected 'key = value'", "not key = value");
	bad("[joint x]\ntype = spherical\ni = ground.o\nj = arm.nowhere\n",
	    "key 'j': no marker 'arm.nowhere'", "unknown marker");
	bad("[joint x]\ntype = spherical\ni = arm.o\nj = arm.tip\n",
	    "same body", "joint markers on one body");
	bad("[body c]\nrelative_to = d.m\nmass = 1\ninertia = 1 1 1\n"
	    "marker.m = 0 0 0\n[body d]\nrelative_to = c.m\nmass = 1\n"
	    "inertia = 1 1 1\nmarker.m = 0 0 0\n", "cycle", "placement cycle");
	bad("[body c]\nmass = 1\ninertia = 1 1 1\norientation = w 3\n",
	    "unknown orientation 'w'", "bad orientation");
	bad("[body c]\nmass = 1\ninertia = 1 1 1\nmarker.m = 0 0\n",
	    "expected x y z", "short marker");
	bad("[curve c]\nx = 0 1 1\ny = 0 1 2\n", "m.ini:25: curve 'c': x must "
	    "increase", "curve x not increasing");
	bad("[curve c]\nx = 0 1 2\ny = 0 1\n", "x has 3 values and y 2",
	    "curve lengths differ");
	bad("[motion m]\njoint = shoulder\ndof = disp\nvalue = 1\n",
	    "a revolute joint has no disp coordinate", "motion of a missing dof");
	bad("[motion m]\njoint = elbow\nvalue = 1\n", "no [joint elbow]",
	    "motion of an unknown joint");
	bad("[motion m]\njoint = shoulder\nvalue = curve none\n",
	    "no [curve none] section", "unknown curve");
	bad("[motion m]\njoint = shoulder\nvalue = sine 1 2\n", "'sine' takes",
	    "short sine");
	bad("[force f]\ntype = spring\ni = arm.tip\nj = ground.o\n"
	    "stiffness = 1\nforce_deflection = 2\n", "not both",
	    "stiffness and force_deflection");
	bad("[force f]\ntype = laser\ni = arm.tip\n", "unknown force type",
	    "unknown force type");
	bad("[force f]\ntype = torque\ni = arm.tip\nvalue = 1 2\n",
	    "expected 3 numbers", "torque with 2 components");
	bad("[output]\nq = arm.q\n", "m.ini:26: [output] key 'q': no channel "
	    "'arm.q'", "output of an unknown channel");
	bad("[body shoulder]\nmass = 1\ninertia = 1 1 1\n", "already used",
	    "a body named like a joint");
	bad("[body ke]\nmass = 1\ninertia = 1 1 1\n", "reserved",
	    "a reserved name");
	bad("[solver]\nlinear_solver = superlu\n", "expected klu or dense",
	    "bad linear solver");
	bad("[solver]\nmax_order = 7\n", "expected an order 1 to 5",
	    "bad max order");
	bad("[solver]\nvelocity_atol_scale = 0\n", "must be positive",
	    "a velocity tolerance scale of 0");
	bad("[model]\ngravity = 0 0\n", "expected 3 numbers", "short gravity");
	bad("[ground]\n", "repeats the section", "second [ground]");
	{
		mbd_system *s;
		rq_err e;
		const char *t = "[solver]\nt_end = 1\n";
		OK(mbd_model_parse(&s, t, strlen(t), "e.ini", NULL, &e) == RQ_EDATA &&
		    strstr(e.msg, "e.ini: the model has no [body NAME] section"),
		    "a model without bodies: %s", e.msg);
	}
	{
		char big[64];
		snprintf(big, sizeof big, "[model]\ntitle = a%cb\n", 1);
		bad(big, "control character", "control character");
	}
}

static void
test_placement(void)
{
	mbd_system *s;
	rq_err e;
	double c = cos(0.5), sn = sin(0.5), A[9];
	int rc = parse("[output]\nshoulder_angle = shoulder.angle\n"
	    "ke = ke\n", &s, &e);

	if (!OK(rc == RQ_OK, "base model parses"))
		printf("# %s\n", e.msg);
	if (rc != RQ_OK)
		return;
	/* arm: frame at the origin turned 0.5 about z; CoM at 0.5 along x */
	NEAR(s->body[0].r0[0], 0.5 * c, 1e-15, "arm CoM x");
	NEAR(s->body[0].r0[1], 0.5 * sn, 1e-15, "arm CoM y");
	NEAR(s->mk[0].s[0], -0.5, 1e-15, "marker arm.o measured from the CoM");
	NEAR(s->mk[1].s[0], 0.5, 1e-15, "marker arm.tip measured from the CoM");
	/* hand: at arm.tip, 0.2 further along the arm's x, turned 90 deg */
	NEAR(s->body[1].r0[0], 1.2 * c, 1e-15, "hand placed relative to arm.tip "
	    "(x)");
	NEAR(s->body[1].r0[1], 1.2 * sn, 1e-15, "hand placed relative to "
	    "arm.tip (y)");
	mbd_quat_to_A(A, s->body[1].p0);
	NEAR(atan2(A[3], A[0]), 0.5 + MBD_PI / 2, 1e-15, "hand orientation "
	    "composes with the marker's");
	OK(s->opts.rtol == 1e-6 && s->opts.atol == 1e-8 && s->opts.t_end == 1 &&
	    s->opts.dt_out == 1e-3 && s->opts.linsol == MBD_LS_KLU,
	    "solver defaults");
	OK(mbd_channel_count(s) > 40 && strcmp(mbd_channel_name(s, 0),
	    "shoulder_angle") == 0 && strcmp(mbd_channel_name(s, 1), "ke") == 0,
	    "aliases come first (%zu channels)", mbd_channel_count(s));
	{
		size_t idx[256];
		long n = mbd_channel_select(s, "arm.*,shoulder.t?", idx, &e);
		OK(n == 19 + 6 + 3, "-c patterns: arm.* (19 body + 2x3 "
		    "marker channels), shoulder.t? (3): %ld", n);
		OK(mbd_channel_select(s, "nothing*", idx, &e) == RQ_EARG &&
		    strstr(e.msg, "no channel matches 'nothing*'"),
		    "a pattern matching nothing: %s", e.msg);
		n = mbd_channel_select(s, "ke", idx, &e);
		OK(n == 1, "an alias repeating its channel's name is one column");
		n = (long)mbd_channel_default(s, idx);
		OK(n == 2, "default channels: the [output] aliases");
	}
	{
		/* the name index: an alias of a taken name or of no channel
		 * fails, ke = ke is allowed only once, and 300 more aliases
		 * (the index rebuilt on the way) each find their target */
		size_t nc = mbd_channel_count(s), k;
		char a[32];
		int ok = 1;
		OK(mbd_system_alias(s, "arm.x", "arm.y", &e) == RQ_EDATA &&
		    strstr(e.msg, "'arm.x' is already a channel"), "an alias "
		    "named like a channel: %s", e.msg);
		OK(mbd_system_alias(s, "shoulder_angle", "arm.y", &e) ==
		    RQ_EDATA, "an alias named like an alias");
		OK(mbd_system_alias(s, "ke", "ke", &e) == RQ_EDATA,
		    "ke = ke a second time");
		OK(mbd_system_alias(s, "q", "arm.q", &e) == RQ_EDATA &&
		    strstr(e.msg, "no channel 'arm.q'"), "an alias of no "
		    "channel: %s", e.msg);
		for (k = 0; k < 300 && ok; k++) {
			snprintf(a, sizeof a, "extra%zu", k);
			ok = mbd_system_alias(s, a, k % 2 ? "arm.z" : "hand.vx",
			    &e) == RQ_OK;
		}
		OK(ok && mbd_channel_count(s) == nc + 300, "300 aliases more "
		    "(%zu channels)", mbd_channel_count(s));
		OK(mbd_system_alias(s, "extra7", "arm.y", &e) == RQ_EDATA,
		    "an alias named like a later alias");
		OK(mbd_system_alias(s, "again", "extra7", &e) == RQ_EDATA,
		    "an alias of an alias is not a channel");
		{
			size_t idx[4];
			long zs = mbd_channel_select(s, "extra299", idx, &e);
			OK(zs == 1 && strcmp(mbd_channel_name(s, idx[0]),
			    "extra299") == 0, "the last alias selectable");
		}
	}
	mbd_system_free(s);
}

static void
test_curve_file(void)
{
	const char *tmp = getenv("TMPDIR");
	char dir[512], path[600], model[2048];
	FILE *fp;
	mbd_system *s;
	rq_err e;
	int rc;

	/* the curve file in a directory of its own, removed at the end */
	snprintf(dir, sizeof dir, "%s/t_mbd_model.XXXXXX", tmp && *tmp ? tmp :
	    "/tmp");
	if (!mkdtemp(dir)) {
		OK(0, "a temporary directory for the curve file");
		return;
	}
	snprintf(path, sizeof path, "%s/law.csv", dir);
	fp = fopen(path, "w");
	fputs("# a bump stop\ndefl,force\n-0.1,-500\n0,0\n0.05,100\n0.1,2000\n",
	    fp);
	fclose(fp);
	snprintf(model, sizeof model, "[curve law]\nfile = law.csv\nxcol = defl\n"
	    "ycol = force\ninterp = pchip\n"
	    "[force s]\ntype = spring\ni = arm.tip\nj = ground.o\n"
	    "force_deflection = curve law\n");
	{
		size_t n = strlen(base) + strlen(model) + 1;
		char *t = malloc(n);
		snprintf(t, n, "%s%s", base, model);
		rc = mbd_model_parse(&s, t, strlen(t), "m.ini", dir, &e);
		free(t);
	}
	if (!OK(rc == RQ_OK && s->cv[0]->n == 4 && s->cv[0]->y[3] == 2000,
	    "a curve read from CSV columns by name, relative to the model"))
		printf("# %s\n", e.msg);
	mbd_system_free(s);
	snprintf(model, sizeof model, "%s[curve law]\nfile = law.csv\n", base);
	rc = mbd_model_parse(&s, model, strlen(model), "m.ini", dir, &e);
	OK(rc == RQ_EDATA && strstr(e.msg, "[curve law]") && strstr(e.msg,
	    "law.csv"), "a missing CSV column: %s", e.msg);
	mbd_system_free(s);
	snprintf(model, sizeof model, "%s[curve law]\nfile = nosuch.csv\n", base);
	rc = mbd_model_parse(&s, model, strlen(model), "m.ini", dir, &e);
	OK(rc == RQ_EIO && strstr(e.msg, "m.ini:26: [curve law] file"),
	    "a missing curve file: %s", e.msg);
	mbd_system_free(s);
	remove(path);
	remove(dir);
	rc = mbd_model_read(&s, "/nonexistent/model.ini", &e);
	OK(rc == RQ_EIO && strstr(e.msg, "/nonexistent/model.ini"),
	    "a missing model file: %s", e.msg);
}

static void
test_assembly(void)
{
	mbd_system *s;
	rq_err e;
	double q[14], mv, phi;
	int it, b;

	/* the hand misplaced by centimetres and turned: assembly brings the
	 * wrist together */
	if (parse("", &s, &e) != RQ_OK)
		return;
	s->body[1].r0[0] += 0.03;
	s->body[1].r0[2] -= 0.02;
	{
		double d[3] = { 0.05, -0.04, 0.1 };
		mbd_quat_rotate(s->body[1].p0, d);
	}
	for (b = 0; b < 2; b++) {
		v3_copy(q + 7 * b, s->body[b].r0);
		memcpy(q + 7 * b + 3, s->body[b].p0, 4 * sizeof(double));
	}
	OK(mbd_ic_assemble(s, 0, q, &it, &mv, &e) == RQ_OK && it >= 2 && it < 10,
	    "a misplaced pose assembles in %d Newton iterations", it);
	{
		mbd_dae *d;
		double *y;
		long n;
		mbd_dae_new(&d, s, &e);
		n = mbd_dae_size(d);
		y = calloc((size_t)n, sizeof *y);
		memcpy(y, q, sizeof q);
		mbd_dae_violation(d, 0, y, &phi, &mv);
		OK(phi < 1e-12, "after assembly max |Phi| = %.2g", phi);
		free(y);
		mbd_dae_free(d);
	}
	mbd_system_free(s);
	/* a distance joint longer than the arm can reach: no assembly */
	parse("[joint tether]\ntype = distance\ni = ground.o\nj = hand.w\n"
	    "length = 5\n", &s, &e);
	for (b = 0; b < 2; b++) {
		v3_copy(q + 7 * b, s->body[b].r0);
		memcpy(q + 7 * b + 3, s->body[b].p0, 4 * sizeof(double));
	}
	OK(mbd_ic_assemble(s, 0, q, &it, &mv, &e) == RQ_ECOMPUTE &&
	    strstr(e.msg, "does not assemble") && strstr(e.msg, "joint '"),
	    "an impossible pose fails, naming a joint: %s", e.msg);
	mbd_system_free(s);
}

/* Deterministic mutations of a real model (bytes replaced, ranges cut,
 * lines repeated, truncations): each must parse or fail with a message
 * naming the file, never crash (the sanitizer build checks memory). */
static void
test_mutations(void)
{
	FILE *fp = fopen(TOP "/samples/mechanisms/andrews.ini", "rb");
	char *orig = malloc(1 << 16), *buf = malloc(1 << 17);
	size_t n = fread(orig, 1, (1 << 16) - 1, fp);
	unsigned long long st = 99;
	int k, ok = 0, failed = 0, named = 0;

	fclose(fp);
	for (k = 0; k < 3000; k++) {
		size_t m = n, a, b, i;
		mbd_system *s;
		rq_err e;
		int rc, kind;
		memcpy(buf, orig, n);
		for (i = 0; i < 1 + (size_t)(k % 3); i++) {
			st = st * 6364136223846793005ULL + 1442695040888963407ULL;
			a = (size_t)(st >> 33) % m;
			b = a + (size_t)(st >> 20) % 40;
			if (b > m)
				b = m;
			kind = (int)((st >> 8) % 4);
			if (kind == 0) {
				buf[a] = (char)(32 + (st >> 40) % 95);
			} else if (kind == 1) {
				memmove(buf + a, buf + b, m - b);
				m -= b - a;
			} else if (kind == 2 && m + (b - a) < (1 << 17)) {
				memmove(buf + b + (b - a), buf + b, m - b);
				memcpy(buf + b, buf + a, b - a);
				m += b - a;
			} else {
				m = a;
			}
			if (m == 0)
				break;
		}
		rc = mbd_model_parse(&s, buf, m, "mut.ini", NULL, &e);
		if (rc == RQ_OK)
			ok++;
		else {
			failed++;
			named += strncmp(e.msg, "mut.ini", 7) == 0;
		}
		mbd_system_free(s);
	}
	OK(ok + failed == 3000 && named == failed, "3000 mutated models: %d "
	    "parse, %d fail, every failure names the file", ok, failed);
	free(orig);
	free(buf);
}

/* mbd_ic_lsq against LAPACK's SVD-based minimum-norm least squares on
 * full-rank, wide, rank-deficient (rows that are combinations of
 * others, consistent or not) and badly scaled matrices */
static void
test_lsq(void)
{
	static const struct { int m, n, rank; double scale; const char *what; }
	    cs[] = {
		{ 8, 5, 5, 1, "tall, full rank" },
		{ 4, 9, 4, 1, "wide, full rank" },
		{ 7, 6, 4, 1, "7 x 6 of rank 4 (3 rows combinations)" },
		{ 12, 30, 9, 1, "12 x 30 of rank 9" },
		{ 9, 9, 6, 1e3, "9 x 9 of rank 6, rows scaled 1e-3 .. 1e3" },
	};
	rng_stream st;
	size_t c;
	int i, j, k, pass;

	rng_stream_init(&st, 12345, 0);
	for (c = 0; c < sizeof cs / sizeof cs[0]; c++) {
		int m = cs[c].m, n = cs[c].n, r = cs[c].rank, ld = m + n;
		double *A = calloc((size_t)ld * (size_t)n, sizeof *A);
		double *B = calloc((size_t)ld * (size_t)n, sizeof *B);
		double *L = calloc((size_t)r * (size_t)n, sizeof *L);
		double *b = calloc((size_t)ld, sizeof *b), *x = calloc((size_t)n,
		    sizeof *x), *y = calloc((size_t)ld, sizeof *y);
		double *sv = calloc((size_t)ld, sizeof *sv), d, nx;
		lapack_int rank;
		int got;

		/* A = W L: r independent rows L, m rows their combinations
		 * (the first r rows L itself), then scaled */
		for (k = 0; k < r * n; k++)
			L[k] = rng_uniform(&st) - 0.5;
		for (i = 0; i < m; i++)
			for (k = 0; k < r; k++) {
				double w = i < r ? (i == k) : rng_uniform(&st) - 0.5;
				for (j = 0; j < n; j++)
					A[(size_t)j * (size_t)ld + (size_t)i] +=
					    w * L[(size_t)k * (size_t)n + (size_t)j];
			}
		for (i = 0; i < m; i++) {
			double sc = pow(cs[c].scale, 2.0 * i / (m - 1) - 1);
			for (j = 0; j < n; j++)
				A[(size_t)j * (size_t)ld + (size_t)i] *= sc;
		}
		for (pass = 0; pass < 2; pass++) {
			/* pass 0: b = A x0 (consistent); 1: any b */
			for (i = 0; i < m; i++)
				b[i] = rng_uniform(&st) - 0.5;
			if (pass == 0)
				for (i = 0; i < m; i++) {
					double t = 0;
					for (j = 0; j < n; j++)
						t += A[(size_t)j * (size_t)ld + (size_t)i] *
						    (j + 1.0) / n;
					b[i] = t;
				}
			got = mbd_ic_lsq(m, n, A, ld, b, x);
			memcpy(B, A, (size_t)ld * (size_t)n * sizeof *B);
			memset(y, 0, (size_t)ld * sizeof *y);
			memcpy(y, b, (size_t)m * sizeof *y);
			LAPACKE_dgelsd(LAPACK_COL_MAJOR, m, n, 1, B, ld, y, ld, sv,
			    1e-10, &rank);
			d = nx = 0;
			for (j = 0; j < n; j++) {
				d = fmax(d, fabs(x[j] - y[j]));
				nx = fmax(nx, fabs(y[j]));
			}
			OK(got == r && rank == r && d <= 1e-10 * nx, "lsq %s, %s: "
			    "rank %d (dgelsd %d), minimum-norm solution = dgelsd's "
			    "to %.2g relative", cs[c].what, pass ? "any b" :
			    "consistent b", got, (int)rank, d / nx);
		}
		free(A);
		free(B);
		free(L);
		free(b);
		free(x);
		free(y);
		free(sv);
	}
}

/* mbd_inertia_check against tensors built from known principal moments:
 * R diag(I1, I2, I3) R^T for a rotation R about (1, 2, 2)/3 by 0.7 rad. */
static void
test_inertia(void)
{
	static const double mom[][3] = { { 1, 2, 3 }, { 1, 2, 2.9 },
		{ 0.4469, 0.4469, 0.8938 }, { 1, 2, 3.001 }, { 0.4, 0.4, 0.8938 },
		{ 0, 1, 1 } };
	static const int ok[] = { 1, 1, 1, 0, 0, 0 };
	double u[3] = { 1.0 / 3, 2.0 / 3, 2.0 / 3 }, c = cos(0.7), sn = sin(0.7);
	double R[9], J[9], ev[3];
	size_t k;
	int i, j, m;

	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++)
			R[3 * i + j] = (i == j ? c : 0) + (1 - c) * u[i] * u[j];
	R[1] -= sn * u[2]; R[3] += sn * u[2];
	R[2] += sn * u[1]; R[6] -= sn * u[1];
	R[5] -= sn * u[0]; R[7] += sn * u[0];
	for (k = 0; k < sizeof ok / sizeof ok[0]; k++) {
		double err = 0;
		for (i = 0; i < 3; i++)
			for (j = 0; j < 3; j++) {
				J[3 * i + j] = 0;
				for (m = 0; m < 3; m++)
					J[3 * i + j] += R[3 * i + m] * mom[k][m] *
					    R[3 * j + m];
			}
		OK((mbd_inertia_check(J, ev) == 0) == ok[k], "inertia %g %g %g "
		    "turned: %s", mom[k][0], mom[k][1], mom[k][2], ok[k] ?
		    "a body" : "refused");
		for (i = 0; i < 3; i++)
			err = fmax(err, fabs(ev[i] - mom[k][i]));
		/* a double root of the characteristic cubic is found to about
		 * sqrt(eps) of the trace, the check's slack is 1e-5 */
		OK(err < 1e-7, "inertia %g %g %g turned: principal moments to "
		    "%.1e", mom[k][0], mom[k][1], mom[k][2], err);
	}
}

int
main(void)
{
	test_inertia();
	test_lsq();
	test_mutations();
	test_errors();
	test_placement();
	test_curve_file();
	test_assembly();
	return tap_done();
}
