/*
** The stratified numbers of a pixel's camera paths: at the first scene vertex
** of a camera path the light choice, the light point, the event and
** direction of the continuation and the roulette (PZ_QMC_* below), and at
** every later vertex the roulette, come from sequences over the paths of the
** pixel instead of from independent random numbers, so that after 1, 2, 4,
** ... paths a pixel's lamp choices are spread evenly over [0, 1), its light
** points and directions are stratified jointly over their square, and at
** each depth the share of its paths that survive the roulette is the
** expected one, not a binomial draw.
**
** Measured on the room (examples/scenes/room-4m.json, the lens model, 64
** spp): stratifying the roulette of every vertex lowers the direct layer's
** RMS error by 9% (0.0337 -> 0.0306), about as much as stratifying all seven
** numbers of every vertex (0.0310), which costs five times a random number
** per number for it; the roulette of a room of high albedo is most of the
** noise of its deep bounces.
**
** Each group of dimensions (the light choice; the light point's pair; the
** event; the direction's pair; the roulette) of each vertex is an
** Owen-scrambled (0, 1)- or (0, 2)-sequence in base 2 (the radical inverse,
** with the second Sobol dimension for a pair's second number) of the path's
** index in the pixel, itself shuffled by a nested uniform scramble of its own
** seed (padding: Burley, "Practical hash-based Owen scrambling", JCGT 9(4),
** 2020). The shuffle maps the first 2^k indices onto themselves and the
** scrambles keep the net; the shuffles decorrelate the groups from each
** other, from the vertices before and from the pixel-position dimension
** (base 2 too). The seeds are random per pixel (pz_rng), so every number is
** uniform on its own and the estimate stays unbiased. The numbers are drawn
** when a vertex asks for them: a path that ends early computes none of the
** rest.
*/
#ifndef PZ_NONSEQ_PATH_QMC_H
#define PZ_NONSEQ_PATH_QMC_H

#include <stdbool.h>
#include <stdint.h>

enum { PZ_QMC_LIGHT = 0, PZ_QMC_POINT = 1, PZ_QMC_BSDF = 3, PZ_QMC_ROULETTE = 6, PZ_QMC_N = 7 };

/* The seeds a pixel keeps at hand: the first vertex's 12, then the
 * roulette's 2 of each vertex up to PZ_QMC_CACHED_VERTS (later vertices hash
 * theirs from key). */
#define PZ_QMC_SEEDS_PER_VERTEX 12
#define PZ_QMC_CACHED_VERTS 8
#define PZ_QMC_SEEDS (PZ_QMC_SEEDS_PER_VERTEX + 2 * (PZ_QMC_CACHED_VERTS - 1))

struct pz_path_qmc {
	uint64_t key;          /* the pixel's seed stream */
	uint32_t seed[PZ_QMC_SEEDS];
	uint32_t index;        /* the path's index among the pixel's paths */
	bool light_only;       /* only the first vertex's light choice is stratified (the
	                        * others NAN: the tests' comparison, render.h) */
};

/* Set q up for a pixel, from the render's seed and the pixel's index: its key
 * and seeds; index 0, light_only false. */
void pz_path_qmc_pixel(struct pz_path_qmc *q, uint64_t seed, uint64_t pixel);

/* Whether number k (PZ_QMC_*) of scene vertex v (0: the first) is
 * stratified: every number of the first vertex, the roulette of the later
 * ones; with light_only the first vertex's light choice alone. Inline: the
 * path asks it of seven numbers a vertex. */
static inline bool pz_path_qmc_stratified(const struct pz_path_qmc *q, int v, int k)
{
	if (v < 0 || k < 0 || k >= PZ_QMC_N)
		return false;
	if (q->light_only)
		return v == 0 && k == PZ_QMC_LIGHT;
	return v == 0 || k == PZ_QMC_ROULETTE;
}

/* Number k of scene vertex v of the path, in [0, 1), or NAN where it is not
 * stratified (a random number takes its place). */
double pz_path_qmc_number(const struct pz_path_qmc *q, int v, int k);

#endif
