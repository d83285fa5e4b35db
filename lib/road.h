/*
 * road.h — a road surface held in memory for the tire contact: height
 * z(x, y), its gradient and the friction factor mu anywhere, from one
 * rgrd frame (layer z, optional layer mu) or flat.
 *
 * Interpolation (road_set_interp):
 *   ROAD_BILINEAR  the bilinear patch of each cell: C0 height, gradient
 *                  piecewise (the one-sided cell's) across cell edges;
 *                  reproduces bilinear fields exactly.
 *   ROAD_BICUBIC   Keys' cubic convolution (a = -1/2, i.e. Catmull-Rom),
 *                  R. G. Keys, "Cubic convolution interpolation for
 *                  digital image processing", IEEE Trans. ASSP 29(6),
 *                  1981: C1 height (continuous gradient across cell
 *                  edges, which the integrator needs), exact for
 *                  quadratic fields (biquadratic, by the tensor product)
 *                  away from the border.  At the border the missing outer
 *                  node is Keys' boundary extrapolation
 *                  f(-1) = 3 f(0) - 3 f(1) + f(2), which keeps quadratics
 *                  exact up to the edge.
 *
 * Outside the grid (documented flat extension): the point is clamped to
 * the nearest grid point, so the height is the edge value, the gradient
 * component across the violated edge is zero (the one along the edge is
 * that of the edge curve), mu is the clamped value; road_eval returns 1.
 * A caller for whom that extension would be an invented road checks its
 * points with road_outside first.
 *
 * mu is the friction *factor* of the surface (as in the ADAMS road files
 * and road-to-rgr's meshes: 1 = the reference surface on which the tire's
 * characteristic curves hold, 0.5 = half its grip); the tire multiplies its
 * friction coefficient by it.  A road without a mu layer has mu = 1.
 * Missing nodes (NaN) in a frame are an error (RQ_EDATA): the tire cannot
 * run over a hole in the data.
 *
 * A road is immutable after construction except for road_set_interp;
 * road_eval is pure and thread-safe.  Memory: nx * ny doubles per layer.
 */
#ifndef RQ_ROAD_H
#define RQ_ROAD_H

#include "err.h"
#include "rgrd.h"

typedef struct road road;

enum road_interp { ROAD_BILINEAR = 0, ROAD_BICUBIC = 1 };

/* The mu of a road without a mu layer. */
#define ROAD_MU_DEFAULT 1.0

/* Loads the current frame of an rgrd reader (after rgrd_reader_next
 * returned 1 and filled *info; no slice read yet) into memory: layer z
 * (and mu when present).  Reads all the frame's slices.  Needs nx >= 2
 * and ny >= 2.  RQ_EDATA on a bad frame (no z layer, NaN node, a mu < 0,
 * a read error), RQ_ENOMEM.  Interpolation starts as ROAD_BICUBIC.  The
 * caller frees *out with road_free. */
int road_from_rgrd(road **out, rgrd_reader *r, const rgrd_info *info, rq_err *e);

/* A flat road z = z0 with friction factor mu (>= 0) everywhere, unbounded
 * (road_eval always returns 0). */
int road_flat(road **out, double z0, double mu, rq_err *e);

/* ROAD_BILINEAR or ROAD_BICUBIC; anything else is ignored. */
void road_set_interp(road *r, int interp);
int road_interp(const road *r);

/* Height z (m), gradient dz/dx, dz/dy and friction factor mu at (x, y),
 * ground metres.  Any output pointer may be NULL.  Returns 0 inside the
 * grid, 1 outside (flat extension, see above).  O(1). */
int road_eval(const road *r, double x, double y, double *z, double *dzdx,
    double *dzdy, double *mu);

/* The height alone (and mu when non-NULL): road_eval without the
 * gradient, a little cheaper (the enveloping tire's inner loop). */
double road_height(const road *r, double x, double y, double *mu);
/* road_height at n points (x[k], y[k]) into z[k] (and mu[k] when mu is
 * not NULL), the same numbers: one call for a tire's samples, so that
 * their lookups overlap in the processor (the enveloping tire's 44
 * points, 10 % of a vehicle run). */
void road_heights(const road *r, int n, const double *x, const double *y,
    double *z, double *mu);

/* The grid's extent (first and last node); a flat road gives
 * -HUGE_VAL .. HUGE_VAL. */
void road_bounds(const road *r, double *xmin, double *xmax, double *ymin,
    double *ymax);

/* Where the box (xmin, xmax, ymin, ymax, ground metres) leaves the grid's
 * extent (road_bounds; its edges are on it): 0 if the grid covers it (a
 * flat road covers everything), else the or of ROAD_AHEAD (x beyond the
 * last node), ROAD_BEHIND (x before the first), ROAD_LEFT (y beyond the
 * last), ROAD_RIGHT (y before the first).  A NaN edge counts as outside
 * ahead.  For callers that must not use the flat extension (the tire
 * contact of mbd-run).  O(1). */
enum { ROAD_AHEAD = 1, ROAD_BEHIND = 2, ROAD_LEFT = 4, ROAD_RIGHT = 8 };
int road_outside(const road *r, const double box[4]);

/* 1 if the road has a mu layer. */
int road_has_mu(const road *r);

void road_free(road *r);

#endif
