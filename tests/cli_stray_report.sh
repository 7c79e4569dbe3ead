#!/bin/sh
# Command-line checks of the stray-light reports and long runs (petzval stray):
# the self-contained HTML report (and its rendering in headless Chromium when
# installed), the EXR layers, resume after a kill equal to an uninterrupted
# run, 2 MPI ranks equal to 1 process (when mpirun is installed and petzval
# was built with MPI), the plan's ray count against what the run needed, and
# the usage errors. Prints "cli-stray-report: N passed, M failed, K skipped".
PETZVAL=${PETZVAL:-build/petzval}
case $PETZVAL in /*) ;; *) PETZVAL=$(pwd)/$PETZVAL ;; esac
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0
fail=0
skip=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "cli-stray-report: FAIL: $*" >&2; }
skipped() { skip=$((skip + 1)); echo "cli-stray-report: skipped: $*" >&2; }

SCT=prescriptions/sct_2000mm_f10.zmx
BARE=prescriptions/sct_2000mm_f10_unbaffled.zmx
# a JSON result without its timings, for bit-for-bit comparisons
numbers() { grep -v '"seconds"' "$1"; }

# usage errors
"$PETZVAL" stray $SCT --resume >/dev/null 2>"$T/err"
[ $? -eq 2 ] && grep -qxF "petzval stray: option '--resume' needs '--checkpoint FILE'" "$T/err" && ok ||
	bad "--resume without --checkpoint: $(cat "$T/err")"
"$PETZVAL" stray $SCT --plan >/dev/null 2>"$T/err"
[ $? -eq 2 ] && grep -qxF "petzval stray: option '--plan' needs '--error E'" "$T/err" && ok ||
	bad "--plan without --error: $(cat "$T/err")"
"$PETZVAL" stray $SCT --cone 95 >/dev/null 2>"$T/err"
[ $? -eq 2 ] && grep -qxF "petzval stray: option '--cone' needs an angle below 90 degrees, not '95'" "$T/err" && ok ||
	bad "--cone 95: $(cat "$T/err")"

# the report: both telescopes, the cone, images; self-contained
"$PETZVAL" stray $SCT --angles 0,1,3.25 --rays 4096 --threads 2 --cone 3.25 --compare $BARE \
	--image "$T/img.exr" --plot "$T/pst.svg" --report "$T/r.html" >"$T/out" 2>"$T/err" ||
	bad "stray --report failed: $(cat "$T/err")"
if [ -s "$T/r.html" ]; then
	if grep -qiE 'https?://' "$T/r.html"; then bad "the report names an http(s) address"; else ok; fi
	n_img=$(grep -o '<img' "$T/r.html" | wc -l)
	n_data=$(grep -o '<img alt="[^"]*" src="data:image/png;base64,' "$T/r.html" | wc -l)
	# the plot, 3 angles and the cone
	[ "$n_img" -eq 5 ] && [ "$n_data" -eq 5 ] && ok || bad "report images: $n_img, data URIs $n_data (want 5)"
	for s in 'PST per angle: sct_2000mm_f10.zmx' 'PST per angle: sct_2000mm_f10_unbaffled.zmx' \
		'paths by flux' 'critical and illuminated objects' 'flux bookkeeping' 'cone 0.625-3.25'; do
		grep -qF "$s" "$T/r.html" && ok || bad "the report lacks '$s'"
	done
	# the files made only for the report do not stay beside it
	[ ! -e "$T/r.plot.png" ] && [ ! -e "$T/pst.report.png" ] && ok || bad "report-only plot left behind"
else
	bad "no report written"
fi
for f in img-0deg.exr img-1deg.exr img-3.25deg.exr img-cone.exr img-cone.png pst.svg; do
	[ -s "$T/$f" ] && ok || bad "no $f"
done
if command -v exrheader >/dev/null 2>&1; then
	exrheader "$T/img-cone.exr" >"$T/hdr" 2>&1
	for l in direct.Y ghost.Y scatter.Y total.Y; do
		grep -q "$l" "$T/hdr" && ok || bad "img-cone.exr has no channel $l"
	done
else
	skipped "exrheader not installed"
fi
# the page renders in a headless browser: the DOM it builds holds the tables
# and images, and a screenshot is written
CHROME=$(command -v chromium || command -v chromium-browser || true)
if [ -n "$CHROME" ] && [ -s "$T/r.html" ]; then
	chrome() {
		timeout 120 "$CHROME" --headless --no-sandbox --disable-gpu --disable-background-networking \
			--disable-component-update --disable-sync --no-first-run --user-data-dir="$T/chrome" "$@" \
			2>/dev/null
	}
	chrome --dump-dom "file://$T/r.html" >"$T/dom"
	n_tab=$(grep -o '<table>' "$T/dom" | wc -l)
	[ "$(grep -o '<img' "$T/dom" | wc -l)" -eq 5 ] && [ "$n_tab" -ge 10 ] && ok ||
		bad "chromium's DOM of the report: $n_tab tables"
	chrome --screenshot="$T/shot.png" --window-size=1200,1600 "file://$T/r.html" >/dev/null
	[ -s "$T/shot.png" ] && ok || bad "no chromium screenshot of the report"
else
	skipped "chromium not installed"
fi

# resume after a kill: the numbers of an uninterrupted run, bit for bit (and
# the thread count changed on resume)
"$PETZVAL" stray $SCT --angles 0,3.25 --rays 100000 --threads 2 --json >"$T/ref.json" 2>"$T/err" ||
	bad "uninterrupted run failed: $(cat "$T/err")"
"$PETZVAL" stray $SCT --angles 0,3.25 --rays 100000 --threads 2 --checkpoint "$T/ck" \
	--checkpoint-every 0.2 --json >/dev/null 2>&1 &
pid=$!
i=0
while [ ! -s "$T/ck" ] && [ $i -lt 300 ]; do sleep 0.1; i=$((i + 1)); done
sleep 0.5
kill -9 $pid 2>/dev/null
wait $pid 2>/dev/null
if [ -s "$T/ck" ]; then
	"$PETZVAL" stray $SCT --angles 0,3.25 --rays 100000 --threads 1 --checkpoint "$T/ck" --resume \
		--json >"$T/res.json" 2>"$T/err" || bad "resume failed: $(cat "$T/err")"
	numbers "$T/ref.json" >"$T/a"
	numbers "$T/res.json" >"$T/b"
	cmp -s "$T/a" "$T/b" && ok || bad "resumed run differs from the uninterrupted one"
	# a checkpoint of another run is refused
	"$PETZVAL" stray $SCT --angles 0,3.25 --rays 100000 --seed 2 --checkpoint "$T/ck" --resume \
		>/dev/null 2>"$T/err"
	[ $? -eq 1 ] && grep -qxF "$T/ck: error: the checkpoint belongs to another run (lens, mount, seed, rays or options differ)" "$T/err" &&
		ok || bad "another run's checkpoint: $(cat "$T/err")"
	# and so is the same run without its mount: the mount file is part of the key
	"$PETZVAL" stray $SCT --no-mount --angles 0,3.25 --rays 100000 --checkpoint "$T/ck" --resume \
		>/dev/null 2>"$T/err"
	[ $? -eq 1 ] && grep -qxF "$T/ck: error: the checkpoint belongs to another run (lens, mount, seed, rays or options differ)" "$T/err" &&
		ok || bad "the checkpoint of the run with a mount taken without it: $(cat "$T/err")"
else
	bad "no checkpoint written before the kill"
fi

# 2 MPI ranks give the numbers of 1 process
if command -v mpirun >/dev/null 2>&1 && nm "$PETZVAL" 2>/dev/null | grep -q MPI_Init; then
	# (Open MPI's components leak at exit, unloaded before LeakSanitizer can name
	# them: no leak check in the sanitizer build's ranks)
	mpirun --allow-run-as-root --oversubscribe -x ASAN_OPTIONS=detect_leaks=0 -np 2 \
		"$PETZVAL" stray $SCT --angles 0,3.25 \
		--rays 100000 --threads 1 --json >"$T/mpi.json" 2>"$T/err" || bad "mpirun failed: $(cat "$T/err")"
	numbers "$T/mpi.json" >"$T/c"
	numbers "$T/ref.json" >"$T/a"
	cmp -s "$T/a" "$T/c" && ok || bad "2 ranks differ from 1 process"
else
	skipped "mpirun not installed or petzval built without MPI"
fi

# the plan: from a pilot it predicts the rays for 3 % at 3.25 deg; the run
# (which stops at the first round of 8 chunks where the error is reached)
# needs that within a factor 2 (the pilot's 16-chunk variance estimate is
# itself uncertain by about sqrt(2/15) = 37 %, and rounds of 16384 rays)
"$PETZVAL" stray $SCT --angles 3.25 --error 0.03 --threads 2 --json >"$T/plan.json" 2>"$T/err" ||
	bad "--error run failed: $(cat "$T/err")"
want=$(sed -n 's/.* \([0-9.e+]*\) rays expected for 0.03.*/\1/p' "$T/err")
got=$(sed -n 's/^\t\t\t"rays":\t\([0-9]*\),$/\1/p' "$T/plan.json" | head -1)
if [ -n "$want" ] && [ -n "$got" ] &&
	awk -v w="$want" -v g="$got" 'BEGIN { r = g / w; exit !(r > 0.5 && r < 2) }'; then
	ok
else
	bad "plan $want rays, the run needed $got"
fi

echo "cli-stray-report: $pass passed, $fail failed, $skip skipped"
[ $fail -eq 0 ]
