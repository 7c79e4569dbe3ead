/*
** The stratified numbers of a pixel's camera paths (path_qmc.h).
*/
#include "path_qmc.h"

#include <math.h>
#include <pthread.h>

#include "../core/rng.h"

/* A hash of x whose every bit depends on itself and the lower bits only
 * (additions and multiplications by even numbers), after Laine and Karras
 * with the constants of Burley 2020. */
static uint32_t lk_hash(uint32_t x, uint32_t seed)
{
	x += seed;
	x ^= x * 0x6c50b47cu;
	x ^= x * 0xb82f1e52u;
	x ^= x * 0xc7afe638u;
	x ^= x * 0x8d22f6e6u;
	return x;
}

static uint32_t reverse_bits(uint32_t x)
{
	x = __builtin_bswap32(x);   /* the bytes reversed, then the bits within each */
	x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
	x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
	return ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
}

/* Owen scrambling (nested uniform) of the 32-bit fraction v. */
static uint32_t owen(uint32_t v, uint32_t seed)
{
	return reverse_bits(lk_hash(reverse_bits(v), seed));
}

/* The second dimension of Sobol's sequence as a 32-bit fraction: its
 * generator matrix is Pascal's triangle mod 2 (the direction numbers 1/2,
 * 3/4, 5/8, 15/16, ...), so that with the radical inverse as the first it
 * is a (0, 2)-sequence in base 2: any 2^k consecutive points from a multiple
 * of 2^k put one point in each elementary interval of area 2^-k. The map is
 * linear over GF(2), so it is the xor of one table entry per byte of i (the
 * shuffled index has all 32 bits: a loop over them took 32 steps). */
static uint32_t sobol2_byte[4][256];
static pthread_once_t sobol2_once = PTHREAD_ONCE_INIT;

static void sobol2_init(void)
{
	uint32_t v[32];
	v[0] = 1u << 31;
	for (int j = 1; j < 32; j++)
		v[j] = v[j - 1] ^ (v[j - 1] >> 1);
	for (int b = 0; b < 4; b++)
		for (int x = 0; x < 256; x++) {
			uint32_t r = 0;
			for (int j = 0; j < 8; j++)
				if (x >> j & 1)
					r ^= v[8 * b + j];
			sobol2_byte[b][x] = r;
		}
}

static uint32_t sobol2(uint32_t i)
{
	return sobol2_byte[0][i & 0xff] ^ sobol2_byte[1][i >> 8 & 0xff] ^
	       sobol2_byte[2][i >> 16 & 0xff] ^ sobol2_byte[3][i >> 24];
}

/* Per vertex PZ_QMC_SEEDS_PER_VERTEX seeds: per group an index shuffle, per
 * dimension a scramble. For dimension k: the seed of its group's shuffle, of its own scramble, and
 * whether it is a pair's second number (Sobol) rather than the first (the
 * radical inverse). */
static const unsigned char shuffle_seed[PZ_QMC_N] = { 0, 2, 2, 5, 7, 7, 10 };
static const unsigned char scramble_seed[PZ_QMC_N] = { 1, 3, 4, 6, 8, 9, 11 };
static const bool second[PZ_QMC_N] = { false, false, true, false, false, true, false };

static uint32_t hashed_seed(uint64_t key, int v, int j)
{
	uint64_t at = (uint64_t)v * PZ_QMC_SEEDS_PER_VERTEX + (uint64_t)j;
	return (uint32_t)(pz_rng_bits_at(key, at) >> 32);
}

/* Where the pixel keeps the roulette's seed (shuffle or scramble) of vertex
 * 1 <= v < PZ_QMC_CACHED_VERTS: after the first vertex's, two a vertex. */
static int roulette_slot(int v, bool scramble)
{
	return PZ_QMC_SEEDS_PER_VERTEX + 2 * (v - 1) + (scramble ? 1 : 0);
}

void pz_path_qmc_pixel(struct pz_path_qmc *q, uint64_t seed, uint64_t pixel)
{
	pthread_once(&sobol2_once, sobol2_init);
	q->key = pz_rng_stream_key(seed, 0x7e7e000000000000ull | pixel);
	for (int j = 0; j < PZ_QMC_SEEDS_PER_VERTEX; j++)
		q->seed[j] = hashed_seed(q->key, 0, j);
	for (int v = 1; v < PZ_QMC_CACHED_VERTS; v++) {
		q->seed[roulette_slot(v, false)] = hashed_seed(q->key, v, shuffle_seed[PZ_QMC_ROULETTE]);
		q->seed[roulette_slot(v, true)] = hashed_seed(q->key, v, scramble_seed[PZ_QMC_ROULETTE]);
	}
	q->index = 0;
	q->light_only = false;
}

/* Seed j of vertex v: kept for the first vertex and the early roulettes. */
static uint32_t seed_of(const struct pz_path_qmc *q, int v, int j)
{
	if (v == 0)
		return q->seed[j];
	bool shuffle = j == shuffle_seed[PZ_QMC_ROULETTE];
	bool scramble = j == scramble_seed[PZ_QMC_ROULETTE];
	if (v < PZ_QMC_CACHED_VERTS && (shuffle || scramble))
		return q->seed[roulette_slot(v, scramble)];
	return hashed_seed(q->key, v, j);
}

double pz_path_qmc_number(const struct pz_path_qmc *q, int v, int k)
{
	if (!pz_path_qmc_stratified(q, v, k))
		return NAN;
	uint32_t i = owen(q->index, seed_of(q, v, shuffle_seed[k]));
	/* owen(reverse_bits(i)) with its two inner reversals cancelled */
	uint32_t x = second[k] ? owen(sobol2(i), seed_of(q, v, scramble_seed[k]))
	                       : reverse_bits(lk_hash(i, seed_of(q, v, scramble_seed[k])));
	return (double)x * (1.0 / 4294967296.0);
}
