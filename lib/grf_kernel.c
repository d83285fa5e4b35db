/*
 * grf_kernel.c — covariance families and their log-parameter gradients
 * (see grf_kernel.h), and the modified Bessel function K_nu for the
 * Matern family.
 *
 * K_nu(x): write nu = n + mu, n = round(nu), |mu| <= 1/2.  K_mu and
 * K_{mu+1} come from Temme's series for x <= 2 (N. M. Temme, "On the
 * numerical evaluation of the modified Bessel function of the third
 * kind", J. Comput. Phys. 19 (1975) 324-337) and from Steed's method for
 * the continued fraction CF2 for x > 2 (I. J. Thompson and A. R.
 * Barnett, J. Comput. Phys. 64 (1986) 490-509), then the upward
 * recurrence K_{m+1} = (2m/x) K_m + K_{m-1}, which is stable for K.
 * Temme's series needs 1/Gamma(1 +- mu), summed from the Taylor series
 * of 1/Gamma (Abramowitz & Stegun 6.1.34).
 */
#include "grf_kernel.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846
#define SQRT3 1.7320508075688772935
#define SQRT5 2.2360679774997896964
#define BESSEL_EPS 1e-16        /* series / continued fraction tolerance */
#define BESSEL_MAXIT 10000
/* The asymptotic expansion is used for x >= ASYM_XMIN and x >= ASYM_NU2
 * nu^2, where it converges to full precision in a few terms. */
#define ASYM_XMIN 25.0
#define ASYM_NU2 1.0
#define ASYM_MAXTERMS 40
/* Beyond this argument K_nu(z) z^nu underflows: the Matern value is 0. */
#define MATERN_ZMAX 700.0
/* Relative step (in nu) of the central difference for dk/dnu:
 * truncation O(h^2) ~ 1e-10 relative, rounding ~ 1e-12. */
#define MATERN_DNU_H 1e-5
/* A covariance below this fraction of sigma2 (far below the rounding
 * of any diagonal entry) gets no nu derivative: it saves four K_nu
 * evaluations for the far pairs that make up most of a long road. */
#define MATERN_NEGLIGIBLE 1e-20
/* Far pairs: K_mu(z) <= sqrt(pi/(2z)) exp(-z + mu^2/(2z)) (from the
 * integral K_mu(z) = int_0^inf exp(-z cosh t) cosh(mu t) dt with
 * cosh t >= 1 + t^2/2) bounds the covariance c z^nu K_nu(z) and its
 * length-scale derivative (~ c z^(nu+1) K_(nu-1)); when the bound is
 * below 1e-20 sigma2 the pair is taken as 0 without evaluating K_nu. */
#define MATERN_LOG_NEGLIGIBLE (-46.0517)  /* log 1e-20 */
/* nn: keep the asin argument inside (-1, 1) so its derivative is finite */
#define NN_SMAX (1.0 - 1e-15)

/* exp(-a) for a >= 0, flushed to 0 where it would be subnormal (a >
 * -log DBL_MIN = 708.396...): far pairs then skip libm's underflow path
 * (400 scattered points, matern32: 3 % of the fit in its xflow) and the
 * arithmetic of subnormals.  A kernel value below 2.2e-308 of sigma2
 * changes no sum it enters. */
static inline double
exp_neg(double a)
{
	return a > 708.39641853226408 ? 0.0 : exp(-a);
}

static const char *const kind_names[GRF_NKINDS] = { "se", "ou", "matern12",
	"matern32", "matern52", "matern", "nn", "nn-full" };

const char *
grf_kind_name(grf_kind kind)
{
	return (unsigned)kind < GRF_NKINDS ? kind_names[kind] : "?";
}

int
grf_kind_parse(const char *name)
{
	int i;

	if (strcmp(name, "exp") == 0)
		return GRF_M12;
	for (i = 0; i < GRF_NKINDS; i++)
		if (strcmp(name, kind_names[i]) == 0)
			return i;
	return -1;
}

int
grf_kernel_separable(grf_kind kind)
{
	return kind == GRF_SE || kind == GRF_OU;
}

int
grf_kernel_stationary(grf_kind kind)
{
	return kind != GRF_NN && kind != GRF_NN_FULL;
}

int
grf_kernel_init(grf_kernel *k, grf_kind kind, int dim)
{
	int m = dim + 1;

	if ((unsigned)kind >= GRF_NKINDS || dim < 1 || dim > GRF_MAX_DIM)
		return -1;
	memset(k, 0, sizeof *k);
	k->kind = kind;
	k->dim = dim;
	switch (kind) {
	case GRF_MATERN:
		k->np = 2 + dim;
		break;
	case GRF_NN:
		k->np = 1 + m;
		break;
	case GRF_NN_FULL:
		k->np = 1 + m * (m + 1) / 2;
		break;
	default:
		k->np = 1 + dim;
	}
	grf_kernel_set(k, k->p);
	return 0;
}

const char *
grf_kernel_param_name(const grf_kernel *k, int j, char *buf)
{
	static const char axis[GRF_MAX_DIM] = { 'x', 'y', 'z' };
	int m = k->dim + 1, r, c, n = 0;

	if (j == 0)
		return strcpy(buf, "log_sigma2");
	j--;
	if (k->kind == GRF_NN) {
		sprintf(buf, "log_nn_sigma_%d", j);
		return buf;
	}
	if (k->kind == GRF_NN_FULL) {
		for (r = 0; r < m; r++)
			for (c = 0; c <= r; c++, n++)
				if (n == j) {
					if (r == c)
						sprintf(buf, "log_nn_L%d%d", r, c);
					else
						sprintf(buf, "nn_L%d%d", r, c);
					return buf;
				}
	}
	if (j < k->dim) {
		sprintf(buf, "log_ell_%c", axis[j]);
		return buf;
	}
	return strcpy(buf, "log_nu");
}

void
grf_kernel_set(grf_kernel *k, const double *p)
{
	int d, m = k->dim + 1;

	if (p != k->p)
		memcpy(k->p, p, (size_t)k->np * sizeof *p);
	k->sigma2 = exp(k->p[0]);
	if (k->kind == GRF_NN) {
		memset(k->S, 0, sizeof k->S);
		for (d = 0; d < m; d++)
			k->S[d * m + d] = exp(2 * k->p[1 + d]);
		return;
	}
	if (k->kind == GRF_NN_FULL) {
		int r, c, n = 1, i;
		memset(k->L, 0, sizeof k->L);
		for (r = 0; r < m; r++)
			for (c = 0; c <= r; c++, n++)
				k->L[r * m + c] = r == c ? exp(k->p[n]) : k->p[n];
		for (r = 0; r < m; r++)
			for (c = 0; c < m; c++) {
				double s = 0;
				for (i = 0; i < m; i++)
					s += k->L[r * m + i] * k->L[c * m + i];
				k->S[r * m + c] = s;
			}
		return;
	}
	for (d = 0; d < k->dim; d++)
		k->inv_ell[d] = exp(-k->p[1 + d]);
	if (k->kind == GRF_MATERN) {
		k->nu = exp(k->p[1 + k->dim]);
		k->log_matern_c = (1 - k->nu) * log(2.0) - lgamma(k->nu);
		k->matern_c = exp(k->log_matern_c);
		k->sqrt2nu = sqrt(2 * k->nu);
		for (d = 0; d < 2; d++) {
			/* the nu derivative's two shapes (see matern_shape) */
			double nu = k->nu + (d ? -1 : 1) * (MATERN_DNU_H * k->nu);
			k->dnu_c[d] = (1 - nu) * log(2.0) - lgamma(nu);
			k->dnu_s[d] = sqrt(2 * nu);
		}
	}
}

/* ---------------------------------------------------------------- */
/* 1/Gamma(1+z) = sum_{k>=0} rg[k] z^k, |z| <= 1/2: A&S 6.1.34 gives
 * 1/Gamma(z) = sum_{k>=1} c_k z^k, and 1/Gamma(1+z) = 1/(z Gamma(z)). */
static const double rg[26] = {
	1.0000000000000000, 0.5772156649015329, -0.6558780715202538,
	-0.0420026350340952, 0.1665386113822915, -0.0421977345555443,
	-0.0096219715278770, 0.0072189432466630, -0.0011651675918591,
	-0.0002152416741149, 0.0001280502823882, -0.0000201348547807,
	-0.0000012504934821, 0.0000011330272320, -0.0000002056338417,
	0.0000000061160950, 0.0000000050020075, -0.0000000011812746,
	0.0000000001043427, 0.0000000000077823, -0.0000000000036968,
	0.0000000000005100, -0.0000000000000206, -0.0000000000000054,
	0.0000000000000014, 0.0000000000000001
};

/* gam1 = (1/Gamma(1-mu) - 1/Gamma(1+mu)) / (2 mu) (odd terms),
 * gam2 = (1/Gamma(1-mu) + 1/Gamma(1+mu)) / 2 (even terms), and
 * gampl = 1/Gamma(1+mu), gammi = 1/Gamma(1-mu). */
static void
temme_gammas(double mu, double *gam1, double *gam2, double *gampl,
    double *gammi)
{
	double odd = 0, even = 0, m2 = mu * mu;
	int k;

	for (k = 24; k >= 0; k -= 2)
		even = even * m2 + rg[k];
	for (k = 25; k >= 1; k -= 2)
		odd = odd * m2 + rg[k];
	/* 1/Gamma(1+mu) = even + mu odd; 1/Gamma(1-mu) = even - mu odd */
	*gam1 = -odd;
	*gam2 = even;
	*gampl = even + mu * odd;
	*gammi = even - mu * odd;
}

/* K_mu(x) and K_{mu+1}(x) for |mu| <= 1/2. */
static void
besselk_mu(double mu, double x, double *kmu, double *kmu1)
{
	int i;

	if (x <= 2) {
		double x2 = 0.5 * x, pimu = PI * mu, d = -log(x2), e = mu * d;
		double fact = fabs(pimu) < DBL_EPSILON ? 1 : pimu / sin(pimu);
		double fact2 = fabs(e) < DBL_EPSILON ? 1 : sinh(e) / e;
		double gam1, gam2, gampl, gammi, ff, sum, sum1, p, q, c, dd;

		temme_gammas(mu, &gam1, &gam2, &gampl, &gammi);
		ff = fact * (gam1 * cosh(e) + gam2 * fact2 * d);
		sum = ff;
		e = exp(e);                 /* (x/2)^-mu */
		p = 0.5 * e / gampl;        /* p0 = (x/2)^-mu Gamma(1+mu) / 2 */
		q = 0.5 / (e * gammi);      /* q0 = (x/2)^mu Gamma(1-mu) / 2 */
		c = 1;
		dd = x2 * x2;
		sum1 = p;
		for (i = 1; i <= BESSEL_MAXIT; i++) {
			double del, del1;
			ff = (i * ff + p + q) / (i * (double)i - mu * mu);
			c *= dd / i;
			p /= i - mu;
			q /= i + mu;
			del = c * ff;
			sum += del;
			del1 = c * (p - i * ff);
			sum1 += del1;
			if (fabs(del) < fabs(sum) * BESSEL_EPS)
				break;
		}
		*kmu = sum;
		*kmu1 = sum1 * 2 / x;
		return;
	}
	{
		/* Steed's method for CF2 (Thompson & Barnett 1986) */
		double b = 2 * (1 + x), d = 1 / b, h = d, delh = d, q1 = 0, q2 = 1;
		double a1 = 0.25 - mu * mu, q = a1, c = a1, a = -a1;
		double s = 1 + q * delh;

		for (i = 1; i <= BESSEL_MAXIT; i++) {
			double qnew, dels;
			a -= 2 * i;
			c = -a * c / (i + 1.0);
			qnew = (q1 - b * q2) / a;
			q1 = q2;
			q2 = qnew;
			q += c * qnew;
			b += 2;
			d = 1 / (b + a * d);
			delh = (b * d - 1) * delh;
			h += delh;
			dels = q * delh;
			s += dels;
			if (fabs(dels / s) < BESSEL_EPS)
				break;
		}
		h = a1 * h;
		*kmu = sqrt(PI / (2 * x)) * exp(-x) / s;
		*kmu1 = *kmu * (mu + x + 0.5 - h) / x;
	}
}

/* Large x: the asymptotic (Hankel) expansion, A&S 9.7.2,
 * K_nu(x) ~ sqrt(pi/(2x)) e^-x sum_k a_k(nu) / x^k, a_0 = 1,
 * a_k = a_{k-1} (4 nu^2 - (2k-1)^2) / (8 k).  For real nu and x > 0 the
 * error after a term with k >= nu - 1/2 is below the first omitted term,
 * so summing until a term falls below BESSEL_EPS of the sum is exact to
 * that precision.  Returns 0, or -1 when the terms stop decreasing
 * first (x too small for nu). */
static int
besselk_asym(double nu, double x, double *k)
{
	double mu = 4 * nu * nu, t = 1, s = 1;
	int j;

	for (j = 1; j <= ASYM_MAXTERMS; j++) {
		double tn = t * (mu - (2.0 * j - 1) * (2.0 * j - 1)) / (8 * j * x);
		if (fabs(tn) >= fabs(t) && j > nu - 0.5)
			return -1;
		t = tn;
		s += t;
		if (fabs(t) < BESSEL_EPS * fabs(s) && j >= nu - 0.5) {
			*k = sqrt(PI / (2 * x)) * exp(-x) * s;
			return 0;
		}
	}
	return -1;
}

double
grf_besselk(double nu, double x, double *knm1)
{
	int n = (int)(nu + 0.5), i;
	double mu = nu - n, km, k1, prev = 0;

	if (x >= ASYM_XMIN && x >= ASYM_NU2 * nu * nu &&
	    besselk_asym(nu, x, &km) == 0 &&
	    (!knm1 || besselk_asym(fabs(nu - 1), x, knm1) == 0))
		return km;
	besselk_mu(mu, x, &km, &k1);
	/* km = K_{mu+i}, k1 = K_{mu+i+1} after i steps */
	for (i = 0; i < n; i++) {
		double t = 2 * (mu + i + 1) / x * k1 + km;
		prev = km;
		km = k1;
		k1 = t;
	}
	if (knm1) {
		if (n >= 1)
			*knm1 = prev;     /* K_{nu-1} */
		else                      /* nu < 1/2: K_{nu-1} = K_{1-nu} */
			*knm1 = grf_besselk(1 - nu, x, NULL);
	}
	return km;
}

/* ---------------------------------------------------------------- */
/* Matern shape 2^(1-nu)/Gamma(nu) z^nu K_nu(z) at z = sqrt(2 nu) r,
 * given c = log(2^(1-nu)/Gamma(nu)) and s2nu = sqrt(2 nu) (computed once
 * for the parameters, grf_kernel_set). */
static double
matern_shape(double nu, double r, double c, double s2nu)
{
	double z = s2nu * r, kv;

	if (r == 0)
		return 1;
	if (z > MATERN_ZMAX)
		return 0;
	kv = grf_besselk(nu, z, NULL);
	return exp(c + nu * log(z)) * kv;
}

double
grf_kernel_factor(const grf_kernel *k, int d, double delta, double *dl)
{
	double u = delta * k->inv_ell[d], v;

	if (k->kind == GRF_SE) {
		v = exp_neg(0.5 * u * u);
		if (dl)
			*dl = v * u * u;
	} else {
		u = fabs(u);
		v = exp_neg(u);
		if (dl)
			*dl = v * u;
	}
	return v;
}

/* Williams' arcsine kernel (R&W eq. 4.29): k = sigma2 (2/pi) asin(s),
 * s = 2 t1' S t2 / sqrt((1 + 2 t1' S t1)(1 + 2 t2' S t2)), t = (1, x),
 * and per parameter p
 *   ds/dp = 2 (t1' dS t2) / sqrt(P) - s (e1_p + e2_p),
 * e_p = (t' dS t) / (1 + 2 t' S t) a per-point quantity, as are
 * 1 + 2 t' S t and g = L^T t (S = L L^T).  The sums run in the order of
 * the pairwise formula, so a pair from two points' quantities has the
 * bits of the direct evaluation. */
void
grf_kernel_nn_point(const grf_kernel *k, const double *x, grf_nn_pt *pt)
{
	int m = k->dim + 1, i, j, r, c, n;
	double b = 0;

	pt->t[0] = 1;
	for (i = 1; i < m; i++)
		pt->t[i] = x[i - 1];
	for (i = 0; i < m; i++)
		for (j = 0; j < m; j++)
			b += pt->t[i] * k->S[i * m + j] * pt->t[j];
	pt->q = 1 + 2 * b;
	if (k->kind == GRF_NN) {
		/* dS_ii / dlog s_i = 2 S_ii */
		for (i = 0; i < m; i++)
			pt->e[1 + i] = 2 * k->S[i * m + i] * pt->t[i] * pt->t[i] /
			    pt->q;
		return;
	}
	/* dS/dL_rc = e_r (L e_c)^T + (L e_c) e_r^T: t' dS t = 2 t_r g_c */
	for (j = 0; j < m; j++) {
		pt->g[j] = 0;
		for (i = 0; i < m; i++)
			pt->g[j] += k->L[i * m + j] * pt->t[i];
	}
	n = 1;
	for (r = 0; r < m; r++)
		for (c = 0; c <= r; c++, n++)
			pt->e[n] = 2 * pt->t[r] * pt->g[c] / pt->q;
}

/* The pair's asin argument s and sqrt(q1 q2) into *sq. */
static double
nn_arg(const grf_kernel *k, const grf_nn_pt *p1, const grf_nn_pt *p2,
    double *sq)
{
	int m = k->dim + 1, i, j;
	double a = 0, s;

	for (i = 0; i < m; i++)
		for (j = 0; j < m; j++)
			a += p1->t[i] * k->S[i * m + j] * p2->t[j];
	*sq = sqrt(p1->q * p2->q);
	s = 2 * a / *sq;
	if (s > NN_SMAX)
		s = NN_SMAX;
	if (s < -NN_SMAX)
		s = -NN_SMAX;
	return s;
}

/* The gradient of the pair's kernel (value v) from its argument s. */
static void
nn_grad(const grf_kernel *k, const grf_nn_pt *p1, const grf_nn_pt *p2,
    double s, double sq, double v, double *grad)
{
	int m = k->dim + 1, i, r, c, n;
	double dks;

	grad[0] = v;
	dks = k->sigma2 * (2 / PI) / sqrt(1 - s * s);
	if (k->kind == GRF_NN) {
		for (i = 0; i < m; i++) {
			double da = 2 * k->S[i * m + i] * p1->t[i] * p2->t[i];
			grad[1 + i] = dks * (2 * da / sq - s * (p1->e[1 + i] +
			    p2->e[1 + i]));
		}
		return;
	}
	n = 1;
	for (r = 0; r < m; r++)
		for (c = 0; c <= r; c++, n++) {
			double da = p1->t[r] * p2->g[c] + p2->t[r] * p1->g[c];
			double dsv = 2 * da / sq - s * (p1->e[n] + p2->e[n]);
			if (r == c)
				dsv *= k->L[r * m + c]; /* log parameter */
			grad[n] = dks * dsv;
		}
}

double
grf_kernel_nn_pair(const grf_kernel *k, const grf_nn_pt *p1,
    const grf_nn_pt *p2, double *grad)
{
	double sq, s = nn_arg(k, p1, p2, &sq), v;

	v = k->sigma2 * ((2 / PI) * asin(s));
	if (grad)
		nn_grad(k, p1, p2, s, sq, v, grad);
	return v;
}

void
grf_kernel_nn_pair_grad(const grf_kernel *k, const grf_nn_pt *p1,
    const grf_nn_pt *p2, double v, double *grad)
{
	double sq, s = nn_arg(k, p1, p2, &sq);

	nn_grad(k, p1, p2, s, sq, v, grad);
}

static double
eval_nn(const grf_kernel *k, const double *x1, const double *x2,
    double *grad)
{
	grf_nn_pt p1, p2;

	grf_kernel_nn_point(k, x1, &p1);
	grf_kernel_nn_point(k, x2, &p2);
	return grf_kernel_nn_pair(k, &p1, &p2, grad);
}

int
grf_kernel_grad_from_value_ok(grf_kind kind)
{
	return kind == GRF_SE || kind == GRF_OU || kind == GRF_M12 ||
	    kind == GRF_M32 || kind == GRF_M52;
}

void
grf_kernel_grad_from_value(const grf_kernel *k, const double *x1,
    const double *x2, double v, double *grad)
{
	double u2[GRF_MAX_DIM], r2 = 0, r, s2 = k->sigma2, e;
	int d, D = k->dim;

	if (k->kind == GRF_OU) {
		grad[0] = v;
		for (d = 0; d < D; d++)
			grad[1 + d] = v * fabs(x1[d] - x2[d]) * k->inv_ell[d];
		return;
	}
	for (d = 0; d < D; d++) {
		double u = (x1[d] - x2[d]) * k->inv_ell[d];
		u2[d] = u * u;
		r2 += u2[d];
	}
	grad[0] = v;
	switch (k->kind) {
	case GRF_SE:
		for (d = 0; d < D; d++)
			grad[1 + d] = v * u2[d];
		break;
	case GRF_M12:
		r = sqrt(r2);
		for (d = 0; d < D; d++)
			grad[1 + d] = r > 0 ? v * u2[d] / r : 0;
		break;
	case GRF_M32:   /* v = s2 (1 + sqrt3 r) e */
		e = v / (s2 * (1 + SQRT3 * sqrt(r2)));
		for (d = 0; d < D; d++)
			grad[1 + d] = s2 * 3 * e * u2[d];
		break;
	default:        /* M52: v = s2 (1 + sqrt5 r + 5 r^2 / 3) e */
		r = sqrt(r2);
		e = v / (s2 * (1 + SQRT5 * r + 5 * r2 / 3));
		for (d = 0; d < D; d++)
			grad[1 + d] = s2 * (5.0 / 3) * (1 + SQRT5 * r) * e * u2[d];
		break;
	}
}

double
grf_kernel_eval(const grf_kernel *k, const double *x1, const double *x2,
    double *grad)
{
	double u2[GRF_MAX_DIM], r2 = 0, r, v, s2 = k->sigma2;
	int d, D = k->dim;

	if (k->kind == GRF_NN || k->kind == GRF_NN_FULL)
		return eval_nn(k, x1, x2, grad);
	if (k->kind == GRF_OU) {
		double sum = 0, au[GRF_MAX_DIM];
		for (d = 0; d < D; d++) {
			au[d] = fabs(x1[d] - x2[d]) * k->inv_ell[d];
			sum += au[d];
		}
		v = s2 * exp_neg(sum);
		if (grad) {
			grad[0] = v;
			for (d = 0; d < D; d++)
				grad[1 + d] = v * au[d];
		}
		return v;
	}
	for (d = 0; d < D; d++) {
		double u = (x1[d] - x2[d]) * k->inv_ell[d];
		u2[d] = u * u;
		r2 += u2[d];
	}
	switch (k->kind) {
	case GRF_SE:
		v = s2 * exp_neg(0.5 * r2);
		if (grad) {
			grad[0] = v;
			for (d = 0; d < D; d++)
				grad[1 + d] = v * u2[d];
		}
		return v;
	case GRF_M12:
		r = sqrt(r2);
		v = s2 * exp_neg(r);
		if (grad) {
			grad[0] = v;
			for (d = 0; d < D; d++)
				grad[1 + d] = r > 0 ? v * u2[d] / r : 0;
		}
		return v;
	case GRF_M32: {
		double e;
		r = sqrt(r2);
		e = exp_neg(SQRT3 * r);
		v = s2 * (1 + SQRT3 * r) * e;
		if (grad) {
			grad[0] = v;
			for (d = 0; d < D; d++)
				grad[1 + d] = s2 * 3 * e * u2[d];
		}
		return v;
	}
	case GRF_M52: {
		double e;
		r = sqrt(r2);
		e = exp_neg(SQRT5 * r);
		v = s2 * (1 + SQRT5 * r + 5 * r2 / 3) * e;
		if (grad) {
			grad[0] = v;
			for (d = 0; d < D; d++)
				grad[1 + d] = s2 * (5.0 / 3) * (1 + SQRT5 * r) * e *
				    u2[d];
		}
		return v;
	}
	case GRF_MATERN: {
		double nu = k->nu, z, kv, kvm1, zp;
		r = sqrt(r2);
		z = k->sqrt2nu * r;
		if (r > 0 && z <= MATERN_ZMAX && z > nu + 1 &&
		    k->log_matern_c + (nu + 1) * log(z) + 0.5 * log(PI / (2 * z)) -
		    z + (nu * nu + 1) / (2 * z) < MATERN_LOG_NEGLIGIBLE)
			z = INFINITY;  /* negligible: no K_nu needed */
		if (r == 0 || z > MATERN_ZMAX) {
			v = r == 0 ? s2 : 0;
			if (grad) {
				grad[0] = v;
				for (d = 0; d <= D; d++)
					grad[1 + d] = 0;
			}
			return v;
		}
		kv = grf_besselk(nu, z, grad ? &kvm1 : NULL);
		zp = k->matern_c * exp(nu * log(z));
		v = s2 * zp * kv;
		if (grad) {
			/* d/dlog ell_d: 2 nu sigma2 c z^(nu-1) K_{nu-1}(z) u_d^2
			 * (from d/dz [z^nu K_nu(z)] = -z^nu K_{nu-1}(z)) */
			double h = MATERN_DNU_H * nu, d1;
			grad[0] = v;
			for (d = 0; d < D; d++)
				grad[1 + d] = 2 * nu * s2 * zp / z * kvm1 * u2[d];
			/* d/dlog nu = nu dk/dnu by a central difference;
			 * where the covariance itself is below
			 * MATERN_NEGLIGIBLE of sigma2 its nu derivative cannot
			 * move a sum of such terms either */
			if (v < MATERN_NEGLIGIBLE * s2) {
				grad[1 + D] = 0;
				return v;
			}
			d1 = (matern_shape(nu + h, r, k->dnu_c[0], k->dnu_s[0]) -
			    matern_shape(nu - h, r, k->dnu_c[1], k->dnu_s[1])) /
			    (2 * h);
			grad[1 + D] = nu * s2 * d1;
		}
		return v;
	}
	default:
		return NAN;
	}
}
