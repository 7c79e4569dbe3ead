#!/bin/sh
# Command-line tests: exit statuses, exact messages, atomic output, round trips,
# --help and a man page for every command, the man pages' examples.
# Prints "cli: N passed, M failed" and exits non-zero on any failure.
PETZVAL=${PETZVAL:-build/petzval}
case $PETZVAL in /*) ;; *) PETZVAL=$(pwd)/$PETZVAL ;; esac
TOP=$(pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0
fail=0

ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "cli: FAIL: $*" >&2; }

# expect STATUS 'STDERR-LINE-OR-EMPTY' command...
expect() {
	want=$1; msg=$2; shift 2
	"$@" >"$T/out" 2>"$T/err"
	got=$?
	if [ "$got" != "$want" ]; then
		bad "$* exited $got, expected $want"; cat "$T/err" >&2; return
	fi
	if [ -n "$msg" ] && ! grep -qxF -- "$msg" "$T/err"; then
		bad "$*: stderr lacks '$msg'"; cat "$T/err" >&2; return
	fi
	ok
}

expect 0 "" "$PETZVAL" --version
grep -qx "petzval [0-9][0-9.]*" "$T/out" && ok || bad "--version output: $(cat "$T/out")"
expect 2 "petzval: 'frobnicate' is not a command; see 'petzval --help'" "$PETZVAL" frobnicate
expect 2 "" "$PETZVAL"
expect 0 "" "$PETZVAL" --help
expect 2 "" "$PETZVAL" lens
expect 2 "petzval lens: unknown option '--bogus'" "$PETZVAL" lens --bogus x.zmx
expect 2 "petzval lens: option '--config' needs a whole number, not 'two'" \
	"$PETZVAL" lens --config two x.zmx
expect 3 "$T/none.zmx: error: cannot open: No such file or directory" "$PETZVAL" lens "$T/none.zmx"

# Every command in the table has --help and a man page.
for cmd in $("$PETZVAL" --help | awk '/^commands:/{on=1; next} on && /^  [a-z]/ {print $1}'); do
	"$PETZVAL" "$cmd" --help >/dev/null 2>&1 && ok || bad "'$cmd --help' failed"
	case $cmd in help|version) continue;; esac
	[ -f "man/petzval-$cmd.1" ] && ok || bad "no man page man/petzval-$cmd.1"
done

# A shipped lens reads, and its .zmx round trip is a fixed point.
L=prescriptions/codev_double_gauss.zmx
expect 0 "" "$PETZVAL" lens "$L" -o "$T/a.zmx"
grep -q "N-SSK2" "$T/out" && ok || bad "lens table lacks N-SSK2"
expect 0 "" "$PETZVAL" lens "$T/a.zmx" -o "$T/b.zmx"
cmp -s "$T/a.zmx" "$T/b.zmx" && ok || bad "write-read-write is not a fixed point"
expect 0 "" "$PETZVAL" lens --json "$L"
grep -q '"surfaces"' "$T/out" && ok || bad "--json lacks surfaces"

# A failed run never destroys an existing output.
printf 'keep me\n' >"$T/keep.zmx"
printf 'SURF 0\n  CURV abc\n' >"$T/broken.zmx"
expect 1 "$T/broken.zmx:2:8: error: bad number 'abc' for 'CURV'" \
	"$PETZVAL" lens "$T/broken.zmx" -o "$T/keep.zmx"
[ "$(cat "$T/keep.zmx")" = "keep me" ] && ok || bad "existing output was overwritten"

# A fit that cannot succeed fails with its message and writes nothing.
expect 1 "prescriptions/olympus_zuiko_100mm_f2.8.zmx: error: refocus: object distance '-5' is not in front of surface 1" \
	"$PETZVAL" refocus -q prescriptions/olympus_zuiko_100mm_f2.8.zmx --object -5 -o "$T/never.zmx"
[ ! -e "$T/never.zmx" ] && ok || bad "a failed refocus wrote its output"

# petzval ies: the flux of an isotropic 500 cd lamp is 4 pi 500 = 6283.19 lm exactly
# (a constant interpolates exactly); a cut file names its line and the counts.
I=tests/data/ies
expect 0 "" "$PETZVAL" ies "$I/isotropic.ies"
grep -q "^flux from the candela table  *6283.19 lm$" "$T/out" && ok || bad "ies: isotropic flux: $(grep flux "$T/out")"
grep -q "symmetry rotational" "$T/out" && ok || bad "ies: symmetry not reported"
expect 0 "" "$PETZVAL" ies --json examples/lamps/linear-suspended.ies
grep -q '"flux_over_rated":' "$T/out" && grep -q '"symmetry":	"quadrant (0-90)"' "$T/out" && ok \
	|| bad "ies --json lacks flux_over_rated or the symmetry"
# the light output ratio: the same isotropic table on a lamp rated 8000 lm gives
# 6283.19 / 8000 = 0.785398 (pi / 4)
sed '9s/^1 -1 /1 8000 /' "$I/isotropic.ies" >"$T/rated.ies"
expect 0 "" "$PETZVAL" ies --json "$T/rated.ies"
grep -q '"flux_over_rated":	0.78539816' "$T/out" && grep -q '"rated_lm":	8000' "$T/out" && ok \
	|| bad "ies: light output ratio of the rated isotropic lamp: $(grep rated "$T/out")"
head -n 14 "$I/cosine.ies" >"$T/short.ies"
expect 1 "$T/short.ies:14: error: candela table short: expected 19 values, read 10" \
	"$PETZVAL" ies "$T/short.ies"
sed 's/^TILT=NONE/TILT=INCLUDE/' "$I/cosine.ies" >"$T/tilt.ies"
expect 1 "$T/tilt.ies:8:1: error: tilt data ('TILT=INCLUDE') are not supported; only 'TILT=NONE'" \
	"$PETZVAL" ies "$T/tilt.ies"
expect 3 "" "$PETZVAL" ies "$T/none.ies"
expect 2 "petzval ies: unknown option '--bogus'" "$PETZVAL" ies --bogus "$I/cosine.ies"
expect 2 "" "$PETZVAL" ies
expect 0 "" "$PETZVAL" ies -q --plot "$T/polar.png" examples/lamps/led-downlight.ies
[ "$(head -c 8 "$T/polar.png" | od -An -c | tr -d ' ')" = "211PNG\r\n032\n" ] && ok \
	|| bad "ies --plot did not write a PNG"
expect 2 "$T/polar.gif: error: unknown plot format; use a name ending in .png, .svg or .pdf" \
	"$PETZVAL" ies --plot "$T/polar.gif" "$I/cosine.ies"

# Ghosts: N(N-1)/2 of the 10 interfaces of the double Gauss, each with its id;
# the adjacent pair at a fixed R has power R^2; a two-mirror telescope has its
# one mirror pair; bad options say what they need; the plot is a PNG.
expect 0 "" "$PETZVAL" ghosts --json "$L"
[ "$(grep -c '"id":' "$T/out")" = 45 ] && ok || bad "ghosts --json: not 45 ghosts"
grep -q '"n_reflectors":[[:space:]]*10,' "$T/out" && ok || bad "ghosts --json: not 10 reflectors"
expect 0 "" "$PETZVAL" ghosts --coating fixed:0.01 "$L"
grep -q '^1-2  *LL 1.000e-02 1.000e-02  1.000e-04 ' "$T/out" && ok || bad "ghost 1-2 at R 0.01: power not 1e-4"
grep -q 'ghosts 45 = N(N-1)/2' "$T/out" && ok || bad "ghosts: count line"
expect 0 "" "$PETZVAL" ghosts prescriptions/optiland_hubble_telescope.zmx
grep -q '^2-3  *MM ' "$T/out" && grep -q 'mirrors 2; ghosts 1 = ' "$T/out" && ok || bad "hubble: one mirror-pair ghost"
expect 2 "petzval ghosts: option '--coating' needs 'none', 'fixed:R' (R from 0 to 1) or 'mgf2', not 'fixed:2'" \
	"$PETZVAL" ghosts --coating fixed:2 "$L"
expect 1 "$L:67: error: ghosts: surface 6 is neither a refracting interface nor a mirror: it has no reflectance" \
	"$PETZVAL" ghosts --reflectance 6:0.5 "$L"
expect 0 "" "$PETZVAL" ghosts --reflectance 3:0.5 --reflectance 4:0.5 "$L"
grep -q '^3-4  *LL 5.000e-01 5.000e-01  2.500e-01 ' "$T/out" && ok || bad "ghost 3-4 at given R 0.5: power not 0.25"
expect 2 "petzval ghosts: option '--field': the lens has 3 fields, not 9" "$PETZVAL" ghosts --field 9 "$L"
"$PETZVAL" ghosts --json --threads 2 "$L" >"$T/g2.json" 2>/dev/null
"$PETZVAL" ghosts --json --threads 1 "$L" >"$T/g1.json" 2>/dev/null
cmp -s "$T/g1.json" "$T/g2.json" && ok || bad "ghosts: 2 threads change the numbers"
expect 0 "" "$PETZVAL" ghosts --top 3 --plot "$T/gh.png" "$L"
[ "$(head -c 4 "$T/gh.png" | od -An -c | tr -d ' ')" = "211PNG" ] && ok || bad "ghosts --plot: not a PNG"

# ---- hostile input and failing systems (issue 8) ------------------------------------
O=prescriptions/olympus_zuiko_100mm_f2.8.zmx

# Outputs never replace what is not a regular file; refused before the work (3).
expect 3 "/dev/full: error: not a regular file (a character device); it is not replaced" \
	"$PETZVAL" lens -q "$L" -o /dev/full
[ -c /dev/full ] && ok || bad "/dev/full is no longer a character device"
[ ! -s "$T/out" ] && ok || bad "lens printed its table before refusing -o /dev/full"
mkfifo "$T/fifo.zmx" "$T/fifo.png"
expect 3 "$T/fifo.zmx: error: not a regular file (a FIFO); it is not replaced" \
	"$PETZVAL" focus -q "$L" -o "$T/fifo.zmx"
expect 3 "$T/fifo.png: error: not a regular file (a FIFO); it is not replaced" \
	"$PETZVAL" spot -q "$L" --plot "$T/fifo.png"
[ -p "$T/fifo.zmx" ] && [ -p "$T/fifo.png" ] && ok || bad "a FIFO was replaced"
expect 2 "x.bmp: error: unknown plot format; use a name ending in .png, .svg or .pdf" \
	"$PETZVAL" spot -q "$L" --plot x.bmp
[ ! -s "$T/out" ] && ok || bad "spot did the work before refusing --plot x.bmp"
# a symbolic link is written through; the file keeps its mode
printf 'old\n' >"$T/real.zmx"; chmod 640 "$T/real.zmx"; ln -s real.zmx "$T/link.zmx"
expect 0 "" "$PETZVAL" lens -q "$L" -o "$T/link.zmx"
[ -L "$T/link.zmx" ] && grep -q "^SURF" "$T/real.zmx" && ok || bad "the link was not written through"
[ "$(stat -c %a "$T/real.zmx")" = 640 ] && ok || bad "mode $(stat -c %a "$T/real.zmx"), not 640"

# A failed write leaves the old file and no temporary file (3): injected at each step ...
printf 'keep me\n' >"$T/keep.zmx"
for step in write sync close rename; do
	expect 3 "" env PETZVAL_TEST_WRITE_FAULT=$step:28 "$PETZVAL" lens -q "$L" -o "$T/keep.zmx"
	[ "$(cat "$T/keep.zmx")" = "keep me" ] && ok || bad "$step failure changed the old file"
	[ -z "$(ls "$T" | grep 'keep.zmx.tmp')" ] && ok || bad "$step failure left a temporary file"
done
expect 3 "$T/keep.png: error: cannot write: No space left on device" \
	env PETZVAL_TEST_WRITE_FAULT=write:28 "$PETZVAL" spot -q "$L" --plot "$T/keep.png"
# ... and on a real full file system: a 64 kB tmpfs, when root may mount one
mkdir "$T/small"
if [ "$(id -u)" = 0 ] && mount -t tmpfs -o size=64k tmpfs "$T/small" 2>/dev/null; then
	printf 'old plot\n' >"$T/small/spot.png"
	head -c 60000 /dev/zero >"$T/small/filler" 2>/dev/null
	expect 3 "" "$PETZVAL" spot -q "$L" --plot "$T/small/spot.png"
	[ "$(cat "$T/small/spot.png")" = "old plot" ] && ok || bad "a plot to a full disk replaced the old one"
	[ "$(ls "$T/small")" = "$(printf 'filler\nspot.png')" ] && ok || bad "full disk: $(ls "$T/small")"
	umount "$T/small"
else
	echo "cli: note: no tmpfs (not root); the full disk is tested by injection only" >&2
fi
# results on stdout are outputs too
expect 3 "petzval: error: cannot write the standard output: No space left on device" \
	sh -c '"$1" spot -q --json "$2" >/dev/full' sh "$PETZVAL" "$L"

# SIGINT, SIGTERM, SIGHUP during a write: no temporary file, the old file kept
for sig in INT TERM HUP; do
	env --default-signal=INT PETZVAL_TEST_WRITE_FAULT=rename:pause "$PETZVAL" lens -q "$L" \
		-o "$T/keep.zmx" >/dev/null 2>&1 &
	pid=$!
	n=0
	while [ -z "$(ls "$T" | grep 'keep.zmx.tmp')" ] && [ $n -lt 100 ]; do sleep 0.1; n=$((n + 1)); done
	kill -$sig $pid
	wait $pid 2>/dev/null
	st=$?
	[ $st -gt 128 ] && ok || bad "SIG$sig: exit status $st"
	[ -z "$(ls "$T" | grep 'keep.zmx.tmp')" ] && ok || bad "SIG$sig left a temporary file"
	[ "$(cat "$T/keep.zmx")" = "keep me" ] && ok || bad "SIG$sig changed the old file"
done

# Far objects approach infinity: the on-axis RMS at 1e9 and 3e9 mm within the
# defocus bound f^2/L / (2N) / sqrt 2 (x 2) of the infinite object's (tests/unit/test_hard_cases.c)
rms1() { "$PETZVAL" spot -q "$@" | awk '/^field 1:/ {f = 1} f && $1 == "poly" {print $2; exit}'; }
r_inf=$(rms1 "$O")
for d in 1e9 3e9 1e10; do
	r=$(rms1 "$O" --object $d)
	awk -v a="$r_inf" -v b="$r" -v d=$d 'BEGIN { e = a - b; if (e < 0) e = -e;
		exit !(b != "" && e <= 2 * 1e4 / d / 5.6 / 1.4142 * 1000) }' && ok ||
		bad "Olympus on axis at $d mm: RMS '$r' um against $r_inf at infinity"
done

# Non-numeric configuration values are located errors (1)
sed 's/^MNUM.*//' "$L" >"$T/mc.zmx"; printf 'MNUM 2 1\nTHIC 1 2 abc\n' >>"$T/mc.zmx"
line=$(wc -l <"$T/mc.zmx")
expect 1 "$T/mc.zmx:$line:10: error: bad number 'abc' for 'THIC'" "$PETZVAL" lens -q "$T/mc.zmx"

# Angle fields past 90 deg with a finite object: not traced, and said
sed -e 's/^YFLN .*/YFLN 0 10 95/' -e '0,/DISZ INFINITY/s//DISZ 1000/' "$L" >"$T/f95.zmx"
expect 0 "$T/f95.zmx: warning: ray aiming: field 3 (0, 95 deg) is not traced: an angle of 90 deg or more cannot come from an object plane at a finite distance" \
	"$PETZVAL" spot "$T/f95.zmx"
grep -q "^  poly  *no rays" "$T/out" && ok || bad "the 95 deg field printed numbers"

# A figure from too few rays: 1 of 127 through a 0.5 mm clear aperture
awk '{print} /^SURF 1\r?$/ {print "  CLAP 0 0.5 0\r"}' "$L" >"$T/clip.zmx"
expect 0 "$T/clip.zmx: warning: spot: field 1 at 0.5876 um: RMS from 1 of 127 rays; too few for a reliable figure" \
	"$PETZVAL" spot "$T/clip.zmx"
# the same in converge: every rung's figure says how many rays made it
expect 0 "$T/clip.zmx: warning: hexapolar 1, field 1: RMS from 3 of 21 rays; too few for a reliable figure" \
	"$PETZVAL" converge --max-rays 10 --reference-rays 4000 "$T/clip.zmx"
expect 0 "" "$PETZVAL" converge --max-rays 10 --reference-rays 4000 --json -q "$T/clip.zmx"
grep -q '"rays_arrived_poly":[[:space:]]*3,' "$T/out" && ok || bad "converge --json: no arrived-ray count"

# Bytes from the input are escaped in messages and tables
printf 'NAME \033[2Jcleared\nENPD 10\nSURF 0\n  DISZ INFINITY\nSURF 1\n  STOP\n  CURV 0.02\n  DISZ 4\n  GLAS ___BLANK 1 0 1.5168 64.17\nSURF 2\n  CURV -0.005\n  DISZ 45.5\nSURF 3\n  CURV x\033]0;t\007\n' >"$T/esc.zmx"
expect 1 "$T/esc.zmx:14:8: error: bad number 'x\\x1b]0;t\\x07' for 'CURV'" "$PETZVAL" lens "$T/esc.zmx"
head -c 4000 "$T/esc.zmx" | sed 's/^  CURV x.*//' >"$T/esc2.zmx"
expect 0 "" "$PETZVAL" lens "$T/esc2.zmx"
grep -q 'lens: \\x1b\[2Jcleared' "$T/out" && ok || bad "the lens name was not escaped"
if tr -d '\n' <"$T/out" | grep -q "$(printf '\033')"; then bad "a raw ESC reached stdout"; else ok; fi

# A binary file: one error, early, always shown
head -c 3000000 /dev/urandom >"$T/binary.zmx"
expect 1 "" "$PETZVAL" lens "$T/binary.zmx"
[ "$(wc -l <"$T/err")" -le 25 ] && ok || bad "binary file: $(wc -l <"$T/err") messages"
grep -q ": error: \(not a ZEMAX prescription\|a NUL byte\)" "$T/err" && ok || bad "binary file: no fatal error shown"

# Exit statuses: one table (petzval(1)); a test per status and command class
printf 'ENPD 10\nSURF 0\n  DISZ INFINITY\nSURF 1\n' >"$T/two.zmx"
printf 'ENPD 10\nSURF 0\n  DISZ INFINITY\nSURF 1\n  STOP\n  CURV 0.02\n  DISZ 4\n  GLAS ___BLANK 1 0 1.5168 64.17\nSURF 2\n  CURV -0.005\n  DISZ 45.5\nSURF 3\n' >"$T/axial.zmx"
expect 1 "$T/axial.zmx: error: pupils: the lens has no off-axis field" "$PETZVAL" pupils "$T/axial.zmx"
expect 1 "$T/axial.zmx: error: ideal: the lens has no off-axis field" "$PETZVAL" ideal "$T/axial.zmx"
expect 1 "$T/axial.zmx: error: distortion: the lens has no off-axis field" "$PETZVAL" distortion "$T/axial.zmx"
expect 1 "$T/two.zmx: error: focus: needs at least 3 surfaces, indices and a primary wavelength" \
	"$PETZVAL" focus "$T/two.zmx"
expect 1 "$T/two.zmx: error: refocus: needs at least 3 surfaces" \
	"$PETZVAL" refocus "$T/two.zmx" --object 1000 -o "$T/two-r.zmx"
mkdir "$T/badagf"
printf 'CC bad catalogue\nNM BADGLASS 2 0 1.5 60 0 0 0\nCD abc 1 2 3 4 5\nLD 0.3 2.5\n' >"$T/badagf/BAD.AGF"
expect 1 "$T/badagf/BAD.AGF:3:4: error: bad number 'abc' for CD coefficient 1 of glass 'BADGLASS'" \
	"$PETZVAL" lens -q --glass-dir "$T/badagf" "$L"
expect 3 "$T/nonexistent: error: cannot open catalogue directory '$T/nonexistent'" \
	"$PETZVAL" lens -q --glass-dir "$T/nonexistent" "$L"
expect 3 "$T/nonexistent: error: cannot read the directory: No such file or directory" \
	"$PETZVAL" bench --read "$T/nonexistent"
# option bounds at parse time (2), quickly
expect 2 "petzval spot: option '--gauss' needs a number from 1 to 1024 (at most 4194304 rays per field and wavelength), not '20000'" \
	"$PETZVAL" spot "$L" --gauss 20000
expect 2 "petzval spot: option '--grid' needs a number from 1 to 2310 (at most 4194304 rays per field and wavelength), not '46341'" \
	"$PETZVAL" spot "$L" --grid 46341
expect 2 "" "$PETZVAL" spot "$L" --grid 100000
expect 2 "" "$PETZVAL" converge "$L" --reference-rays 40000000
# '--' ends the options
cp "$L" "$T/-dash.zmx"
expect 0 "" sh -c 'cd "$1" && "$2" lens -q -- -dash.zmx' sh "$T" "$PETZVAL"
expect 2 "petzval lens: unknown option '-dash.zmx'" sh -c 'cd "$1" && "$2" lens -q -dash.zmx' sh "$T" "$PETZVAL"

# refocus inside the front focal length: refused, said, nothing written (1)
for d in 1 1e-300; do
	expect 1 "$O: error: refocus: object distance '$d' is inside the front focal length (the front focal point is 108.970689 in front of surface 1): the image is virtual and cannot be focused" \
		"$PETZVAL" refocus -q "$O" --object $d -o "$T/virtual.zmx"
	[ ! -e "$T/virtual.zmx" ] && ok || bad "refocus --object $d wrote its output"
done

# petzval stray: in field the window + paraboloid test lens gives T A_pupil / A_det =
# 0.99^4 (25^2 - 2^2) / 2^2 = 149.13; its flux budget adds up to 1; threads do not matter
W=tests/data/stray/window_parabola.zmx
expect 0 "" "$PETZVAL" stray --angles 0 --rays 16384 --threads 2 --json "$W"
python3 -c "
import json, sys
p = json.load(open(sys.argv[1]))['points'][0]
assert abs(p['pst_direct'] - 149.134) < 3 * p['err_direct'] + 0.5, p['pst_direct']
assert abs(p['flux']['sum'] - 1) < 1e-9, p['flux']
assert p['paths'][0]['class'] == 'direct' and p['paths'][0]['n_events'] == 5
" "$T/out" && ok || bad "stray: in-field PST or budget of the window + paraboloid"
expect 0 "" "$PETZVAL" stray --angles 3.25 --rays 4096 --seed 5 --threads 1 prescriptions/sct_2000mm_f10.zmx
sed -n 6p "$T/out" | awk '{print $3, $4}' >"$T/one.pst"
expect 0 "" "$PETZVAL" stray --angles 3.25 --rays 4096 --seed 5 --threads 2 prescriptions/sct_2000mm_f10.zmx
sed -n 6p "$T/out" | awk '{print $3, $4}' | cmp -s - "$T/one.pst" && ok \
	|| bad "stray: 1 and 2 threads differ: $(cat "$T/one.pst") / $(sed -n 6p "$T/out")"
grep -q "^  flux (fraction of the source): .*; sum 1.000000000$" "$T/out" && ok \
	|| bad "stray: flux budget: $(grep 'flux (' "$T/out")"
grep -q "^paths at 3.25 deg, azimuth 0 deg: " "$T/out" && grep -q "critical objects" "$T/out" && ok \
	|| bad "stray: no path table"
# with the baffles no straight or ghost path reaches the detector at 3.25 deg
# (test_telescope.c: closed up to 4.06 deg): the direct and ghost columns are 0
# and the top path is a scatter path
sed -n 6p "$T/out" | awk '{exit !($6 == 0 && $7 == 0 && $8 > 0)}' && ok \
	|| bad "stray: baffled 3.25 deg has direct or ghost flux: $(sed -n 6p "$T/out")"
grep -q "^     1  .* scatter  " "$T/out" && ok || bad "stray: the top path at 3.25 deg is not scatter"
grep -q "^mount: prescriptions/sct_2000mm_f10.mount.json$" "$T/out" && ok || bad "stray: sidecar not read"
expect 0 "" "$PETZVAL" stray --no-mount --angles 0 --rays 2048 prescriptions/sct_2000mm_f10.zmx
grep -q "^mount: none$" "$T/out" && ok || bad "stray --no-mount"
expect 0 "" "$PETZVAL" stray --ring --angles 0 --rays 2048 "$W"
grep -Eq "^0 +ring +[0-9]" "$T/out" && ok || bad "stray --ring: azimuth column: $(grep '^0 ' "$T/out")"
expect 2 "petzval stray: option '--angles' needs angles from 0 to below 90 degrees, not '95'" \
	"$PETZVAL" stray --angles 0,95 "$W"
expect 2 "petzval stray: option '--error' needs a relative error between 0 and 1, not '2'" \
	"$PETZVAL" stray --error 2 "$W"
expect 2 "petzval stray: option '--rays' needs a whole number >= 1, not '1.5'" \
	"$PETZVAL" stray --rays 1.5 "$W"
expect 2 "petzval stray: unknown option '--bogus'" "$PETZVAL" stray --bogus "$W"
expect 2 "" "$PETZVAL" stray
expect 3 "" "$PETZVAL" stray --mount "$T/none.mount.json" "$W"

# petzval render: the model said on stderr and in the EXR, the named layers,
# the flux bookkeeping, the same image with 1 and 2 threads, usage errors.
W=tests/data/render/wall.json
expect 0 "petzval render: model 'ideal' (the scene has no prescription)" \
	"$PETZVAL" render "$W" -o "$T/w1.exr" --preview "$T/w1.png" --threads 1
awk '/^  source /{s=$2} /^  balance /{b=$2} END{exit !(s > 0 && b * b <= 1e-18 * s * s)}' "$T/out" && ok \
	|| bad "render report: the flux balance is not zero: $(grep balance "$T/out")"
[ -s "$T/w1.png" ] && ok || bad "render wrote no preview"
expect 0 "" "$PETZVAL" render "$W" -o "$T/w2.exr" --threads 2 --json
python3 -c "
import json, sys
f = json.load(open(sys.argv[1]))['flux']
rest = f['detected'] + f['absorbed'] + f['escaped'] + f['roulette']
assert f['source'] > 0 and abs(f['source'] - rest) <= 1e-9 * f['source'], f
" "$T/out" && ok || bad "render --json: detected + absorbed + escaped + roulette is not the source"
if command -v exrheader >/dev/null 2>&1; then
	exrheader "$T/w1.exr" >"$T/hdr" 2>&1 && ok || bad "exrheader cannot read the render"
	for ch in direct.Y direct_err.Y ghost.R scatter.B sum.G sum_err.Y; do
		grep -q "^ *$ch, 32-bit floating-point" "$T/hdr" && ok || bad "EXR lacks channel $ch"
	done
	grep -q '^model (type string): "ideal"' "$T/hdr" && ok || bad "EXR lacks the model"
	grep -q '^samples (type string): "2"' "$T/hdr" && ok || bad "EXR lacks the samples"
	grep -q '^seed (type string): "3"' "$T/hdr" && ok || bad "EXR lacks the seed"
	grep -q '^petzvalVersion (type string)' "$T/hdr" && ok || bad "EXR lacks the version"
fi
# same seed, same pixels whatever the thread count (the files differ only in nothing)
cmp -s "$T/w1.exr" "$T/w2.exr" && ok || bad "1 and 2 threads gave different images"
# the preview of one layer: through the ideal lens the sum is the direct layer
# (no ghost, no scatter), so their previews are the same, and the ghost
# layer's preview is another (black) image; a stop brighter differs
expect 0 "" "$PETZVAL" render "$W" -o "$T/w3.exr" --preview "$T/w3.png" --preview-layer direct --threads 1
cmp -s "$T/w1.png" "$T/w3.png" && ok || bad "the direct layer's preview differs from the sum's"
expect 0 "" "$PETZVAL" render "$W" -o "$T/w3g.exr" --preview "$T/w3g.png" --preview-layer ghost --threads 1
cmp -s "$T/w1.png" "$T/w3g.png" && bad "--preview-layer ghost previewed the sum" || ok
expect 0 "" "$PETZVAL" render "$W" -o "$T/w4.exr" --preview "$T/w4.png" --preview-stops 1 --threads 1
cmp -s "$T/w1.png" "$T/w4.png" && bad "--preview-stops 1 changed nothing" || ok
# a crop of the whole sensor is the image itself; a window past the edge is refused
expect 0 "" "$PETZVAL" render "$W" -o "$T/w5.exr" --crop 0,0,24,16 --threads 1
cmp -s "$T/w1.exr" "$T/w5.exr" && ok || bad "a crop of the whole sensor changed the image"
# a window inside it is an image of the window's size
expect 0 "" "$PETZVAL" render "$W" -o "$T/w5c.exr" --crop 3,2,8,6 --threads 1
if command -v exrheader >/dev/null 2>&1; then
	exrheader "$T/w5c.exr" | grep -q '^dataWindow (type box2i): (0 0) - (7 5)$' && ok \
		|| bad "--crop 3,2,8,6 did not give an 8 x 6 image"
fi
expect 2 "petzval render: option '--crop' 20,0,5,16 is not inside the sensor's 24 x 16 pixels" \
	"$PETZVAL" render "$W" -o "$T/x.exr" --crop 20,0,5,16
expect 2 "petzval render: option '--crop' takes I,J,NX,NY (whole numbers, I, J >= 0, NX, NY >= 1), not '1,2,3'" \
	"$PETZVAL" render "$W" -o "$T/x.exr" --crop 1,2,3
# the ghost layer's own preview: the ideal lens has no ghosts, so it is black
expect 0 "" "$PETZVAL" render "$W" -o "$T/w6.exr" --ghost-preview "$T/w6g.png" --light-chunks 8 --threads 1
[ -s "$T/w6g.png" ] && ok || bad "render wrote no ghost preview"
if command -v python3 >/dev/null 2>&1; then
	python3 -c 'import sys, zlib, struct
d = open(sys.argv[1], "rb").read(); i = 8; z = b""; w = 0
while i < len(d):
    n, = struct.unpack(">I", d[i:i + 4]); t = d[i + 4:i + 8]
    if t == b"IHDR": w, = struct.unpack(">I", d[i + 8:i + 12])
    if t == b"IDAT": z += d[i + 8:i + 8 + n]
    i += 12 + n
r = zlib.decompress(z); row = 1 + 3 * w
sys.exit(0 if w and not any(b for k, b in enumerate(r) if k % row) else 1)' "$T/w6g.png" && ok || bad "the ghost preview of an ideal lens is not black"
fi
expect 2 "petzval render: option '--light-chunks' must be a number above 0, at most 1e6, not '0'" \
	"$PETZVAL" render "$W" -o "$T/x.exr" --light-chunks 0
expect 2 "petzval render: option '--preview-layer' takes 'sum', 'direct', 'ghost' or 'scatter', not 'flare'" \
	"$PETZVAL" render "$W" -o "$T/x.exr" --preview-layer flare
expect 2 "petzval render: option '--preview-stops' must be within -30 to 30, not '40'" \
	"$PETZVAL" render "$W" -o "$T/x.exr" --preview-stops 40
expect 2 "petzval render: option '--model' takes 'auto', 'ideal', 'lens' or 'device', not 'pinhole'" \
	"$PETZVAL" render "$W" -o "$T/x.exr" --model pinhole
expect 2 "petzval render: option '--sampling' takes 'pupil', 'rear' or 'rear-surface', not 'housing'" \
	"$PETZVAL" render "$W" -o "$T/x.exr" --sampling housing
expect 2 "petzval render: no output given (-o OUT.exr)" "$PETZVAL" render "$W"
expect 2 "petzval render: option '--time' must be a positive number of seconds, not '-1'" \
	"$PETZVAL" render "$W" -o "$T/x.exr" --time -1
expect 1 "" "$PETZVAL" render "$W" -o "$T/x.exr" --model lens
[ ! -e "$T/x.exr" ] && ok || bad "a failed render wrote its output"
# media: the estimator said on stderr and in the EXR; a bad value is a located error
WF=tests/data/render/wall-fog.json
expect 0 "petzval render: medium 'fog' (fills the scene): path tracing (chosen): transport optical depth 0.184 across 4000 mm, albedo 0.9, g 0.85" \
	"$PETZVAL" render "$WF" -o "$T/fog.exr" --threads 1
if command -v exrheader >/dev/null 2>&1; then
	exrheader "$T/fog.exr" 2>&1 | grep -q "^media (type string): \"medium 'fog' (fills the scene): path tracing" \
		&& ok || bad "EXR lacks the media"
fi
expect 1 "tests/data/render/wall-fog-bad.json: /media/0/albedo: error: expected a number in [0, 1], got 1.2" \
	"$PETZVAL" render tests/data/render/wall-fog-bad.json -o "$T/x.exr"
# a device run says which effects it traces and which it skips (a reflector
# with black mounts: no ghost, no split, no scatter); --all-effects traces
# them all and gives the same image (the same layer means)
WH=tests/data/render/hubble-sky.json
expect 0 "petzval render: device: ghosts skipped: no refracting lens face, ghost light tracing of 1 area light skipped: no ghost, Fresnel splitting skipped: no surface both reflects and refracts, scatter skipped: no scattering surface, media skipped: none in the scene" \
	"$PETZVAL" render "$WH" -o "$T/h1.exr" --threads 1 --json
grep -q '"light_chunks":[[:space:]]*0,' "$T/out" && ok || bad "the reflector's run traced light chunks"
grep '"mean"' "$T/out" >"$T/h1.means"
expect 0 "" "$PETZVAL" render "$WH" -o "$T/h2.exr" --threads 1 --json --all-effects
grep -q '"light_chunks":[[:space:]]*0,' "$T/out" && bad "--all-effects traced no light chunk" || ok
grep '"mean"' "$T/out" | cmp -s - "$T/h1.means" && ok || bad "--all-effects changed the image"
if command -v exrheader >/dev/null 2>&1; then
	exrheader "$T/h1.exr" 2>&1 | grep -q '^effects (type string): "ghosts skipped: no refracting lens face, ' \
		&& ok || bad "EXR lacks the effects"
fi
# a scene glass by catalogue name; one no catalogue has is a located error
expect 0 "" "$PETZVAL" render tests/data/render/wall-glass.json -o "$T/glass.exr" --threads 1
expect 1 "tests/data/render/wall-glass-bad.json: /materials/window/glass: error: glass 'N-BK8' is not in any loaded catalogue" \
	"$PETZVAL" render tests/data/render/wall-glass-bad.json -o "$T/x.exr"
# a medium in a lens element: the device model, the estimator said; a missing element is located
expect 0 "petzval render: model 'device' (a medium in a lens element)" \
	"$PETZVAL" render examples/scenes/dgauss-milky-glare.json -o "$T/milky.exr" --crop 99,49,2,2 --spp 1 --threads 1
grep -qxF "petzval render: medium 'milky N-SSK2' (inside lens element 1, surfaces 1-2): path tracing (chosen): transport optical depth 0.0292 across 8.75 mm, albedo 1, g 0.9" "$T/err" \
	&& ok || bad "render: no estimator line for the lens medium: $(cat "$T/err")"
expect 1 "tests/data/render/milky-bad.json: /media/0/element: error: element 9 is not an element of the lens (1 to 6)" \
	"$PETZVAL" render tests/data/render/milky-bad.json -o "$T/x.exr"
# Ctrl-C stops cleanly and writes what is done
if command -v timeout >/dev/null 2>&1; then
	timeout --preserve-status -s INT 3 "$PETZVAL" render "$W" -o "$T/int.exr" --spp 100000000 --threads 2 \
		>"$T/out" 2>"$T/err"
	st=$?
	[ "$st" = 0 ] && ok || bad "render after Ctrl-C exited $st"
	grep -q "^petzval render: interrupted: writing the [0-9]* samples per pixel done$" "$T/err" \
		&& ok || bad "render after Ctrl-C: $(cat "$T/err")"
	[ -s "$T/int.exr" ] && ok || bad "render after Ctrl-C wrote no image"
fi

# petzval receivers: a bare panel's luminance (1000 cd/m^2) and its illuminance
# within the 30 deg cone (pi 1000 sin^2 30 deg = 785.4 lx) by both estimators,
# one EXR and preview per receiver, the same map with 1 and 2 threads, the
# light guide's choice said on stderr, usage and input errors.
R=tests/data/receivers/panel.json
expect 0 "petzval receivers: receiver 'lum': forward light tracing (asked for); no medium behind it" \
	"$PETZVAL" receivers "$R" --estimator forward --photons 200000 --threads 1 --json \
	-o "$T/p.exr" --preview "$T/p.png"
cp "$T/out" "$T/p1.json"
for e in forward backward; do
	[ $e = backward ] && expect 0 "" "$PETZVAL" receivers "$R" --estimator backward --spp 256 --json
	python3 -c "
import json, math, sys
r = json.load(open(sys.argv[1]))['receivers']
want = [1000.0, 1000.0 * math.pi * math.sin(math.radians(30)) ** 2]
for k in range(2):
    assert r[k]['estimator'] == sys.argv[2], r[k]['estimator']
    assert 0 < r[k]['mean_error'] < 0.05 * want[k], r[k]
    assert abs(r[k]['mean'] - want[k]) < 4 * r[k]['mean_error'] + 1e-3 * want[k], (r[k]['mean'], want[k])
    assert len(r[k]['map']) == 2 and len(r[k]['map'][0]) == 2 and len(r[k]['points']) == 9
assert r[0]['unit'] == 'cd/m^2' and r[1]['unit'] == 'lx'
" "$T/out" $e && ok || bad "receivers $e: the panel's luminance or illuminance is off: $(cat "$T/out")"
done
[ -s "$T/p-lum.exr" ] && [ -s "$T/p-ill.exr" ] && [ -s "$T/p-lum.png" ] && ok \
	|| bad "receivers: no EXR or preview per receiver"
expect 0 "" "$PETZVAL" receivers "$R" --estimator forward --photons 200000 --threads 2 --json
python3 -c "
import json, sys
a, b = (json.load(open(f))['receivers'] for f in sys.argv[1:3])
assert all(x['map'] == y['map'] and x['map_error'] == y['map_error'] for x, y in zip(a, b))
" "$T/p1.json" "$T/out" && ok || bad "receivers: 1 and 2 threads gave different maps"
if command -v exrheader >/dev/null 2>&1; then
	exrheader "$T/p-lum.exr" >"$T/hdr" 2>&1 && ok || bad "exrheader cannot read the map"
	for ch in luminance.Y luminance_err.Y; do
		grep -q "^ *$ch, 32-bit floating-point" "$T/hdr" && ok || bad "map EXR lacks channel $ch"
	done
	grep -q '^estimator (type string): "forward"' "$T/hdr" && ok || bad "map EXR lacks the estimator"
	grep -q '^units (type string): "cd/m^2"' "$T/hdr" && ok || bad "map EXR lacks the units"
fi
expect 0 "petzval receivers: receiver 'top': forward light tracing (chosen: the medium fills a refracting solid, whose light enters through faces next-event estimation from inside cannot see through); medium 'PMMA volume scatter' (inside an object): path tracing (chosen): transport optical depth 0.0301 across 4 mm, albedo 0.999, g 0.7" \
	"$PETZVAL" receivers examples/scenes/lightguide.json --photons 20000 --threads 1
grep -q "^9-point " "$T/out" && grep -q "^min/max " "$T/out" && ok || bad "receivers: no uniformity figures"
expect 2 "petzval receivers: option '--estimator' takes 'auto', 'forward' or 'backward', not 'sideways'" \
	"$PETZVAL" receivers "$R" --estimator sideways
expect 2 "petzval receivers: the scene has no receiver 'nope'" "$PETZVAL" receivers "$R" --receiver nope
expect 1 "tests/data/render/wall.json: error: the scene has no receivers (key 'receivers')" \
	"$PETZVAL" receivers tests/data/render/wall.json

# The examples of the man pages run (lines '.Dl $ petzval ...').
for page in man/*.1; do
	grep '^\.Dl \$ petzval ' "$page" | sed 's/^\.Dl \$ petzval //' | while read -r args; do
		# shellcheck disable=SC2086
		if ( mkdir -p "$T/ex" && cd "$T/ex" && cp -r "$TOP/prescriptions" "$TOP/examples" . 2>/dev/null; "$PETZVAL" $args ) \
			>/dev/null 2>"$T/ex.err"; then echo pass; else echo "fail $page: petzval $args"; fi
	done
done >"$T/examples"
while read -r r; do
	case $r in pass) ok;; *) bad "$r";; esac
done <"$T/examples"

echo "cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
