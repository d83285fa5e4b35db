# mbd-run end to end: the validation runs against published and
# closed-form references (Andrews' squeezing mechanism against the Test
# Set for IVP Solvers, pendulum energy and period, double pendulum
# energy, slider-crank kinematics, an elastic pendulum), constraint
# violations, KLU = dense = coloured FD, joint reactions, output
# selection and metadata, determinism, and the failure paths: bad usage
# (2), bad models and solver failures (1) with no partial -o file,
# /dev/full.
. "$RQ_TOP/tests/cli/lib.sh"
M=$TOP/samples/mechanisms

# num FILE COLUMN ROW: a value by column name from a data row (1-based
# among data rows; -1 the last)
num() {
	awk -F, -v col="$2" -v row="$3" '
	    /^#/ { next }
	    !h { for (i = 1; i <= NF; i++) if ($i == col) c = i; h = 1; next }
	    { n++; v[n] = $c }
	    END { if (row < 0) row = n + 1 + row; print v[row] }' "$1"
}
meta() { sed -n "s/^# $2 = //p" "$1"; }
# le A B: A <= B as numbers
le() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 <= b + 0) }'; }

# --- Andrews' squeezing mechanism --------------------------------------
# Reference at t = 0.03 s: Test Set for IVP Solvers (Mazzia & Magherini),
# problem "andrews"; tolerance 1e-6 absolute.
REF='15.81077119629904 -15.75637105984298 4.082224013073101e-2 -0.5347301163226948 0.5244099658805304 0.5347301163226948 1.048080741042263'
andrews_err() { # FILE: max |value - reference| over the 7 angles at t = 0.03
	awk -F, -v ref="$REF" '
	    /^#/ { next }
	    !h { h = 1; split(ref, r, " "); next }
	    { last = $0 }
	    END { n = split(last, v, ","); if (v[1] != 0.03) { print "t=" v[1]; exit }
	          m = 0; for (i = 2; i <= 8; i++) { d = v[i] - r[i - 1]; if (d < 0) d = -d; if (d > m) m = d }
	          printf "%.3g\n", m }' "$1"
}
for ls in klu dense; do
	mbd-run -m "$M/andrews.ini" --rtol 1e-11 --atol 1e-11 --linsol $ls -o a-$ls.csv
	e=$(andrews_err a-$ls.csv)
	check "andrews ($ls): the 7 angles at t = 0.03 match the test set to 1e-6 (max error $e)" le "$e" 1e-6
	check "andrews ($ls): |Phi| < 1e-8 throughout ($(meta a-$ls.csv max_constraint_violation))" \
	    le "$(meta a-$ls.csv max_constraint_violation)" 1e-8
	check "andrews ($ls): |Phi_x v| < 1e-8 throughout ($(meta a-$ls.csv max_velocity_violation))" \
	    le "$(meta a-$ls.csv max_velocity_violation)" 1e-8
done
check "andrews: header t,beta,theta,gamma,phi,delta,omega,epsilon" \
    grep -qx 't,beta,theta,gamma,phi,delta,omega,epsilon' a-klu.csv
check "andrews: 31 rows at dt_out = 1 ms" test "$(grep -vc '^#' a-klu.csv)" -eq 32
check "andrews: 9 redundant constraint rows left out, 1 degree of freedom" \
    test "$(meta a-klu.csv redundant_constraints)/$(meta a-klu.csv dof)" = 9/1
check "andrews: beta unwrapped past 2 pi (15.8 rad after 2.5 turns)" \
    le 15 "$(num a-klu.csv beta -1)"
mbd-run -m "$M/andrews.ini" --rtol 1e-10 --atol 1e-10 --jacobian fd -o a-fd.csv
e=$(andrews_err a-fd.csv)
check "andrews (coloured FD Jacobian): matches the test set to 1e-6 ($e)" le "$e" 1e-6
check "andrews (coloured FD): |Phi|, |Phi_x v| < 1e-8" sh -c "awk 'BEGIN{exit !($(meta a-fd.csv max_constraint_violation) < 1e-8 && $(meta a-fd.csv max_velocity_violation) < 1e-8)}'"
check "andrews (coloured FD): residual calls for the Jacobian recorded" \
    test "$(meta a-fd.csv fd_residual_evals)" -gt 0
for k in steps residual_evals jacobian_evals linear_setups newton_iterations \
    newton_failures error_test_failures last_order last_step max_velocity_violation; do
	check "andrews: trailing metadata $k" test -n "$(meta a-klu.csv $k)"
done
check "andrews: the metadata after the rows follows the last row" \
    sh -c "tail -n 1 a-klu.csv | grep -q '^# max_velocity_violation = '"
check "no wall time in the output (it would differ between identical runs)" \
    sh -c "! grep -q 'wall' a-klu.csv"

# --- pendulum: energy and period ---------------------------------------
mbd-run -m "$M/pendulum.ini" -o pend.csv
drift=$(awk -F, '/^#/ { next } !h { for (i = 1; i <= NF; i++) if ($i == "energy") c = i; h = 1; next }
    { if (!n++) e0 = $c; d = ($c - e0) / e0; if (d < 0) d = -d; if (d > m) m = d }
    END { printf "%.3g\n", m }' pend.csv)
check "pendulum: energy conserved to 1e-6 relative over 10 s (drift $drift)" le "$drift" 1e-6
check "pendulum: |Phi|, |Phi_x v| < 1e-8" sh -c "awk 'BEGIN{exit !($(meta pend.csv max_constraint_violation) < 1e-8 && $(meta pend.csv max_velocity_violation) < 1e-8)}'"
# small amplitude: 1 mrad; period from the zero crossings of the angle
sed 's/^orientation = z 1.0/orientation = z 0.001/' "$M/pendulum.ini" > small.ini
mbd-run -m small.ini -t 8.1 --dt-out 0.001 -c t,angle -o small.csv
T=$(awk -F, '/^#/ || /^t/ { next }
    { if (n && p > 0 && $2 <= 0) { tc = tp + (t0 = p / (p - $2)) * ($1 - tp); if (!first) first = tc; last = tc; k++ }
      n = 1; p = $2; tp = $1 }
    END { printf "%.12g\n", (last - first) / (k - 1) }' small.csv)
# 2 pi sqrt(L/g), L = 1 m (+ I/(m L) = 1e-9 for the bob's own inertia)
rel=$(awk -v T="$T" 'BEGIN { T0 = 2 * 3.141592653589793 * sqrt(1 / 9.81); d = (T - T0) / T0; if (d < 0) d = -d; printf "%.3g\n", d }')
check "pendulum: small-amplitude period $T s = 2 pi sqrt(L/g) to 1e-5 (rel $rel)" le "$rel" 1e-5
# at rest: the hinge carries the weight; the reaction on the ground's
# marker (x = ground x, y = ground z, z = ground -y) is the bob's pull
sed 's/^orientation = z 1.0/orientation = z 0/' "$M/pendulum.ini" > rest.ini
mbd-run -m rest.ini -t 0.1 -c 'hinge.f?' -o rest.csv
check "pendulum at rest: hinge reaction fy = -m g = -9.81 N in the marker's axes" \
    sh -c "awk -F, '/^#/||/^t/{next}{d=\$3+9.81; if(d<0)d=-d; if(d>m)m=d; e=\$2<0?-\$2:\$2; if(e>m)m=e}END{exit !(m<1e-9)}' rest.csv"

# --- double pendulum: energy -------------------------------------------
mbd-run -m "$M/double_pendulum.ini" -o dp.csv
drift=$(awk -F, '/^#/ { next } !h { for (i = 1; i <= NF; i++) if ($i == "energy") c = i; h = 1; next }
    { if (!n++) e0 = $c; d = ($c - e0) / e0; if (d < 0) d = -d; if (d > m) m = d }
    END { printf "%.3g\n", m }' dp.csv)
check "double pendulum: energy conserved to 1e-6 relative over 10 s (drift $drift)" le "$drift" 1e-6
check "double pendulum: |Phi|, |Phi_x v| < 1e-8" sh -c "awk 'BEGIN{exit !($(meta dp.csv max_constraint_violation) < 1e-8 && $(meta dp.csv max_velocity_violation) < 1e-8)}'"
check "double pendulum: it really moves (chaotic, elbow past 2 pi)" \
    sh -c "awk -F, '/^#/||/^t/{next}{v=\$3<0?-\$3:\$3; if(v>m)m=v}END{exit !(m>6.3)}' dp.csv"

# --- slider-crank: closed-form kinematics, power balance ---------------
mbd-run -m "$M/slider_crank.ini" -o sc.csv
err=$(awk -F, '/^#/ || /^t/ { next }
    { th = 10 * 3.141592653589793 * $1; s = sin(th)
      x = 0.1 * cos(th) + sqrt(0.09 - 0.01 * s * s); d = $3 - x; if (d < 0) d = -d; if (d > m) m = d
      d = $2 - th; if (d < 0) d = -d; if (d > mt) mt = d }
    END { printf "%.3g %.3g\n", m, mt }' sc.csv)
check "slider-crank: slider x = r cos + sqrt(l^2 - r^2 sin^2) to 1e-8 (max error ${err% *})" le "${err% *}" 1e-8
check "slider-crank: the driven angle reads 10 pi t, unwrapped (${err#* })" le "${err#* }" 1e-8
check "slider-crank: |Phi|, |Phi_x v| < 1e-8" sh -c "awk 'BEGIN{exit !($(meta sc.csv max_constraint_violation) < 1e-8 && $(meta sc.csv max_velocity_violation) < 1e-8)}'"
# the driving torque (minus the reaction on the ground) times the crank
# speed is the rate of change of the mechanism's energy (central
# differences of the energy at 0.2 ms: truncation error 4e-5)
mbd-run -m "$M/slider_crank.ini" -c 'O.tz,energy' --dt-out 0.0002 -o pw.csv
bal=$(awk -F, 'BEGIN { n = 0 } /^#/ || /^t/ { next }
    { t[n] = $1; tz[n] = $2; e[n] = $3; n++ }
    END { for (i = 1; i < n - 1; i++) { dE = (e[i + 1] - e[i - 1]) / (t[i + 1] - t[i - 1]); P = -tz[i] * 10 * 3.141592653589793
          d = dE - P; if (d < 0) d = -d; if (d > m) m = d; if (P > pm) pm = P; if (-P > pm) pm = -P }
          printf "%.3g\n", m / pm }' pw.csv)
check "slider-crank: driving torque x speed = dE/dt (relative $bal)" le "$bal" 1e-4

# velocities and accelerations: slider vx and ax against the derivatives
# of the closed form (by central differences of x(t), h = 1e-5 s; scaled
# by their peaks, 3.2 m/s and 1000 m/s^2)
mbd-run -m "$M/slider_crank.ini" -c 'slider.vx,slider.ax' -o va.csv
err=$(awk -F, 'function x(t,  th, s) { th = 10 * 3.141592653589793 * t; s = sin(th)
        return 0.1 * cos(th) + sqrt(0.09 - 0.01 * s * s) }
    /^#/ || /^t/ { next }
    { h = 1e-5; v = (x($1 + h) - x($1 - h)) / (2 * h); a = (x($1 + h) - 2 * x($1) + x($1 - h)) / (h * h)
      d = ($2 - v) / 3.2; if (d < 0) d = -d; if (d > m) m = d
      d = ($3 - a) / 1000; if (d < 0) d = -d; if (d > ma) ma = d }
    END { printf "%.3g %.3g\n", m, ma }' va.csv)
check "slider-crank: slider.vx = dx/dt (relative to its peak: ${err% *})" le "${err% *}" 1e-7
check "slider-crank: slider.ax = d2x/dt2 (relative to its peak: ${err#* })" le "${err#* }" 1e-5
# marker outputs: the crank pin K1.P at rr (cos beta, sin beta)
mbd-run -m "$M/andrews.ini" -t 0.01 -c 'O.angle,K1.P.x,K1.P.y' -o mk.csv
check "andrews: marker K1.P at rr (cos beta, sin beta)" sh -c "awk -F, '/^#/||/^t/{next}
    {d=\$3-0.007*cos(\$2); if(d<0)d=-d; if(d>m)m=d; d=\$4-0.007*sin(\$2); if(d<0)d=-d; if(d>m)m=d} END{exit !(m<1e-12)}' mk.csv"

# a body resting on a bushing at its static deflection: the bushing's
# force on the body carries its weight, reported in a ground marker
# turned 90 degrees about x (so the ground's z is the marker's y)
printf '%s\n' '[model]' 'gravity = 0 0 -9.81' '[solver]' 't_end = 0.5' \
    'dt_out = 0.05' 'rtol = 1e-9' 'atol = 1e-12' '[ground]' \
    'marker.seat = 0 0 0' 'marker.view = 0 0 0 xdeg 90' '[body box]' \
    'mass = 2' 'inertia = 0.02 0.02 0.02' 'position = 0 0 -0.00981' \
    'marker.foot = 0 0 0' '[force mount]' 'type = bushing' 'i = box.foot' \
    'j = ground.seat' 'report = ground.view' \
    'stiffness = 1000 1000 2000 50 50 50' 'damping = 10 10 10 0.1 0.1 0.1' \
    > seat.ini
mbd-run -m seat.ini -c 'mount.f?,mount.dz,box.z' -o br.csv
check "bushing: the force on the body, in the report marker's axes, is (0, m g, 0) at rest" \
    sh -c "awk -F, '/^#/||/^t/{next}{d=\$3-19.62; if(d<0)d=-d; e=\$2<0?-\$2:\$2; f=\$4<0?-\$4:\$4; if(d>m)m=d; if(e>m)m=e; if(f>m)m=f}END{exit !(m<1e-9)}' br.csv"
check "bushing: deflection dz = -m g / k and the body stays put" \
    sh -c "awk -F, '/^#/||/^t/{next}{d=\$5+0.00981; if(d<0)d=-d; e=\$6+0.00981; if(e<0)e=-e; if(d>m)m=d; if(e>m)m=e}END{exit !(m<1e-12)}' br.csv"

# a load tabulated in time: a free 2 kg body pushed along x by a force
# that ramps 0 -> 4 N over 1 s and back to 0 at 2 s:
# v = int F dt / m = t^2 for t < 1, 1 + 2 (t - 1) - (t - 1)^2 after
printf '%s\n' '[solver]' 't_end = 2' 'dt_out = 0.1' 'rtol = 1e-10' \
    'atol = 1e-12' '[curve ramp]' 'x = 0 1 2' 'y = 0 4 0' '[body puck]' \
    'mass = 2' 'inertia = 0.1 0.1 0.1' 'marker.c = 0 0 0' '[force shove]' \
    'type = force' 'i = puck.c' 'x = curve ramp' > push.ini
mbd-run -m push.ini -c 'puck.vx' -o push.csv
check "a force tabulated in time: v(t) = int F dt / m" \
    sh -c "awk -F, '/^#/||/^t/{next}{t=\$1; v=t<=1?t*t:1+2*(t-1)-(t-1)*(t-1); d=\$2-v; if(d<0)d=-d; if(d>m)m=d}END{exit !(m<1e-8)}' push.csv"

# --- an elastic pendulum on a spring and a bushing: energy -------------
cat > elastic.ini <<'EOF'
[model]
gravity = 0 0 -9.81
[solver]
t_end = 3
dt_out = 0.01
rtol = 1e-10
atol = 1e-12
[ground]
marker.top = 0 0 0
marker.side = 0.5 0 -0.6
[curve stop]
x = -0.5 0 0.1 0.5
y = -500 0 30 900
interp = pchip
[body mass]
mass = 2
inertia = 0.01 0.02 0.03
position = 0.3 0.1 -1.1
velocity = 0.2 -0.4 0.1
angular_velocity = 1 -2 3
marker.hook = 0 0 0.05
marker.b = 0.05 0 0
[force rope]
type = spring
i = ground.top
j = mass.hook
stiffness = 200
length = 1
[force mount]
type = bushing
i = mass.b
j = ground.side
k.x = 50
k.y = curve stop
k.z = 80
EOF
mbd-run -m elastic.ini -o el.csv
drift=$(awk -F, '/^#/ { next } !h { for (i = 1; i <= NF; i++) if ($i == "energy") c = i; h = 1; next }
    { if (!n++) e0 = $c; d = ($c - e0) / e0; if (d < 0) d = -d; if (d > m) m = d }
    END { printf "%.3g\n", m }' el.csv)
check "free body on a spring and a tabulated bushing: energy conserved to 1e-6 ($drift)" le "$drift" 1e-6

# --- channels, metadata, determinism -----------------------------------
mbd-run -m "$M/andrews.ini" -t 0.005 -c 'K1.*,spring.f' -o sel.csv
check "-c patterns select K1.* (19 body and 2 x 3 marker channels) and spring.f" \
    test "$(grep -v '^#' sel.csv | head -n 1 | tr ',' '\n' | wc -l)" -eq 27
check "-t and --dt-out: 6 rows to t = 0.005" test "$(grep -vc '^#' sel.csv)" -eq 7
mbd-run -m "$M/andrews.ini" -t 0.005 > run1.csv
mbd-run -v -m "$M/andrews.ini" -t 0.005 > run2.csv 2> run2.err
check "two runs (one with -v): the same bytes" cmp -s run1.csv run2.csv
check "-v: the wall time on standard error, in the last line" \
    sh -c "tail -n 1 run2.err | grep -q '^mbd-run: done: .*, wall [0-9.]* s\$'"
check "metadata: program, model, CRC-32, formulation" sh -c \
    "grep -q '^# program = mbd-run ' run1.csv && grep -q '^# model_crc32 = [0-9a-f]\{8\}$' run1.csv && grep -q '^# formulation = GGL' run1.csv"

# --- failures ------------------------------------------------------------
expect 2 '-m MODEL is required' "no -m" mbd-run
expect 2 "-t: expected a positive" "-t 0" mbd-run -m "$M/andrews.ini" -t 0
expect 2 "--rtol: expected a positive" "--rtol x" mbd-run -m "$M/andrews.ini" --rtol x
expect 2 "--linsol: expected klu or dense" "--linsol lapack" mbd-run -m "$M/andrews.ini" --linsol lapack
expect 2 "no channel matches 'nope\*'" "-c matching nothing" mbd-run -m "$M/andrews.ini" -c 'nope*'
expect 2 'unrecognized|invalid option' "unknown option" mbd-run --bogus
check "--help shows the synopsis" sh -c "mbd-run --help | grep -q '^usage: mbd-run -m MODEL'"
check "--version" sh -c "mbd-run --version | grep -q '^mbd-run (roaduq) '"
expect 1 'nosuch.ini: No such file' "a missing model" mbd-run -m nosuch.ini
# a tether from the ground far out to the crank: no pose satisfies it
sed 's/^\[joint E6\]/[joint tie]\ntype = distance\ni = ground.C\nj = K1.O\nlength = 5\n\n[joint E6]/' "$M/andrews.ini" > tied.ini
expect 1 "does not assemble: .*joint 'tie'" "a model that cannot assemble names the joint" \
    mbd-run -m tied.ini
sed 's/^type = revolute/type = revolut/' "$M/andrews.ini" > typo.ini
expect 1 "typo.ini:[0-9]+: \[joint O\] key 'type': unknown joint type 'revolut'" \
    "a model error names file, line, section and key" mbd-run -m typo.ini
# a slider-crank whose rod (0.05 m) is shorter than the crank (0.1 m):
# past 30 degrees the mechanism cannot close, and IDA fails
sed -e 's/^marker.B = 0.3 0 0/marker.B = 0.05 0 0/' -e 's/^position = 0.4 0 0/position = 0.15 0 0/' \
    "$M/slider_crank.ini" > locked.ini
echo precious > out.csv
expect 1 'IDA failed at t = 0\.0[0-9]+ s: IDA_' "a mechanism that locks up: IDA's reason and the time" \
    mbd-run -m locked.ini -o out.csv
check "the failed run left the existing -o file untouched" grep -qx precious out.csv
check "the failed run left no temporary file" sh -c "! ls .out.csv.tmp* 2>/dev/null | grep -q ."
if [ -w /dev/full ]; then
	expect 1 'write error' "/dev/full" mbd-run -m "$M/andrews.ini" -t 0.002 -o /dev/full
else
	skip "/dev/full absent"
fi
(mbd-run -m "$M/pendulum.ini" -t 5; echo $? > pipe.st) | head -n 1 > /dev/null
check "a closed pipe ends the run quietly with status 0" test "$(cat pipe.st)" = 0
finish
