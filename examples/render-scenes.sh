#!/bin/sh
# The paper's figures as renders (docs/paper.md): one `petzval render` per
# scene of examples/scenes, each writing NAME.exr (layers direct, ghost,
# scatter, sum and their errors) and a tone-mapped NAME.png preview.
#
# - room-4m, room-7m: the room through the 100 mm f/2.8 at 4 m and 7 m
#   (figure 2: depth of field; the lens model, the sequential ray path);
# - hall-ideal, hall-singlet-f4, -f16, -f32: the hall through the ideal
#   17 mm f/4 and through the 17 mm singlet at f/4, f/16, f/32 (figure 5);
# - fisheye-hall: the hall through the Canon EF 15 mm f/2.8 fisheye, traced
#   as the real lens (figures 6 and 7: its distortion, and lateral colour on
#   lamps near the field edge); fisheye-hall-lamp: a 300 x 200 pixel crop of
#   the same view at 4 x the resolution around the lamp 64 deg right, where
#   the colour fringes show;
# - dgauss-lamp-inside, -outside: a bright lamp inside and outside the double
#   Gauss's field, the lens as a device in a black barrel: its ghosts and
#   flare; NAME-ghost.png is the ghost layer's luminance alone, stretched from
#   its 1st to its 99.5th percentile. The ghosts are broad (RMS radii 8 to
#   18 mm on the 50 mm sensor: discs that overlap into a glow, whose edges
#   are contrasts of a few per cent), so the sensor has 100 x 50 pixels, and
#   the light tracer gets 2500 x its default chunks a sample (about 90 % of
#   the time) for the whole 270 s.
# - by name only: room-4m-fog-light, -medium, -dense (the room in fogs of
#   visibility 100, 30 and 10 m) and room-lamps-clear, room-lamps-fog-light,
#   -medium, -dense (looking up at two lamps: their halos in the fogs).
#
# Usage: sh examples/render-scenes.sh [NAME ...]   (from the top of the checkout)
# PETZVAL names the binary (default build/petzval); OUT the output directory
# (default examples/previews); TIME the budget per scene in seconds (default
# 60; the scene's spp otherwise bounds it).
set -e
PETZVAL=${PETZVAL:-build/petzval}
OUT=${OUT:-examples/previews}
TIME=${TIME:-60}
mkdir -p "$OUT"
[ $# -gt 0 ] || set -- room-4m room-7m hall-ideal hall-singlet-f4 hall-singlet-f16 \
	hall-singlet-f32 fisheye-hall fisheye-hall-lamp dgauss-lamp-inside dgauss-lamp-outside
for name in "$@"; do
	case $name in
	fisheye-hall-lamp) opts="--crop 2100,500,300,200" ;;
	dgauss-lamp-*) opts="--spp 4000 --light-chunks 10000 --time 270 --ghost-preview $OUT/$name-ghost.png" ;;
	*) opts= ;;
	esac
	# shellcheck disable=SC2086
	"$PETZVAL" render "examples/scenes/$name.json" -o "$OUT/$name.exr" \
		--preview "$OUT/$name.png" --time "$TIME" $opts >"$OUT/$name.txt"
done
