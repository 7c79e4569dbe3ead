#!/bin/sh
# Veiling glare of a milky lens element, as ISO 9358 measures it: the image
# of a black patch (a light trap) in a uniformly bright field. The double
# Gauss with bulk scatter in its front element (a medium in a lens element,
# examples/scenes/dgauss-milky-glare.json) and the same lens clear
# (dgauss-clear-glare.json), both modelled as a device. For each: a full
# frame render with its preview (OUT/dgauss-LENS-glare.png), then
# the sum layer's mean illuminance over 8 x 8 pixels in the middle of the
# patch's image (E_black) and over 8 x 8 pixels of the bright field 11 mm to
# its right (E_field), rendered as crops with many samples; the veiling glare
# index is E_black / E_field.
#
# Usage: sh examples/lens-glare.sh   (from the top of the checkout)
# PETZVAL names the binary (default build/petzval); OUT the preview directory
# (default examples/previews); SPP the full frames' samples per pixel
# (default 128); CROP_SPP the crops' (default 2048).
set -e
PETZVAL=${PETZVAL:-build/petzval}
OUT=${OUT:-examples/previews}
SPP=${SPP:-128}
CROP_SPP=${CROP_SPP:-2048}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$OUT"
# the sum layer's mean (lx) of a crop I,J,NX,NY of scene $1
crop_mean() {
	"$PETZVAL" render "$1" -o "$tmp/crop.exr" --crop "$2" --spp "$CROP_SPP" -q 2>/dev/null |
		awk '$1 == "sum" { print $2 }'
}
printf '%-6s %12s %12s %10s\n' lens 'E_black lx' 'E_field lx' 'VGI %'
for lens in clear milky; do
	scene=examples/scenes/dgauss-$lens-glare.json
	"$PETZVAL" render "$scene" -o "$tmp/$lens.exr" --preview "$OUT/dgauss-$lens-glare.png" \
		--spp "$SPP" -q >"$tmp/$lens.txt" 2>&1
	black=$(crop_mean "$scene" 96,46,8,8)
	field=$(crop_mean "$scene" 140,46,8,8)
	awk -v l="$lens" -v b="$black" -v f="$field" \
		'BEGIN { printf "%-6s %12.4g %12.4g %10.2f\n", l, b, f, 100 * b / f }'
done
