/*
 * simbody_model.cpp — an independent peer of mbd-run: reads a model file
 * of mbd-model(5) (the subset below) and integrates it with Simbody
 * (Sherman, Seth & Delp, "Simbody: multibody dynamics for biomedical
 * research", Procedia IUTAM 2, 2011; Debian libsimbody-dev 3.7), writing
 * the model's [output] channels as CSV `t,<aliases>` at its dt_out, the
 * same columns as mbd-run.
 *
 * Nothing of mbd-run's engine is used: Simbody describes the mechanism in
 * relative (joint) coordinates on a spanning tree — the joints reached
 * first from the ground become mobilizers (Pin, Ball, Slider, Weld, Free
 * for bodies held by force elements only), the others loop-closure
 * constraints (Ball, Rod, ConstantAngle) — and integrates the ODE of the
 * tree with its constraints projected, by an explicit error-controlled
 * Runge-Kutta method, where mbd-run writes the Newton-Euler equations in
 * absolute coordinates as an index-2 DAE for BDF (IDA).  What the two
 * share is only the model text and the definitions of mbd-model(5): the
 * force laws (spring tension on the markers' distance, the bushing's
 * per-axis laws on the position of marker i in j's axes and on the
 * rotation vector, the exact logarithm), the tabulated curves (linear, or
 * the monotone cubic of Fritsch & Carlson in the form of Fritsch &
 * Butland 1984 with the three-point end slopes of MATLAB's pchip, linear
 * beyond the ends), orientations and channel definitions, written here
 * again from the manual page.
 *
 * Subset: [model] gravity, title; [solver] t_end, dt_out (others
 * ignored); [ground] markers; [body] mass, inertia, cm, position,
 * orientation, relative_to, markers (no initial velocities); joints
 * spherical, revolute, prismatic, fixed, distance, ground; [motion] on a
 * revolute or prismatic joint of the tree; forces spring, bushing,
 * force and torque;
 * curves inline or from a CSV file; channels of bodies (x y z vx vy vz
 * wx wy wz ke, marker x y z), joints (angle, disp; reactions of tree
 * joints), springs, bushings, ke, pe, energy.  Anything else is refused.
 *
 * Usage: simbody_model MODEL [-t TEND] [-a ACCURACY] [-o FILE]
 * Exit 0, 1 on a bad model or integration failure, 2 on bad usage.
 */
#include <Simbody.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using namespace SimTK;

namespace {

/* Simbody's default (relative) accuracy for this peer: tight enough that
 * its error is far below mbd-run's at the tolerances the tests use. */
const double DEFAULT_ACCURACY = 1e-9;
/* the position and velocity constraints are projected to this tolerance */
const double CONSTRAINT_TOL = 1e-12;

struct Fail : std::runtime_error {
	explicit Fail(const std::string &m) : std::runtime_error(m) {}
};

/* ---- the INI text ------------------------------------------------------ */

struct Entry {
	std::string key, val;
	int line;
};

struct Section {
	std::string type, name;
	int line;
	std::vector<Entry> e;
	const Entry *find(const std::string &k) const
	{
		for (const Entry &x : e)
			if (x.key == k)
				return &x;
		return nullptr;
	}
};

std::string file_name;

[[noreturn]] void
fail_at(int line, const std::string &m)
{
	throw Fail(file_name + ":" + std::to_string(line) + ": " + m);
}

std::string
trim(const std::string &s)
{
	size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
	return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

std::vector<Section>
read_ini(const std::string &path)
{
	std::ifstream in(path);
	std::vector<Section> out;
	std::string l;
	int line = 0;

	if (!in)
		throw Fail(path + ": cannot open: " + std::strerror(errno));
	while (std::getline(in, l)) {
		line++;
		for (size_t k = 1; k < l.size(); k++)
			if (l[k] == '#' && (l[k - 1] == ' ' || l[k - 1] == '\t')) {
				l.resize(k);
				break;
			}
		l = trim(l);
		if (l.empty() || l[0] == '#' || l[0] == ';')
			continue;
		if (l[0] == '[') {
			if (l.back() != ']')
				fail_at(line, "malformed section header");
			std::istringstream ss(l.substr(1, l.size() - 2));
			Section s;
			ss >> s.type >> s.name;
			s.line = line;
			out.push_back(s);
			continue;
		}
		size_t eq = l.find('=');
		if (eq == std::string::npos || out.empty())
			fail_at(line, "'key = value' in a section expected");
		out.back().e.push_back({ trim(l.substr(0, eq)),
		    trim(l.substr(eq + 1)), line });
	}
	return out;
}

std::vector<std::string>
tokens(const std::string &s)
{
	std::vector<std::string> t;
	std::string cur;
	for (char c : s) {
		if (c == ' ' || c == '\t' || c == ',') {
			if (!cur.empty())
				t.push_back(cur);
			cur.clear();
		} else {
			cur += c;
		}
	}
	if (!cur.empty())
		t.push_back(cur);
	return t;
}

double
number(const std::string &s, int line)
{
	char *end;
	double v = std::strtod(s.c_str(), &end);
	if (s.empty() || *end || !std::isfinite(v))
		fail_at(line, "bad number '" + s + "'");
	return v;
}

std::vector<double>
numbers(const Entry &e, size_t lo, size_t hi)
{
	std::vector<double> v;
	for (const std::string &t : tokens(e.val))
		v.push_back(number(t, e.line));
	if (v.size() < lo || v.size() > hi)
		fail_at(e.line, "key '" + e.key + "': wrong number of values");
	return v;
}

/* ---- curves and functions ---------------------------------------------- */

struct Curve {
	std::vector<double> x, y, d;  /* knots, values, slopes */
	bool pchip = false;

	static int sgn(double v) { return (v > 0) - (v < 0); }

	void setup()
	{
		size_t n = x.size();
		std::vector<double> h(n), del(n);
		d.assign(n, 0);
		for (size_t k = 0; k + 1 < n; k++) {
			h[k] = x[k + 1] - x[k];
			del[k] = (y[k + 1] - y[k]) / h[k];
		}
		if (!pchip || n == 2) {
			for (size_t k = 0; k + 1 < n; k++)
				d[k] = del[k];
			d[n - 1] = del[n - 2];
			return;
		}
		/* interior: weighted harmonic mean of the secants of one sign */
		for (size_t k = 1; k + 1 < n; k++)
			if (sgn(del[k - 1]) * sgn(del[k]) > 0) {
				double w1 = 2 * h[k] + h[k - 1], w2 = h[k] + 2 * h[k - 1];
				d[k] = (w1 + w2) / (w1 / del[k - 1] + w2 / del[k]);
			}
		/* ends: the non-centred three-point slope, shape preserving */
		for (int e = 0; e < 2; e++) {
			size_t i = e ? n - 1 : 0, a = e ? n - 2 : 0, b = e ? n - 3 : 1;
			double s = ((2 * h[a] + h[b]) * del[a] - h[a] * del[b]) /
			    (h[a] + h[b]);
			if (sgn(s) != sgn(del[a]))
				s = 0;
			else if (sgn(del[a]) != sgn(del[b]) &&
			    std::fabs(s) > std::fabs(3 * del[a]))
				s = 3 * del[a];
			d[i] = s;
		}
	}

	/* value and first two derivatives */
	void eval(double v, double o[3]) const
	{
		size_t n = x.size();
		if (v <= x[0] || v >= x[n - 1]) {
			size_t i = v <= x[0] ? 0 : n - 1;
			o[0] = y[i] + d[i] * (v - x[i]);
			o[1] = d[i];
			o[2] = 0;
			return;
		}
		size_t k = std::upper_bound(x.begin(), x.end(), v) - x.begin() - 1;
		double h = x[k + 1] - x[k], t = (v - x[k]) / h;
		double y0 = y[k], y1 = y[k + 1], m0 = h * d[k], m1 = h * d[k + 1];
		if (!pchip) {
			o[0] = y0 + (y1 - y0) * t;
			o[1] = (y1 - y0) / h;
			o[2] = 0;
			return;
		}
		double t2 = t * t, t3 = t2 * t;
		o[0] = y0 * (2 * t3 - 3 * t2 + 1) + m0 * (t3 - 2 * t2 + t) +
		    y1 * (3 * t2 - 2 * t3) + m1 * (t3 - t2);
		o[1] = (y0 * (6 * t2 - 6 * t) + m0 * (3 * t2 - 4 * t + 1) +
		    y1 * (6 * t - 6 * t2) + m1 * (3 * t2 - 2 * t)) / h;
		o[2] = (y0 * (12 * t - 6) + m0 * (6 * t - 4) + y1 * (6 - 12 * t) +
		    m1 * (6 * t - 2)) / (h * h);
	}
};

std::map<std::string, Curve> curves;

struct Fn {
	enum { CONST, SLOPE, POLY, SINE, CURVE } kind = CONST;
	std::vector<double> c;
	const Curve *cv = nullptr;

	void eval(double x, double o[3]) const
	{
		o[0] = o[1] = o[2] = 0;
		switch (kind) {
		case CONST:
			o[0] = c.empty() ? 0 : c[0];
			break;
		case SLOPE:
			o[0] = c[0] * x;
			o[1] = c[0];
			break;
		case POLY:
			for (size_t k = c.size(); k-- > 0;) {
				o[2] = o[2] * x + 2 * o[1];
				o[1] = o[1] * x + o[0];
				o[0] = o[0] * x + c[k];
			}
			break;
		case SINE: {
			double w = 2 * Pi * c[2], a = w * x + c[3];
			o[0] = c[0] + c[1] * std::sin(a);
			o[1] = c[1] * w * std::cos(a);
			o[2] = -c[1] * w * w * std::sin(a);
			break;
		}
		case CURVE:
			cv->eval(x, o);
		}
	}
	double value(double x) const
	{
		double o[3];
		eval(x, o);
		return o[0];
	}
	/* the integral from 0 to x, for the elastic energy: exact for the
	 * polynomials, by 4-point Gauss-Legendre on each piece of a curve
	 * (exact for its cubics) */
	double integral(double x) const
	{
		if (kind == SLOPE)
			return 0.5 * c[0] * x * x;
		if (kind == CONST)
			return (c.empty() ? 0 : c[0]) * x;
		if (kind == POLY) {
			double s = 0;
			for (size_t k = c.size(); k-- > 0;)
				s = s * x + c[k] / (double)(k + 1);
			return s * x;
		}
		if (kind == SINE)
			throw Fail("the energy of a sine law is not supported");
		std::vector<double> b = { 0, x };
		for (double k : cv->x)
			if (k > std::min(0.0, x) && k < std::max(0.0, x))
				b.push_back(k);
		std::sort(b.begin(), b.end());
		static const double g[4] = { -0.8611363115940526, -0.3399810435848563,
			0.3399810435848563, 0.8611363115940526 };
		static const double w[4] = { 0.3478548451374538, 0.6521451548625461,
			0.6521451548625461, 0.3478548451374538 };
		double s = 0;
		for (size_t k = 0; k + 1 < b.size(); k++)
			for (int q = 0; q < 4; q++)
				s += 0.5 * (b[k + 1] - b[k]) * w[q] *
				    value(0.5 * (b[k] + b[k + 1]) + 0.5 * (b[k + 1] - b[k]) *
				    g[q]);
		return x >= 0 ? s : -s;
	}
};

/* A function of mbd-model(5); law: a plain number is a slope. */
Fn
parse_fn(const Entry &e, bool law)
{
	std::vector<std::string> t = tokens(e.val);
	Fn f;

	if (t.empty())
		fail_at(e.line, "empty function");
	if (t[0] == "curve") {
		if (t.size() != 2 || !curves.count(t[1]))
			fail_at(e.line, "unknown curve in '" + e.val + "'");
		f.kind = Fn::CURVE;
		f.cv = &curves[t[1]];
		return f;
	}
	if (t[0] == "poly" || t[0] == "sine") {
		for (size_t k = 1; k < t.size(); k++)
			f.c.push_back(number(t[k], e.line));
		f.kind = t[0] == "poly" ? Fn::POLY : Fn::SINE;
		if ((f.kind == Fn::SINE && f.c.size() != 4) || f.c.empty())
			fail_at(e.line, "bad function '" + e.val + "'");
		return f;
	}
	if (t.size() != 1)
		fail_at(e.line, "bad function '" + e.val + "'");
	f.c.push_back(number(t[0], e.line));
	f.kind = law ? Fn::SLOPE : Fn::CONST;
	return f;
}

/* ---- orientations ------------------------------------------------------ */

Rotation
parse_orient(const std::vector<std::string> &t, size_t k, int line)
{
	Rotation R;  /* identity */

	while (k < t.size()) {
		const std::string &w = t[k];
		if (w == "x" || w == "y" || w == "z" || w == "xdeg" || w == "ydeg" ||
		    w == "zdeg") {
			if (k + 1 >= t.size())
				fail_at(line, "'" + w + "' needs an angle");
			double a = number(t[k + 1], line);
			if (w.size() == 4)
				a *= Pi / 180;
			if (w[0] == 'x')
				R = R * Rotation(a, XAxis);
			else if (w[0] == 'y')
				R = R * Rotation(a, YAxis);
			else
				R = R * Rotation(a, ZAxis);
			k += 2;
		} else if (w == "quat") {
			if (k + 4 >= t.size())
				fail_at(line, "'quat' needs 4 numbers");
			Vec4 q(number(t[k + 1], line), number(t[k + 2], line),
			    number(t[k + 3], line), number(t[k + 4], line));
			R = R * Rotation(Quaternion(q / q.norm()));
			k += 5;
		} else if (w == "zx") {
			if (k + 6 >= t.size())
				fail_at(line, "'zx' needs 6 numbers");
			Vec3 z, x;
			for (int a = 0; a < 3; a++) {
				z[a] = number(t[k + 1 + a], line);
				x[a] = number(t[k + 4 + a], line);
			}
			z = z / z.norm();
			x = x - dot(x, z) * z;
			x = x / x.norm();
			Mat33 M;
			M.col(0) = x;
			M.col(1) = cross(z, x);
			M.col(2) = z;
			R = R * Rotation(M, true);
			k += 7;
		} else {
			fail_at(line, "bad orientation item '" + w + "'");
		}
	}
	return R;
}

Transform
parse_frame(const Entry &e)
{
	std::vector<std::string> t = tokens(e.val);
	if (t.size() < 3)
		fail_at(e.line, "marker: x y z [orientation] expected");
	Vec3 p(number(t[0], e.line), number(t[1], e.line), number(t[2], e.line));
	return Transform(parse_orient(t, 3, e.line), p);
}

/* ---- the model --------------------------------------------------------- */

struct Marker {
	int body;       /* 0: ground */
	Transform X;    /* in the body frame */
};

struct BodyDef {
	std::string name;
	double mass = 0;
	Vec3 cm{ 0 }, pos{ 0 };
	Vec6 J{ 0 };
	Rotation R;
	std::string rel;
	int line = 0;
	Transform X_G;  /* the initial frame in ground */
	bool placed = false;
	MobilizedBody mobod;
};

struct JointDef {
	std::string name, type;
	int i = -1, j = -1, report = -1, line = 0;
	double length = -1;
	bool tree = false;
	double sgn = 1;          /* +1: marker i on the mobilizer's F side */
	MobilizedBody mobod;     /* the tree joint's mobilizer */
	bool i_parent = true;
	double unwrap = 0, last = 0;
	bool have_last = false;
};

struct ForceDef {
	std::string name, type;
	int i = -1, j = -1, report = -1;  /* force, torque: j the reaction */
	Fn k[6], c[6], act, comp[3];
	double len0 = -1;
	bool follower = false;
};

struct Model {
	std::string title;
	Vec3 g{ 0 };
	double t_end = 1, dt_out = 1e-3;
	std::vector<BodyDef> bodies;    /* [0] = ground */
	std::vector<Marker> markers;
	std::map<std::string, int> mk;  /* "body.name" -> marker */
	std::vector<JointDef> joints;
	std::vector<ForceDef> forces;
	std::vector<std::pair<std::string, std::string>> outputs;
};

int
body_index(const Model &m, const std::string &n)
{
	for (size_t k = 0; k < m.bodies.size(); k++)
		if (m.bodies[k].name == n)
			return (int)k;
	return -1;
}

int
marker_of(const Model &m, const Entry *e, const Section &s, const char *key)
{
	if (!e)
		fail_at(s.line, "[" + s.type + " " + s.name + "] missing key '" +
		    key + "'");
	auto it = m.mk.find(e->val);
	if (it == m.mk.end())
		fail_at(e->line, "unknown marker '" + e->val + "'");
	return it->second;
}

void
place(Model &m, int b, int depth)
{
	BodyDef &B = m.bodies[b];
	if (B.placed)
		return;
	if (depth > (int)m.bodies.size())
		fail_at(B.line, "relative_to makes a cycle");
	Transform base;
	if (!B.rel.empty()) {
		auto it = m.mk.find(B.rel);
		if (it == m.mk.end())
			fail_at(B.line, "unknown marker '" + B.rel + "'");
		place(m, m.markers[it->second].body, depth + 1);
		base = m.bodies[m.markers[it->second].body].X_G *
		    m.markers[it->second].X;
	}
	B.X_G = base * Transform(B.R, B.pos);
	B.placed = true;
}

Model
read_model(const std::string &path)
{
	std::vector<Section> secs = read_ini(path);
	Model m;
	BodyDef ground;

	ground.name = "ground";
	ground.placed = true;
	m.bodies.push_back(ground);
	/* curves first: functions refer to them by name */
	std::string dir = path.find('/') == std::string::npos ? "" :
	    path.substr(0, path.rfind('/') + 1);
	for (const Section &s : secs) {
		if (s.type != "curve")
			continue;
		Curve c;
		const Entry *f = s.find("file"), *ip = s.find("interp");
		if (f) {
			std::string p = f->val[0] == '/' ? f->val : dir + f->val;
			std::ifstream in(p);
			if (!in)
				fail_at(f->line, "cannot open '" + p + "'");
			const Entry *xc = s.find("xcol"), *yc = s.find("ycol");
			std::string xn = xc ? xc->val : "x", yn = yc ? yc->val : "y", l;
			int xi = -1, yi = -1;
			while (std::getline(in, l)) {
				if (l.empty() || l[0] == '#')
					continue;
				std::vector<std::string> t;
				std::stringstream ss(l);
				std::string cell;
				while (std::getline(ss, cell, ','))
					t.push_back(trim(cell));
				if (xi < 0) {
					for (size_t k = 0; k < t.size(); k++) {
						if (t[k] == xn)
							xi = (int)k;
						if (t[k] == yn)
							yi = (int)k;
					}
					if (xi < 0 || yi < 0)
						fail_at(f->line, p + ": no columns " + xn + ", " + yn);
					continue;
				}
				c.x.push_back(number(t.at(xi), f->line));
				c.y.push_back(number(t.at(yi), f->line));
			}
		} else {
			const Entry *x = s.find("x"), *y = s.find("y");
			if (!x || !y)
				fail_at(s.line, "curve needs x and y or file");
			c.x = numbers(*x, 2, 100000);
			c.y = numbers(*y, c.x.size(), c.x.size());
		}
		if (c.x.size() < 2 || c.x.size() != c.y.size())
			fail_at(s.line, "curve '" + s.name + "': bad knots");
		for (size_t k = 1; k < c.x.size(); k++)
			if (!(c.x[k] > c.x[k - 1]))
				fail_at(s.line, "curve '" + s.name + "': x must increase");
		c.pchip = ip && ip->val == "pchip";
		c.setup();
		curves[s.name] = c;
	}
	/* bodies and markers */
	for (const Section &s : secs) {
		int b;
		if (s.type == "ground") {
			b = 0;
		} else if (s.type == "body") {
			BodyDef B;
			B.name = s.name;
			B.line = s.line;
			for (const Entry &e : s.e) {
				if (e.key == "mass")
					B.mass = numbers(e, 1, 1)[0];
				else if (e.key == "inertia") {
					std::vector<double> v = numbers(e, 3, 6);
					if (v.size() != 3 && v.size() != 6)
						fail_at(e.line, "inertia: 3 or 6 numbers");
					for (size_t k = 0; k < v.size(); k++)
						B.J[k] = v[k];
				} else if (e.key == "cm")
					B.cm = Vec3(&numbers(e, 3, 3)[0]);
				else if (e.key == "position")
					B.pos = Vec3(&numbers(e, 3, 3)[0]);
				else if (e.key == "orientation")
					B.R = parse_orient(tokens(e.val), 0, e.line);
				else if (e.key == "relative_to")
					B.rel = e.val;
				else if (e.key.compare(0, 7, "marker.") != 0)
					fail_at(e.line, "key '" + e.key + "' not supported by "
					    "the Simbody peer");
			}
			if (!(B.mass > 0))
				fail_at(s.line, "mass must be > 0");
			m.bodies.push_back(B);
			b = (int)m.bodies.size() - 1;
		} else {
			continue;
		}
		for (const Entry &e : s.e)
			if (e.key.compare(0, 7, "marker.") == 0) {
				m.mk[m.bodies[b].name + "." + e.key.substr(7)] =
				    (int)m.markers.size();
				m.markers.push_back({ b, parse_frame(e) });
			}
	}
	for (size_t b = 1; b < m.bodies.size(); b++)
		place(m, (int)b, 0);
	for (const Section &s : secs) {
		if (s.type == "model") {
			for (const Entry &e : s.e)
				if (e.key == "gravity")
					m.g = Vec3(&numbers(e, 3, 3)[0]);
				else if (e.key == "title")
					m.title = e.val;
		} else if (s.type == "solver") {
			if (const Entry *e = s.find("t_end"))
				m.t_end = numbers(*e, 1, 1)[0];
			if (const Entry *e = s.find("dt_out"))
				m.dt_out = numbers(*e, 1, 1)[0];
		} else if (s.type == "joint") {
			JointDef J;
			J.name = s.name;
			J.line = s.line;
			const Entry *t = s.find("type");
			if (!t)
				fail_at(s.line, "joint without a type");
			J.type = t->val;
			J.j = marker_of(m, s.find("j"), s, "j");
			if (J.type == "ground") {
				/* a ground marker at j's initial frame */
				const Marker &mj = m.markers[J.j];
				m.markers.push_back({ 0, m.bodies[mj.body].X_G * mj.X });
				J.i = (int)m.markers.size() - 1;
				J.type = "fixed";
			} else {
				J.i = marker_of(m, s.find("i"), s, "i");
			}
			J.report = s.find("report") ? marker_of(m, s.find("report"), s,
			    "report") : J.i;
			if (const Entry *e = s.find("length"))
				J.length = numbers(*e, 1, 1)[0];
			if (J.type != "spherical" && J.type != "revolute" &&
			    J.type != "prismatic" && J.type != "fixed" &&
			    J.type != "distance")
				fail_at(t->line, "joint type '" + J.type + "' not supported "
				    "by the Simbody peer");
			m.joints.push_back(J);
		} else if (s.type == "force") {
			ForceDef F;
			F.name = s.name;
			const Entry *t = s.find("type");
			if (!t || (t->val != "spring" && t->val != "bushing" &&
			    t->val != "force" && t->val != "torque"))
				fail_at(s.line, "force type not supported by the Simbody "
				    "peer");
			F.type = t->val;
			F.i = marker_of(m, s.find("i"), s, "i");
			if (F.type == "force" || F.type == "torque") {
				/* components, constant or functions of time, in ground
				 * axes or marker i's; an optional reaction marker */
				for (int a = 0; a < 3; a++)
					F.comp[a].c = { 0 };
				for (const Entry &e : s.e) {
					if (e.key == "value") {
						std::vector<double> v = numbers(e, 3, 3);
						for (int a = 0; a < 3; a++)
							F.comp[a].c = { v[a] };
					} else if (e.key == "x" || e.key == "y" || e.key == "z") {
						F.comp[e.key[0] - 'x'] = parse_fn(e, false);
					} else if (e.key == "frame") {
						if (e.val != "ground" && e.val != "i")
							fail_at(e.line, "frame: ground or i");
						F.follower = e.val == "i";
					} else if (e.key == "reaction") {
						F.j = marker_of(m, &e, s, "reaction");
					} else if (e.key != "type" && e.key != "i") {
						fail_at(e.line, "key '" + e.key + "' not supported");
					}
				}
				m.forces.push_back(F);
				continue;
			}
			F.j = marker_of(m, s.find("j"), s, "j");
			F.report = s.find("report") ? marker_of(m, s.find("report"), s,
			    "report") : (F.type == "bushing" ? F.j : F.i);
			for (int a = 0; a < 6; a++) {
				F.k[a].kind = Fn::SLOPE;
				F.k[a].c = { 0 };
				F.c[a] = F.k[a];
			}
			F.act.c = { 0 };
			static const char *const ax[6] = { "x", "y", "z", "rx", "ry",
				"rz" };
			for (const Entry &e : s.e) {
				if (e.key == "type" || e.key == "i" || e.key == "j" ||
				    e.key == "report")
					continue;
				if (F.type == "spring") {
					if (e.key == "stiffness" || e.key == "force_deflection")
						F.k[0] = parse_fn(e, true);
					else if (e.key == "damping" || e.key == "force_velocity")
						F.c[0] = parse_fn(e, true);
					else if (e.key == "actuator")
						F.act = parse_fn(e, false);
					else if (e.key == "length")
						F.len0 = numbers(e, 1, 1)[0];
					else
						fail_at(e.line, "key '" + e.key + "' not supported");
					continue;
				}
				if (e.key == "stiffness" || e.key == "damping") {
					std::vector<double> v = numbers(e, 6, 6);
					for (int a = 0; a < 6; a++)
						(e.key[0] == 's' ? F.k : F.c)[a].c = { v[a] };
					continue;
				}
				int a;
				for (a = 0; a < 6; a++)
					if (e.key == std::string("k.") + ax[a] ||
					    e.key == std::string("c.") + ax[a])
						break;
				if (a == 6)
					fail_at(e.line, "key '" + e.key + "' not supported");
				(e.key[0] == 'k' ? F.k : F.c)[a] = parse_fn(e, true);
			}
			m.forces.push_back(F);
		} else if (s.type == "output") {
			for (const Entry &e : s.e)
				m.outputs.push_back({ e.key, e.val });
		} else if (s.type != "ground" && s.type != "body" &&
		    s.type != "curve" && s.type != "motion") {
			fail_at(s.line, "section [" + s.type + "] not supported by the "
			    "Simbody peer");
		}
	}
	return m;
}

/* ---- Simbody ----------------------------------------------------------- */

struct Sim {
	Model *m;
	MultibodySystem sys;
	SimbodyMatterSubsystem matter{ sys };
	GeneralForceSubsystem forces{ sys };
	std::vector<Constraint> cons;
};

Transform
marker_G(const Sim &S, const State &st, int k)
{
	const Marker &mk = S.m->markers[k];
	return S.m->bodies[mk.body].mobod.getBodyTransform(st) * mk.X;
}

/* The element's force on i's body at i's origin F, torque T (ground),
 * and its channel values v (spring: f defl length vel; bushing: F, T in
 * j's axes, x, theta); *pe its elastic energy. */
void
element(const Sim &S, const State &st, const ForceDef &f, Vec3 &F, Vec3 &T,
    double v[12], double *pe)
{
	const Model &m = *S.m;
	if (f.type == "force" || f.type == "torque") {
		Vec3 fv;
		for (int a = 0; a < 3; a++)
			fv[a] = f.comp[a].value(st.getTime());
		if (f.follower)
			fv = marker_G(S, st, f.i).R() * fv;
		F = f.type == "force" ? fv : Vec3(0);
		T = f.type == "torque" ? fv : Vec3(0);
		for (int a = 0; a < 3; a++)
			v[a] = fv[a];
		if (pe)
			*pe = 0;
		return;
	}
	const Marker &mi = m.markers[f.i], &mj = m.markers[f.j];
	const MobilizedBody &bi = m.bodies[mi.body].mobod,
	    &bj = m.bodies[mj.body].mobod;
	Vec3 pi = bi.findStationLocationInGround(st, mi.X.p());
	Vec3 pj = bj.findStationLocationInGround(st, mj.X.p());
	Vec3 vi = bi.findStationVelocityInGround(st, mi.X.p());
	Vec3 vj = bj.findStationVelocityInGround(st, mj.X.p());

	if (f.type == "spring") {
		Vec3 d = pj - pi;
		double l = d.norm();
		if (!(l > 1e-12))
			throw Fail("spring '" + f.name + "' of zero length");
		Vec3 n = d / l;
		double ld = dot(n, vj - vi), defl = l - f.len0, ften;
		ften = f.k[0].value(defl) + f.c[0].value(ld) +
		    f.act.value(st.getTime());
		F = ften * n;
		T = Vec3(0);
		v[0] = ften;
		v[1] = defl;
		v[2] = l;
		v[3] = ld;
		if (pe)
			*pe = f.k[0].integral(defl);
		return;
	}
	/* bushing: x = A_J^T (P_I - P_J), x' its rate in J's axes */
	Rotation AJ = bj.getBodyRotation(st) * mj.X.R();
	Rotation AI = bi.getBodyRotation(st) * mi.X.R();
	Vec3 d = pi - pj, wj = bj.getBodyAngularVelocity(st),
	    wi = bi.getBodyAngularVelocity(st);
	Vec3 x = ~AJ * d, xd = ~AJ * ((vi - vj) - cross(wj, d));
	Vec4 aa = (~AJ * AI).convertRotationToAngleAxis();
	Vec3 th = aa[0] * Vec3(aa[1], aa[2], aa[3]);
	Vec3 wr = ~AJ * (wi - wj), FJ, TJ;
	if (pe)
		*pe = 0;
	for (int a = 0; a < 3; a++) {
		FJ[a] = -f.k[a].value(x[a]) - f.c[a].value(xd[a]);
		TJ[a] = -f.k[3 + a].value(th[a]) - f.c[3 + a].value(wr[a]);
		if (pe)
			*pe += f.k[a].integral(x[a]) + f.k[3 + a].integral(th[a]);
	}
	F = AJ * FJ;
	T = AJ * TJ;
	for (int a = 0; a < 3; a++) {
		v[6 + a] = x[a];
		v[9 + a] = th[a];
	}
}

class Elements : public Force::Custom::Implementation {
public:
	explicit Elements(const Sim *s) : S(s) {}
	void calcForce(const State &st, Vector_<SpatialVec> &bf,
	    Vector_<Vec3> &, Vector &) const override
	{
		for (const ForceDef &f : S->m->forces) {
			Vec3 F, T;
			double v[12];
			element(*S, st, f, F, T, v, nullptr);
			const Marker &mi = S->m->markers[f.i];
			const MobilizedBody &bi = S->m->bodies[mi.body].mobod;
			if (f.type == "force" || f.type == "torque") {
				/* at i's origin; the opposite at the reaction marker's */
				bi.applyForceToBodyPoint(st, mi.X.p(), F, bf);
				bi.applyBodyTorque(st, T, bf);
				if (f.j >= 0) {
					const Marker &mr = S->m->markers[f.j];
					const MobilizedBody &br = S->m->bodies[mr.body].mobod;
					br.applyForceToBodyPoint(st, mr.X.p(), -F, bf);
					br.applyBodyTorque(st, -T, bf);
				}
				continue;
			}
			const Marker &mj = S->m->markers[f.j];
			const MobilizedBody &bj = S->m->bodies[mj.body].mobod;
			if (f.type == "spring") {
				bi.applyForceToBodyPoint(st, mi.X.p(), F, bf);
				bj.applyForceToBodyPoint(st, mj.X.p(), -F, bf);
			} else {
				/* the reaction on j's body at i's origin */
				Vec3 pi = bi.findStationLocationInGround(st, mi.X.p());
				bi.applyForceToBodyPoint(st, mi.X.p(), F, bf);
				bi.applyBodyTorque(st, T, bf);
				bj.applyForceToBodyPoint(st,
				    bj.findStationAtGroundPoint(st, pi), -F, bf);
				bj.applyBodyTorque(st, -T, bf);
			}
		}
	}
	Real calcPotentialEnergy(const State &st) const override
	{
		double pe = 0, e, v[12];
		Vec3 F, T;
		for (const ForceDef &f : S->m->forces) {
			element(*S, st, f, F, T, v, &e);
			pe += e;
		}
		return pe;
	}
	bool dependsOnlyOnPositions() const override { return false; }

private:
	const Sim *S;
};

/* q = sgn f(t) on a one-coordinate mobilizer */
class Prescribed : public Motion::Custom::Implementation {
public:
	Prescribed(Fn f, double sgn) : fn(f), s(sgn) {}
	Prescribed *clone() const override { return new Prescribed(*this); }
	Motion::Level getLevel(const State &) const override
	{
		return Motion::Position;
	}
	void calcPrescribedPosition(const State &st, int, Real *q) const override
	{
		double o[3];
		fn.eval(st.getTime(), o);
		q[0] = s * o[0];
	}
	void calcPrescribedPositionDot(const State &st, int,
	    Real *qd) const override
	{
		double o[3];
		fn.eval(st.getTime(), o);
		qd[0] = s * o[1];
	}
	void calcPrescribedPositionDotDot(const State &st, int,
	    Real *qdd) const override
	{
		double o[3];
		fn.eval(st.getTime(), o);
		qdd[0] = s * o[2];
	}

private:
	Fn fn;
	double s;
};

/* x axis -> z axis: Simbody's Slider moves along x, mbd's prismatic along z */
const Rotation X_TO_Z(-Pi / 2, YAxis);

MassProperties
mass_props(const BodyDef &B)
{
	/* mbd-model: inertia about the CoM in body axes; Simbody: about the
	 * body origin (parallel axes) */
	Mat33 I(B.J[0], B.J[3], B.J[4],
	        B.J[3], B.J[1], B.J[5],
	        B.J[4], B.J[5], B.J[2]);
	Vec3 c = B.cm;
	Mat33 S = B.mass * (dot(c, c) * Mat33(1) - c * ~c);
	return MassProperties(B.mass, c, Inertia(I + S));
}

void
build(Sim &S, const std::vector<Section> &secs)
{
	Model &m = *S.m;
	size_t nb = m.bodies.size();
	std::vector<bool> in(nb, false);

	m.bodies[0].mobod = S.matter.Ground();
	in[0] = true;
	/* the spanning tree, breadth first from the ground over the joints in
	 * file order (distance joints always close loops) */
	for (bool grew = true; grew;) {
		std::vector<bool> was = in;  /* the tree before this level */
		grew = false;
		for (JointDef &J : m.joints) {
			if (J.tree || J.type == "distance")
				continue;
			int bi = m.markers[J.i].body, bj = m.markers[J.j].body;
			if (in[bi] == in[bj] || !(was[bi] || was[bj]))
				continue;
			J.tree = true;
			J.i_parent = in[bi];
			int P = J.i_parent ? J.i : J.j, C = J.i_parent ? J.j : J.i;
			const Marker &mp = m.markers[P], &mc = m.markers[C];
			BodyDef &child = m.bodies[mc.body];
			MobilizedBody &parent = m.bodies[mp.body].mobod;
			Body::Rigid body(mass_props(child));
			if (J.type == "revolute")
				child.mobod = MobilizedBody::Pin(parent, mp.X, body, mc.X);
			else if (J.type == "spherical")
				child.mobod = MobilizedBody::Ball(parent, mp.X, body, mc.X);
			else if (J.type == "prismatic")
				child.mobod = MobilizedBody::Slider(parent,
				    mp.X * Transform(X_TO_Z), body, mc.X * Transform(X_TO_Z));
			else
				child.mobod = MobilizedBody::Weld(parent, mp.X, body, mc.X);
			J.mobod = child.mobod;
			J.sgn = J.i_parent ? 1 : -1;
			in[mc.body] = true;
			grew = true;
		}
	}
	/* bodies held only by force elements move freely */
	for (size_t b = 1; b < nb; b++)
		if (!in[b])
			m.bodies[b].mobod = MobilizedBody::Free(S.matter.Ground(),
			    Transform(), Body::Rigid(mass_props(m.bodies[b])), Transform());
	/* the loop-closing joints as constraints */
	for (JointDef &J : m.joints) {
		if (J.tree)
			continue;
		const Marker &mi = m.markers[J.i], &mj = m.markers[J.j];
		MobilizedBody &bi = m.bodies[mi.body].mobod,
		    &bj = m.bodies[mj.body].mobod;
		if (J.type == "distance") {
			double L = J.length;
			if (L < 0)
				L = ((m.bodies[mi.body].X_G * mi.X.p()) -
				    (m.bodies[mj.body].X_G * mj.X.p())).norm();
			S.cons.push_back(Constraint::Rod(bi, mi.X.p(), bj, mj.X.p(), L));
		} else if (J.type == "spherical" || J.type == "revolute") {
			S.cons.push_back(Constraint::Ball(bi, mi.X.p(), bj, mj.X.p()));
			if (J.type == "revolute") {
				/* i's x and y axes perpendicular to j's z axis */
				UnitVec3 zj(mj.X.R().z());
				S.cons.push_back(Constraint::ConstantAngle(bi,
				    UnitVec3(mi.X.R().x()), bj, zj));
				S.cons.push_back(Constraint::ConstantAngle(bi,
				    UnitVec3(mi.X.R().y()), bj, zj));
			}
		} else if (J.type == "fixed") {
			S.cons.push_back(Constraint::Weld(bi, mi.X, bj, mj.X));
		} else {
			fail_at(J.line, "a " + J.type + " joint closing a loop is not "
			    "supported by the Simbody peer");
		}
	}
	/* motions, on tree joints */
	for (const Section &s : secs) {
		if (s.type != "motion")
			continue;
		const Entry *je = s.find("joint"), *ve = s.find("value");
		if (!je || !ve)
			fail_at(s.line, "motion needs joint and value");
		JointDef *J = nullptr;
		for (JointDef &x : m.joints)
			if (x.name == je->val)
				J = &x;
		if (!J || !J->tree || (J->type != "revolute" && J->type != "prismatic"))
			fail_at(je->line, "motion on '" + je->val + "': only a revolute "
			    "or prismatic joint of the spanning tree is supported");
		Motion::Custom(J->mobod, new Prescribed(parse_fn(*ve, false),
		    J->sgn));
	}
	if (m.g.norm() > 0)
		Force::UniformGravity(S.forces, S.matter, m.g);
	Force::Custom(S.forces, new Elements(&S));
}

/* the initial state: each mobilizer's coordinates from the initial poses */
State
initial_state(Sim &S, double acc)
{
	Model &m = *S.m;
	State st = S.sys.realizeTopology();
	for (size_t b = 1; b < m.bodies.size(); b++) {
		MobilizedBody &mb = m.bodies[b].mobod;
		const MobilizedBody &p = mb.getParentMobilizedBody();
		int pb = 0;
		for (size_t k = 0; k < m.bodies.size(); k++)
			if (m.bodies[k].mobod.getMobilizedBodyIndex() ==
			    p.getMobilizedBodyIndex())
				pb = (int)k;
		Transform X_GF = m.bodies[pb].X_G * mb.getDefaultInboardFrame();
		Transform X_GM = m.bodies[b].X_G * mb.getDefaultOutboardFrame();
		mb.setQToFitTransform(st, ~X_GF * X_GM);
		mb.setUToFitVelocity(st, SpatialVec(Vec3(0), Vec3(0)));
	}
	S.sys.realize(st, Stage::Time);
	S.sys.prescribe(st);
	S.sys.realize(st, Stage::Position);
	S.sys.projectQ(st, acc * 1e-3);
	S.sys.realize(st, Stage::Velocity);
	S.sys.projectU(st, acc * 1e-3);
	return st;
}

/* ---- channels ---------------------------------------------------------- */

struct Channel {
	enum { BODY, MARKER, JOINT, FORCE, KE, PE, ENERGY } kind;
	int idx = 0;
	std::string what;
};

Channel
resolve(const Sim &S, const std::string &name)
{
	const Model &m = *S.m;
	Channel c;
	if (name == "ke" || name == "pe" || name == "energy") {
		c.kind = name == "ke" ? Channel::KE : name == "pe" ? Channel::PE :
		    Channel::ENERGY;
		return c;
	}
	size_t dot1 = name.find('.'), dot2 = name.rfind('.');
	if (dot1 == std::string::npos)
		throw Fail("unknown channel '" + name + "'");
	std::string obj = name.substr(0, dot1);
	c.what = name.substr(dot2 + 1);
	if (dot1 != dot2) {
		auto it = m.mk.find(name.substr(0, dot2));
		if (it == m.mk.end())
			throw Fail("unknown marker in channel '" + name + "'");
		c.kind = Channel::MARKER;
		c.idx = it->second;
		return c;
	}
	int b = body_index(m, obj);
	if (b > 0) {
		c.kind = Channel::BODY;
		c.idx = b;
		return c;
	}
	for (size_t k = 0; k < m.joints.size(); k++)
		if (m.joints[k].name == obj) {
			c.kind = Channel::JOINT;
			c.idx = (int)k;
			if (c.what != "angle" && c.what != "disp" && !m.joints[k].tree)
				throw Fail("channel '" + name + "': reactions of "
				    "loop-closing joints are not supported by the peer");
			return c;
		}
	for (size_t k = 0; k < m.forces.size(); k++)
		if (m.forces[k].name == obj) {
			c.kind = Channel::FORCE;
			c.idx = (int)k;
			return c;
		}
	throw Fail("unknown channel '" + name + "'");
}

int
comp(const std::string &w)
{
	return w.back() == 'x' ? 0 : w.back() == 'y' ? 1 : 2;
}

double
gravity_pe(const Sim &S, const State &st)
{
	double pe = 0;
	for (size_t b = 1; b < S.m->bodies.size(); b++)
		pe -= S.m->bodies[b].mass * dot(S.m->g,
		    S.m->bodies[b].mobod.findMassCenterLocationInGround(st));
	return pe;
}

double
value(Sim &S, const State &st, const Channel &c)
{
	Model &m = *S.m;
	const std::string &w = c.what;
	switch (c.kind) {
	case Channel::KE:
		return S.matter.calcKineticEnergy(st);
	case Channel::PE:
	case Channel::ENERGY: {
		double pe = gravity_pe(S, st);
		Elements el(&S);
		pe += el.calcPotentialEnergy(st);
		return c.kind == Channel::PE ? pe : pe +
		    S.matter.calcKineticEnergy(st);
	}
	case Channel::MARKER:
		return marker_G(S, st, c.idx).p()[comp(w)];
	case Channel::BODY: {
		const MobilizedBody &mb = m.bodies[c.idx].mobod;
		if (w == "x" || w == "y" || w == "z")
			return mb.findMassCenterLocationInGround(st)[comp(w)];
		if (w == "vx" || w == "vy" || w == "vz")
			return mb.findStationVelocityInGround(st, m.bodies[c.idx].cm)[comp(w)];
		if (w == "wx" || w == "wy" || w == "wz")
			return mb.getBodyAngularVelocity(st)[comp(w)];
		if (w == "ax" || w == "ay" || w == "az")
			return mb.findStationAccelerationInGround(st, m.bodies[c.idx].cm)[comp(w)];
		if (w == "ke") {
			const BodyDef &B = m.bodies[c.idx];
			Vec3 v = mb.findStationVelocityInGround(st, m.bodies[c.idx].cm);
			Vec3 wb = ~mb.getBodyRotation(st) * mb.getBodyAngularVelocity(st);
			Mat33 I(B.J[0], B.J[3], B.J[4], B.J[3], B.J[1], B.J[5], B.J[4],
			    B.J[5], B.J[2]);
			return 0.5 * B.mass * dot(v, v) + 0.5 * dot(wb, I * wb);
		}
		throw Fail("channel '" + w + "' of a body not supported");
	}
	case Channel::JOINT: {
		JointDef &J = m.joints[c.idx];
		Transform Xi = marker_G(S, st, J.i), Xj = marker_G(S, st, J.j);
		if (w == "disp")
			return (~Xi.R() * (Xj.p() - Xi.p()))[2];
		if (w == "angle") {
			Vec3 xj = ~Xi.R() * Vec3(Xj.R().x());
			double a = std::atan2(xj[1], xj[0]);
			if (J.have_last) {
				while (a + J.unwrap - J.last > Pi)
					J.unwrap -= 2 * Pi;
				while (a + J.unwrap - J.last < -Pi)
					J.unwrap += 2 * Pi;
			}
			J.have_last = true;
			J.last = a + J.unwrap;
			return J.last;
		}
		/* the reaction on marker i's body about i's origin */
		SpatialVec R = J.i_parent ?
		    J.mobod.findMobilizerReactionOnParentAtFInGround(st) :
		    J.mobod.findMobilizerReactionOnBodyAtMInGround(st);
		Rotation Rr = marker_G(S, st, J.report).R();
		if (w == "fx" || w == "fy" || w == "fz")
			return (~Rr * R[1])[comp(w)];
		if (w == "tx" || w == "ty" || w == "tz")
			return (~Rr * R[0])[comp(w)];
		throw Fail("joint channel '" + w + "' not supported");
	}
	case Channel::FORCE: {
		const ForceDef &f = m.forces[c.idx];
		Vec3 F, T;
		double v[12];
		element(S, st, f, F, T, v, nullptr);
		if (f.type == "force" || f.type == "torque") {
			/* the applied vector in ground axes */
			if (w == (f.type == "force" ? "fx" : "tx") ||
			    w == (f.type == "force" ? "fy" : "ty") ||
			    w == (f.type == "force" ? "fz" : "tz"))
				return v[comp(w)];
			throw Fail("channel '" + w + "' of '" + f.name + "' not "
			    "supported");
		}
		if (f.type == "spring") {
			static const char *const n[4] = { "f", "defl", "length", "vel" };
			for (int k = 0; k < 4; k++)
				if (w == n[k])
					return v[k];
			throw Fail("spring channel '" + w + "' not supported");
		}
		Rotation Rr = marker_G(S, st, f.report).R();
		if (w == "fx" || w == "fy" || w == "fz")
			return (~Rr * F)[comp(w)];
		if (w == "tx" || w == "ty" || w == "tz")
			return (~Rr * T)[comp(w)];
		if (w == "dx" || w == "dy" || w == "dz")
			return v[6 + comp(w)];
		if (w == "rx" || w == "ry" || w == "rz")
			return v[9 + comp(w)];
		throw Fail("bushing channel '" + w + "' not supported");
	}
	}
	return 0;
}

[[noreturn]] void
usage(int rc)
{
	std::fprintf(rc ? stderr : stdout, "usage: simbody_model MODEL [-t TEND] "
	    "[-a ACCURACY] [-i rkm|cpodes] [-o FILE]\n");
	std::exit(rc);
}

} // namespace

int
main(int argc, char **argv)
{
	std::string model, out, method = "rkm";
	double t_end = -1, acc = DEFAULT_ACCURACY;

	for (int k = 1; k < argc; k++) {
		std::string a = argv[k];
		if ((a == "-t" || a == "-a" || a == "-o" || a == "-i") &&
		    k + 1 < argc) {
			std::string v = argv[++k];
			if (a == "-o" || a == "-i") {
				(a == "-o" ? out : method) = v;
				if (a == "-i" && v != "rkm" && v != "cpodes")
					usage(2);
				continue;
			}
			char *end;
			double x = std::strtod(v.c_str(), &end);
			if (*end || !(x > 0))
				usage(2);
			(a == "-t" ? t_end : acc) = x;
		} else if (a == "-h") {
			usage(0);
		} else if (a[0] != '-' && model.empty()) {
			model = a;
		} else {
			usage(2);
		}
	}
	if (model.empty())
		usage(2);
	file_name = model;
	try {
		Model m = read_model(model);
		std::vector<Section> secs = read_ini(model);
		if (t_end > 0)
			m.t_end = t_end;
		Sim S;
		S.m = &m;
		build(S, secs);
		std::vector<Channel> ch;
		for (auto &o : m.outputs)
			ch.push_back(resolve(S, o.second));
		State st = initial_state(S, acc);
		std::unique_ptr<Integrator> ip;
		if (method == "cpodes")
			ip.reset(new CPodesIntegrator(S.sys, CPodes::BDF,
			    CPodes::Newton));
		else
			ip.reset(new RungeKuttaMersonIntegrator(S.sys));
		Integrator &integ = *ip;
		integ.setAccuracy(acc);
		integ.setConstraintTolerance(CONSTRAINT_TOL);
		integ.setAllowInterpolation(false);
		integ.setProjectInterpolatedStates(false);
		integ.initialize(st);
		std::ostringstream os;
		os.precision(17);
		os << "# program = simbody_model (Simbody)\n# integrator = " <<
		    integ.getMethodName() << "\n";
		os << "# accuracy = " << acc << "\nt";
		for (auto &o : m.outputs)
			os << "," << o.first;
		os << "\n";
		long n = std::lround(m.t_end / m.dt_out);
		for (long k = 0; k <= n; k++) {
			double t = k == n ? m.t_end : k * m.dt_out;
			if (k > 0) {
				Integrator::SuccessfulStepStatus r;
				do
					r = integ.stepTo(t);
				while (integ.getTime() < t && r !=
				    Integrator::EndOfSimulation);
				if (integ.getTime() < t)
					throw Fail("Simbody stopped at t = " +
					    std::to_string(integ.getTime()));
			}
			const State &s = integ.getState();
			S.sys.realize(s, Stage::Acceleration);
			os << std::setprecision(12) << t << std::setprecision(17);
			for (const Channel &c : ch)
				os << "," << value(S, s, c);
			os << "\n";
		}
		os << "# steps = " << integ.getNumStepsTaken() << "\n";
		if (out.empty()) {
			std::fputs(os.str().c_str(), stdout);
			if (std::fflush(stdout) != 0)
				throw Fail("write error");
		} else {
			std::string tmp = out + ".tmp";
			std::ofstream f(tmp);
			f << os.str();
			f.close();
			if (!f || std::rename(tmp.c_str(), out.c_str()) != 0) {
				std::remove(tmp.c_str());
				throw Fail(out + ": write error");
			}
		}
	} catch (const std::exception &e) {
		std::fprintf(stderr, "simbody_model: %s\n", e.what());
		return 1;
	}
	return 0;
}
