# mbd-run -V: the full vehicle (samples/vehicles/hmmwv.ini) end to end.
#   - static equilibrium on a flat road (the statics solve, the default):
#     the four tire loads sum to the weight (0.1 %), left = right (1e-9),
#     the front/rear split is the moment balance about the contact points
#     (0.1 %); the estimated start pose is within stated bounds of it;
#   - the statics against a long, tight settle on a road of four
#     plateaus (the chassis pitched and rolled): tire loads and LCA
#     bushing loads equal to 1e-6; the statics takes few Newton
#     iterations; a bad run.equilibrium is refused;
#   - a laterally symmetric road gives mirror-identical left/right
#     channels;
#   - flat road at constant speed: after the settle the chassis vertical
#     acceleration and the bushing loads hold still (stated bounds), the
#     speed is held; from the statics the start transient (rolling
#     resistance and drive torque set in) has died out to 1 % by 0.6 s;
#   - the shock's force follows its rounded force-velocity curve (the
#     rates) and its map (Chrono's, hmmwv.ini: the midstroke and bump
#     rates by hand on the plateaus, between them in the ramp); a map
#     constant in the length gives the run of the rates it equals; the
#     statics, the weight and the symmetry above are the map's;
#   - a half-sine cleat: the enveloping tire's effective height rises over
#     a length of the order of the contact patch, the point tire's over
#     the cleat's; the peak load lies in a band around the quasi-static
#     estimate; the response does not depend on the output step;
#   - convergence: halving the tolerances changes the LCA bushing loads
#     by < 1 % RMS, a 100x tighter run by < 1 %; the coloured FD Jacobian
#     gives the analytic one's loads;
#   - failure paths: bad keys (file:line:key), bad --set, bad usage, a bad
#     road, no partial -o file, malformed shock maps (file:line:key).
. "$RQ_TOP/tests/cli/lib.sh"
V=$TOP/samples/vehicles/hmmwv.ini
command -v python3 > /dev/null || { skip "python3 not installed"; finish; }

# py SCRIPT: runs python (standard library only) with a CSV reader
# rd(FILE) -> dict of columns (class A: elementwise arithmetic, max, ptp)
# and meta(FILE, KEY); prints what the script prints
cat > h.py <<'PY'
import sys, math
class A(list):
    def _op(s, o, f):
        return A(f(a, b) for a, b in zip(s, o if isinstance(o, list) else [o] * len(s)))
    def __sub__(s, o): return s._op(o, lambda a, b: a - b)
    def __add__(s, o): return s._op(o, lambda a, b: a + b)
    def __rmul__(s, o): return s._op(o, lambda a, b: a * b)
    def __gt__(s, o): return s._op(o, lambda a, b: a > b)
    def __abs__(s): return A(abs(a) for a in s)
    def __getitem__(s, i):
        if isinstance(i, slice): return A(list.__getitem__(s, i))
        if isinstance(i, list): return A(a for a, m in zip(s, i) if m)
        return list.__getitem__(s, i)
    def max(s): return max(s)
    def min(s): return min(s)
def ptp(a): return max(a) - min(a)
def rms(a): return math.sqrt(sum(x * x for x in a) / len(a))
def rd(f):
    rows = [l for l in open(f) if not l.startswith('#')]
    h = rows[0].strip().split(',')
    a = [[float(x) for x in l.split(',')] for l in rows[1:]]
    return {k: A(r[i] for r in a) for i, k in enumerate(h)}
def write_grid(name, x, y, zf):
    """an x,y,z CSV grid of float32-exact heights zf(x, y)"""
    import struct
    f32 = lambda v: struct.unpack('f', struct.pack('f', v))[0]
    with open(name, 'w') as f:
        f.write('x,y,z\n')
        for xi in x:
            for yi in y:
                f.write('%r,%r,%r\n' % (xi, yi, f32(zf(xi, yi))))
def meta(f, k):
    for l in open(f):
        if l.startswith('# ' + k + ' = '):
            return l.split(' = ', 1)[1].strip()
PY
py() { python3 -c "exec(open('h.py').read()); $1"; }

BODIES=chassis.x,rack.x
for c in fl fr rl rr; do
	for b in uca lca upright wheel belt; do BODIES=$BODIES,${c}_$b.x; done
done

# --- static equilibrium on a flat road -----------------------------------
mbd-run -V "$V" --flat --speed 0 -t 0.2 --dt-out 0.1 \
    -c "*_tire_fz,*_tire_cpx,*_spring_length,cg_z,$BODIES" -o st.csv
r=$(py "
d = rd('st.csv'); m = float(meta('st.csv', 'total_mass')); W = m * 9.81
fz = [d[c + '_tire_fz'][-1] for c in ('fl', 'fr', 'rl', 'rr')]
print('%.3g' % abs(sum(fz) / W - 1))")
check "static: the four tire loads sum to the weight within 0.1 % ($r)" \
    py "exit(0 if $r < 1e-3 else 1)"
r=$(py "
d = rd('st.csv')
print('%.3g' % max(abs(d['fl_tire_fz'][-1] / d['fr_tire_fz'][-1] - 1),
                   abs(d['rl_tire_fz'][-1] / d['rr_tire_fz'][-1] - 1)))")
check "static: left and right loads equal to 1e-9 ($r)" py "exit(0 if $r < 1e-9 else 1)"
# moment balance about the rear contact line: F_front (x_f - x_r) = W (x_G - x_r)
r=$(py "
d = rd('st.csv'); m = float(meta('st.csv', 'total_mass')); W = m * 9.81
masses = {}
for l in open('$V'):
    pass
Ff = d['fl_tire_fz'][-1] + d['fr_tire_fz'][-1]
Fr = d['rl_tire_fz'][-1] + d['rr_tire_fz'][-1]
xf = 0.5 * (d['fl_tire_cpx'][-1] + d['fr_tire_cpx'][-1])
xr = 0.5 * (d['rl_tire_cpx'][-1] + d['rr_tire_cpx'][-1])
# the CG from the loads' own balance must match the mass-weighted body
# positions: the engine's body masses are in the metadata-free way the
# vehicle file gives them, so take them from the file
import re
txt = open('$V').read()
def val(sec, key):
    s = txt.split('[' + sec + ']')[1].split('\n[')[0]
    return float(re.search('^' + re.escape(key) + r' = (\S+)', s, re.M).group(1))
mass = {'chassis': val('chassis', 'mass'), 'rack': val('steering', 'rack.mass')}
for c in ('fl', 'fr', 'rl', 'rr'):
    ax = 'front' if c[0] == 'f' else 'rear'
    mass[c + '_uca'] = val(ax, 'uca.mass'); mass[c + '_lca'] = val(ax, 'lca.mass')
    mass[c + '_upright'] = val(ax, 'upright.mass')
    mass[c + '_wheel'] = val(ax, 'spindle.mass') + val(ax, 'wheel.mass')
    mass[c + '_belt'] = val(ax, 'belt.mass')
M = sum(mass.values())
xG = sum(mass[b] * d[b + '.x'][-1] for b in mass) / M
print('%.3g %.3g' % (abs(Ff * (xf - xr) / (M * 9.81 * (xG - xr)) - 1), abs(M / m - 1)))")
check "static: front/rear split = moment balance about the contacts within 0.1 % ($r)" \
    py "exit(0 if ${r% *} < 1e-3 and ${r#* } < 1e-12 else 1)"

# the start pose is an estimate of the static one (the design pose is
# 50 mm of spring and 100 mm of chassis height away from it)
mbd-run -V "$V" --flat --speed 0 --set run.equilibrium=settle \
    --set run.settle=0 -t 0.001 -c "*_spring_length,cg_z" -o start.csv
r=$(py "
a = rd('start.csv'); b = rd('st.csv')
print('%.3g %.3g' % (max(abs(a[c + '_spring_length'][0] - b[c + '_spring_length'][-1])
    for c in ('fl', 'fr', 'rl', 'rr')), abs(a['cg_z'][0] - b['cg_z'][-1])))")
set -- $r
check "start pose: spring lengths within 5 mm of the settled ones ($1 m)" py "exit(0 if $1 < 5e-3 else 1)"
check "start pose: chassis height within 3 mm of the settled one ($2 m)" py "exit(0 if $2 < 3e-3 else 1)"

# --- the statics against a settle ------------------------------------------
# four plateaus, one under each wheel (FL 30, FR 10, RL 0, RR 20 mm), the
# steps between the axles and on the centre line: at rest the contact
# patches are level, so an exact equilibrium exists with no tread
# forces.  The settle's reference: 8 s at rtol 1e-8, the steering loop
# off (else the chassis' drift in yaw while it settles steers the
# wheels) and a viscous tread (v_low 20 m/s: no tread preload from the
# suspension's scrub survives the settle); neither changes the statics.
py "
write_grid('plat.csv', [-3 + 0.05 * i for i in range(121)], [-1.5 + 0.05 * j for j in range(61)],
    lambda xi, yi: (0.03 if yi > 0 else 0.01) if xi > 0 else (0.0 if yi > 0 else 0.02))
"
road-to-rgr -o plat.rgrd plat.csv
X="--set driver.ky=0 --set driver.kpsi=0 --set tire.v_low=20"
mbd-run -V "$V" -r plat.rgrd --start 1.689 --speed 0 -t 0.001 $X \
    -c '*_tire_fz,*_lca_*_f?,pitch,roll' -o plat-statics.csv
mbd-run -V "$V" -r plat.rgrd --start 1.689 --speed 0 -t 0.001 $X \
    --set run.equilibrium=settle --set run.settle=8 --set run.settle_rtol=1e-8 \
    --set run.settle_atol=1e-10 -c '*_tire_fz,*_lca_*_f?,pitch,roll' -o plat-settle.csv
r=$(py "
a = rd('plat-statics.csv'); b = rd('plat-settle.csv')
t = max(abs(a[k][0] / b[k][0] - 1) for k in a if k.endswith('_tire_fz'))
l = max(abs(a[k][0] - b[k][0]) for k in a if '_lca_' in k) / max(abs(b[k][0]) for k in b if '_lca_' in k)
print('%.3g %.3g %.3g %.3g %s' % (t, l, abs(a['pitch'][0]), abs(a['roll'][0]),
    meta('plat-statics.csv', 'statics_iterations')))")
set -- $r
check "statics = settle: the tire loads to 1e-6 relative ($1), pitched and rolled ($3, $4 rad)" \
    py "exit(0 if $1 < 1e-6 and $3 > 1e-3 and $4 > 1e-3 else 1)"
check "statics = settle: the LCA bushing loads to 1e-6 of the largest ($2)" py "exit(0 if $2 < 1e-6 else 1)"
check "statics: $5 Newton iterations (<= 8)" py "exit(0 if 0 < $5 <= 8 else 1)"
check "metadata: equilibrium = statics by default, settle on request" sh -c \
    "grep -q '^# equilibrium = statics' plat-statics.csv && grep -q '^# equilibrium = settle' plat-settle.csv"
# the measured Belgian block from its first row: the estimated pose is far
# from static on the blocks (full Newton steps diverged; the step is
# capped and halved)
road-to-rgr -R 730/734/-1.2/1.2 -o bbr.rgrd "$BB" 2> /dev/null
mbd-run -V "$V" -r bbr.rgrd --speed 5 -t 0.01 -c '*_tire_fz' -o bbr.csv
r=$(py "
d = rd('bbr.csv'); m = float(meta('bbr.csv', 'total_mass'))
print('%s %s' % (meta('bbr.csv', 'statics_residual'), meta('bbr.csv', 'statics_iterations')))")
set -- $r
check "statics on the measured Belgian block: residual $1 of the weight in $2 iterations" \
    py "exit(0 if $1 < 1e-8 and $2 <= 40 else 1)"
# two rough OU posterior roads of the block (tests/data/NOTICE) on which
# two capped Newton steps undid each other for ever (0.53 <-> 0.80 of the
# weight): the statics converges, no settle
for i in 8 51; do
	mbd-run -V "$V" -r "$TOP/tests/data/statics-ou$i.rgrd" --start 730 \
	    --speed 10 -t 0.01 -c '*_tire_fz' -o ou$i.csv 2> ou$i.err
	r=$(py "print('%s %s' % (meta('ou$i.csv', 'statics_residual'),
    meta('ou$i.csv', 'statics_iterations')))")
	set -- $r
	check "statics on rough OU road $i: residual $1 of the weight in $2 iterations, no settle" \
	    sh -c "! grep -q statics_failed ou$i.csv && ! grep -q . ou$i.err &&
	    python3 -c 'exit(0 if $1 < 1e-8 and $2 <= 20 else 1)'"
done
expect 1 "run.equilibrium.*statics or settle" "a bad run.equilibrium" \
    mbd-run -V "$V" --flat -t 0.1 --set run.equilibrium=relax

# --- flat road, constant speed ------------------------------------------
mbd-run -V "$V" --flat --speed 10 -t 1 --dt-out 0.005 --set run.equilibrium=settle \
    -c 'cg_vx,cg_az,cg_y,yaw,fl_lca_front_fz,rl_lca_rear_fz,fl_tire_fz' -o fl.csv
r=$(py "
d = rd('fl.csv')
print('%.3g %.3g %.3g %.3g' % (abs(d['cg_az']).max(),
    max(ptp(d['fl_lca_front_fz']) / abs(d['fl_lca_front_fz']).max(),
        ptp(d['rl_lca_rear_fz']) / abs(d['rl_lca_rear_fz']).max()),
    abs(d['cg_vx'] - 10).max(), abs(d['cg_y']).max()))")
set -- $r
check "flat road, 10 m/s: |cg_az| < 0.05 m/s^2 after the settle ($1)" py "exit(0 if $1 < 0.05 else 1)"
check "flat road, 10 m/s: LCA bushing vertical loads vary by < 1 % ($2)" py "exit(0 if $2 < 0.01 else 1)"
check "flat road: the speed is held within 0.1 m/s ($3)" py "exit(0 if $3 < 0.1 else 1)"
check "flat road: the path is held within 1 mm ($4)" py "exit(0 if $4 < 1e-3 else 1)"
mbd-run -V "$V" --flat --speed 10 -t 1 --dt-out 0.005 \
    -c 'cg_vx,cg_az,cg_y,yaw,fl_lca_front_fz,rl_lca_rear_fz,fl_tire_fz' -o fl-statics.csv
r=$(py "
a = rd('fl-statics.csv'); b = rd('fl.csv'); late = a['t'] > 0.6
print('%.3g' % max(abs(a[k][late] - b[k][late]).max() / abs(b[k]).max()
    for k in ('fl_lca_front_fz', 'rl_lca_rear_fz', 'fl_tire_fz')))")
check "flat road from the statics: loads within 1 % of the settled ones after 0.6 s ($r)" \
    py "exit(0 if $r < 0.01 else 1)"

# --- roads made here: x,y,z CSV grids through road-to-rgr ------------------
# a laterally symmetric road: bumps and a cross-slope pattern even in y,
# from x = -4 so that the rear tires are on it at --start 0
py "
write_grid('sym.csv', [-4 + 0.02 * i for i in range(1001)], [-1.5 + 0.05 * j for j in range(61)],
    lambda xi, yi: 0.02 * math.sin(2 * math.pi * xi / 1.7) * math.cos(2 * math.pi * yi / 2.2)
    + 0.01 * math.sin(2 * math.pi * xi / 0.6 + 1) * (yi * yi))
"
road-to-rgr -o sym.rgrd sym.csv
mbd-run -V "$V" -r sym.rgrd --start 0 -t 1 --dt-out 0.01 -o sym.out.csv \
    -c '*_lca_*_f?,*_uca_*_f?,*_spring_*,*_shock_*,*_tire_*,*_wheel_travel,cg_y,roll,yaw'
r=$(py "
d = rd('sym.out.csv')
worst = 0; n = 0
for k in d:
    for a, b in (('fl_', 'fr_'), ('rl_', 'rr_')):
        if not k.startswith(a):
            continue
        q = b + k[3:]
        # lateral components change sign in the mirror
        lat = k.endswith(('_fy', '_cpy', '_tire_alpha'))
        s = -1 if lat else 1
        if k.endswith('_contact'):
            continue
        scale = max(abs(d[k]).max(), abs(d[q]).max(), 1e-9)
        worst = max(worst, abs(d[k] - s * d[q]).max() / scale); n += 1
print('%.3g %d %.3g' % (worst, n, max(abs(d['cg_y']).max(), abs(d['roll']).max())))")
set -- $r
check "symmetric road: $2 left/right channel pairs mirror-identical (worst relative $1)" \
    py "exit(0 if $1 < 1e-6 and $2 == 52 else 1)"
check "symmetric road: no lateral motion or roll ($3 < 1e-7 m, rad)" py "exit(0 if $3 < 1e-7 else 1)"

# a half-sine cleat 0.05 m high, 0.2 m long, across the road at x = 10
py "
write_grid('cleat.csv', [-2 + 0.01 * i for i in range(1601)], [-1.5 + 0.1 * j for j in range(31)],
    lambda xi, yi: 0.05 * math.sin(math.pi * (xi - 9.9) / 0.2) if 9.9 < xi < 10.1 else 0.0)
"
road-to-rgr -o cleat.rgrd cleat.csv

# the vehicle with the shocks' midstroke rates instead of their maps
# (rates.ini), and with maps constant in the length that equal those
# rates (const.ini)
awk '/^shock.map.length/ { n++; if (n == 1) print "shock.compression = 12521.5641\nshock.rebound = 22460.0083"
	else print "shock.compression = 14535.5219\nshock.rebound = 35025.354"; next }
    /^shock.map/ { next } { print }' "$V" > rates.ini
awk '/^shock.map.length/ { n++; print "shock.map.length = 0.2 0.6\nshock.map.velocity = -1 0 1"
	if (n == 1) print "shock.map.force = -12521.5641 -12521.5641 0 0 22460.0083 22460.0083"
	else print "shock.map.force = -14535.5219 -14535.5219 0 0 35025.354 35025.354"; next }
    /^shock.map/ { next } { print }' "$V" > const.ini
check "rates.ini and const.ini: two rates and one map per axle" sh -c \
    "[ \$(grep -c '^shock.rebound' rates.ini) = 2 ] && [ \$(grep -c '^shock.map' rates.ini) = 0 ] &&
     [ \$(grep -c '^shock.map.force = -1' const.ini) = 2 ] && [ \$(grep -c '^shock.rebound' const.ini) = 0 ]"

# the rates' shock: its corner at zero velocity rounded (mbd-vehicle(5)
# shock.round): its force against the rate of its length (the element's
# own fl_shock.vel at the row's state) follows (cr + cc)/2 v + (cr - cc)/2
# v tanh(v / 0.05) to the curve's tabulation (about 1 N), not the two
# lines (which differ from it by up to 70 N).  The central differences of
# the length (0.2 ms) agree with that rate to 1e-3 m/s: positions and
# velocities are one solution, to Newton's accepted error over a step
# (its coefficient 0.33 times the tolerance, divided by h ~ 0.5 ms: 7.6e-4
# m/s measured; 3.1e-4 at a coefficient of 0.1)
mbd-run -V rates.ini -r sym.rgrd --start 0 -t 0.6 --dt-out 0.0002 \
    -c 'fl_shock_f,fl_shock_length,fl_shock.vel' -o shock-rates.csv
r=$(py "
d = rd('shock-rates.csv'); t, f, L, V = d['t'], d['fl_shock_f'], d['fl_shock_length'], d['fl_shock.vel']
cc, cr, w = 12521.5641, 22460.0083, 0.05
a = b = c = 0; n = 0
for i in range(1, len(t) - 1):
    v = V[i]
    c = max(c, abs((L[i + 1] - L[i - 1]) / (t[i + 1] - t[i - 1]) - v))
    if abs(v) > 0.2:
        continue
    n += 1
    a = max(a, abs(f[i] - (0.5 * (cr + cc) * v + 0.5 * (cr - cc) * v * math.tanh(v / w))))
    b = max(b, abs(f[i] - (cr if v > 0 else cc) * v))
print('%.3g %.3g %d %.3g' % (a, b, n, c))")
set -- $r
check "shock rates: force = the rounded curve within 3 N ($1 N over $3 rows below 0.2 m/s; the two lines: $2 N)" \
    py "exit(0 if $1 < 3 and $2 > 30 and $3 > 100 else 1)"
check "shock rates: the length's central differences = its rate within 1e-3 m/s ($4)" \
    py "exit(0 if $4 < 1e-3 else 1)"

# a map constant in the length is the rate curve it equals: with the
# corners unrounded (shock.round 0: both piecewise linear in the rate)
# and a shock.scale, the two vehicles' runs agree to 1e-9
Z="--set front.shock.round=0 --set rear.shock.round=0 --set front.shock.scale=1.5"
mbd-run -V rates.ini $Z -r sym.rgrd --start 0 -t 0.6 --dt-out 0.002 \
    -c '*_shock_f,*_lca_*_f?,cg_z,pitch,roll' -o eq-rates.csv
mbd-run -V const.ini $Z -r sym.rgrd --start 0 -t 0.6 --dt-out 0.002 \
    -c '*_shock_f,*_lca_*_f?,cg_z,pitch,roll' -o eq-map.csv
r=$(py "
a = rd('eq-rates.csv'); b = rd('eq-map.csv')
print('%.3g %d %.4g' % (max(max(abs(a[k] - b[k])) / max(abs(a[k])) for k in a if k != 't'),
    len(a) - 1, max(abs(a['fl_shock_f']))))")
set -- $r
check "shock map constant in the length = the rates' curve: $2 channels within $1 of their largest (fl shock up to $3 N)" \
    py "exit(0 if $1 < 1e-9 and $2 == 31 and $3 > 500 else 1)"

# the shock's tension map (mbd-vehicle(5) shock.map.*, Chrono's
# HMMWV_DoubleWishboneFront_mapShock.json): its force against the rate of
# its length (central differences at 0.2 ms), on the midstroke plateau
# (12.76-16.48 in) and beyond the rebound bump (> 16.68 in: the front
# shock sits at 16.49 in at rest), below 0.2 m/s, follows the two rates'
# lines with the corner at 0 rounded over +-shock.round (0.05 m/s) by the
# smoothstep: v (cc + (cr - cc) s(v / r)), s(u) = 1/2 + (3u - u^3)/4,
# hand-written here from the rates (lbf s/in x 175.12677); in the ramps
# between the plateaus (pchip in the length, monotone) it lies between
# the two plateaus' forces.  At rtol 1e-6, atol 1e-8: at the defaults
# the velocities' error (to 4e-4 m/s) times the bump rebound rate (60068
# N s/m) reaches 25 N; here the law holds to 1 N
mbd-run -V "$V" -r sym.rgrd --start 0 -t 0.6 --dt-out 0.0002 --rtol 1e-6 \
    --atol 1e-8 -c 'fl_shock_f,fl_shock_length' -o shock.csv
mbd-run -V "$V" -r cleat.rgrd --start 7 -t 0.6 --dt-out 0.0002 --rtol 1e-6 \
    --atol 1e-8 -c 'fl_shock_f,fl_shock_length' -o shock2.csv
r=$(py "
def law(v, cc, cr, w=0.05):
    if v <= -w: return cc * v
    if v >= w: return cr * v
    u = v / w
    return v * (cc + (cr - cc) * (0.5 + (3 * u - u ** 3) / 4))
k = 175.12677
ms, bump = (71.50 * k, 128.25 * k), (33.67 * k, 343.00 * k)
worst = {}; n = {}; lines = 0; ramp = 0; nr = 0
for f in ('shock.csv', 'shock2.csv'):
    d = rd(f); t, F, L = d['t'], d['fl_shock_f'], d['fl_shock_length']
    for i in range(1, len(t) - 1):
        v = (L[i + 1] - L[i - 1]) / (t[i + 1] - t[i - 1])
        if abs(v) > 0.2:
            continue
        if 0.4187 < L[i] < 0.4236:
            a, b = law(v, *ms), law(v, *bump)
            ramp = max(ramp, max(min(a, b) - F[i], F[i] - max(a, b)))
            nr += 1
        zone = 'mid' if 0.3242 < L[i] < 0.4185 else 'bump' if L[i] > 0.4238 else None
        if zone is None:
            continue
        cc, cr = ms if zone == 'mid' else bump
        worst[zone] = max(worst.get(zone, 0), abs(F[i] - law(v, cc, cr)))
        n[zone] = n.get(zone, 0) + 1
        lines = max(lines, abs(F[i] - (cr if v > 0 else cc) * v))
print('%.3g %d %.3g %d %.3g %.3g %d' % (worst.get('mid', 1e9), n.get('mid', 0), worst.get('bump', 1e9),
    n.get('bump', 0), lines, ramp, nr))")
set -- $r
check "shock map: midstroke force = the rounded rates within 2 N ($1 N over $2 rows below 0.2 m/s)" \
    py "exit(0 if $1 < 2 and $2 > 100 else 1)"
check "shock map: beyond the rebound bump, the bump rates within 2 N ($3 N over $4 rows; the unrounded lines: $5 N)" \
    py "exit(0 if $3 < 2 and $4 > 5 and $5 > 30 else 1)"
check "shock map: in the rebound ramp between the two plateaus' forces within 2 N ($6 N outside over $7 rows)" \
    py "exit(0 if $6 < 2 and $7 > 5 else 1)"

for tire in enveloping point; do
	mbd-run -V "$V" -r cleat.rgrd --start 9 --speed 5 -t 0.45 --dt-out 0.001 \
	    --set tire.contact=$tire -c 'fl_wheel.x,fl_tire_heff,fl_tire_fz' \
	    -o cleat-$tire.csv
done
r=$(py "
def extent(f):
    d = rd(f); on = d['fl_tire_heff'] > 0.005
    x = d['fl_wheel.x'][on]
    return x.max() - x.min(), d['fl_tire_fz'].max(), d['fl_tire_fz'][0], d['fl_tire_heff'].max()
e, fe, f0, he = extent('cleat-enveloping.csv'); p, fp, g0, hp = extent('cleat-point.csv')
print('%.3f %.3f %.0f %.0f %.0f %.4f %.4f' % (e, p, fe, fp, f0, he, hp))")
set -- $r
check "cleat: the point tire's effective height follows the profile (above 5 mm over $2 m, cleat 0.19 m)" \
    py "exit(0 if abs($2 - 0.187) < 0.03 and abs($7 - 0.05) < 0.002 else 1)"
check "cleat: the enveloping tire's rises over a patch-length scale ($1 m > $2 + 0.1 m) and is filtered (peak $6 < $7)" \
    py "exit(0 if $1 > $2 + 0.1 and $6 < $7 else 1)"
# quasi-static estimate of the peak load: the static load plus the
# vertical stiffness (411 kN/m) times the effective height, the wheel
# held; the wheel's rise lowers the increment, the tire's damping at the
# impact raises it: stated band [0.3, 2] of the estimate's increment
check "cleat: peak tire load $3 N within [0.3, 2] x the quasi-static increment 411e3 x $6 m over $5 N" \
    py "inc = $3 - $5; q = 411e3 * $6; exit(0 if 0.3 * q < inc < 2 * q else 1)"
mbd-run -V "$V" -r cleat.rgrd --start 9 --speed 5 -t 0.45 --dt-out 0.0005 \
    -c 'fl_wheel.x,fl_tire_heff,fl_tire_fz' -o cleat-fine.csv
r=$(py "
a = rd('cleat-enveloping.csv'); b = rd('cleat-fine.csv')
print('%.3g' % max(abs(a[k] - b[k][::2]).max() / abs(a[k]).max() for k in a))")
check "cleat: the response does not depend on the output step (worst $r)" py "exit(0 if $r < 1e-9 else 1)"

# --- convergence ----------------------------------------------------------
for tol in 1 2 100; do
	rt=$(py "print(1e-4 / $tol)"); at=$(py "print(1e-6 / $tol)")
	mbd-run -V "$V" -r sym.rgrd --start 0 -t 0.6 --dt-out 0.002 --rtol $rt --atol $at \
	    -c '*_lca_*_f?' -o conv-$tol.csv
done
for tol in 2 100; do
	r=$(py "
a = rd('conv-1.csv'); b = rd('conv-$tol.csv')
print('%.3g' % max(rms(a[k] - b[k]) / rms(b[k]) for k in a if k != 't'))")
	check "convergence: tolerances / $tol change the LCA bushing loads by $r RMS (< 1 %)" \
	    py "exit(0 if $r < 0.01 else 1)"
done

# --- the coloured finite-difference Jacobian on the vehicle -------------------
mbd-run -V "$V" -r sym.rgrd --start 0 -t 0.3 --dt-out 0.002 \
    -c '*_lca_*_fz' -o jac-an.csv
check "the coloured FD Jacobian runs the vehicle" \
    mbd-run -V "$V" -r sym.rgrd --start 0 -t 0.3 --dt-out 0.002 \
    --jacobian fd -c '*_lca_*_fz' -o jac-fd.csv
r=$(py "
a = rd('jac-an.csv'); b = rd('jac-fd.csv')
print('%.3g' % max(rms(a[k] - b[k]) / rms(a[k]) for k in a if k != 't'))")
check "FD and analytic Jacobians give the same LCA loads within 1 % RMS ($r)" \
    py "exit(0 if $r < 0.01 else 1)"

# --- metadata, determinism ----------------------------------------------------
check "metadata: total_mass, the vehicle digest, solver statistics" sh -c \
    "grep -q '^# total_mass = ' st.csv && grep -q '^# vehicle_crc32 = ' st.csv && grep -q '^# jacobian_evals = ' st.csv"
mbd-run -V "$V" --flat --speed 0 -t 0.2 --dt-out 0.1 \
    -c "*_tire_fz,*_tire_cpx,*_spring_length,cg_z,$BODIES" -o st2.csv
check "deterministic: the same run writes the same bytes" cmp -s st.csv st2.csv

# --- failure paths ------------------------------------------------------------
sed 's/^uca.mass = 5.813$/uca.mas = 5.813/' "$V" > bad.ini
expect 1 'bad.ini:[0-9]+: unknown key .front.uca.mas' "a bad key names file:line:key" \
    mbd-run -V bad.ini --flat -t 0.1 -o never.csv
check "no partial -o file" test ! -e never.csv
expect 1 "--set front.spring.scael" "a bad --set key names the option" \
    mbd-run -V "$V" --flat -t 0.1 --set front.spring.scael=2
expect 1 "front.spring.scale.*number" "a bad --set value" \
    mbd-run -V "$V" --flat -t 0.1 --set front.spring.scale=abc
expect 1 "tire" "a bad tire key" mbd-run -V "$V" --flat -t 0.1 --set tire.nosuch=1
# Chrono's LCA moments (0.4 0.4 0.8938: Ixx + Iyy < Izz) are no body's
expect 1 "key 'front.lca.inertia': no mass distribution has this inertia: its principal moments 0.4 0.4 0.8938 break the triangle inequality" \
    "an impossible inertia is refused, with its principal moments" \
    mbd-run -V "$V" --flat -t 0.1 --set "front.lca.inertia=0.4 0.4 0.8938"
expect 1 "key 'chassis.inertia': no mass distribution" \
    "an impossible chassis inertia (with products) is refused" \
    mbd-run -V "$V" --flat -t 0.1 --set "chassis.inertia=1000 3000 3500 0 1500 0"
# malformed shock maps, named by file:line:key
sed 's/^\(shock.map.length = 0.273304 0.278384\) 0.283464/\1 0.278384/' "$V" > badmap1.ini
expect 1 "badmap1.ini:[0-9]+: key 'front.shock.map.length': not increasing \(0.278384 then 0.278384, numbers 2 and 3\)" \
    "a shock map's lengths not increasing" mbd-run -V badmap1.ini --flat -t 0.1 -o never.csv
sed 's/^shock.map.velocity = -0.666667 -0.333333 0 /shock.map.velocity = -0.666667 0 -0.333333 /' "$V" > badmap2.ini
expect 1 "badmap2.ini:[0-9]+: key 'front.shock.map.velocity': not increasing" \
    "a shock map's velocities not increasing" mbd-run -V badmap2.ini --flat -t 0.1
sed 's/^\(shock.map.force = .*\) 40045.7$/\1/' "$V" > badmap3.ini
expect 1 "badmap3.ini:[0-9]+: key 'front.shock.map.force': 74 tensions, expected 5 velocities x 15 lengths = 75" \
    "a shock map's size not velocities x lengths" mbd-run -V badmap3.ini --flat -t 0.1
expect 1 "hmmwv.ini:[0-9]+: key 'rear.shock.map.force': 75 tensions, expected 4 velocities x 15 lengths = 60" \
    "a --set map velocity list of the wrong size" \
    mbd-run -V "$V" --flat -t 0.1 --set "rear.shock.map.velocity=-1 0 1 2"
expect 1 "key 'front.shock.rebound': the shock has a map" \
    "a shock's rates and map together" mbd-run -V "$V" --flat -t 0.1 --set front.shock.rebound=1000
grep -v '^shock.map.velocity' "$V" > badmap4.ini
expect 1 "missing key 'front.shock.map.velocity'" "a shock map without its velocities" \
    mbd-run -V badmap4.ini --flat -t 0.1
grep -v '^shock.map' "$V" > badmap5.ini
expect 1 "missing key 'front.shock.compression' \(or a map" "a shock with neither rates nor a map" \
    mbd-run -V badmap5.ini --flat -t 0.1
expect 1 "key 'front.shock.map.length': more than 64 numbers" "a map's lengths beyond the table size" \
    mbd-run -V "$V" --flat -t 0.1 --set "front.shock.map.length=$(seq -s ' ' 1 65)"
expect 2 "-m and -V exclude" "-m and -V together" \
    mbd-run -V "$V" -m "$TOP/samples/mechanisms/pendulum.ini"
expect 2 "exclude" "-r and --flat together" mbd-run -V "$V" -r sym.rgrd --flat
expect 2 "exclude" "-t and --distance together" mbd-run -V "$V" --flat -t 1 --distance 3
head -c 500 sym.rgrd > trunc.rgrd
expect 1 "trunc.rgrd" "a truncated road names the file" mbd-run -V "$V" -r trunc.rgrd -t 0.1 -o never.csv
check "no partial -o file after a bad road" test ! -e never.csv
expect 1 "no frame with realization index 5" "-i: a missing realization" \
    mbd-run -V "$V" -r sym.rgrd -i 5 -t 0.1
finish
