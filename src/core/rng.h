/*
** Counter-based random numbers: sample k of stream s under seed is a pure
** function of (seed, s, k), so a result drawn from it does not depend on the
** thread count or on the order in which samples are taken.
*/
#ifndef PZ_CORE_RNG_H
#define PZ_CORE_RNG_H

#include <stdint.h>

/*
** 64 random bits for (seed, stream, index): the SplitMix64 finaliser (Steele,
** Lea and Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014)
** applied three times, folding in the seed, the stream and the index in turn.
** Every input bit changes about half the output bits.
*/
uint64_t pz_rng_bits(uint64_t seed, uint64_t stream, uint64_t index);

/* pz_rng_bits in two steps, for many indices of one stream: the stream's key
 * once, then pz_rng_bits(seed, stream, index) ==
 * pz_rng_bits_at(pz_rng_stream_key(seed, stream), index). */
uint64_t pz_rng_stream_key(uint64_t seed, uint64_t stream);
uint64_t pz_rng_bits_at(uint64_t key, uint64_t index);

/* A uniform double in [0, 1) on the 2^-53 lattice, from pz_rng_bits. */
double pz_rng_uniform(uint64_t seed, uint64_t stream, uint64_t index);

#endif
