/*
 * t_mbd_sim.c — whole runs through the library API against closed
 * forms, one per joint type not covered by the CLI validations:
 *   universal   a Cardan joint between shafts at an angle beta: tan f2 =
 *               cos(beta) tan f1, f1 measured from the input pin normal
 *               to the plane of the shafts (the non-uniform transmission)
 *   inplane     a body sliding on a frictionless plane tilted by alpha:
 *               s = g sin(alpha) t^2 / 2 along the slope
 *   cylindrical a driven angle and a free fall along the axis
 *   prismatic   a driven displacement: the joint force = m (s'' - g_axis)
 *   fixed       a welded body at rest: reaction force and torque
 *   ground      the same, welded to the ground where it starts
 *   distance    a spherical pendulum: the length holds, energy is kept
 *   revolute    a gyroscope in steady precession: a rotor spinning at
 *               100 rad/s on an arm pivoted at one end, its axis
 *               horizontal, turns about the vertical at M g l / (J_a w)
 *               (exact for a horizontal axis), with and without the
 *               turned Jacobian of mbd_sim.c (same answer, fewer
 *               Jacobians and Newton iterations)
 * and the IDA driver: rows at the output step, the end time, stats.
 */
#include <stdio.h>
#include <stdlib.h>

#include "mbd_int.h"
#include "tap.h"

#define MAXROWS 4096

typedef struct run {
	int nrow;
	size_t nch;
	double t[MAXROWS];
	double v[MAXROWS][8];
	mbd_stats st;
} run;

/* mbd_opts.turn_jacobian for simulate */
static int turn_jacobian = 1;

/* Runs model text with the channels of pattern; 0 ok. */
static int
simulate(const char *text, const char *pattern, run *r)
{
	mbd_system *s;
	mbd_sim *sim;
	mbd_opts o;
	rq_err e;
	size_t idx[64];
	long n;
	int rc = 0;

	memset(r, 0, sizeof *r);
	if (mbd_model_parse(&s, text, strlen(text), "t.ini", NULL, &e) != RQ_OK) {
		printf("# %s\n", e.msg);
		return -1;
	}
	if ((n = mbd_channel_select(s, pattern, idx, &e)) < 0 || n > 8) {
		printf("# %s\n", e.msg);
		mbd_system_free(s);
		return -1;
	}
	r->nch = (size_t)n;
	o = mbd_system_opts(s);
	o.turn_jacobian = turn_jacobian;
	if (mbd_sim_new(&sim, s, &o, idx, r->nch, &e) != RQ_OK) {
		printf("# %s\n", e.msg);
		mbd_system_free(s);
		return -1;
	}
	while (r->nrow < MAXROWS && (rc = mbd_sim_next(sim, &r->t[r->nrow],
	    r->v[r->nrow], &e)) == 1)
		r->nrow++;
	mbd_sim_stats(sim, &r->st);
	mbd_sim_free(sim);
	mbd_system_free(s);
	if (rc < 0) {
		printf("# %s\n", e.msg);
		return -1;
	}
	OK(r->st.max_phi < 1e-8 && r->st.max_phiv < 1e-8, "|Phi| < 1e-8 and "
	    "|Phi_x v + Phi_t| < 1e-8 throughout (%.2g, %.2g)", r->st.max_phi,
	    r->st.max_phiv);
	return 0;
}

static const char cardan[] =
    "[solver]\nt_end = 0.5\ndt_out = 0.01\nrtol = 1e-10\natol = 1e-12\n"
    "[ground]\n"
    "marker.in = 0 0 0 ydeg 90\n"        /* input shaft axis: ground x */
    "marker.out = 0 0 0 ydeg 90 xdeg -30\n" /* output axis: turned 30 deg */
    "[body shaft1]\nmass = 1\ninertia = 0.01 0.02 0.02\n"
    "orientation = ydeg 90\n"            /* body z = shaft axis */
    "marker.b = 0 0 0\n"
    "marker.u = 0 0 0 ydeg -90\n"        /* z of the cross pin: body x */
    "[body shaft2]\nmass = 1\ninertia = 0.01 0.02 0.02\n"
    "orientation = ydeg 90 xdeg -30\n"
    "marker.b = 0 0 0\n"
    "marker.u = 0 0 0 xdeg 90\n"         /* z of its pin: body -y */
    "[joint r1]\ntype = revolute\ni = ground.in\nj = shaft1.b\n"
    "[joint r2]\ntype = revolute\ni = ground.out\nj = shaft2.b\n"
    "[joint cross]\ntype = universal\ni = shaft1.u\nj = shaft2.u\n"
    "[motion drive]\njoint = r1\nvalue = poly 0 10\n";

static void
test_cardan(void)
{
	run r;
	double worst = 0, b = 30 * MBD_PI / 180;
	int k;

	int rc = simulate(cardan, "r1.angle,r2.angle", &r);

	if (!OK(rc == 0 && r.nrow == 51, "cardan shafts run (%d rows)", r.nrow))
		return;
	for (k = 0; k < r.nrow; k++) {
		double f1 = r.v[k][0], f2 = r.v[k][1];
		/* tan f2 = cos b tan f1, on the same branch */
		double want = atan2(sin(f1) * cos(b), cos(f1));
		double d = remainder(f2 - want, 2 * MBD_PI);
		worst = fmax(worst, fabs(d));
	}
	OK(worst < 1e-8, "universal joint: tan f2 = cos(30 deg) tan f1 "
	    "(worst %.2g rad over 0.8 turns)", worst);
	NEAR(r.v[r.nrow - 1][0], 5, 1e-9, "the driven shaft turned 5 rad");
}

static const char slope[] =
    "[model]\ngravity = 0 0 -9.81\n"
    "[solver]\nt_end = 1\ndt_out = 0.1\nrtol = 1e-10\natol = 1e-12\n"
    "[ground]\nmarker.plane = 0 0 0 y 0.3\n"
    "[body sled]\nmass = 3\ninertia = 0.1 0.2 0.3\n"
    "angular_velocity = 0.5 1 -2\n"
    "marker.c = 0 0 0\n"
    "[joint on]\ntype = inplane\ni = ground.plane\nj = sled.c\n";

static void
test_slope(void)
{
	run r;
	double worst = 0, a = 9.81 * sin(0.3);
	int k;

	if (!OK(simulate(slope, "sled.x,sled.z", &r) == 0, "sled on a plane"))
		return;
	for (k = 0; k < r.nrow; k++) {
		/* the plane's normal is (sin 0.3, 0, cos 0.3): down the slope
		 * is (cos 0.3, 0, -sin 0.3) . s */
		double s = 0.5 * a * r.t[k] * r.t[k];
		worst = fmax(worst, fabs(r.v[k][0] - s * cos(0.3)));
		worst = fmax(worst, fabs(r.v[k][1] + s * sin(0.3)));
	}
	OK(worst < 1e-9, "inplane: a spinning sled slides s = g sin(a) t^2 / 2 "
	    "(worst %.2g m)", worst);
}

/* velocity_atol_scale: 1 is the default exactly; a large scale loosens
 * the velocities' absolute tolerance only (the sled's spin components
 * are O(1) rad/s, its position error stays bounded by the positions'
 * tolerance) */
static void
test_vatol(void)
{
	static run r0, r1, r2;
	char t1[1024], t2[1024];
	double worst = 0, a = 9.81 * sin(0.3);
	int k, same = 1;

	const char *sv = strstr(slope, "[solver]\n") + strlen("[solver]\n");
	int hd = (int)(sv - slope);

	snprintf(t1, sizeof t1, "%.*svelocity_atol_scale = 1\n%s", hd, slope, sv);
	snprintf(t2, sizeof t2, "%.*svelocity_atol_scale = 1e4\n%s", hd, slope,
	    sv);
	if (!OK(simulate(slope, "sled.x,sled.z", &r0) == 0 &&
	    simulate(t1, "sled.x,sled.z", &r1) == 0 &&
	    simulate(t2, "sled.x,sled.z", &r2) == 0, "sled with velocity "
	    "tolerance scales"))
		return;
	for (k = 0; k < r0.nrow; k++)
		same &= r0.v[k][0] == r1.v[k][0] && r0.v[k][1] == r1.v[k][1];
	OK(same && r0.nrow == r1.nrow && r0.st.steps == r1.st.steps,
	    "velocity_atol_scale = 1: the default, bit for bit");
	for (k = 0; k < r2.nrow; k++) {
		double sl = 0.5 * a * r2.t[k] * r2.t[k];
		worst = fmax(worst, fabs(r2.v[k][0] - sl * cos(0.3)));
		worst = fmax(worst, fabs(r2.v[k][1] + sl * sin(0.3)));
	}
	/* the work (residuals, one per Newton iteration and solve), not the
	 * steps: at IDA's Newton coefficient a looser tolerance may take a
	 * few more steps, each converging in fewer iterations */
	OK(r2.st.res_evals <= r0.st.res_evals && worst < 1e-6,
	    "velocity_atol_scale = 1e4: %ld residuals in %ld steps (default "
	    "%ld in %ld), still within 1e-6 m (%.2g)", r2.st.res_evals,
	    r2.st.steps, r0.st.res_evals, r0.st.steps, worst);
}

static const char cyl[] =
    "[model]\ngravity = 0 0 -9.81\n"
    "[solver]\nt_end = 1\ndt_out = 0.1\nrtol = 1e-10\natol = 1e-12\n"
    "[ground]\nmarker.axis = 0 0 0\n"
    "[body nut]\nmass = 0.5\ninertia = 0.01 0.01 0.02\nmarker.a = 0 0 0\n"
    "[joint screw]\ntype = cylindrical\ni = ground.axis\nj = nut.a\n"
    "[motion spin]\njoint = screw\ndof = angle\nvalue = sine 0 1.2 0.5 0\n";

static void
test_cylindrical(void)
{
	run r;
	double wa = 0, wz = 0;
	int k;

	if (!OK(simulate(cyl, "screw.angle,screw.disp,screw.tz", &r) == 0,
	    "cylindrical joint runs"))
		return;
	for (k = 0; k < r.nrow; k++) {
		double t = r.t[k];
		wa = fmax(wa, fabs(r.v[k][0] - 1.2 * sin(MBD_PI * t)));
		wz = fmax(wz, fabs(r.v[k][1] + 0.5 * 9.81 * t * t));
	}
	OK(wa < 1e-9, "cylindrical: the driven angle follows 1.2 sin(pi t) "
	    "(%.2g)", wa);
	OK(wz < 1e-9, "cylindrical: free fall along the axis, -g t^2 / 2 "
	    "(%.2g)", wz);
	/* the driving torque on the ground is -Izz angle'' */
	{
		double t = r.t[3], want = 0.02 * 1.2 * MBD_PI * MBD_PI *
		    sin(MBD_PI * t);
		NEAR(r.v[3][2], want, 1e-8, "cylindrical: the motion's torque on "
		    "the ground is -Izz f''");
	}
}

static const char rail[] =
    "[model]\ngravity = 0 0 -9.81\n"
    "[solver]\nt_end = 1\ndt_out = 0.05\nrtol = 1e-10\natol = 1e-12\n"
    "[ground]\nmarker.rail = 0 0 0 y 0.5\n"
    "[body cart]\nmass = 4\ninertia = 0.1 0.1 0.1\n"
    "orientation = y 0.5\nmarker.r = 0 0 0\n"
    "[joint slide]\ntype = prismatic\ni = ground.rail\nj = cart.r\n"
    "[motion stroke]\njoint = slide\nvalue = sine 0 0.2 2 0\n";

static void
test_prismatic(void)
{
	run r;
	double wd = 0, wf = 0, w = 4 * MBD_PI, gz = -9.81 * cos(0.5);
	int k;

	if (!OK(simulate(rail, "slide.disp,slide.fz,slide.fx", &r) == 0,
	    "prismatic joint runs"))
		return;
	for (k = 0; k < r.nrow; k++) {
		double t = r.t[k], s = 0.2 * sin(w * t), sdd = -w * w * s;
		/* force on the cart along the rail: m s'' - m g_axis; the
		 * reaction on the ground (marker i) is its opposite */
		double f = -(4 * sdd - 4 * gz);
		wd = fmax(wd, fabs(r.v[k][0] - s));
		wf = fmax(wf, fabs(r.v[k][1] - f));
	}
	OK(wd < 1e-9, "prismatic: disp follows the motion (%.2g)", wd);
	/* to 1e-8 of the force's 126 N amplitude */
	OK(wf < 1.26e-6, "prismatic: joint force along the rail = -(m s'' - m "
	    "g_axis) on the ground (%.2g N)", wf);
	/* across the rail (marker x): the weight's component m g sin(0.5),
	 * passed to the ground */
	NEAR(r.v[5][2], 4 * 9.81 * sin(0.5), 1e-7, "prismatic: normal force");
}

static const char weld[] =
    "[model]\ngravity = 0 0 -9.81\n"
    "[solver]\nt_end = 0.2\ndt_out = 0.1\nrtol = 1e-10\natol = 1e-12\n"
    "[ground]\nmarker.wall = 0 0 0\n"
    "[body beam]\nmass = 2\ninertia = 0.01 0.1 0.1\ncm = 0.3 0 0\n"
    "marker.root = 0 0 0\n"
    "[joint weld]\ntype = fixed\ni = ground.wall\nj = beam.root\n";

static void
test_fixed(void)
{
	run r;

	if (!OK(simulate(weld, "weld.f?,weld.t?,beam.x", &r) == 0,
	    "fixed joint runs"))
		return;
	/* on the wall: the weight (0, 0, -m g) and the moment d x m g of the
	 * cantilever, d = (0.3, 0, 0): (0, 0.3 * 2 * 9.81, 0) */
	NEAR(r.v[2][2], -2 * 9.81, 1e-9, "fixed: the wall carries the weight");
	NEAR(r.v[2][4], 0.3 * 2 * 9.81, 1e-9, "fixed: and the cantilever's "
	    "moment");
	NEAR(r.v[2][0] + r.v[2][1] + r.v[2][3] + r.v[2][5], 0, 1e-9,
	    "fixed: nothing else");
	NEAR(r.v[2][6], 0.3, 1e-12, "fixed: the beam stays");
}

/* the same cantilever, grounded where it starts, turned and raised */
static const char grounded[] =
    "[model]\ngravity = 0 0 -9.81\n"
    "[solver]\nt_end = 0.2\ndt_out = 0.1\nrtol = 1e-10\natol = 1e-12\n"
    "[body beam]\nmass = 2\ninertia = 0.01 0.1 0.1\ncm = 0.3 0 0\n"
    "position = 1 2 3\norientation = z 0.4\nmarker.root = 0 0 0\n"
    "[joint weld]\ntype = ground\nj = beam.root\n";

static void
test_ground(void)
{
	run r;
	int rc = simulate(grounded, "weld.fz,weld.tx,weld.ty,beam.x,beam.z", &r);

	if (!OK(rc == 0, "ground joint runs"))
		return;
	/* the reaction on the ground, about the weld, in the weld marker's
	 * axes (turned 0.4 about z): d x m g with d = 0.3 along that x */
	NEAR(r.v[2][0], -2 * 9.81, 1e-9, "ground joint: carries the weight");
	NEAR(r.v[2][2], 0.3 * 2 * 9.81, 1e-9, "ground joint: and the moment, "
	    "in its marker's axes");
	NEAR(r.v[2][1], 0, 1e-9, "ground joint: no other moment");
	NEAR(r.v[2][3], 1 + 0.3 * cos(0.4), 1e-12, "ground joint: the beam "
	    "stays where it started (x)");
	NEAR(r.v[2][4], 3, 1e-12, "ground joint: (z)");
}

static const char sph_pend[] =
    "[model]\ngravity = 0 0 -9.81\n"
    "[solver]\nt_end = 3\ndt_out = 0.01\nrtol = 1e-10\natol = 1e-12\n"
    "[ground]\nmarker.o = 0 0 0\n"
    "[body bob]\nmass = 1\ninertia = 1e-3 1e-3 1e-3\n"
    "position = 0.6 0 -0.8\nvelocity = 0 1.5 0\n"
    "marker.c = 0 0 0\n"
    "[joint rope]\ntype = distance\ni = ground.o\nj = bob.c\n";

static void
test_distance(void)
{
	run r;
	double wl = 0, we = 0;
	int k;

	if (!OK(simulate(sph_pend, "bob.x,bob.y,bob.z,energy", &r) == 0,
	    "spherical pendulum runs"))
		return;
	for (k = 0; k < r.nrow; k++) {
		double L = sqrt(r.v[k][0] * r.v[k][0] + r.v[k][1] * r.v[k][1] +
		    r.v[k][2] * r.v[k][2]);
		wl = fmax(wl, fabs(L - 1));
		we = fmax(we, fabs(r.v[k][3] - r.v[0][3]) / fabs(r.v[0][3]));
	}
	OK(wl < 1e-9, "distance: the bob stays 1 m from the pivot (%.2g)", wl);
	OK(we < 1e-7, "distance: energy conserved (%.2g)", we);
	OK(r.nrow == 301 && r.t[300] == 3, "rows at t = 0, 0.01, ..., 3 (%d, "
	    "last %g)", r.nrow, r.t[r.nrow - 1]);
	OK(r.st.steps > 10 && r.st.res_evals > r.st.steps &&
	    r.st.jac_evals > 0 && r.st.unknowns == 14 + 2 * 1,
	    "stats: %ld steps, %ld residuals, %ld Jacobians, %ld unknowns",
	    r.st.steps, r.st.res_evals, r.st.jac_evals, r.st.unknowns);
}

/* the arm (0.1 kg at 0.1 m) and the rotor (1 kg at 0.2 m, J_a 0.02) both
 * yaw at W = M g l / (J_a w) = (1 0.2 + 0.1 0.1) 9.81 / (0.02 100) */
#define GYRO_W (2.0601 / 2.0)
static const char gyro[] =
    "[model]\ngravity = 0 0 -9.81\n"
    "[solver]\nt_end = 1\ndt_out = 0.01\nrtol = 1e-8\natol = 1e-10\n"
    "[ground]\nmarker.o = 0 0 0\n"
    "[body arm]\nmass = 0.1\ninertia = 1e-4 1e-3 1e-3\n"
    "position = 0.1 0 0\nvelocity = 0 0.103005 0\n"
    "angular_velocity = 0 0 1.03005\n"
    "marker.pivot = -0.1 0 0\nmarker.axle = 0.1 0 0 ydeg 90\n"
    "[body rotor]\nmass = 1\ninertia = 0.02 0.01 0.01\n"
    "position = 0.2 0 0\nvelocity = 0 0.20601 0\n"
    "angular_velocity = 100 0 1.03005\n"
    "marker.axle = 0 0 0 ydeg 90\n"
    "[joint pivot]\ntype = spherical\ni = ground.o\nj = arm.pivot\n"
    "[joint axle]\ntype = revolute\ni = arm.axle\nj = rotor.axle\n";

static void
test_gyro(void)
{
	static run r[2];
	double wz[2] = { 0, 0 }, wy[2] = { 0, 0 }, d = 0;
	int k, m;

	for (m = 0; m < 2; m++) {
		turn_jacobian = 1 - m;
		if (!OK(simulate(gyro, "rotor.x,rotor.y,rotor.z", &r[m]) == 0,
		    "gyroscope, turned Jacobian %s", m ? "off" : "on"))
			return;
		for (k = 0; k < r[m].nrow; k++) {
			double yaw = atan2(r[m].v[k][1], r[m].v[k][0]);
			wz[m] = fmax(wz[m], fabs(r[m].v[k][2]));
			wy[m] = fmax(wy[m], fabs(remainder(yaw - GYRO_W *
			    r[m].t[k], 2 * MBD_PI)));
		}
	}
	turn_jacobian = 1;
	for (k = 0; k < r[0].nrow && k < r[1].nrow; k++)
		for (m = 0; m < 3; m++)
			d = fmax(d, fabs(r[0].v[k][m] - r[1].v[k][m]));
	for (m = 0; m < 2; m++) {
		OK(wz[m] < 1e-7 && wy[m] < 1e-7, "revolute: the gyroscope "
		    "precesses at M g l / (J_a w), axis level (turned Jacobian "
		    "%s: height %.2g m, yaw %.2g rad)", m ? "off" : "on", wz[m],
		    wy[m]);
	}
	OK(r[0].nrow == r[1].nrow && d < 1e-7, "the turned Jacobian changes "
	    "the rotor's path by %.2g m (< 1e-7)", d);
	OK(5 * r[0].st.jac_evals <= r[1].st.jac_evals &&
	    2 * r[0].st.res_evals <= r[1].st.res_evals, "the turned Jacobian: "
	    "5x fewer Jacobians, 2x fewer residuals: %ld "
	    "Jacobians, %ld residuals (not turned: %ld, %ld)",
	    r[0].st.jac_evals, r[0].st.res_evals, r[1].st.jac_evals,
	    r[1].st.res_evals);
}

int
main(void)
{
	test_cardan();
	test_slope();
	test_vatol();
	test_cylindrical();
	test_prismatic();
	test_fixed();
	test_ground();
	test_distance();
	test_gyro();
	return tap_done();
}
