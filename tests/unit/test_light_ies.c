/*
** An IES light: the flux emitted through pz_light_sample_emit equals the
** flux the reader integrates from the candela table (pz_ies_flux), and the
** frame puts the nadir where light.h says; the light choice's table
** (pz_light_pick_weight) bounds the exact intensity from above.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <string.h>

#include "core/rng.h"
#include "nonseq/light_ies.h"

/* A type C, rotationally symmetric downlight: 1000 cd at the nadir falling to
 * 0 at 90 deg, absolute photometry, LM-63-2002. */
static const char lamp[] =
	"IESNA:LM-63-2002\n"
	"[TEST] petzval light test\n"
	"TILT=NONE\n"
	"1 -1 1 5 1 1 2 0.0 0.0 0.0\n"
	"1.0 1.0 100\n"
	"0 22.5 45 67.5 90\n"
	"0\n"
	"1000 900 700 400 0\n";

Test(light_ies, flux_equals_table)
{
	struct pz_ies *ies = NULL;
	cr_assert_eq(pz_ies_read_buffer("lamp.ies", lamp, strlen(lamp), &ies, NULL), 0);
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_GONIO, "ies");
	pz_light_gonio_from_ies(&l.gonio, ies);
	double ax[3] = { 0, 0, 1 }, c0[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, c0), 0);
	l.unit = PZ_LIGHT_TABLE;
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_A);
	l.pos[2] = 3000.0;
	char why[128];
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	double flux = pz_ies_flux(ies);
	cr_assert_gt(flux, 0.0);
	double s1 = 0, s2 = 0;
	const int N = 100000;
	for (int k = 0; k < N; k++) {
		double pw, w = pz_spectrum_sample_wave(pz_rng_uniform(31, 0, (uint64_t)k), &pw);
		double u[4];
		for (int j = 0; j < 4; j++)
			u[j] = pz_rng_uniform(31, 1 + (uint64_t)j, (uint64_t)k);
		struct pz_light_ray r;
		double v = 0;
		if (pz_light_sample_emit(&l, w, u, &r) == 0) {
			cr_assert_leq(r.dir[2], 1e-12);      /* a downlight: nothing upward */
			v = PZ_KM * r.power * pz_cie_y(w) / pw;
		}
		s1 += v;
		s2 += v * v;
	}
	double m = s1 / N, se = sqrt(fmax(0.0, s2 / N - m * m) / N);
	cr_assert(fabs(m - flux) < 4 * se + 1e-9 * flux, "%.3f +- %.3f vs %.3f lm", m, se, flux);
	/* 3 m straight below: 1000 cd / 9 m^2 in lux, at every wavelength's weight */
	double p[3] = { 0, 0, 0 };
	double u2[2] = { 0.5, 0.5 }, y = 0.0;
	for (int i = 0; i <= 470; i++) {
		double w = (360 + i) * 1e-3;
		struct pz_light_li li;
		cr_assert_eq(pz_light_sample_li(&l, p, w, u2, &li), 0);
		y += li.li * pz_cie_y(w) * ((i == 0 || i == 470) ? 0.5 : 1.0) * 1e-3;
	}
	cr_assert_float_eq(PZ_KM * y, 1000.0 / 9.0, 1e-6, "%.6f lux", PZ_KM * y);
	pz_light_release(&l);
	pz_ies_free(ies);
}

/*
** The pick table of an IES lamp against its exact intensity, at 200000
** directions uniform on the sphere (counter-based, so the same each run), the
** lamp in a tilted frame so the world-to-local turn is part of it; the weight
** is read at 1 m, where lux = cd. Files: the room's two lamps (cos and cos^10
** below the horizon, nothing above), a lamp with no symmetry in phi
** (b90-90-270: 1000 cos t (1 + 0.5 sin p), unfolded from a half table), one
** in two quadrants (quad-0-90), and an isotropic one (light in every
** direction, both halves of the octahedral map). Asserted:
** - never 0, and never below the floor, 1e-3 of the peak (cd at 1 m), in any
**   direction: what keeps the light choice unbiased;
** - where the lamp has light, weight >= I (1 - 1e-3) in all but 1e-4 of the
**   directions, and >= I (1 - 1e-2) in all. A cell's table value is the
**   largest of I on a lattice less than 1 degree apart (257 points a side
**   over the square, which spans 180 degrees between opposite edge mid-points:
**   0.7 degrees, at most about 1.4 where the map stretches) covering the
**   cell, its edges included; I, bilinear in (theta, phi) between the
**   table's nodes (2.5 to 15 degrees apart), exceeds that only where its
**   largest value over the cell falls between lattice points, by at most its
**   slope times the distance to the nearest one. For these distributions the
**   relative slope is a few per radian where they have light (10 tan t for
**   cos^10, 0.5 per 15 degrees in phi), times under 0.01 rad: below 1e-2;
** - sum of weights over sum of I below 1.5: the table follows the
**   distribution (a constant table at the peak would give 2 for the cosine
**   lamp, 11 for cos^10).
*/
static void pick_bounds(const char *path)
{
	struct pz_ies *ies = NULL;
	cr_assert_eq(pz_ies_read_file(path, &ies, NULL), 0, "%s", path);
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_GONIO, "ies");
	pz_light_gonio_from_ies(&l.gonio, ies);
	const double ax[3] = { 0.3, -0.2, 0.9 }, c0[3] = { 1, 0.4, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, c0), 0);
	l.unit = PZ_LIGHT_TABLE;
	l.gonio_scale = 1.0;
	l.pos[0] = 100.0;
	l.pos[1] = -50.0;
	l.pos[2] = 3000.0;
	char why[128];
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	/* a table of one horizontal angle takes the 1-D table in z */
	cr_assert_eq(l.gonio.rotational, ies->symmetry == PZ_IES_ROTATIONAL, "%s", path);
	double peak, t, p;
	pz_ies_peak(ies, &peak, &t, &p);
	cr_assert_gt(peak, 0.0);
	const int n = 200000;
	int lit = 0, below = 0;
	double worst = INFINITY, sum_w = 0.0, sum_i = 0.0;
	for (int k = 0; k < n; k++) {
		double z = 1.0 - 2.0 * pz_rng_uniform(41, 0, (uint64_t)k);
		double ph = 2.0 * M_PI * pz_rng_uniform(41, 1, (uint64_t)k), r = sqrt(fmax(0.0, 1.0 - z * z));
		double loc[3] = { r * cos(ph), r * sin(ph), z }, x[3];
		for (int i = 0; i < 3; i++)
			x[i] = l.pos[i] + 1000.0 * (l.rot[3 * i] * loc[0] + l.rot[3 * i + 1] * loc[1] +
			                            l.rot[3 * i + 2] * loc[2]);
		double wgt = pz_light_pick_weight(&l, x, NULL);
		double ex = pz_ies_intensity_dir(ies, loc);
		if (k < 2000 && l.gonio.intensity_z) {
			/* the next-event estimate's shortcut for a rotational lamp (the
			 * cosine alone) gives what the direction's callback gives */
			struct pz_light g = l;
			g.gonio.intensity_z = NULL;
			struct pz_light_li a, b;
			const double u[2] = { 0.5, 0.5 };
			int ra = pz_light_sample_li(&l, x, 0.55, u, &a);
			int rb = pz_light_sample_li(&g, x, 0.55, u, &b);
			cr_assert_eq(ra, rb, "%s: returns %d and %d", path, ra, rb);
			cr_assert_eq(ra == 0, ex > 0.0, "%s: lit %d, intensity %g", path, ra == 0, ex);
			cr_assert_eq(a.li, b.li, "%s: %.17g against %.17g", path, a.li, b.li);
		}
		cr_assert_geq(wgt, 1e-3 * peak * (1.0 - 1e-12), "%s: weight %g below the floor", path, wgt);
		if (!(ex > 0.0))
			continue;
		lit++;
		if (wgt < ex * (1.0 - 1e-3))
			below++;
		worst = fmin(worst, wgt / ex);
		sum_w += wgt;
		sum_i += ex;
	}
	cr_assert_gt(lit, n / 4, "%s: %d directions with light", path, lit);
	cr_assert_geq(worst, 1.0 - 1e-2, "%s: weight / intensity down to %.6f", path, worst);
	cr_assert_leq(below, n / 10000, "%s: %d of %d below I (1 - 1e-3)", path, below, lit);
	cr_assert_lt(sum_w / sum_i, 1.5, "%s: sum of weights / intensities %.4f", path, sum_w / sum_i);
	cr_assert_geq(sum_w / sum_i, 1.0 - 1e-3);
	pz_light_release(&l);
	pz_ies_free(ies);
}

Test(light_ies, pick_table_bounds_intensity)
{
	/* rotational (the 1-D table): the room's two lamps and the isotropic one;
	 * the others the octahedral one */
	pick_bounds("examples/scenes/ies/downlight.ies");
	pick_bounds("examples/scenes/ies/spot.ies");
	pick_bounds("tests/data/ies/b90-90-270.ies");
	pick_bounds("tests/data/ies/quad-0-90.ies");
	pick_bounds("tests/data/ies/isotropic.ies");
}
