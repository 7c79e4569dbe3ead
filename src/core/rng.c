/*
** Counter-based random numbers (SplitMix64 finaliser as a hash).
*/
#include "rng.h"

/* The SplitMix64 output function (Steele, Lea and Flood 2014; the constants
 * are those of Java's SplittableRandom). */
static uint64_t mix64(uint64_t z)
{
	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
	return z ^ (z >> 31);
}

#define GOLDEN 0x9e3779b97f4a7c15u   /* 2^64 / golden ratio, SplitMix64's increment */

uint64_t pz_rng_stream_key(uint64_t seed, uint64_t stream)
{
	return mix64(mix64(seed + GOLDEN) ^ (stream * GOLDEN + 0x632be59bd9b4e019u));
}

uint64_t pz_rng_bits_at(uint64_t key, uint64_t index)
{
	return mix64(key + index * GOLDEN);
}

uint64_t pz_rng_bits(uint64_t seed, uint64_t stream, uint64_t index)
{
	return pz_rng_bits_at(pz_rng_stream_key(seed, stream), index);
}

double pz_rng_uniform(uint64_t seed, uint64_t stream, uint64_t index)
{
	/* the top 53 bits, scaled by 2^-53 */
	return (double)(pz_rng_bits(seed, stream, index) >> 11) * 0x1.0p-53;
}
