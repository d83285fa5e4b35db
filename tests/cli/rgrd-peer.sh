# rgrd peer: tests/peer/rgrd_peer.py, a validating reader written from
# rgrd(5) alone, reads what road-to-rgr writes and gets the same values;
# and on every truncation and a bit flip in every byte of a small stream the
# peer and road-to-rgr agree that it is broken.
. "$RQ_TOP/tests/cli/lib.sh"
R=road-to-rgr
PEER=$TOP/tests/peer/rgrd_peer.py
if ! command -v python3 > /dev/null 2>&1; then
	skip "python3 not installed: rgrd peer reader"
	finish
fi

# --- streams to read --------------------------------------------------------
check "belgian_block.crg -> rgrd" $R -o bb.rgrd "$BB" 2> /dev/null
printf 'frame,x,y,z\n3,0,0,1\n3,1,0,2\n3,0,1,3\n3,1,1,4\n8,0,0,5\n8,1,0,6\n8,0,1,7\n8,1,1,8\n' > frames.csv
check "2x2 x 2 frames csv -> rgrd" $R -i all -o frames.rgrd frames.csv
# two layers, one node (2,1) missing: nan in both layers
printf 'x,y,z,mu\n0,0,1,0.5\n0,1,2,0.6\n1,0,3.25,0.7\n1,1,-4,0.8\n2,0,5e-3,0.9\n' > mu.csv
check "x,y,z,mu csv -> 2-layer rgrd" $R -o mu.rgrd mu.csv
# a rough road as grf-sample writes it (white-noise low mantissa bytes:
# the default encoding stores those planes, run-length codes the others)
printf '# format = grf-model 1\n# kernel = se\n# dims = 2\n# mean = const\n# beta = 2.1\n# sigma2 = 0.00058\n# ell = 0.23,0.69\n# nugget = 0\nx,y,z\n' > se.grf
check "grf-sample: 2 frames of 501 x 81 -> rgrd" grf-sample --prior --method fft -m se.grf -R 0/10/0/4 -I 0.02/0.05 -n 2 -o gs.rgrd

# cmp.py PEER_OUT XYZ_OUT: the peer's --values against road-to-rgr's xyz
# (--keep-nan, rows x outer, y inner; a leading frame column with -i all).
# Coordinates to 1e-9 relative, values exactly as float32; prints a summary.
cat > cmp.py <<'EOF'
import math, struct, sys
f32 = lambda v: struct.unpack("<f", struct.pack("<f", v))[0]
same = lambda a, b: (math.isnan(a) and math.isnan(b)) or a == b
frames = []
for line in open(sys.argv[1]):
    if line.startswith("frame "):
        h = dict(w.split("=", 1) for w in line.split()[2:])
        n = int(h["nx"]) * int(h["ny"]) * int(h["nlayers"])
        frames.append((h, [None] * n))
    else:
        i, j, l, v = line.split(",")
        h, vals = frames[-1]
        vals[(int(i) * int(h["ny"]) + int(j)) * int(h["nlayers"]) + int(l)] = float(v)
rows, head = [], None
for line in open(sys.argv[2]):
    if line.startswith("#"):
        continue
    if head is None:
        head = line.strip().split(","); continue
    rows.append(line.strip().split(","))
framed = head[0] == "frame"
at, nodes = 0, 0
for k, (h, vals) in enumerate(frames):
    nx, ny, nl = int(h["nx"]), int(h["ny"]), int(h["nlayers"])
    if head[2 + framed:] != h["layers"].split(","):
        sys.exit("frame %d: columns %s, layers %s" % (k, head, h["layers"]))
    for i in range(nx):
        for j in range(ny):
            if at >= len(rows):
                sys.exit("xyz has only %d rows" % len(rows))
            r = rows[at]; at += 1
            if framed and int(r[0]) != int(h["index"]):
                sys.exit("row %d: frame %s, peer index %s" % (at, r[0], h["index"]))
            x, y = float(r[framed]), float(r[framed + 1])
            for c, want in ((x, float(h["x0"]) + i * float(h["dx"])),
                            (y, float(h["y0"]) + j * float(h["dy"]))):
                if abs(c - want) > 1e-9 * max(1.0, abs(want)):
                    sys.exit("node %d,%d: coordinate %r, peer %r" % (i, j, c, want))
            for l in range(nl):
                a, b = f32(float(r[framed + 2 + l])), vals[(i * ny + j) * nl + l]
                if b is None or not same(a, b):
                    sys.exit("node %d,%d layer %d: xyz %s, peer %r" % (i, j, l, r[framed + 2 + l], b))
            nodes += 1
if at != len(rows):
    sys.exit("xyz has %d rows, the peer %d nodes" % (len(rows), at))
print("%d frames, %d nodes" % (len(frames), nodes))
EOF

for f in bb frames mu gs; do
	all=; [ $f = frames ] || [ $f = gs ] && all="-i all"
	python3 "$PEER" --values $f.rgrd > $f.peer 2> $f.err
	check "peer reads $f.rgrd (exit 0)" test $? -eq 0
	$R $all -f xyz --keep-nan $f.rgrd > $f.xyz
	if out=$(python3 cmp.py $f.peer $f.xyz 2>&1); then
		ok "$f.rgrd: peer values = road-to-rgr -f xyz --keep-nan ($out)"
	else
		notok "$f.rgrd: peer values differ from road-to-rgr xyz: $out $(head -c 200 $f.err)"
	fi
done
check "bb.rgrd: 1001 x 341, layers z" grep -q '^frame 0 index=0 seed=0 nx=1001 ny=341 nlayers=1 x0=730.0 y0=-1.7 dx=0.01 dy=0.01 layers=z$' bb.peer
check "mu.rgrd: the missing node is nan in both layers" grep -q '^2,1,1,nan$' mu.peer
check "frames.rgrd: indices 3 and 8" test "$(grep -c '^frame [01] index=[38] ' frames.peer)" -eq 2

# --- stream-level rules -----------------------------------------------------
: > empty.rgrd
check "the empty file is a stream of no frames" sh -c "python3 '$PEER' empty.rgrd > e.out && test ! -s e.out"
cat frames.rgrd mu.rgrd > cat.rgrd
check "a concatenation of streams is a stream (3 frames)" test "$(python3 "$PEER" cat.rgrd | grep -c '^frame ')" -eq 3
{ cat frames.rgrd; printf 'garbage!'; } > garbage.rgrd
expect 1 '^rgrd_peer: ERROR: .*bad magic' "peer: garbage after a frame" python3 "$PEER" garbage.rgrd
expect 1 '.' "road-to-rgr: garbage after a frame" $R -i all -f xyz garbage.rgrd

# --- every truncation and every bit flip of frames.rgrd ---------------------
# One python process: the peer as a module (read_stream raises RgrdError),
# road-to-rgr -i all -f xyz run per mutation (-i all: without it only the
# first frame is read, so damage to the second would go unseen).  A
# truncation at the frame boundary leaves a valid one-frame stream; every
# other truncation and every flip must be rejected by both.
cat > mut.py <<'EOF'
import subprocess, sys
sys.path.insert(0, sys.argv[1])
import rgrd_peer
data = open(sys.argv[2], "rb").read()
def peer_ok(d):
    try:
        return rgrd_peer.read_stream(d) >= 0
    except rgrd_peer.RgrdError:
        return False
def start(slot, d):   # road-to-rgr on d, in the background, in file slot
    name = "mut%d.rgrd" % slot
    with open(name, "wb") as f:
        f.write(d)
    return subprocess.Popen(["road-to-rgr", "-i", "all", "-f", "xyz", name],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
# valid truncations: at a frame boundary, i.e. where a magic begins
boundaries = {0, len(data)}
at = data.find(rgrd_peer.MAGIC, 1)
while at > 0:
    boundaries.add(at)
    at = data.find(rgrd_peer.MAGIC, at + 1)
muts = [("truncated to %d bytes" % n, data[:n], n in boundaries) for n in range(1, len(data))]
for i in range(len(data)):   # one bit per byte here (t_rgrd flips them all)
    b = (i * 3) % 8
    m = bytearray(data); m[i] ^= 1 << b
    muts.append(("byte %d bit %d flipped" % (i, b), bytes(m), False))
running, prog = [None] * 4, [None] * len(muts)   # 4 at a time
for n, (what, d, valid) in enumerate(muts):
    slot = n % 4
    if running[slot]:
        prog[running[slot][0]] = running[slot][1].wait() == 0
    running[slot] = (n, start(slot, d))
for r in running:
    if r:
        prog[r[0]] = r[1].wait() == 0
bad = []
for (what, d, valid), r in zip(muts, prog):
    p = peer_ok(d)
    if p != valid or r != valid:
        bad.append("%s: peer %s, road-to-rgr %s" % (what, "accepts" if p else "rejects", "accepts" if r else "rejects"))
print("%d truncations (valid at %s), %d bit flips, %d disagreements"
      % (len(data) - 1, sorted(boundaries - {0, len(data)}), len(data), len(bad)))
for b in bad[:10]:
    print("  " + b)
sys.exit(1 if bad else 0)
EOF
if out=$(python3 mut.py "$TOP/tests/peer" frames.rgrd 2>&1); then
	ok "mutations of frames.rgrd: $out"
else
	notok "mutations of frames.rgrd: $out"
fi

finish
