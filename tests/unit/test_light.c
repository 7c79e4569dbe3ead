/*
** Lights: photometric normalisation (the flux emitted by Monte Carlo over
** pz_light_sample_emit equals the lumens asked for), next-event estimates
** against the inverse-square law and the view factor of a rectangle, and the
** MIS densities against the sampler's own.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <string.h>

#include "core/rng.h"
#include "nonseq/light.h"

/* The luminous flux emitted by l, by Monte Carlo over wavelength and
 * emission: mean of K_m power ybar / p(lambda); *se its standard error. */
static double mc_lumens(const struct pz_light *l, int n, uint64_t seed, double *se)
{
	double s1 = 0.0, s2 = 0.0;
	for (int k = 0; k < n; k++) {
		double pw, w = pz_spectrum_sample_wave(pz_rng_uniform(seed, 0, (uint64_t)k), &pw);
		double u[4];
		for (int j = 0; j < 4; j++)
			u[j] = pz_rng_uniform(seed, 1 + (uint64_t)j, (uint64_t)k);
		struct pz_light_ray r;
		double v = 0.0;
		if (pz_light_sample_emit(l, w, u, &r) == 0) {
			cr_assert_float_eq(r.dir[0] * r.dir[0] + r.dir[1] * r.dir[1] + r.dir[2] * r.dir[2],
			                   1.0, 1e-12);
			v = PZ_KM * r.power * pz_cie_y(w) / pw;
		}
		s1 += v;
		s2 += v * v;
	}
	double m = s1 / n;
	*se = sqrt(fmax(0.0, s2 / n - m * m) / n);
	return m;
}

/* The illuminance (lux) at point with surface normal nrm, by Monte Carlo over
 * wavelength and pz_light_sample_li. */
static double mc_lux(const struct pz_light *l, const double point[3], const double nrm[3], int n,
                     uint64_t seed, double *se)
{
	double s1 = 0.0, s2 = 0.0;
	for (int k = 0; k < n; k++) {
		double pw, w = pz_spectrum_sample_wave(pz_rng_uniform(seed, 0, (uint64_t)k), &pw);
		double u[2] = { pz_rng_uniform(seed, 1, (uint64_t)k), pz_rng_uniform(seed, 2, (uint64_t)k) };
		struct pz_light_li li;
		double v = 0.0;
		if (pz_light_sample_li(l, point, w, u, &li) == 0) {
			double c = li.wi[0] * nrm[0] + li.wi[1] * nrm[1] + li.wi[2] * nrm[2];
			if (c > 0.0)
				v = PZ_KM * li.li * c / li.pdf * pz_cie_y(w) / pw;
		}
		s1 += v;
		s2 += v * v;
	}
	double m = s1 / n;
	*se = sqrt(fmax(0.0, s2 / n - m * m) / n);
	return m;
}

/* Illuminance on the axis of a Lambertian rectangle 2a x 2b at distance h,
 * luminance L: four corner rectangles, each (L/2) [x/sqrt(1+x^2) atan(y/sqrt(1+x^2))
 * + y/sqrt(1+y^2) atan(x/sqrt(1+y^2))] with x = a/h, y = b/h (the view factor
 * of a rectangle to a parallel element at its corner, Howell's catalogue B-3). */
static double rect_axis_lux(double L, double a, double b, double h)
{
	double x = a / h, y = b / h;
	double sx = sqrt(1 + x * x), sy = sqrt(1 + y * y);
	return 4.0 * 0.5 * L * (x / sx * atan(y / sx) + y / sy * atan(x / sy));
}

Test(light, point_flux_and_inverse_square)
{
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_POINT, "bulb");
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_A);
	l.value = 1000.0;
	l.pos[2] = 2000.0;
	char why[128];
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	double se, lm = mc_lumens(&l, 100000, 1, &se);
	cr_assert(fabs(lm - 1000.0) < 4 * se, "%.3f +- %.3f lm", lm, se);
	/* 1000 lm isotropic: I = 79.577 cd; at 2 m on a plane tilted 60 deg: I cos / d^2 */
	double p[3] = { 0, 0, 0 }, nrm[3] = { sin(M_PI / 3), 0, cos(M_PI / 3) };
	double want = 1000.0 / (4 * M_PI) * 0.5 / 4.0;
	double lux = mc_lux(&l, p, nrm, 20000, 2, &se);
	cr_assert(fabs(lux - want) < 4 * se + 1e-12, "%.6f +- %.1e vs %.6f lux", lux, se, want);
	/* at one wavelength exactly: li = I_e / d^2 */
	struct pz_light_li li;
	double u[2] = { 0.3, 0.7 };
	cr_assert_eq(pz_light_sample_li(&l, p, 0.555, u, &li), 0);
	cr_assert(li.delta);
	cr_assert_float_eq(li.dist_mm, 2000.0, 1e-9);
	cr_assert_float_eq(li.li, pz_light_power(&l, 0.555) / (4 * M_PI) / 4.0, 1e-12 * li.li);
	cr_assert_eq(pz_light_pdf_li(&l, p, l.pos, 0), 0.0);
	/* the same lamp given in candela */
	l.unit = PZ_LIGHT_CANDELA;
	l.value = 1000.0 / (4 * M_PI);
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	cr_assert_float_eq(l.phi_v, 1000.0, 1e-9);
	/* photometric identity: K_m integral Phi_e ybar = Phi_v (1 nm trapezoid) */
	double y = 0.0;
	for (int i = 0; i <= 470; i++) {
		double w = (360 + i) * 1e-3;
		y += pz_light_power(&l, w) * pz_cie_y(w) * ((i == 0 || i == 470) ? 0.5 : 1.0) * 1e-3;
	}
	cr_assert_float_eq(PZ_KM * y, 1000.0, 1e-9, "%.12f", PZ_KM * y);
	pz_light_release(&l);
}

Test(light, spot)
{
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_SPOT, "spot");
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_D65);
	double ax[3] = { 0, 0, -1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.cos_inner = cos(20 * M_PI / 180);
	l.cos_outer = cos(30 * M_PI / 180);
	l.value = 500.0;
	char why[128];
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	double se, lm = mc_lumens(&l, 100000, 3, &se);
	cr_assert(fabs(lm - 500.0) < 4 * se, "%.3f +- %.3f lm", lm, se);
	/* on axis below, the full intensity; at 25 deg, smoothstep(1/2)... exactly 1/2
	 * only at the middle in cos: check the middle cosine; beyond 30 deg nothing */
	double u[2] = { 0, 0 };
	struct pz_light_li li;
	double below[3] = { 0, 0, -1000 };
	cr_assert_eq(pz_light_sample_li(&l, below, 0.55, u, &li), 0);
	double i_e = l.i_v * pz_spectrum_eval(&l.spectrum, 0.55) * l.norm;
	cr_assert_float_eq(li.li, i_e, 1e-12 * i_e);
	double cm = 0.5 * (l.cos_inner + l.cos_outer), sm = sqrt(1 - cm * cm);
	double mid[3] = { 1000 * sm, 0, -1000 * cm };
	cr_assert_eq(pz_light_sample_li(&l, mid, 0.55, u, &li), 0);
	cr_assert_float_eq(li.li, 0.5 * i_e, 1e-9 * i_e);
	double out[3] = { 1000 * sin(0.55), 0, -1000 * cos(0.55) };
	cr_assert_eq(pz_light_sample_li(&l, out, 0.55, u, &li), -1);
	cr_assert_eq(li.li, 0.0);
	/* bad cone */
	l.cos_inner = 0.5;
	l.cos_outer = 0.9;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), -1);
	cr_assert_str_eq(why, "'spot': spot outer angle inside the inner one");
}

Test(light, rectangle_view_factor)
{
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_RECT, "panel");
	double ax[3] = { 0, 0, -1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.pos[2] = 500.0;
	l.width_mm = 200.0;
	l.height_mm = 100.0;
	l.unit = PZ_LIGHT_NITS;
	l.value = 1000.0;
	char why[128];
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	/* flux: pi L A, A = 0.02 m^2 */
	cr_assert_float_eq(l.phi_v, M_PI * 1000.0 * 0.02, 1e-9);
	double se, lm = mc_lumens(&l, 100000, 4, &se);
	cr_assert(fabs(lm - l.phi_v) < 4 * se, "%.4f +- %.4f lm", lm, se);
	double p[3] = { 0, 0, 0 }, nrm[3] = { 0, 0, 1 };
	double want = rect_axis_lux(1000.0, 100.0, 50.0, 500.0);
	double lux = mc_lux(&l, p, nrm, 200000, 5, &se);
	cr_assert(fabs(lux - want) < 4 * se, "%.5f +- %.1e vs %.5f lux", lux, se, want);
	/* the MIS density and Le agree with the sample */
	struct pz_light_li li;
	double u[2] = { 0.2, 0.9 };
	cr_assert_eq(pz_light_sample_li(&l, p, 0.55, u, &li), 0);
	cr_assert(!li.delta);
	cr_assert_float_eq(pz_light_pdf_li(&l, p, li.pos, 0), li.pdf, 1e-12 * li.pdf);
	double wo[3] = { -li.wi[0], -li.wi[1], -li.wi[2] };
	cr_assert_float_eq(pz_light_le(&l, li.pos, 0, wo, 0.55), li.li, 1e-15);
	/* one-sided: nothing above it; two-sided: the same above as below, twice the flux */
	double above[3] = { 0, 0, 1000 };
	cr_assert_eq(pz_light_sample_li(&l, above, 0.55, u, &li), -1);
	cr_assert_eq(pz_light_pdf_li(&l, above, li.pos, 0), 0.0);
	double up[3] = { 0, 0, 1 };
	cr_assert_eq(pz_light_le(&l, li.pos, 0, up, 0.55), 0.0);
	l.two_sided = true;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	cr_assert_float_eq(l.phi_v, 2 * M_PI * 1000.0 * 0.02, 1e-9);
	lm = mc_lumens(&l, 100000, 6, &se);
	cr_assert(fabs(lm - l.phi_v) < 4 * se, "%.4f +- %.4f lm", lm, se);
	double down[3] = { 0, 0, -1 };
	lux = mc_lux(&l, above, down, 200000, 7, &se);
	cr_assert(fabs(lux - want) < 4 * se, "%.5f +- %.1e vs %.5f lux", lux, se, want);
	/* given in lumens instead */
	l.two_sided = false;
	l.unit = PZ_LIGHT_LUMENS;
	l.value = 100.0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	cr_assert_float_eq(l.l_v, 100.0 / (M_PI * 0.02), 1e-9);
	l.width_mm = 0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), -1);
	cr_assert_str_eq(why, "'panel': rectangle light of size 0 x 100 mm");
}

/* The same panel as two triangles: the same illuminance and flux; the MIS
 * density of each face matches the sample's. */
Test(light, mesh_as_rectangle)
{
	/* z = 500, x in [-100, 100], y in [-50, 50]; winding normal -z */
	const double tri[18] = { -100, -50, 500, -100, 50, 500, 100, 50, 500,
	                         -100, -50, 500, 100, 50, 500, 100, -50, 500 };
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_MESH, "mesh");
	l.tri = tri;
	l.n_tri = 2;
	l.unit = PZ_LIGHT_NITS;
	l.value = 1000.0;
	char why[128];
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	cr_assert_float_eq(l.area_mm2, 20000.0, 1e-9);
	double se, lm = mc_lumens(&l, 100000, 8, &se);
	cr_assert(fabs(lm - M_PI * 1000 * 0.02) < 4 * se, "%.4f +- %.4f lm", lm, se);
	double p[3] = { 0, 0, 0 }, nrm[3] = { 0, 0, 1 };
	double want = rect_axis_lux(1000.0, 100.0, 50.0, 500.0);
	double lux = mc_lux(&l, p, nrm, 200000, 9, &se);
	cr_assert(fabs(lux - want) < 4 * se, "%.5f +- %.1e vs %.5f lux", lux, se, want);
	for (int k = 0; k < 100; k++) {
		double u[2] = { pz_rng_uniform(10, 0, (uint64_t)k), pz_rng_uniform(10, 1, (uint64_t)k) };
		struct pz_light_li li;
		cr_assert_eq(pz_light_sample_li(&l, p, 0.55, u, &li), 0);
		size_t face = u[0] < 0.5 ? 0 : 1;
		cr_assert_float_eq(pz_light_pdf_li(&l, p, li.pos, face), li.pdf, 1e-12 * li.pdf);
		cr_assert(fabs(li.pos[0]) <= 100 && fabs(li.pos[1]) <= 50);
	}
	pz_light_release(&l);
	l.n_tri = 0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), -1);
	cr_assert_str_eq(why, "'mesh': mesh light without triangles");
}

/* A measured distribution, in-test (src/io/ies.c lives on another branch):
 * I = I0 cos(theta) about the nadir, flux pi I0, sampled cosine-weighted
 * about -z (pdf = I / flux exactly, as pz_ies_sample is). */
static double cos_intensity(const void *ctx, const double d[3])
{
	double i0 = *(const double *)ctx;
	return d[2] < 0.0 ? -i0 * d[2] : 0.0;
}

static void cos_sample(const void *ctx, const double u[2], double d[3], double *pdf)
{
	(void)ctx;
	double r = sqrt(u[0]), ph = 2 * M_PI * u[1], c = sqrt(fmax(0.0, 1.0 - u[0]));
	d[0] = r * cos(ph);
	d[1] = r * sin(ph);
	d[2] = -c;
	*pdf = c / M_PI;
}

static double cos_pdf(const void *ctx, const double d[3])
{
	(void)ctx;
	return d[2] < 0.0 ? -d[2] / M_PI : 0.0;
}

Test(light, gonio)
{
	static const double i0 = 300.0;
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_GONIO, "downlight");
	pz_spectrum_init_blackbody(&l.spectrum, 3000.0);
	l.gonio.ctx = &i0;
	l.gonio.intensity = cos_intensity;
	l.gonio.sample = cos_sample;
	l.gonio.pdf = cos_pdf;
	l.gonio.flux_lm = M_PI * i0;
	l.gonio.peak_cd = i0;
	/* nadir along world +x: axis (local +z) = -x */
	double ax[3] = { -1, 0, 0 }, rx[3] = { 0, 0, 1 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.unit = PZ_LIGHT_TABLE;
	char why[128];
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	cr_assert_float_eq(l.phi_v, M_PI * i0, 1e-9);
	double se, lm = mc_lumens(&l, 100000, 11, &se);
	cr_assert(fabs(lm - M_PI * i0) < 4 * se, "%.3f +- %.3f lm", lm, se);
	/* 2 m along the nadir: I0 / 4 lux on a plane facing the lamp; at 60 deg
	 * from the nadir: I0 cos 60 / 4 on a plane facing it; behind: nothing */
	double p[3] = { 2000, 0, 0 }, nrm[3] = { -1, 0, 0 };
	double lux = mc_lux(&l, p, nrm, 20000, 12, &se);
	cr_assert_float_eq(lux, i0 / 4.0, 4 * se + 1e-9 * i0, "%.6f lux", lux);
	double q[3] = { 2000 * 0.5, 0, 2000 * sin(M_PI / 3) };
	double nq[3] = { -0.5, 0, -sin(M_PI / 3) };
	lux = mc_lux(&l, q, nq, 20000, 13, &se);
	cr_assert_float_eq(lux, i0 * 0.5 / 4.0, 4 * se + 1e-9 * i0, "%.6f lux", lux);
	double behind[3] = { -1000, 0, 0 };
	struct pz_light_li li;
	double u[2] = { 0, 0 };
	cr_assert_eq(pz_light_sample_li(&l, behind, 0.55, u, &li), -1);
	/* scaled: to 1000 lm, and to a 1000 cd peak */
	l.unit = PZ_LIGHT_LUMENS;
	l.value = 1000.0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	lm = mc_lumens(&l, 100000, 14, &se);
	cr_assert(fabs(lm - 1000.0) < 4 * se, "%.3f +- %.3f lm", lm, se);
	l.unit = PZ_LIGHT_CANDELA;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	cr_assert_float_eq(l.phi_v, M_PI * 1000.0, 1e-9);
	l.gonio.flux_lm = 0.0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), -1);
	cr_assert_str_eq(why, "'downlight': distribution of flux 0 lm");
}

/*
** The light choice's weight (pz_light_pick_weight): for point and spot lights
** the exact I / d^2 (lx at a face turned to the lamp): 100 cd at 2 m is 25 lx;
** on a face, times the cosine, and 0 from behind it;
** a 500 cd spot gives its full intensity inside the inner cone, half at the
** middle cosine of the falloff, none outside. For a gonio light, the table:
** a distribution peaking at the nadir (the cosine one above) has its peak in
** the nadir's cell, which the lattice holds (a corner of the octahedral map),
** so 2 m below gives exactly I0 / 4 (also on a face turned to the lamp);
** straight behind the lamp, where no cell has light, the floor, 1e-3 I0 / 4.
** Area lights and the lamp's own position weigh 0.
*/
Test(light, pick_weight)
{
	char why[128];
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_POINT, "bulb");
	l.unit = PZ_LIGHT_CANDELA;
	l.value = 100.0;
	l.pos[0] = 10.0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	double x[3] = { 10.0 + 2000.0 * 0.6, 2000.0 * 0.8, 0.0 };
	cr_assert_float_eq(pz_light_pick_weight(&l, x, NULL), 25.0, 1e-12);
	/* on a face: times the cosine toward the lamp (-0.6, -0.8, 0), nothing from behind */
	const double nf[3] = { 0.0, -1.0, 0.0 }, nb[3] = { 0.0, 1.0, 0.0 };
	cr_assert_float_eq(pz_light_pick_weight(&l, x, nf), 25.0 * 0.8, 1e-12);
	cr_assert_eq(pz_light_pick_weight(&l, x, nb), 0.0);
	cr_assert_eq(pz_light_pick_weight(&l, l.pos, NULL), 0.0);

	pz_light_init(&l, PZ_LIGHT_SPOT, "spot");
	const double down[3] = { 0, 0, -1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, down, rx), 0);
	l.cos_inner = cos(20 * M_PI / 180);
	l.cos_outer = cos(30 * M_PI / 180);
	l.unit = PZ_LIGHT_CANDELA;
	l.value = 500.0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	double s10 = sin(10 * M_PI / 180), c10 = cos(10 * M_PI / 180);
	double in[3] = { 2000 * s10, 0, -2000 * c10 };
	cr_assert_float_eq(pz_light_pick_weight(&l, in, NULL), 500.0 / 4.0, 1e-12);
	double cm = 0.5 * (l.cos_inner + l.cos_outer), sm = sqrt(1 - cm * cm);
	double mid[3] = { 0, 2000 * sm, -2000 * cm };
	cr_assert_float_eq(pz_light_pick_weight(&l, mid, NULL), 0.5 * 500.0 / 4.0, 1e-9);
	double s35 = sin(35 * M_PI / 180), c35 = cos(35 * M_PI / 180);
	double out[3] = { -1000 * s35, 0, -1000 * c35 };
	cr_assert_eq(pz_light_pick_weight(&l, out, NULL), 0.0);

	static const double i0 = 300.0;
	pz_light_init(&l, PZ_LIGHT_GONIO, "downlight");
	l.gonio.ctx = &i0;
	l.gonio.intensity = cos_intensity;
	l.gonio.sample = cos_sample;
	l.gonio.pdf = cos_pdf;
	l.gonio.flux_lm = M_PI * i0;
	l.gonio.peak_cd = i0;
	const double ax[3] = { -1, 0, 0 }, rz[3] = { 0, 0, 1 };   /* nadir along world +x */
	cr_assert_eq(pz_light_set_frame(&l, ax, rz), 0);
	l.unit = PZ_LIGHT_TABLE;
	l.pos[1] = 50.0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	cr_assert_not_null(l.pick_cd);
	double nadir[3] = { 2000.0, 50.0, 0.0 }, behind[3] = { -2000.0, 50.0, 0.0 };
	cr_assert_float_eq(pz_light_pick_weight(&l, nadir, NULL), i0 / 4.0, 1e-9 * i0);
	const double nx[3] = { -1.0, 0.0, 0.0 };   /* a face at the nadir turned to the lamp */
	cr_assert_float_eq(pz_light_pick_weight(&l, nadir, nx), i0 / 4.0, 1e-9 * i0);
	cr_assert_float_eq(pz_light_pick_weight(&l, behind, NULL), 1e-3 * i0 / 4.0, 1e-12 * i0);
	/* twice the lumens, twice the weight */
	l.unit = PZ_LIGHT_LUMENS;
	l.value = 2.0 * M_PI * i0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	cr_assert_float_eq(pz_light_pick_weight(&l, nadir, NULL), 2.0 * i0 / 4.0, 1e-9 * i0);
	pz_light_release(&l);
	cr_assert_null(l.pick_cd);

	pz_light_init(&l, PZ_LIGHT_RECT, "panel");
	l.width_mm = l.height_mm = 100.0;
	l.unit = PZ_LIGHT_NITS;
	l.value = 1000.0;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	double above[3] = { 0, 0, 1000 };
	cr_assert_eq(pz_light_pick_weight(&l, above, NULL), 0.0);
	pz_light_release(&l);
}

Test(light, frame_and_errors)
{
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_POINT, "p");
	double ax[3] = { 0, 0, 2 }, par[3] = { 0, 0, 1 };
	cr_assert_eq(pz_light_set_frame(&l, ax, par), -1);
	double rx[3] = { 1, 1, 5 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	/* columns orthonormal, third = axis, first in the plane of axis and ref */
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++) {
			double d = 0;
			for (int k = 0; k < 3; k++)
				d += l.rot[3 * k + i] * l.rot[3 * k + j];
			cr_assert_float_eq(d, i == j ? 1.0 : 0.0, 1e-15);
		}
	cr_assert_float_eq(l.rot[2 * 3 + 2], 1.0, 1e-15);
	cr_assert_float_eq(l.rot[0], sqrt(0.5), 1e-15);
	char why[128];
	l.unit = PZ_LIGHT_NITS;
	l.value = 10;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), -1);
	cr_assert_str_eq(why, "'p': a point light takes lumens or candela");
	const double w[2] = { 0.9, 1.0 }, v[2] = { 1, 1 };
	pz_spectrum_init_table(&l.spectrum, w, v, 2);
	l.unit = PZ_LIGHT_LUMENS;
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), -1);
	cr_assert_str_eq(why, "'p': spectrum has no visible power");
	cr_assert_str_eq(pz_light_kind_name(PZ_LIGHT_GONIO), "gonio");
}

/* The rectangle is sampled uniformly in solid angle: 1 / pdf is the solid
 * angle it subtends (on its axis 4 asin(a b / sqrt((a^2 + h^2)(b^2 + h^2))),
 * half-sides a, b), the irradiance close to it and at the foot of a corner
 * matches the view-factor formula, and close up its standard error is far
 * below that of the same panel sampled by area (as a two-triangle mesh). */
Test(light, rectangle_solid_angle_sampling)
{
	const double tri[18] = { -100, -50, 10, -100, 50, 10, 100, 50, 10,
	                         -100, -50, 10, 100, 50, 10, 100, -50, 10 };
	struct pz_light l, m;
	pz_light_init(&l, PZ_LIGHT_RECT, "panel");
	double ax[3] = { 0, 0, -1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.pos[2] = 10.0;
	l.width_mm = 200.0;
	l.height_mm = 100.0;
	l.unit = PZ_LIGHT_NITS;
	l.value = 1000.0;
	pz_light_init(&m, PZ_LIGHT_MESH, "panel mesh");
	m.tri = tri;
	m.n_tri = 2;
	m.unit = PZ_LIGHT_NITS;
	m.value = 1000.0;
	char why[128];
	cr_assert_eq(pz_light_prepare(&l, why, sizeof why), 0, "%s", why);
	cr_assert_eq(pz_light_prepare(&m, why, sizeof why), 0, "%s", why);
	double p[3] = { 0, 0, 0 }, nrm[3] = { 0, 0, 1 };
	struct pz_light_li li;
	double u[2] = { 0.3, 0.6 };
	cr_assert_eq(pz_light_sample_li(&l, p, 0.55, u, &li), 0);
	double a = 100, b = 50, h = 10;
	double omega = 4 * asin(a * b / sqrt((a * a + h * h) * (b * b + h * h)));
	cr_assert_float_eq(1.0 / li.pdf, omega, 1e-9 * omega, "%.12f vs %.12f", 1 / li.pdf, omega);
	cr_assert(fabs(li.pos[0]) <= 100 + 1e-9 && fabs(li.pos[1]) <= 50 + 1e-9);
	cr_assert_float_eq(li.pos[2], 10.0, 1e-9);
	double want = rect_axis_lux(1000.0, a, b, h);
	double se_r, se_m;
	double lux_r = mc_lux(&l, p, nrm, 50000, 15, &se_r);
	double lux_m = mc_lux(&m, p, nrm, 50000, 15, &se_m);
	cr_assert(fabs(lux_r - want) < 4 * se_r, "%.5f +- %.1e vs %.5f lux", lux_r, se_r, want);
	cr_assert(fabs(lux_m - want) < 4 * se_m, "%.5f +- %.1e vs %.5f lux", lux_m, se_m, want);
	cr_assert_lt(se_r, 0.2 * se_m, "solid angle %.2e, area %.2e", se_r, se_m);
	/* below a corner, 300 mm away: one corner term of sides 200 x 100 */
	double pc[3] = { -100, -50, -290 };
	double x = 200.0 / 300.0, y = 100.0 / 300.0, sx = sqrt(1 + x * x), sy = sqrt(1 + y * y);
	double wc = 0.5 * 1000.0 * (x / sx * atan(y / sx) + y / sy * atan(x / sy));
	double lux = mc_lux(&l, pc, nrm, 50000, 16, &se_r);
	cr_assert(fabs(lux - wc) < 4 * se_r, "%.5f +- %.1e vs %.5f lux", lux, se_r, wc);
	for (int k = 0; k < 200; k++) {
		double uu[2] = { pz_rng_uniform(17, 0, (uint64_t)k), pz_rng_uniform(17, 1, (uint64_t)k) };
		cr_assert_eq(pz_light_sample_li(&l, pc, 0.55, uu, &li), 0);
		cr_assert_float_eq(pz_light_pdf_li(&l, pc, li.pos, 0), li.pdf, 1e-12 * li.pdf);
	}
	/* far away (Omega < 1e-3 sr): by area, and still right */
	double pf[3] = { 0, 0, -9990 };
	cr_assert_eq(pz_light_sample_li(&l, pf, 0.55, u, &li), 0);
	double d2 = li.dist_mm * li.dist_mm, cl = 10000.0 / li.dist_mm;
	cr_assert_float_eq(li.pdf, d2 / (20000.0 * cl), 1e-9 * li.pdf);
	lux = mc_lux(&l, pf, nrm, 20000, 18, &se_r);
	want = rect_axis_lux(1000.0, a, b, 10000.0);
	cr_assert(fabs(lux - want) < 4 * se_r + 1e-9 * want, "%.8f +- %.1e vs %.8f lux", lux, se_r,
	          want);
	pz_light_release(&m);
}
