/*
 * grf_model.h — the grf-model file (grf-model(5)): a fitted GRF road
 * model with its conditioning data, written by grf-fit and read by
 * grf-sample.
 *
 * Text, readable by any CSV tool that skips `#` comments: metadata lines
 * `# key = value` give the format, kernel, mean model and every
 * parameter in SI units (plus the fit report), then the measurements as
 * CSV `x,y,z` (or `x,z` for a single profile).  Numbers are written in
 * their shortest exact form, so a model read back is the same model.
 */
#ifndef RQ_GRF_MODEL_H
#define RQ_GRF_MODEL_H

#include <stdint.h>
#include <stdio.h>

#include "err.h"
#include "grf_lik.h"
#include "kv.h"

#define GRF_MODEL_FORMAT "grf-model 1"

typedef struct grf_model {
	grf_kind kind;
	int dim;
	grf_mean mean;
	/* kernel parameters on their natural scale, in the order of the
	 * kernel's log-parameters (grf_kernel.h): sigma2, then ell_d (or
	 * nn_sigma, or the nn_chol entries), then nu.  Stored this way so
	 * that a model read back is bit-identical to the one written. */
	double par[GRF_MAX_KPAR];
	double nugget;               /* measurement noise variance, m^2 */
	int nbeta;
	double beta[GRF_MAX_BETA];   /* m(x) = beta0 + sum_d beta_{1+d} x_d */
	grf_data data;               /* owned */
	kv_list meta;                /* every other entry (the fit report) */
} grf_model;

/* Writes m: the model keys first (format, kernel, dims, mean, beta,
 * sigma2, ell | nn_sigma | nn_chol, nu, nugget, model_digest), then the
 * entries of m->meta, then the data.  Returns RQ_OK or RQ_EIO. */
int grf_model_write(FILE *fp, const grf_model *m, rq_err *e);

/* Reads a model from fp (name for messages) into m (to free with
 * grf_model_free).  Every key is checked: RQ_EDATA names the file, the
 * key and what is wrong. */
int grf_model_read(FILE *fp, const char *name, grf_model *m, rq_err *e);

void grf_model_free(grf_model *m);

/* The kernel's log-parameters from par (theta_j = log par_j, except the
 * off-diagonal entries of nn-full, which are taken as they are). */
void grf_model_theta(const grf_model *m, double *theta);
/* par from log-parameters (the inverse). */
void grf_model_set_theta(grf_model *m, const double *theta);
/* The model's kernel, ready to evaluate. */
void grf_model_kernel(const grf_model *m, grf_kernel *k);
/* The mean function at the point x (dim coordinates): beta0 + sum_d
 * beta_{1+d} x_d over the model's nbeta coefficients (0 without). */
double grf_model_mean(const grf_model *m, const double *x);

/* FNV-1a 64-bit digest of the model's kernel, parameters and data (the
 * bytes of their canonical text), for provenance. */
uint64_t grf_model_digest(const grf_model *m);

#endif
