/*
** Light tracing through participating media (src/nonseq/lighttrace.c):
**
** - the image photons of a point lamp seen through a plate device (its
**   direct image and its ghosts) in fog keep exp(-tau) of their clear-air
**   flux, tau the optical depth of the whole unscattered path in the fog: the
**   lamp-to-lens line plus the air gap behind the plate (inside the glass
**   there is no fog), whatever the fog's albedo and g (what it scatters is
**   the backward tracer's);
** - the flux photons of a point lamp in unbounded fog: in a purely absorbing
**   fog the flux entering the ideal lens's entrance pupil is the closed form
**   (Phi / 2) L int e^(-sigma r) / r^2 dr over the pupil; in a scattering fog
**   nothing escapes (every photon collides in an unbounded medium) and the
**   four ends add up to the source.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "core/spectrum.h"
#include "nonseq/lighttrace.h"
#include "nonseq/world.h"

/* A plane-parallel plate of index n, 4 mm thick, 6 mm in front of the sensor
 * (tests/unit/test_render.c's device), and a point lamp on the axis at D. */
static struct pz_lens *plate_world(struct pz_world *w, double D, double sigma)
{
	double n = 1.8;
	struct pz_lens *L = pz_lens_new();
	cr_assert_not_null(L);
	pz_lens_set_defaults(L);
	L->aper_type = PZ_APERTURE_ENPD;
	L->aper_value = 16.0;
	const double t[4] = { INFINITY, 4.0, 6.0, 0.0 };
	for (int i = 0; i < 4; i++) {
		struct pz_surface *s = pz_lens_add_surface(L);
		cr_assert_not_null(s);
		s->thickness = t[i];
		s->semi_diam = i == 1 || i == 2 ? 10.0 : 12.0;
		if (i == 1) {
			s->medium.kind = PZ_MEDIUM_MODEL;
			s->medium.nd = n;
			s->medium.vd = 1e12;
		}
	}
	L->stop = 1;
	L->surf[1].stop = true;
	L->index = pz_calloc(4, sizeof *L->index);
	for (int i = 0; i < 4; i++)
		L->index[i] = i == 1 ? n : 1.0;
	cr_assert_eq(pz_world_init(w, NULL), 0);
	struct pz_light p;
	pz_light_init(&p, PZ_LIGHT_POINT, "lamp");
	p.pos[2] = -D;
	p.unit = PZ_LIGHT_CANDELA;
	p.value = 1e6;
	pz_spectrum_init(&p.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(w, &p, NULL), 0);
	if (sigma > 0.0) {
		struct pz_pmedium md;
		pz_pmedium_init(&md, "fog", sigma, 0.9, 0.85);
		cr_assert_eq(pz_pmedium_check(&md, NULL, 0), 0);
		pz_world_set_fill_medium(w, pz_world_add_medium(w, &md));
	}
	struct pz_camera c;
	const double wv[1] = { 0.55 };
	cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_DEVICE, L, wv, 1, 20.0, NULL), PZ_OK);
	struct pz_sensor s;
	pz_sensor_init(&s, 20, 20, 24.0, 24.0, 0.0);
	cr_assert_eq(pz_world_set_camera(w, &c, NULL, &s, NULL, NULL), 0);
	cr_assert_eq(pz_world_commit(w, NULL), 0);
	return L;
}

/* Flux of the image photons on the central 10 x 10 pixels of the sensor
 * (within 6 mm of the axis: light through the plate; photons sampled beside
 * the plate reach the sensor's edge): [0] direct, [1] ghost layer. */
static void image_flux(double sigma, double D, double f[2])
{
	struct pz_world w;
	struct pz_lens *L = plate_world(&w, D, sigma);
	struct pz_lt_splats sp = { 0 };
	struct pz_path_stats st = { 0 };
	double pa = pz_sensor_pixel_area(&w.sensor) * 1e-6;
	f[0] = f[1] = 0.0;
	for (uint64_t k = 0; k < 20000; k++) {
		struct pz_path_rng rng = { .seed = 11, .stream = k };
		sp.n = 0;
		cr_assert_eq(pz_lt_image_photon(&w, 0.55, 1.0, &rng, &sp, &st), 0);
		for (size_t q = 0; q < sp.n; q++) {
			int i = sp.v[q].pix % w.sensor.nx, j = sp.v[q].pix / w.sensor.nx;
			if (i < 5 || i >= 15 || j < 5 || j >= 15)
				continue;
			if (sp.v[q].layer == PZ_LAYER_DIRECT)
				f[0] += sp.v[q].e * pa;
			else if (sp.v[q].layer == PZ_LAYER_GHOST)
				f[1] += sp.v[q].e * pa;
		}
	}
	pz_lt_splats_release(&sp);
	pz_world_release(&w);
	pz_lens_free(L);
}

Test(lighttrace_media, ghost_and_direct_fall_as_exp_minus_tau)
{
	const double D = 10000.0;
	double clear[2];
	image_flux(0.0, D, clear);
	cr_assert(clear[0] > 0.0 && clear[1] > 0.0);
	/* the rays from the lamp to the plate are within 1e-3 rad of the axis:
	 * their fog length is D + 6 mm (the gap behind the plate) to 2e-6 relative */
	const double taus[3] = { 0.5, 1.0, 2.0 };
	for (int i = 0; i < 3; i++) {
		double sigma = taus[i] / D, fog[2];
		image_flux(sigma, D, fog);
		double want = exp(-sigma * (D + 6.0)), lamp_line_only = exp(-taus[i]);
		for (int l = 0; l < 2; l++) {
			double got = fog[l] / clear[l];
			cr_assert(fabs(got / want - 1.0) < 1e-5,
			          "tau %g, %s: fog / clear %.9g, exp(-sigma (D + 6 mm)) %.9g", taus[i],
			          l ? "ghost" : "direct", got, want);
			/* the gap behind the plate counts: 6 sigma = 6e-4 tau relative */
			cr_assert(fabs(got / lamp_line_only - 1.0) > 2e-4 * taus[i]);
		}
	}
}

/* A point lamp of 1000 cd on the axis of the ideal 50 mm f/1 lens at D in
 * unbounded fog; n flux photons. */
static void fog_flux(double sigma, double albedo, double D, long n, struct pz_flux *f,
                     double *L_out, double *R_out)
{
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	struct pz_light p;
	pz_light_init(&p, PZ_LIGHT_POINT, "lamp");
	p.pos[2] = -D;
	p.unit = PZ_LIGHT_CANDELA;
	p.value = 1000.0;
	pz_spectrum_init(&p.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(&w, &p, NULL), 0);
	struct pz_pmedium md;
	pz_pmedium_init(&md, "fog", sigma, albedo, 0.5);
	cr_assert_eq(pz_pmedium_check(&md, NULL, 0), 0);
	pz_world_set_fill_medium(&w, pz_world_add_medium(&w, &md));
	struct pz_ideal_lens il;
	pz_ideal_lens_thin(&il, 50.0, 1.0);
	struct pz_sensor s;
	pz_sensor_init(&s, 16, 16, 8.0, 8.0, 0.0);
	struct pz_camera c;
	cr_assert_eq(pz_camera_init_ideal(&c, &il, -D, pz_sensor_half_diag(&s), NULL), PZ_OK);
	cr_assert_eq(pz_world_set_camera(&w, &c, NULL, &s, NULL, NULL), 0);
	cr_assert_eq(pz_world_commit(&w, NULL), 0);
	memset(f, 0, sizeof *f);
	struct pz_path_stats st = { 0 };
	for (long k = 0; k < n; k++) {
		struct pz_path_rng rng = { .seed = 3, .stream = (uint64_t)k };
		pz_lt_flux_photon(&w, 0.55, 1.0, &rng, f, &st);
	}
	*L_out = w.cam.ideal.z_ep + D;
	*R_out = w.cam.ideal.r_ep;
	cr_assert_float_eq(il.transmission, 1.0, 0.0);
	pz_world_release(&w);
}

/* (1 / 2) L int_L^sqrt(L^2 + R^2) e^(-sigma r) / r^2 dr: the fraction of an
 * isotropic source's flux crossing a disc of radius R at distance L
 * unscattered (Simpson). */
static double disc_fraction(double sigma, double L, double R)
{
	double a = L, b = sqrt(L * L + R * R), s = 0.0;
	const int n = 2000;
	double h = (b - a) / n;
	for (int i = 0; i <= n; i++) {
		double r = a + i * h;
		s += exp(-sigma * r) / (r * r) * (i == 0 || i == n ? 1.0 : (i & 1) ? 4.0 : 2.0);
	}
	return 0.5 * L * s * h / 3.0;
}

Test(lighttrace_media, absorbing_fog_flux_into_the_pupil)
{
	const double D = 100.0;
	const long n = 400000;
	struct pz_flux f;
	double L, R;
	fog_flux(1.0 / D, 0.0, D, n, &f, &L, &R);
	double sum = f.detected + f.absorbed + f.escaped + f.roulette;
	cr_assert(fabs(sum - f.source) <= 1e-9 * f.source, "balance %.12g of %.12g", sum, f.source);
	cr_assert_eq(f.escaped, 0.0);
	double p = f.detected / f.source, want = disc_fraction(1.0 / D, L, R);
	double se = sqrt(want * (1.0 - want) / (double)n);
	cr_assert(fabs(p - want) <= 4.0 * se, "detected %.6g of the source, closed form %.6g (se %.2g)",
	          p, want, se);
	/* and it is not the clear-air fraction */
	cr_assert(disc_fraction(0.0, L, R) - want > 20.0 * se);
}

Test(lighttrace_media, scattering_fog_balance)
{
	struct pz_flux f;
	double L, R;
	fog_flux(1.0 / 200.0, 0.9, 100.0, 100000, &f, &L, &R);
	double sum = f.detected + f.absorbed + f.escaped + f.roulette;
	cr_assert(fabs(sum - f.source) <= 1e-9 * f.source, "balance %.12g of %.12g", sum, f.source);
	cr_assert_eq(f.escaped, 0.0, "escaped %g: nothing leaves an unbounded fog", f.escaped);
	/* the unscattered part alone (tau 0.5 from the lamp) is a lower bound of
	 * what the lens collects; the scattered light adds to it */
	double unscattered = disc_fraction(1.0 / 200.0, L, R);
	double p = f.detected / f.source, se = sqrt(unscattered / 100000.0);
	cr_assert(p > unscattered - 4.0 * se, "detected %.6g, unscattered alone %.6g", p, unscattered);
	/* most of the flux is absorbed by the fog (albedo 0.9: the mean photon
	 * collides ten times); roulette is zero on average */
	cr_assert(f.absorbed > 0.9 * f.source, "absorbed %.4g of %.4g", f.absorbed, f.source);
	cr_assert(fabs(f.roulette) < 0.05 * f.source, "roulette %.4g of %.4g", f.roulette, f.source);
}
