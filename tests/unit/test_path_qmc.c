/*
** The stratified numbers of a pixel's camera paths (src/nonseq/path_qmc.h)
** and the path's random numbers (pz_path_rand): the nets they must form,
** the dimensions left to random numbers, uniformity over pixels.
*/
#include <criterion/criterion.h>
#include <math.h>

#include "core/rng.h"
#include "nonseq/path.h"
#include "nonseq/path_qmc.h"

/* The stratified numbers of path i of pixel pix under seed. */
static struct pz_path_qmc path_of(uint64_t seed, uint64_t pix, uint32_t i)
{
	struct pz_path_qmc q;
	pz_path_qmc_pixel(&q, seed, pix);
	q.index = i;
	return q;
}

/* The numbers (k, k + 1) of vertex v for the first 2^m paths of a pixel put
 * exactly one point in every elementary interval of area 2^-m: a (0, m,
 * 2)-net in base 2. */
static void assert_net(uint64_t pix, int v, int k, int m)
{
	int n = 1 << m;
	double u[256][2];
	for (int i = 0; i < n; i++) {
		struct pz_path_qmc q = path_of(5, pix, (uint32_t)i);
		u[i][0] = pz_path_qmc_number(&q, v, k);
		u[i][1] = pz_path_qmc_number(&q, v, k + 1);
		cr_assert(u[i][0] >= 0.0 && u[i][0] < 1.0 && u[i][1] >= 0.0 && u[i][1] < 1.0);
	}
	for (int a = 0; a <= m; a++) {
		int nx = 1 << a, ny = 1 << (m - a);
		int count[256] = { 0 };
		for (int i = 0; i < n; i++)
			count[(int)(u[i][0] * nx) * ny + (int)(u[i][1] * ny)]++;
		for (int c = 0; c < n; c++)
			cr_assert_eq(count[c], 1, "pixel %llu, dims %d-%d, %d x %d cells: cell %d has %d",
			             (unsigned long long)pix, k, k + 1, nx, ny, c, count[c]);
	}
}

Test(path_qmc, first_vertex_pairs_are_nets)
{
	for (uint64_t pix = 0; pix < 20; pix++) {
		assert_net(pix, 0, PZ_QMC_POINT, 6);
		assert_net(pix, 0, PZ_QMC_BSDF + 1, 8);
	}
}

Test(path_qmc, roulette_is_stratified_at_every_vertex)
{
	/* the first 64 paths of a pixel: one roulette number in each 1/64, at the
	 * vertices whose seeds the pixel keeps and past them */
	for (int v = 0; v < PZ_QMC_CACHED_VERTS + 3; v++) {
		int count[64] = { 0 };
		for (uint32_t i = 0; i < 64; i++) {
			struct pz_path_qmc q = path_of(9, 123, i);
			double u = pz_path_qmc_number(&q, v, PZ_QMC_ROULETTE);
			cr_assert(u >= 0.0 && u < 1.0, "vertex %d: %g", v, u);
			count[(int)(u * 64)]++;
		}
		for (int c = 0; c < 64; c++)
			cr_assert_eq(count[c], 1, "vertex %d, interval %d: %d", v, c, count[c]);
	}
}

Test(path_qmc, what_is_left_to_random_numbers)
{
	struct pz_path_qmc q = path_of(1, 7, 3);
	for (int k = 0; k < PZ_QMC_N; k++) {
		cr_assert(isfinite(pz_path_qmc_number(&q, 0, k)), "vertex 0, number %d", k);
		for (int v = 1; v < 5; v++)
			cr_assert_eq(isfinite(pz_path_qmc_number(&q, v, k)), k == PZ_QMC_ROULETTE,
			             "vertex %d, number %d", v, k);
	}
	cr_assert(isnan(pz_path_qmc_number(&q, -1, 0)));
	cr_assert(isnan(pz_path_qmc_number(&q, 0, PZ_QMC_N)));
	/* the tests' comparison: the first vertex's light choice alone */
	q.light_only = true;
	for (int v = 0; v < 3; v++)
		for (int k = 0; k < PZ_QMC_N; k++)
			cr_assert_eq(isfinite(pz_path_qmc_number(&q, v, k)), v == 0 && k == PZ_QMC_LIGHT);
}

Test(path_qmc, uniform_over_pixels)
{
	/* each number is uniform on its own: over 20000 pixels the first path's
	 * numbers have mean 1/2 and variance 1/12 (4 standard errors) and fall
	 * in the quarters of [0, 1) equally (chi-square, 3 degrees of freedom,
	 * below its 0.9999 quantile 21.1) */
	const int n = 20000;
	const int dims[4][2] = { { 0, PZ_QMC_LIGHT }, { 0, PZ_QMC_POINT + 1 }, { 0, PZ_QMC_BSDF + 2 },
	                         { 4, PZ_QMC_ROULETTE } };
	for (int d = 0; d < 4; d++) {
		double s = 0.0, s2 = 0.0;
		int quarter[4] = { 0 };
		for (int p = 0; p < n; p++) {
			struct pz_path_qmc q = path_of(3, (uint64_t)p, 0);
			double u = pz_path_qmc_number(&q, dims[d][0], dims[d][1]);
			s += u;
			s2 += u * u;
			quarter[(int)(4.0 * u)]++;
		}
		double mean = s / n, var = s2 / n - mean * mean;
		cr_assert_lt(fabs(mean - 0.5), 4.0 * sqrt(1.0 / 12.0 / n), "dims %d: mean %.5f", d, mean);
		cr_assert_lt(fabs(var - 1.0 / 12.0), 4.0 * sqrt(1.0 / 180.0 / n), "dims %d: var %.5f", d, var);
		double chi2 = 0.0;
		for (int k = 0; k < 4; k++)
			chi2 += (quarter[k] - n / 4.0) * (quarter[k] - n / 4.0) / (n / 4.0);
		cr_assert_lt(chi2, 21.1, "dims %d: chi-square %.2f", d, chi2);
	}
}

Test(path_qmc, pixels_are_scrambled_apart)
{
	/* two pixels' first vertex numbers for the same path index differ */
	int same = 0;
	for (uint32_t i = 0; i < 64; i++) {
		struct pz_path_qmc a = path_of(1, 10, i), b = path_of(1, 11, i);
		same += pz_path_qmc_number(&a, 0, PZ_QMC_BSDF) == pz_path_qmc_number(&b, 0, PZ_QMC_BSDF);
	}
	cr_assert_eq(same, 0);
}

Test(path_qmc, path_rand_is_the_counter_rng)
{
	/* the path's numbers with the stream's key made once are pz_rng_uniform's */
	struct pz_path_rng r = { .seed = 77, .stream = 0x123456789ull };
	for (uint64_t k = 0; k < 1000; k++)
		cr_assert_eq(pz_path_rand(&r), pz_rng_uniform(77, 0x123456789ull, k), "number %llu",
		             (unsigned long long)k);
	cr_assert_eq(pz_rng_bits(5, 6, 7), pz_rng_bits_at(pz_rng_stream_key(5, 6), 7));
}
