# README: every ```sh block runs as written, in order, in a temporary copy
# of the tree (the files git tracks, as a fresh clone has them) with the
# programs on PATH, so the front page cannot rot (the man pages' EXAMPLES
# are run by man.sh).  Each block runs under `set -e` (any failing command
# fails it) and every file it names after `-o` or `>` must exist and be
# non-empty afterwards.  Scaled for time, otherwise as written: a study
# of 200 roads drives 3 (`seq 0 199` -> `seq 0 2`).  A block of
# `make` lines (the build, `make check`, which runs this test, the study
# of hours) is checked statically: every target and VAR= it names is in
# its Makefile.
. "$RQ_TOP/tests/cli/lib.sh"

# the copy: tracked files where git is there, else the tree without its
# build products
mkdir copy
if [ -e "$TOP/.git" ] && command -v git > /dev/null 2>&1; then
	git -C "$TOP" ls-files -z | tar -C "$TOP" --null -T - -cf - 2> tar.err |
	    tar -C copy -xf -
else
	tar -C "$TOP" --exclude=./build --exclude=./bin --exclude=./out -cf - . |
	    tar -C copy -xf -
fi
check "a copy of the tree with the README and the samples" \
    test -s copy/README.md -a -s copy/samples/roads/belgian_block.crg

# the ```sh blocks, one file each: block-1.sh, block-2.sh, ...
awk '/^```sh[ \t]*$/ { n++; f = sprintf("block-%d.sh", n); inb = 1; next }
	/^```/ { if (inb) close(f); inb = 0; next }
	inb { print > f }' copy/README.md
nb=$(ls block-*.sh 2> /dev/null | wc -l)
check "the README has shell blocks ($nb)" test "$nb" -ge 3

k=1
while [ -f block-$k.sh ]; do
	b=block-$k.sh
	first=$(grep -v '^[[:space:]]*\(#\|$\)' $b | head -n 1 | cut -c1-60)
	if ! grep -v '^[[:space:]]*\(#\|$\)' $b | grep -qv '^\(make \|    \)'; then
		# make lines (the build, make check, the study): every target
		# and VAR= they name is the Makefile's (make -n would run the
		# recipes that call $(MAKE), the study itself)
		bad=$(sed -e :a -e '/\\$/N; s/\\\n//; ta' $b | sed 's/[[:space:]]#.*//' |
		    while read -r cmd args; do
			eval "set -- $args"
			mf=Makefile
			[ "${1:-}" = -f ] && { mf=$2; shift 2; }
			db=$( (cd copy && make -pRrq -f "$mf" : 2> /dev/null) |
			    sed -n 's/^\([A-Za-z0-9_.%/-]*\):.*/\1/p')
			for w in "$@"; do
				case $w in
				*=*) grep -Eq "^${w%%=*}[[:space:]]*[?:+]?=" "copy/$mf" ||
				    echo "$mf: no variable ${w%%=*}" ;;
				-*) ;;
				*) echo "$db" | grep -qx "$w" || echo "$mf: no target $w" ;;
				esac
			done
		done)
		check "README block $k ($first ...): its make targets and variables exist${bad:+: $bad}" \
		    test -z "$bad"
		k=$((k + 1))
		continue
	fi
	sed 's/seq 0 199/seq 0 2/' $b > copy/run-$b
	if (cd copy && sh -e run-$b) > $b.out 2> $b.err; then
		missing=""
		for f in $(grep -o '\(-o \|> *\)[^ ;|]*' $b | sed 's/^-o //; s/^> *//' |
		    grep -v '[{}$]'); do
			[ -s "copy/$f" ] || missing="$missing $f"
		done
		check "README block $k ($first ...) runs as written${missing:+; missing:$missing}" \
		    test -z "$missing"
	else
		notok "README block $k ($first ...) fails: $(tail -n 5 $b.err | cut -c1-300)"
	fi
	k=$((k + 1))
done

# what the pipeline block promises: ensemble bands over the runs it made
if [ -s copy/bands.csv ]; then
	n=$(sed -n "s/^# runs = //p" copy/bands.csv | head -n 1)
	check "the pipeline's bands.csv summarises the runs in runs/ (runs = ${n:-?})" \
	    test "${n:-0}" -ge 4
fi
check "the pipeline wrote a run per road (runs/0..3.csv, 13.7 m at 1 kHz)" sh -c \
    'for i in 0 1 2 3; do test $(grep -vc "^#" copy/runs/$i.csv) -ge 1370 || exit 1; done'
finish
