# mbd-run against an independent peer, Simbody (Debian libsimbody-dev):
# tests/peer/simbody_model.cpp reads the same model file (mbd-model(5))
# and integrates it with Simbody's Runge-Kutta-Merson in joint
# coordinates, where mbd-run integrates absolute coordinates as
# an index-2 DAE with BDF (IDA).  Compared: the pendulum, the double
# pendulum, the slider-crank and Andrews' squeezing mechanism
# (samples/mechanisms), and the HMMWV
# corner (samples/mechanisms/corner.ini: wheel height, spring and shock
# forces, tire load, the four arm bushings' forces) over one road of four
# windows: the settle from the design pose, a 5 cm step, a 2-20 Hz sine
# sweep and a random road.
#
# The bounds.  Both solvers control the local error of each step; the
# global error of a run is that times the growth of errors along the
# solution.  mbd-run runs at the models' own tolerances (rtol 1e-10,
# atol 1e-12 for the three mechanisms; rtol 1e-8, atol 1e-10 for the
# corner), Simbody at relative accuracy 1e-9 (mechanisms) and 1e-7 (the
# corner, whose steps Simbody's explicit method must keep below ~4e-5 s
# for the stability of the bushings' fastest modes anyway, so a tighter
# accuracy buys nothing but time).  The mechanisms are smooth: the two
# agree to ~1e-8 (pendulum over 10 s, slider-crank) and ~1e-9 (double
# pendulum over 3 s, before its chaos amplifies the difference, ~1e-4 at
# 10 s), so 1e-6 bounds them with a margin for the platform.  Joint
# reactions are multipliers that IDA leaves out of its error test, so
# rtol does not bound them: they get bounds of their own, below.  The
# corner is stiff (bushings of 7e7 N/m) and its shock's rate changes at
# zero velocity, a kink both solvers step over; its force differences
# are relative to the channel's largest value in the window (bushing
# forces to the largest bushing force component).  Measured: up to
# 1.2e-6 (the tire load in the sweep: mbd-run's share, as mbd-run at
# rtol 1e-10 moves by as much) and 7.5e-7 (the bushings: Simbody's
# share, as Simbody at 1e-9 moves by as much); with mbd-run at rtol
# 1e-10 and Simbody at 1e-9 (too slow for make check) the two agree to
# 2.5e-8 and 1.8e-8, the wheel height to 1.2e-10 m.  The error growth
# is thus ~100 times the tolerance; the bound is 1e-5, a thousand times
# mbd-run's rtol and a hundred times Simbody's accuracy.  The wheel
# height agrees to 1.2e-8 m, bound 1e-7 m.  Runtime: ~14 s of CPU for
# the peer's corner (26000 steps), ~25 s for the whole test.
. "$RQ_TOP/tests/cli/lib.sh"
M=$TOP/samples/mechanisms
INC=/usr/include/simbody
if ! command -v g++ > /dev/null 2>&1; then
	skip "simbody peer: g++ not installed (apt-get install g++)"
	finish
fi
if [ ! -f "$INC/Simbody.h" ]; then
	skip "simbody peer: libsimbody-dev not installed (apt-get install libsimbody-dev)"
	finish
fi
PEER=$TEST_TMP/simbody_model
if ! g++ -std=c++17 -O2 -I"$INC" -o "$PEER" "$TOP/tests/peer/simbody_model.cpp" \
    -lSimTKsimbody -lSimTKmath -lSimTKcommon 2> build.err; then
	notok "simbody peer: the peer does not build: $(head -c 300 build.err)"
	finish
fi
ok "simbody peer: tests/peer/simbody_model.cpp builds against libsimbody-dev"

# diff A B T0 T1 SCALE COL...: the largest |a - b| over the rows of A
# (the peer) and B (mbd-run) with T0 <= t <= T1, over the columns COL,
# divided by SCALE (a number), or when SCALE is "rel" by the largest |b|
# of these columns in the window.  The rows must share their times.
diff_max() {
	a=$1 b=$2 t0=$3 t1=$4 sc=$5; shift 5
	awk -F, -v t0="$t0" -v t1="$t1" -v sc="$sc" -v cols="$*" '
	    function abs(x) { return x < 0 ? -x : x }
	    FNR == 1 { nf++; hdr = 0 }
	    /^#/ { next }
	    !hdr { hdr = 1; for (i = 1; i <= NF; i++) col[nf, $i] = i; next }
	    nf == 1 { na++; for (i = 1; i <= NF; i++) A[na, i] = $i; next }
	    { nb++; for (i = 1; i <= NF; i++) B[nb, i] = $i }
	    END {
	        if (na != nb) { print "rows " na " != " nb; exit }
	        n = split(cols, c, " "); d = 0; s = 0
	        for (k = 1; k <= n; k++)
	            if (!col[1, c[k]] || !col[2, c[k]]) { print "no column " c[k]; exit }
	        for (r = 1; r <= na; r++) {
	            if (abs(A[r, 1] - B[r, 1]) > 1e-9) { print "t " A[r, 1] " != " B[r, 1]; exit }
	            if (B[r, 1] < t0 - 1e-9 || B[r, 1] > t1 + 1e-9) continue
	            for (k = 1; k <= n; k++) {
	                x = abs(A[r, col[1, c[k]]] - B[r, col[2, c[k]]])
	                if (x > d) d = x
	                y = abs(B[r, col[2, c[k]]]); if (y > s) s = y
	            }
	        }
	        if (sc == "rel") sc = s
	        printf "%.3g\n", d / sc
	    }' "$a" "$b"
}
# le A B: A <= B, both numbers (a message in A fails)
le() {
	awk -v a="$1" -v b="$2" 'BEGIN {
	    num = "^[-+]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][-+]?[0-9]+)?$"
	    exit !(a ~ num && b ~ num && a + 0 <= b + 0) }'
}
# within DESCRIPTION VALUE BOUND
within() { check "$1: $2 <= $3" le "$2" "$3"; }

# --- the pendulum chain and the slider-crank ----------------------------
for m in pendulum double_pendulum slider_crank; do
	T=
	[ $m = double_pendulum ] && T="-t 3"
	if ! mbd-run -m "$M/$m.ini" $T -o mb-$m.csv 2> err ||
	    ! "$PEER" "$M/$m.ini" $T -o sb-$m.csv 2>> err; then
		notok "simbody peer: $m runs on both ($(head -c 300 err))"
		continue
	fi
	case $m in
	pendulum)
		within "pendulum, 10 s: hinge angle, |peer - mbd-run| (rad)" \
		    "$(diff_max sb-$m.csv mb-$m.csv 0 10 1 angle)" 1e-6
		within "pendulum, 10 s: bob x, z (m)" \
		    "$(diff_max sb-$m.csv mb-$m.csv 0 10 1 x z)" 1e-6
		within "pendulum, 10 s: ke, pe, energy relative to the largest" \
		    "$(diff_max sb-$m.csv mb-$m.csv 0 10 rel ke pe energy)" 1e-6 ;;
	double_pendulum)
		within "double pendulum, 3 s: theta1, theta2 (rad)" \
		    "$(diff_max sb-$m.csv mb-$m.csv 0 3 1 theta1 theta2)" 1e-6
		within "double pendulum, 3 s: ke, pe, energy relative" \
		    "$(diff_max sb-$m.csv mb-$m.csv 0 3 rel ke pe energy)" 1e-6 ;;
	slider_crank)
		within "slider-crank, 2 turns: slider x (m)" \
		    "$(diff_max sb-$m.csv mb-$m.csv 0 0.4 1 x)" 1e-9
		within "slider-crank: crank angle (rad)" \
		    "$(diff_max sb-$m.csv mb-$m.csv 0 0.4 1 theta)" 1e-9
		# the reactions are multipliers, left out of IDA's error test,
		# so rtol does not bound their error: against Simbody (the same
		# to 1e-12 at accuracy 1e-9 and 1e-12) mbd-run's are off by
		# 4.7e-5 of the largest at the model's rtol 1e-10 and 4.9e-8 at
		# rtol 1e-12
		within "slider-crank: driving torque relative (mbd-run rtol 1e-10)" \
		    "$(diff_max sb-$m.csv mb-$m.csv 0 0.4 rel torque)" 2e-4
		within "slider-crank: rail reaction fy relative (rtol 1e-10)" \
		    "$(diff_max sb-$m.csv mb-$m.csv 0 0.4 rel rail_fy)" 2e-4
		if mbd-run -m "$M/$m.ini" --rtol 1e-12 --atol 1e-14 -o mb-tight.csv &&
		    "$PEER" -a 1e-12 "$M/$m.ini" -o sb-tight.csv; then
			within "slider-crank: torque, fy relative (rtol 1e-12, Simbody 1e-12)" \
			    "$(diff_max sb-tight.csv mb-tight.csv 0 0.4 rel torque rail_fy)" 1e-6
		else
			notok "slider-crank: mbd-run at rtol 1e-12"
		fi ;;
	esac
done

# --- Andrews' squeezing mechanism ----------------------------------------
# Seven bodies, ten revolute joints closing three loops at E (Simbody's
# tree takes seven, the other three are constraints with redundant rows),
# a spring and a motor torque.  Both at tight tolerance, the angles
# against each other over the run and against the Test Set for IVP
# Solvers' reference at t = 0.03 s (as tests/cli/mbd-run.sh), 1e-6 rad.
REF='15.81077119629904 -15.75637105984298 4.082224013073101e-2 -0.5347301163226948 0.5244099658805304 0.5347301163226948 1.048080741042263'
ANG="beta theta gamma phi delta omega epsilon"
if mbd-run -m "$M/andrews.ini" --rtol 1e-11 --atol 1e-11 -o mb-andrews.csv 2> err &&
    "$PEER" -a 1e-10 "$M/andrews.ini" -o sb-andrews.csv 2>> err; then
	within "andrews, 30 ms: the seven angles, |peer - mbd-run| (rad)" \
	    "$(diff_max sb-andrews.csv mb-andrews.csv 0 0.03 1 $ANG)" 1e-6
	e=$(awk -F, -v ref="$REF" '/^#/ || !/^0.03,/ { next }
	    { split(ref, r, " "); m = 0
	      for (i = 2; i <= 8; i++) { d = $i - r[i - 1]; if (d < 0) d = -d; if (d > m) m = d }
	      printf "%.3g\n", m }' sb-andrews.csv)
	within "andrews: the peer's angles at 0.03 s against the test set (rad)" "$e" 1e-6
else
	notok "simbody peer: andrews runs on both ($(head -c 300 err))"
fi

# --- the HMMWV corner ------------------------------------------------------
# The road r(t) (m), knots for pchip: at rest to 0.25 s, a 5 cm step over
# 10 ms, a sweep from 0.45 to 0.85 s of 2 cm about 5 cm whose frequency
# rises linearly from 2 to 20 Hz (50 ms fade in and out, knots every
# 1 ms), then random heights, 5 cm +- 2 cm at 10 ms knots (a 10 cm grid
# at 10 m/s), to 1.15 s.
awk 'BEGIN {
	srand(15); print "t,r"
	print "0,0"; print "0.25,0"; print "0.26,0.05"
	T = 0.4; f0 = 2; f1 = 20; pi = 3.141592653589793
	for (k = 0; k <= 400; k++) {
		tau = k / 1000; a = 0.02
		if (tau < 0.05) a *= tau / 0.05
		if (tau > T - 0.05) a *= (T - tau) / 0.05
		printf "%.3f,%.12g\n", 0.45 + tau,
		    0.05 + a * sin(2 * pi * (f0 * tau + (f1 - f0) * tau * tau / (2 * T)))
	}
	for (k = 1; k <= 30; k++)
		printf "%.2f,%.12g\n", 0.85 + k / 100, 0.05 + 0.04 * (rand() - 0.5)
}' > road.csv
awk '/^\[curve road\]/ { print; print "file = road.csv"; print "xcol = t"
	 print "ycol = r"; print "interp = pchip"; skip = 1; next }
     /^\[/ { skip = 0 }
     skip { next }
     /^t_end/ { print "t_end = 1.15"; next }
     { print }' "$M/corner.ini" > corner.ini
# the bounds (see the top): 1e-5 of the largest force, 1e-7 m
ACC_CORNER=1e-7 TOL_F=1e-5 TOL_Z=1e-7
if ! mbd-run -m corner.ini -o mb-corner.csv 2> err ||
    ! "$PEER" -a $ACC_CORNER corner.ini -o sb-corner.csv 2>> err; then
	notok "simbody peer: the corner runs on both ($(head -c 300 err))"
	finish
fi
within "corner: the prescribed road r(t), |peer - mbd-run| (m)" \
    "$(diff_max sb-corner.csv mb-corner.csv 0 1.15 1 road)" 1e-9
BUSH="lca_front_fx lca_front_fy lca_front_fz lca_rear_fx lca_rear_fy lca_rear_fz uca_front_fx uca_front_fy uca_front_fz uca_rear_fx uca_rear_fy uca_rear_fz"
for w in "settle 0 0.25" "step 0.25 0.45" "sweep 0.45 0.85" "random 0.85 1.15"; do
	set -- $w
	within "corner, $1 ($2-$3 s): wheel height (m)" \
	    "$(diff_max sb-corner.csv mb-corner.csv $2 $3 1 wheel_z)" $TOL_Z
	for ch in spring_f shock_f tire_fz; do
			within "corner, $1: $ch relative" \
		    "$(diff_max sb-corner.csv mb-corner.csv $2 $3 rel $ch)" $TOL_F
	done
	within "corner, $1: the four bushings' forces relative to the largest" \
	    "$(diff_max sb-corner.csv mb-corner.csv $2 $3 rel $BUSH)" $TOL_F
done
finish
