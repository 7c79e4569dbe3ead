/*
** The halo strategy of the path tracer in fog (src/nonseq/path.c): a point
** lamp 500 mm over a grey Lambertian floor in forward-scattering fog (g 0.85,
** optical depth 1 from the lamp to the floor, 4 from the lens), seen
** by the ideal lens. The floor is lit by the lamp directly and by the lamp's
** halo (light the fog scatters toward it close to the lamp's direction),
** which the path's own diffuse and phase-sampled directions find only rarely
** and with huge weights; the halo strategy draws those directions about the
** lamp and combines both by MIS. Asserted: the two estimators (with and
** without the halo strategy, w->no_halo_strategy) agree on the image's mean
** within their errors (the MIS weights add up to one: no bias), and the halo
** strategy's error is the smaller at equal samples.
*/
#include <criterion/criterion.h>
#include <math.h>

#include "core/spectrum.h"
#include "nonseq/render.h"
#include "nonseq/world.h"

/* lamps: bit 0 the lamp 500 mm over the floor, bit 1 a second one, 10 times
 * brighter, 1 m to the side and 1 m over the floor; spp samples */
static void fog_floor_lamps(bool halo, int lamps, uint64_t spp, double *mean, double *se)
{
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	w.no_halo_strategy = !halo;
	struct pz_material grey;
	pz_material_init_lambert(&grey, "floor", 0.5, 0.0);
	int mat = pz_world_add_material(&w, &grey);
	/* the floor: z = -2000, facing the camera (+z) */
	const double X = 6000.0, z = -2000.0;
	double v[12] = { -X, -X, z, X, -X, z, X, X, z, -X, X, z };
	unsigned t[6] = { 0, 1, 2, 0, 2, 3 };
	cr_assert_geq(pz_world_add_mesh(&w, "floor", v, 4, t, 2, mat, -1), 0);
	for (int k = 0; k < 2; k++) {
		if (!(lamps & (1 << k)))
			continue;
		struct pz_light l;
		pz_light_init(&l, PZ_LIGHT_POINT, k ? "far lamp" : "lamp");
		l.pos[0] = k ? -1000.0 : 300.0;
		l.pos[2] = k ? -1000.0 : -1500.0;
		l.unit = PZ_LIGHT_CANDELA;
		l.value = k ? 10000.0 : 1000.0;
		pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
		cr_assert_geq(pz_world_add_light(&w, &l, NULL), 0);
	}
	struct pz_pmedium md;
	pz_pmedium_init(&md, "fog", 2e-3, 0.9, 0.85);
	cr_assert_eq(pz_pmedium_check(&md, NULL, 0), 0);
	pz_world_set_fill_medium(&w, pz_world_add_medium(&w, &md));
	struct pz_ideal_lens il;
	pz_ideal_lens_thin(&il, 50.0, 8.0);
	struct pz_sensor s;
	pz_sensor_init(&s, 24, 16, 36.0, 24.0, 0.0);
	struct pz_camera c;
	cr_assert_eq(pz_camera_init_ideal(&c, &il, z, pz_sensor_half_diag(&s), NULL), PZ_OK);
	cr_assert_eq(pz_world_set_camera(&w, &c, NULL, &s, NULL, NULL), 0);
	cr_assert_eq(pz_world_commit(&w, NULL), 0);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = spp;
	o.threads = 2;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	pz_render_region_mean(&r, 3, 0, 24, 0, 16, mean, se);
	pz_render_result_release(&r);
	pz_world_release(&w);
}

static void fog_floor(bool halo, double *mean, double *se)
{
	fog_floor_lamps(halo, 1, 256, mean, se);
}

/* Two lamps: the image is the sum of the images of each alone (the line
 * NEE's light pick, by each lamp's in-scatter estimate along the segment,
 * and its MIS with the halo strategy's flux pick lose nothing). */
Test(fog_halo, two_lamps_add_up)
{
	double m[3], e[3];
	fog_floor_lamps(true, 3, 128, &m[0], &e[0]);
	fog_floor_lamps(true, 1, 128, &m[1], &e[1]);
	fog_floor_lamps(true, 2, 128, &m[2], &e[2]);
	double sum = m[1] + m[2], se = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
	cr_log_info("two lamps %.6g +- %.3g lx, each alone %.6g + %.6g lx", m[0], e[0], m[1], m[2]);
	cr_assert(m[2] > 0.2 * m[1], "the far lamp matters: %.4g against %.4g", m[2], m[1]);
	cr_assert(fabs(m[0] - sum) <= 4.0 * se, "two lamps %.6g, the sum of each alone %.6g (se %.3g)",
	          m[0], sum, se);
}

Test(fog_halo, mis_agrees_without_it_and_has_the_smaller_error)
{
	double m1, s1, m0, s0;
	fog_floor(true, &m1, &s1);
	fog_floor(false, &m0, &s0);
	cr_log_info("halo strategy: %.6g +- %.3g lx; without: %.6g +- %.3g lx", m1, s1, m0, s0);
	cr_assert(m1 > 0.0 && m0 > 0.0);
	cr_assert(fabs(m1 - m0) <= 4.0 * sqrt(s1 * s1 + s0 * s0),
	          "with the halo strategy %.6g +- %.3g, without %.6g +- %.3g", m1, s1, m0, s0);
	cr_assert(s1 < 0.7 * s0, "error with the halo strategy %.3g, without %.3g", s1, s0);
}
