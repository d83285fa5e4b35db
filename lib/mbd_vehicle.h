/*
 * mbd_vehicle.h — the full-vehicle template of mbd-run (issue 7): a
 * chassis and four double-wishbone corners (upper and lower control arms
 * each on two 6-DOF bushings to the chassis, free about the arm's pivot
 * axis; upright on two ball joints; wheel on a revolute joint; tie rod
 * between the upright and the steering rack, a prismatic joint on the
 * chassis, at the front, and the chassis at the rear; coil spring with
 * a tabulated curve and bump/rebound stops, and a piecewise-linear shock
 * between the lower arm and the chassis), a rigid-ring tire per wheel
 * (the belt a body on a 6-DOF bushing to the wheel, carrying the contact
 * and slip forces of lib/tire), a PI speed controller on the wheel drive
 * torques and a steering controller on the rack — built on the engine
 * of mbd.h from a vehicle file (mbd-vehicle(5)).
 *
 * Use: mbd_vehicle_read (file and --set overrides), then
 * mbd_vehicle_build for a road and a speed: an mbd_system ready for
 * mbd_sim_new, whose default channels are the names of DESIGN.md
 * (fl_lca_front_fz, fl_spring_f, fl_tire_fz, cg_az, ...).  The vehicle
 * owns the contexts of the system's user elements: free the system
 * first, then the vehicle.
 */
#ifndef RQ_MBD_VEHICLE_H
#define RQ_MBD_VEHICLE_H

#include <stddef.h>

#include "err.h"
#include "mbd.h"
#include "road.h"

typedef struct mbd_vehicle mbd_vehicle;

/* Reads a vehicle file; sets[0..nset) are "key=value" overrides (the
 * --set options, key as section.key, e.g. front.spring.scale=0.9),
 * applied after the file.  Errors name file:line:key (or "--set key"):
 * RQ_EDATA, RQ_EIO, RQ_ENOMEM. */
int mbd_vehicle_read(mbd_vehicle **out, const char *path,
    const char *const *sets, int nset, rq_err *e);
/* As mbd_vehicle_read from text in memory named name. */
int mbd_vehicle_parse(mbd_vehicle **out, const char *text, size_t len,
    const char *name, const char *const *sets, int nset, rq_err *e);
void mbd_vehicle_free(mbd_vehicle *v);

/* The run a vehicle is built for. */
typedef struct mbd_vehicle_run {
	double speed;    /* target forward speed, m/s (>= 0) */
	double start;    /* x of the front axle at the end of the settle, m */
	double lateral;  /* y of the path (straight line along x), m */
	int contact;     /* -1: the tire file's; else TIRE_POINT/TIRE_ENVELOPING */
} mbd_vehicle_run;

/* Builds the multibody system of v on road rd (which must outlive the
 * system) for run r: the design pose placed on the road with the
 * chassis level, every body moving at the speed and the wheels rolling.
 * RQ_EDATA (a design that does not hold together), RQ_ENOMEM. */
int mbd_vehicle_build(mbd_vehicle *v, const road *rd,
    const mbd_vehicle_run *r, mbd_system **out, rq_err *e);

/* The settle time before the output starts (the vehicle file's
 * run.settle, s, with run.equilibrium = settle; 0 with the default
 * statics), and the solver settings of the file. */
double mbd_vehicle_settle(const mbd_vehicle *v);
/* run.equilibrium, "statics" or "settle"; for the statics the Newton
 * iterations and the force residual over the weight of the last
 * mbd_vehicle_build. */
const char *mbd_vehicle_equilibrium(const mbd_vehicle *v, int *iters,
    double *resid);
/* Why the statics of the last mbd_vehicle_build failed, when they did
 * (NULL otherwise): the build then fell back to the settle
 * (run.equilibrium = settle from then on), which mbd_vehicle_settle and
 * mbd_vehicle_equilibrium report. */
const char *mbd_vehicle_statics_failed(const mbd_vehicle *v);
/* The settle's tolerances (run.settle_rtol, run.settle_atol): the settle
 * only has to reach the equilibrium, not to follow it accurately. */
void mbd_vehicle_settle_tol(const mbd_vehicle *v, double *rtol, double *atol);
void mbd_vehicle_solver(const mbd_vehicle *v, mbd_opts *o);
/* Total mass of the vehicle, kg. */
double mbd_vehicle_mass(const mbd_vehicle *v);

/* The tires on the road grid (mbd-run(1), --off-road): the ground box of
 * every road point a tire samples (tire_footprint) must lie on the grid
 * (road_outside), or the tire runs on the flat extension, a road no one
 * measured.  mbd_vehicle_path_check checks the nominal path before the
 * run (before or after mbd_vehicle_build): the wheels upright at their design
 * centres, the front axle at x = r->start when the output starts and at
 * r->start + r->speed t_run at its end.  mbd_vehicle_road_check checks
 * the state of the output row sim last evaluated (s: the system built by
 * mbd_vehicle_build for rd).  Both return 0 when every contact is on the
 * grid (always on a flat road), else the ROAD_* directions of the first
 * corner off it, with a message in e naming the corner, its contact box
 * and the grid's edge (path_check: and the time).  The settle
 * (run.equilibrium = settle) is not checked: it runs on the extension
 * before the grid by design. */
int mbd_vehicle_path_check(const mbd_vehicle *v, const road *rd,
    const mbd_vehicle_run *r, double t_run, rq_err *e);
int mbd_vehicle_road_check(const mbd_vehicle *v, const mbd_system *s,
    const mbd_sim *sim, rq_err *e);
/* --start's default on rd: the first x of the front axle at which the
 * nominal pose (as mbd_vehicle_path_check, the tires as read) has every
 * tire's contact on the grid, plus 5 cm for the settle's end; 0 on a flat
 * road. */
double mbd_vehicle_start_default(const mbd_vehicle *v, const road *rd);

#endif
