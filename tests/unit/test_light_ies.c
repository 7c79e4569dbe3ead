/*
** An IES light: the flux emitted through pz_light_sample_emit equals the
** flux the reader integrates from the candela table (pz_ies_flux), and the
** frame puts the nadir where light.h says.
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
	pz_ies_free(ies);
}
