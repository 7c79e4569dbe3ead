/*
** The render (src/nonseq/render.h, path.h, lighttrace.h) against closed
** forms: image irradiance of a uniform Lambertian wall through the ideal lens
** (E = pi L T cos^4(theta) / (4 N_w^2), docs/stray-light.md sec. 5), the
** white furnace (a closed box of albedo rho whose walls emit L_e has radiance
** L_e / (1 - rho) everywhere), the thin-lens defocus blur of a point lamp,
** the flux bookkeeping of every run, and the same image whatever the thread
** count.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/spectrum.h"
#include "nonseq/render.h"
#include "nonseq/world.h"

#ifndef RHO
#define RHO 0.5
#endif

/* A world with a rectangle light of luminance lum (cd/m^2) facing +z at z. */
static void wall_world(struct pz_world *w, double z, double half, double lum)
{
	cr_assert_eq(pz_world_init(w, NULL), 0);
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_RECT, "wall");
	l.pos[2] = z;
	const double ax[3] = { 0, 0, 1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.width_mm = l.height_mm = 2.0 * half;
	l.unit = PZ_LIGHT_NITS;
	l.value = lum;
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(w, &l, NULL), 0);
}

static void ideal_camera(struct pz_world *w, double f, double fno, double T, double obj_z,
                         int nx, int ny, double wmm, double hmm)
{
	struct pz_ideal_lens il;
	pz_ideal_lens_thin(&il, f, fno);
	il.transmission = T;
	struct pz_sensor s;
	pz_sensor_init(&s, nx, ny, wmm, hmm, 0.0);
	struct pz_camera c;
	cr_assert_eq(pz_camera_init_ideal(&c, &il, obj_z, pz_sensor_half_diag(&s), NULL), PZ_OK);
	cr_assert_eq(pz_world_set_camera(w, &c, NULL, &s, NULL, NULL), 0);
	cr_assert_eq(pz_world_commit(w, NULL), 0);
}

static void check_flux(const struct pz_render_result *r)
{
	const struct pz_flux *f = &r->flux;
	double sum = f->detected + f->absorbed + f->escaped + f->roulette;
	cr_assert(f->photons > 0);
	cr_assert(fabs(sum - f->source) <= 1e-9 * f->source,
	          "flux: source %.12g, detected + absorbed + escaped + roulette %.12g", f->source, sum);
}

/* Mean over pixel (i, j) of cos^4(theta) / (4 N_w^2) pi, N_w = d / (2 r):
 * midpoint quadrature over the pixel (the pixel value is the mean over it). */
static double formula_pixel(const struct pz_sensor *s, int i, int j, double d, double r)
{
	double sum = 0.0;
	int n = 40;
	for (int b = 0; b < n; b++)
		for (int a = 0; a < n; a++) {
			double x, y;
			pz_sensor_point(s, i, j, (a + 0.5) / n, (b + 0.5) / n, &x, &y);
			double c2 = d * d / (d * d + x * x + y * y);
			double nw = d / (2.0 * r);
			sum += M_PI * c2 * c2 / (4.0 * nw * nw);
		}
	return sum / (n * n);
}

/* The radiometry: a uniform Lambertian wall through the ideal lens.
 * The formula is the small-aperture limit: at f/16 it is exact to
 * sin^2(alpha) <= 1 / (4 N^2) relative (the exact on-axis value is
 * pi L sin^2 alpha), which the tolerance allows besides 3 standard errors. */
Test(render, ideal_wall_cos4)
{
	struct pz_world w;
	double L = 100.0, T = 0.9, f = 50.0, N = 16.0;
	wall_world(&w, -1000.0, 4000.0, L);
	ideal_camera(&w, f, N, T, -1000.0, 36, 24, 36.0, 24.0);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 64;
	o.threads = 2;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	check_flux(&r);
	double d = w.cam.sensor_z - w.cam.ideal.z_xp, rx = w.cam.ideal.r_xp;
	/* 6 x 6 pixel blocks: the centre, off axis, the corner */
	int pts[3][2] = { { 15, 9 }, { 26, 3 }, { 0, 0 } };
	double Ek[3], sek[3], refk[3];
	for (int k = 0; k < 3; k++) {
		int i0 = pts[k][0], j0 = pts[k][1];
		double E, se, ref = 0.0;
		pz_render_region_mean(&r, PZ_RENDER_LAYERS - 1, i0, i0 + 6, j0, j0 + 6, &E, &se);
		for (int j = j0; j < j0 + 6; j++)
			for (int i = i0; i < i0 + 6; i++)
				ref += L * T * formula_pixel(&w.sensor, i, j, d, rx) / 36.0;
		double tol = 3.0 * se + ref / (4.0 * N * N);
		cr_assert(fabs(E - ref) <= tol, "block (%d, %d): E %.6g lx, formula %.6g lx, tol %.3g",
		          i0, j0, E, ref, tol);
		cr_assert(se > 0.0 && se < 0.05 * ref, "block (%d, %d): error %.3g of %.3g", i0, j0, se, E);
		Ek[k] = E, sek[k] = se, refk[k] = ref;
	}
	/* the falloff itself: the corner is well below the centre (the geometry
	 * makes cos^4 matter), and the rendered corner / centre ratio is the
	 * formula's within the combined errors plus the small-aperture term */
	cr_assert(formula_pixel(&w.sensor, 0, 0, d, rx) < 0.75 * formula_pixel(&w.sensor, 18, 12, d, rx));
	double ratio = Ek[2] / Ek[0], want = refk[2] / refk[0];
	double rse = ratio * hypot(sek[2] / Ek[2], sek[0] / Ek[0]);
	cr_assert(fabs(ratio - want) <= 3.0 * rse + want / (2.0 * N * N),
	          "corner / centre %.5f (+- %.5f), cos^4 formula %.5f", ratio, rse, want);
	pz_render_result_release(&r);
	pz_world_release(&w);
}

/* Same seed, same image with 1 and 2 threads, bit for bit. */
Test(render, threads_bit_identical)
{
	struct pz_render_result r[2];
	for (int t = 0; t < 2; t++) {
		struct pz_world w;
		wall_world(&w, -800.0, 300.0, 50.0);
		struct pz_light p;
		pz_light_init(&p, PZ_LIGHT_POINT, "lamp");
		p.pos[0] = 30.0;
		p.pos[2] = -700.0;
		p.unit = PZ_LIGHT_LUMENS;
		p.value = 1000.0;
		pz_spectrum_init(&p.spectrum, PZ_SPECTRUM_D65);
		cr_assert_geq(pz_world_add_light(&w, &p, NULL), 0);
		ideal_camera(&w, 35.0, 2.8, 1.0, -800.0, 24, 16, 36.0, 24.0);
		struct pz_render_opts o;
		pz_render_opts_default(&o);
		o.spp = 6;
		o.seed = 7;
		o.threads = t + 1;
		cr_assert_eq(pz_render(&w, &o, &r[t], NULL), PZ_OK);
		check_flux(&r[t]);
		pz_world_release(&w);
	}
	size_t np = 24 * 16;
	for (int l = 0; l < PZ_RENDER_LAYERS; l++) {
		cr_assert_eq(memcmp(r[0].xyz[l], r[1].xyz[l], np * 3 * sizeof(double)), 0, "layer %d", l);
		cr_assert_eq(memcmp(r[0].err[l], r[1].err[l], np * sizeof(double)), 0, "layer %d", l);
	}
	cr_assert_eq(r[0].flux.detected, r[1].flux.detected);
	double m, se;
	pz_render_region_mean(&r[0], 0, 0, 24, 0, 16, &m, &se);
	cr_assert(m > 0.0);
	pz_render_result_release(&r[0]);
	pz_render_result_release(&r[1]);
}

/*
** Defocus: a point lamp on the axis at 2 m, the lens (f = 50 mm, f/2, thin)
** focused at 1 m. Thin lens: images at a'_p = 1 / (1/f - 1/2000) and
** a' = 1 / (1/f - 1/1000); the blur is the pupil (radius r = f / 2N) scaled
** by (a' - a'_p) / a'_p: a uniform disc of radius R, whose second moment
** about its centre is R^2 / 2 (per axis R^2 / 4), plus p^2 / 12 per axis
** for pixels of pitch p (the pixel-centre positions).
*/
Test(render, ideal_defocus_blur)
{
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	struct pz_light p;
	pz_light_init(&p, PZ_LIGHT_POINT, "lamp");
	p.pos[2] = -2000.0;
	p.unit = PZ_LIGHT_CANDELA;
	p.value = 1000.0;
	pz_spectrum_init(&p.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(&w, &p, NULL), 0);
	double f = 50.0, N = 2.0;
	int n = 100;
	double size = 1.0;
	ideal_camera(&w, f, N, 1.0, -1000.0, n, n, size, size);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 8;
	o.threads = 2;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	check_flux(&r);
	double ap = 1.0 / (1.0 / f - 1.0 / 2000.0), a = 1.0 / (1.0 / f - 1.0 / 1000.0);
	double R = f / (2.0 * N) * (a - ap) / ap;
	double s0 = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0;
	for (int j = 0; j < n; j++)
		for (int i = 0; i < n; i++) {
			double x, y, e = r.xyz[0][3 * ((size_t)j * n + i) + 1];
			pz_sensor_point(&w.sensor, i, j, 0.5, 0.5, &x, &y);
			s0 += e; sx += e * x; sy += e * y; sxx += e * x * x; syy += e * y * y;
		}
	double px = size / n;
	double mx = sx / s0, my = sy / s0;
	double vx = sxx / s0 - mx * mx - px * px / 12.0, vy = syy / s0 - my * my - px * px / 12.0;
	double r_meas = sqrt(2.0 * (vx + vy)); /* = R for a uniform disc */
	cr_assert(fabs(mx) < 0.01 * R && fabs(my) < 0.01 * R, "centroid (%g, %g)", mx, my);
	cr_assert(fabs(r_meas - R) < 0.02 * R, "blur radius %.5f mm, thin lens %.5f mm", r_meas, R);
	/* the flux on the sensor: I * pupil solid angle (inverse square) */
	double flux_lm = 0.0;
	for (size_t q = 0; q < (size_t)n * n; q++)
		flux_lm += r.xyz[0][3 * q + 1] * (px * px * 1e-6);
	double want = 1000.0 * M_PI * (f / (2 * N)) * (f / (2 * N)) / (2000.0 * 2000.0);
	cr_assert(fabs(flux_lm - want) < 0.02 * want, "flux on the sensor %.6g lm, I dOmega %.6g lm",
	          flux_lm, want);
	pz_render_result_release(&r);
	pz_world_release(&w);
}

/*
** White furnace: inside a closed box (inward normals) of Lambert albedo rho
** whose walls all emit L_e, the radiance is L_e / (1 - rho) in every
** direction, so the ideal lens sees a uniform wall of that luminance. No
** photon escapes a closed box.
*/
Test(render, furnace)
{
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	double rho = RHO, Le = 10.0, h = 500.0;
	struct pz_material m;
	pz_material_init_lambert(&m, "white", rho, 0.0);
	int mat = pz_world_add_material(&w, &m);
	/* a cube of side 2h centred at the origin, faces wound to point inward */
	static const double cv[8][3] = { { -1, -1, -1 }, { 1, -1, -1 }, { 1, 1, -1 }, { -1, 1, -1 },
	                                 { -1, -1, 1 },  { 1, -1, 1 },  { 1, 1, 1 },  { -1, 1, 1 } };
	static const unsigned ct[12][3] = { { 0, 1, 2 }, { 0, 2, 3 }, { 4, 6, 5 }, { 4, 7, 6 },
	                                    { 0, 4, 5 }, { 0, 5, 1 }, { 3, 2, 6 }, { 3, 6, 7 },
	                                    { 0, 3, 7 }, { 0, 7, 4 }, { 1, 5, 6 }, { 1, 6, 2 } };
	double v[24], tri[108];
	unsigned t[36];
	for (int i = 0; i < 8; i++)
		for (int k = 0; k < 3; k++)
			v[3 * i + k] = h * cv[i][k];
	for (int i = 0; i < 12; i++)
		for (int k = 0; k < 3; k++) {
			t[3 * i + k] = ct[i][k];
			memcpy(tri + 9 * i + 3 * k, v + 3 * ct[i][k], 3 * sizeof(double));
		}
	/* check the winding: every normal points to the centre */
	for (int i = 0; i < 12; i++) {
		const double *a = tri + 9 * i, *b = a + 3, *c = a + 6;
		double e1[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] };
		double e2[3] = { c[0] - a[0], c[1] - a[1], c[2] - a[2] };
		double nz[3] = { e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
		                 e1[0] * e2[1] - e1[1] * e2[0] };
		cr_assert_lt(nz[0] * a[0] + nz[1] * a[1] + nz[2] * a[2], 0.0, "triangle %d faces out", i);
	}
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_MESH, "walls");
	l.tri = tri;
	l.n_tri = 12;
	l.unit = PZ_LIGHT_NITS;
	l.value = Le;
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
	int li = pz_world_add_light(&w, &l, NULL);
	cr_assert_geq(li, 0);
	cr_assert_geq(pz_world_add_mesh(&w, "box", v, 8, t, 12, mat, li), 0);
	double N = 8.0;
	ideal_camera(&w, 20.0, N, 1.0, -300.0, 8, 8, 4.0, 4.0);
#ifdef DEPTH
	w.max_depth = DEPTH; w.rr_depth = RR;
#endif
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 64;
	o.threads = 2;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	double mean, se;
	pz_render_region_mean(&r, 3, 0, 8, 0, 8, &mean, &se);
#ifdef DEPTH
	fprintf(stderr, "furnace E = %.5f (se %.5f) escaped %g of %g\n", mean, se, r.flux.escaped, r.flux.source);
#endif
	check_flux(&r);
	cr_assert_eq(r.flux.escaped, 0.0);
	double d = w.cam.sensor_z - w.cam.ideal.z_xp, rx = w.cam.ideal.r_xp, ref = 0.0;
	for (int j = 0; j < 8; j++)
		for (int i = 0; i < 8; i++)
			ref += formula_pixel(&w.sensor, i, j, d, rx) / 64.0;
	ref *= Le / (1.0 - rho);
#ifdef DEPTH
	fprintf(stderr, "furnace E/ref*20 = %.4f (se %.4f) escaped %g of %g\n", mean / ref * 20, se / ref * 20, r.flux.escaped, r.flux.source);
#endif
	double tol = 3.0 * se + ref / (4.0 * N * N);
	cr_assert(fabs(mean - ref) <= tol, "furnace: E %.6g lx, L_e / (1 - rho) gives %.6g (tol %.3g)",
	          mean, ref, tol);
	/* the walls absorb what they emit, less what the camera's pupil takes */
	cr_assert(fabs(r.flux.absorbed + r.flux.detected - r.flux.source) <=
	          fabs(r.flux.roulette) + 1e-9 * r.flux.source);
	pz_render_result_release(&r);
	pz_world_release(&w);
}

/*
** The device model: a plane-parallel plate of index n (no dispersion) in
** front of the sensor, lit by a point lamp far away on the axis. At normal
** incidence each face reflects R = ((n - 1) / (n + 1))^2 (Fresnel); the
** direct beam keeps T^2, the ghosts (an even number of reflections inside
** the plate) T^2 sum_k (R1 R2)^k = T^2 R^2 / (1 - R^2), so on the sensor
** ghost / direct = R^2 / (1 - R^2).
*/
/* The plate of index n, 4 mm thick, 10 mm clear radius, in front of a 24 mm
 * sensor of 20 x 20 pixels 20 mm behind it, lit by a point lamp of 1e12 cd
 * 10 km away on the axis (the lens is returned in *lens). */
static void plate_world(struct pz_world *w_out, double n, struct pz_lens **lens)
{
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
			s->medium.vd = 1e12;   /* no dispersion */
		}
	}
	L->stop = 1;
	L->surf[1].stop = true;
	L->index = pz_calloc(4, sizeof *L->index);
	for (int i = 0; i < 4; i++)
		L->index[i] = i == 1 ? n : 1.0;
	struct pz_world *wp = w_out;
	cr_assert_eq(pz_world_init(wp, NULL), 0);
	struct pz_light p;
	pz_light_init(&p, PZ_LIGHT_POINT, "lamp");
	p.pos[2] = -1e7;
	p.unit = PZ_LIGHT_CANDELA;
	p.value = 1e12;
	pz_spectrum_init(&p.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(wp, &p, NULL), 0);
	struct pz_camera c;
	const double wv[1] = { 0.55 };
	cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_DEVICE, L, wv, 1, 20.0, NULL), PZ_OK);
	struct pz_sensor s;
	pz_sensor_init(&s, 20, 20, 24.0, 24.0, 0.0);
	cr_assert_eq(pz_world_set_camera(wp, &c, NULL, &s, NULL, NULL), 0);
	cr_assert_eq(pz_world_commit(wp, NULL), 0);
	*lens = L;
}

Test(render, device_plate_ghost)
{
	double n = 3.0;
	struct pz_lens *L;
	struct pz_world w;
	plate_world(&w, n, &L);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 1;
	o.threads = 2;
	o.lt_photons = 12500;   /* x PZ_RENDER_MIN_CHUNKS chunks */
	o.flux_photons = 64;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	check_flux(&r);
	double dm, ds, gm, gs;
	/* inside the plate's clear aperture (light from the entrance disc that
	 * passes outside the plate and its stop reaches the sensor's corners) */
	pz_render_region_mean(&r, PZ_LAYER_DIRECT, 6, 14, 6, 14, &dm, &ds);
	pz_render_region_mean(&r, PZ_LAYER_GHOST, 6, 14, 6, 14, &gm, &gs);
	double R = (n - 1) / (n + 1) * ((n - 1) / (n + 1));
	double want = R * R / (1.0 - R * R), got = gm / dm;
	double se = got * sqrt(pow(gs / gm, 2) + pow(ds / dm, 2));
	cr_log_info("plate: ghost/direct %.5f +- %.5f, R^2 / (1 - R^2) = %.5f", got, se, want);
	cr_assert(se < 0.1 * want, "error %.3g of %.3g", se, got);
	cr_assert(fabs(got - want) <= 3.0 * se, "ghost / direct %.5f (+- %.5f), analytic %.5f", got,
	          se, want);
	/* the direct beam: the lamp's irradiance at the plate times T^2 */
	double E0 = 1e12 / (1e7 * 1e7 * 1e-6) * (1.0 - R) * (1.0 - R);
	size_t pc = 10 * 20 + 10;
	cr_assert(fabs(r.xyz[0][3 * pc + 1] - E0) <= 3.0 * r.err[0][pc] + 1e-3 * E0,
	          "direct %.6g lx (+- %.3g), I T^2 / d^2 %.6g lx", r.xyz[0][3 * pc + 1], r.err[0][pc], E0);
	pz_render_result_release(&r);
	pz_world_release(&w);
	pz_lens_free(L);
}

/*
** The light-traced layers' per-pixel errors are honest: on the plate (above)
** every pixel inside its clear aperture has the same expected direct value,
** E0 = I T^2 / d^2, and ghost value, E0 R^2 / (1 - R^2) (parallel beams), so
** over 8 seeds x 2 layers x 64 pixels the z-scores (value - expected) /
** error must look like a unit normal's: |z| < 2 for 88 % to 99 % of them (a
** Student t of the 15 degrees of freedom of 16 chunks: 93.6 %; a binomial's
** 3 sigma on 1024 is 2.3 %) and a mean z^2 within 0.75 to 1.45 (t_15:
** 1.15). With the former floor of 2 chunks a pass (one degree of freedom: a
** Cauchy z, 70 % within 2) a 90 deg turn of the entrance disc's basis moved
** the centre pixel by 4.3 of its errors.
*/
Test(render, light_traced_errors_are_honest)
{
	double n = 3.0, R = (n - 1) / (n + 1) * ((n - 1) / (n + 1));
	struct pz_lens *L;
	struct pz_world w;
	plate_world(&w, n, &L);
	double E0 = 1e12 / (1e7 * 1e7 * 1e-6) * (1.0 - R) * (1.0 - R);
	const double want[2] = { E0, E0 * R * R / (1.0 - R * R) };
	const int layer[2] = { PZ_LAYER_DIRECT, PZ_LAYER_GHOST };
	int within = 0, total = 0;
	double z2 = 0.0;
	for (uint64_t seed = 1; seed <= 8; seed++) {
		struct pz_render_opts o;
		pz_render_opts_default(&o);
		o.spp = 1;
		o.seed = seed;
		o.threads = 2;
		o.lt_photons = 2048;
		o.flux_photons = 16;
		struct pz_render_result r;
		cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
		cr_assert_geq(r.chunks_done, 16);
		for (int l = 0; l < 2; l++)
			for (int j = 6; j < 14; j++)
				for (int i = 6; i < 14; i++) {
					size_t p = (size_t)j * 20 + (size_t)i;
					double v = r.xyz[layer[l]][3 * p + 1], e = r.err[layer[l]][p];
					cr_assert(e > 0.0, "layer %d pixel (%d, %d): no error", layer[l], i, j);
					double z = (v - want[l]) / e;
					z2 += z * z;
					within += fabs(z) < 2.0;
					total++;
				}
		pz_render_result_release(&r);
	}
	double f = (double)within / total;
	z2 /= total;
	cr_log_info("light-traced errors: %d of %d within 2 errors (%.3f), mean z^2 %.3f", within,
	            total, f, z2);
	cr_assert(f >= 0.88 && f <= 0.99, "%.3f of the pixels within 2 errors", f);
	cr_assert(z2 >= 0.75 && z2 <= 1.45, "mean z^2 %.3f", z2);
	pz_world_release(&w);
	pz_lens_free(L);
}

/*
** A lamp that the bare sensor sees around the lens (the device has no barrel
** or housing): a 10 x 10 mm Lambertian square of luminance L facing the
** sensor's centre from 500 mm at 70 deg off the axis, beside the plate of
** the tests above. Where a pixel's line of sight to it passes outside the
** plate (its rim, r = 10 mm, at z = 4 mm) and its stop plate (out to the
** default housing, r = 12 mm, at z = 0), the direct layer is
** E = L A cos(lamp) cos(sensor) / d^2 (to (a / d)^2 = 4e-4 of the small
** source's own angle), found by the sensor's next-event estimate: the
** camera rays sample the rear opening only, which the lamp is far outside
** (before that estimate the layer was 0 there), and where a lamp is inside
** that cone but beside the lens (the double Gauss's 16 deg lamp) they found
** it so seldom that each find was a firefly. Asserted: every pixel whose 8 x
** 8 points all see the lamp within 4 errors of E averaged over them (its
** error is the spectral sampling's, the lamp's point hardly matters; a
** pixel the shadow's edge crosses is left out, its centre's E is not its
** value), and their mean value / E within 3 errors + 1e-3 of 1, that error
** under 3 % at 16 samples of 4 wavelengths.
*/
Test(render, sensor_sees_a_lamp_beside_the_lens)
{
	struct pz_lens *L;
	struct pz_world w;
	plate_world(&w, 1.5, &L);
	pz_world_release(&w);
	/* the same world without the point lamp, with the square */
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	const double th = 70.0 * M_PI / 180.0, D = 500.0, lum = 1000.0, a = 10.0;
	const double zs = 10.0;                        /* the sensor plane (4 + 6 mm) */
	const double dir[3] = { sin(th), 0.0, -cos(th) };
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_RECT, "square");
	for (int k = 0; k < 3; k++)
		l.pos[k] = (k == 2 ? zs : 0.0) + D * dir[k];
	const double ax[3] = { -dir[0], -dir[1], -dir[2] }, rx[3] = { 0, 1, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.width_mm = l.height_mm = a;
	l.unit = PZ_LIGHT_NITS;
	l.value = lum;
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(&w, &l, NULL), 0);
	struct pz_camera c;
	const double wv[1] = { 0.55 };
	cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_DEVICE, L, wv, 1, 20.0, NULL), PZ_OK);
	struct pz_sensor s;
	pz_sensor_init(&s, 20, 20, 24.0, 24.0, 0.0);
	cr_assert_eq(pz_world_set_camera(&w, &c, NULL, &s, NULL, NULL), 0);
	cr_assert_eq(pz_world_commit(&w, NULL), 0);
	cr_assert_float_eq(w.sensor.z, zs, 1e-9);
	w.hero_waves = 4;                              /* 4 wavelengths a sample, stratified */
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 16;
	o.threads = 2;
	o.lt_photons = 256;
	o.flux_photons = 16;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	int n = 0;
	double q = 0.0, vq = 0.0;
	for (int j = 0; j < 20; j++)
		for (int i = 0; i < 20; i++) {
			/* E over the pixel: 8 x 8 points, each lit or in the shadow of
			 * the plate's rim (z = 4, r = 10 mm) or of the stop plate (the
			 * housing's 1.2 x 10 mm, z = 0) */
			double E = 0.0;
			int lit = 0;
			for (int b = 0; b < 8; b++)
				for (int a8 = 0; a8 < 8; a8++) {
					double x, y;
					pz_sensor_point(&w.sensor, i, j, (a8 + 0.5) / 8, (b + 0.5) / 8, &x, &y);
					double v[3] = { l.pos[0] - x, l.pos[1] - y, l.pos[2] - zs };
					double d = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
					bool clear = true;
					for (int k = 0; k < 2; k++) {
						double z = k ? 4.0 : 0.0, t = (z - zs) / v[2];
						clear = clear && hypot(x + t * v[0], y + t * v[1]) > (k ? 10.0 : 12.0);
					}
					if (!clear)
						continue;
					double cl = -(ax[0] * v[0] + ax[1] * v[1] + ax[2] * v[2]) / d, cs = -v[2] / d;
					E += lum * a * a * 1e-6 * cl * cs / (d * d * 1e-6) / 64.0;
					lit++;
				}
			if (lit < 64)
				continue;                          /* the shadow's edge crosses it */
			size_t p = (size_t)j * 20 + (size_t)i;
			double got = r.xyz[PZ_LAYER_DIRECT][3 * p + 1], e = r.err[PZ_LAYER_DIRECT][p];
			cr_assert(e > 0.0 && fabs(got - E) <= 4.0 * e, "pixel (%d, %d): %.6g lx +- %.3g, E %.6g",
			          i, j, got, e, E);
			q += got / E;
			vq += e * e / (E * E);
			n++;
		}
	/* the mean of value / E over those pixels (its error: the pixels'
	 * wavelength samples are independent) */
	q /= n;
	double sq = sqrt(vq) / n;
	cr_log_info("%d pixels see the lamp past the plate: value / E %.5f +- %.5f", n, q, sq);
	cr_assert_geq(n, 40);
	cr_assert(fabs(q - 1.0) <= 3.0 * sq + 1e-3 && sq < 0.03, "value / E %.5f +- %.5f", q, sq);
	pz_render_result_release(&r);
	pz_world_release(&w);
	pz_lens_free(L);
}

/* Cancellation before the first pass writes nothing rendered but returns
 * cleanly; a time budget stops between passes with whole samples. */
Test(render, cancel_and_budget)
{
	struct pz_world w;
	wall_world(&w, -1000.0, 2000.0, 10.0);
	ideal_camera(&w, 50.0, 4.0, 1.0, -1000.0, 64, 48, 36.0, 24.0);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	atomic_int stop = 1;
	o.cancel = &stop;
	o.spp = 1000000;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	cr_assert(r.cancelled);
	cr_assert_eq(r.spp_done, 0);
	pz_render_result_release(&r);
	atomic_store(&stop, 0);
	o.time_s = 0.5;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	cr_assert(r.out_of_time && !r.cancelled);
	cr_assert(r.spp_done >= 1 && r.spp_done < o.spp, "%llu samples", (unsigned long long)r.spp_done);
	check_flux(&r);
	pz_render_result_release(&r);
	pz_world_release(&w);
}

/* A crop is a window of the same sensor: its pixel (i, j) is the full
 * sensor's pixel (i0 + i, j0 + j), point for point, and a window that does
 * not fit is refused with the sensor unchanged. */
Test(render, sensor_crop_window)
{
	struct pz_sensor full, c;
	pz_sensor_init(&full, 60, 40, 36.0, 24.0, 5.0);
	c = full;
	cr_assert(pz_sensor_crop(&c, 45, 3, 12, 8));
	cr_assert_eq(c.nx, 12);
	cr_assert_eq(c.ny, 8);
	cr_assert_float_eq(pz_sensor_pixel_area(&c), pz_sensor_pixel_area(&full), 1e-15);
	const double ab[3][2] = { { 0.0, 0.0 }, { 0.5, 0.25 }, { 0.999, 0.001 } };
	for (int j = 0; j < c.ny; j++)
		for (int i = 0; i < c.nx; i++)
			for (int k = 0; k < 3; k++) {
				double x0, y0, x1, y1, fi, fj;
				pz_sensor_point(&full, 45 + i, 3 + j, ab[k][0], ab[k][1], &x0, &y0);
				pz_sensor_point(&c, i, j, ab[k][0], ab[k][1], &x1, &y1);
				cr_assert_float_eq(x1, x0, 1e-12);
				cr_assert_float_eq(y1, y0, 1e-12);
				cr_assert(pz_sensor_pixel(&c, x0, y0, &fi, &fj));
				cr_assert_float_eq(fi, i + ab[k][0], 1e-9);
				cr_assert_float_eq(fj, j + ab[k][1], 1e-9);
			}
	struct pz_sensor d = full;
	cr_assert_not(pz_sensor_crop(&d, 50, 0, 11, 1));
	cr_assert_not(pz_sensor_crop(&d, 0, 0, 0, 1));
	cr_assert_not(pz_sensor_crop(&d, -1, 0, 2, 2));
	cr_assert_eq(d.nx, 60);
	cr_assert_float_eq(d.width, 36.0, 0.0);
	cr_assert_float_eq(d.off_x, 0.0, 0.0);
}

/* A world holding one Lambertian plane z = zw (10 x 10 m, normal +z) of
 * reflectance rho. */
static void lambert_plane_world(struct pz_world *w, const char *name, double rho, double zw)
{
	cr_assert_eq(pz_world_init(w, NULL), 0);
	struct pz_material m;
	pz_material_init_lambert(&m, "white", rho, 0.0);
	int mat = pz_world_add_material(w, &m);
	const double v[12] = { -5000, -5000, zw, 5000, -5000, zw, 5000, 5000, zw, -5000, 5000, zw };
	const unsigned t[6] = { 0, 1, 2, 0, 2, 3 };
	cr_assert_geq(pz_world_add_mesh(w, name, v, 4, t, 2, mat, -1), 0);
}

/*
** pz_world_pick_light_at on a face z = 0 (normal +z) at the origin: a lamp
** above (100 cd at 2 m: 25 lx), a second one (800 cd at 2 m, 60 deg off the
** normal: 100 lx), one below the face (100 cd at 1 m), a spot above aimed away, and an area
** light. The area light keeps its flux share; the delta lights share theirs
** as 25 : 100 : 0 : 0; through a transmitting face (n NULL) the lamp below
** counts at normal incidence; the probabilities sum to 1.
*/
static int add_point(struct pz_world *w, enum pz_light_kind kind, const double p[3], double cd)
{
	struct pz_light l;
	pz_light_init(&l, kind, "lamp");
	memcpy(l.pos, p, sizeof l.pos);
	l.unit = PZ_LIGHT_CANDELA;
	l.value = cd;
	if (kind == PZ_LIGHT_SPOT) {
		const double ax[3] = { 0, 0, 1 }, rx[3] = { 1, 0, 0 };
		cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
		l.cos_inner = cos(10 * M_PI / 180);
		l.cos_outer = cos(20 * M_PI / 180);
	}
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
	return pz_world_add_light(w, &l, NULL);
}

Test(render, light_pick_by_illuminance)
{
	struct pz_world w;
	lambert_plane_world(&w, "floor", 0.5, 0.0);
	double s60 = sin(M_PI / 3), c60 = cos(M_PI / 3);
	const double above[3] = { 0, 0, 2000 }, slant[3] = { 2000 * s60, 0, 2000 * c60 };
	const double below[3] = { 0, 0, -1000 }, spot[3] = { 0, 300, 2000 };
	cr_assert_eq(add_point(&w, PZ_LIGHT_POINT, above, 100.0), 0);
	cr_assert_eq(add_point(&w, PZ_LIGHT_POINT, slant, 800.0), 1);
	cr_assert_eq(add_point(&w, PZ_LIGHT_POINT, below, 100.0), 2);
	cr_assert_eq(add_point(&w, PZ_LIGHT_SPOT, spot, 1000.0), 3);
	struct pz_light a;
	pz_light_init(&a, PZ_LIGHT_RECT, "panel");
	a.pos[2] = 3000.0;
	const double ax[3] = { 0, 0, -1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&a, ax, rx), 0);
	a.width_mm = a.height_mm = 500.0;
	a.unit = PZ_LIGHT_NITS;
	a.value = 1000.0;
	pz_spectrum_init(&a.spectrum, PZ_SPECTRUM_E);
	cr_assert_eq(pz_world_add_light(&w, &a, NULL), 4);
	cr_assert_eq(pz_world_commit(&w, NULL), 0);
	const double x[3] = { 0, 0, 0 }, n[3] = { 0, 0, 1 };
	double e[4] = { 100.0 / 4.0, 800.0 * c60 / 4.0, 0.0, 0.0 };
	double D = 0.0;
	for (int i = 0; i < 4; i++)
		D += pz_world_light_prob(&w, i);
	for (int pass = 0; pass < 2; pass++) {
		const double *nn = pass ? NULL : n;
		if (pass)
			e[1] = 800.0 / 4.0, e[2] = 100.0 / 1.0;
		double E = e[0] + e[1] + e[2] + e[3], seen[5] = { 0 }, sum = 0.0;
		enum { K = 20000 };
		for (int k = 0; k < K; k++) {
			double p;
			int l = pz_world_pick_light_at(&w, x, nn, (k + 0.5) / K, &p);
			cr_assert(l >= 0 && l < 5);
			double want = l == 4 ? pz_world_light_prob(&w, 4) : D * e[l] / E;
			cr_assert_float_eq(p, want, 1e-12, "light %d: %.15g, want %.15g", l, p, want);
			if (seen[l] == 0.0) {
				seen[l] = p;
				sum += p;
			}
		}
		cr_assert_float_eq(sum, 1.0, 1e-12);
		cr_assert_eq(seen[3], 0.0, "the spot aimed away is never picked");
		cr_assert_eq(seen[2] > 0.0, pass == 1, "the lamp below: %g", seen[2]);
	}
	pz_world_release(&w);
}

/*
** The light choice at a scene face (pz_world_pick_light_at): a Lambertian
** wall lit by two point lamps of equal flux, one 8.5 times the other's
** illuminance, seen through the ideal lens at f/16 with direct light only.
** A pick by flux would leave each pixel a relative error of about
** |E1 - E2| / (E1 + E2) / sqrt(spp), 0.28 at 8 spp, unless stratified over
** the pixel's samples (render.c); picked in proportion to each lamp's
** illuminance at the point, every sample is rho (E1 + E2) / pi there, and
** every pixel is the closed form E = rho (E1 + E2) cos^4 / (4 N_w^2)
** (averaged over the pixel) to within the pixel footprint's sampling. The
** lamps' spectrum is the wavelength sampling density over ybar (wherever
** ybar > 0), so no sample carries spectral noise.
*/
static double sw_w[471], sw_v[471];

/* sw_w, sw_v: the wavelength sampling density over ybar (0 where ybar is),
 * a spectrum whose every sample carries the same Y. */
static void fill_flat_y_spectrum(void)
{
	for (int i = 0; i < 471; i++) {
		sw_w[i] = 0.360 + 0.001 * i;
		double y = pz_cie_y(sw_w[i]);
		sw_v[i] = y > 0.0 ? pz_spectrum_wave_pdf(sw_w[i]) / y : 0.0;
	}
}

/* Illuminance (lux) of a point lamp of I cd at p (mm) on the wall z = zw
 * (normal +z) at (x, y). */
static double lamp_lux(const double p[3], double I, double x, double y, double zw)
{
	double d[3] = { p[0] - x, p[1] - y, p[2] - zw };
	double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
	return I * (d[2] / sqrt(r2)) / (r2 * 1e-6);
}

Test(render, stratified_light_choice)
{
	struct pz_world w;
	double rho = 0.5, zw = -1000.0, I = 1000.0, N = 16.0;
	lambert_plane_world(&w, "wall", rho, zw);
	fill_flat_y_spectrum();
	const double pa[3] = { 0, 400, -800 }, pb[3] = { 0, -1200, -200 };
	const double *pos[2] = { pa, pb };
	for (int k = 0; k < 2; k++) {
		struct pz_light l;
		pz_light_init(&l, PZ_LIGHT_POINT, k ? "far" : "near");
		memcpy(l.pos, pos[k], sizeof l.pos);
		l.unit = PZ_LIGHT_CANDELA;
		l.value = I;
		pz_spectrum_init_table(&l.spectrum, sw_w, sw_v, 471);
		cr_assert_geq(pz_world_add_light(&w, &l, NULL), 0);
	}
	ideal_camera(&w, 50.0, N, 1.0, zw, 4, 4, 2.0, 2.0);
	w.max_depth = 1;
	double e1 = lamp_lux(pa, I, 0, 0, zw), e2 = lamp_lux(pb, I, 0, 0, zw);
	cr_assert(e1 > 8.0 * e2 && e1 < 9.0 * e2, "lamps %g and %g lx", e1, e2);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 8;
	o.threads = 2;
	o.lt_photons = 0;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	/* the closed form: the sensor point (x, y) sees the wall at -(x, y) D / a' */
	double d = w.cam.sensor_z - w.cam.ideal.z_xp, rx = w.cam.ideal.r_xp;
	double mag = -zw / w.cam.sensor_z;
	double worst = 0.0, ss = 0.0;
	for (int j = 0; j < 4; j++)
		for (int i = 0; i < 4; i++) {
			double ref = 0.0;
			int n = 40;
			for (int b = 0; b < n; b++)
				for (int a = 0; a < n; a++) {
					double x, y;
					pz_sensor_point(&w.sensor, i, j, (a + 0.5) / n, (b + 0.5) / n, &x, &y);
					double X = -x * mag, Y = -y * mag;
					double c2 = d * d / (d * d + x * x + y * y), nw = d / (2.0 * rx);
					double L = rho / M_PI * (lamp_lux(pa, I, X, Y, zw) + lamp_lux(pb, I, X, Y, zw));
					ref += M_PI * L * c2 * c2 / (4.0 * nw * nw) / (n * n);
				}
			double e = r.xyz[0][3 * (size_t)(j * 4 + i) + 1];
			worst = fmax(worst, fabs(e / ref - 1.0));
			ss += (e / ref - 1.0) * (e / ref - 1.0) / 16.0;
		}
	double rms = sqrt(ss);
	cr_log_info("light choice by illuminance: pixels off by %.4f RMS, %.4f at worst (a random "
	            "choice by flux: about %.2f RMS)", rms, worst, (e1 - e2) / (e1 + e2) / sqrt(8.0));
	/* what is left: the pixel footprint (the near lamp's illuminance changes
	 * by 6% across it) sampled by 8 samples, and the f/16 small-aperture term
	 * 1 / (4 N^2) = 0.1% (measured: 0.4% RMS, 0.6% at worst) */
	cr_assert(rms < 0.01 && worst < 0.015, "pixels off the closed form by %.4f RMS, %.4f at worst",
	          rms, worst);
	pz_render_result_release(&r);
	pz_world_release(&w);
}

/* The view factor from a floor element to a parallel rectangle of which one
 * corner is straight above it at height 1 and the far corner at (a, b)
 * (Howell, "A catalog of radiation heat transfer configuration factors",
 * B-3 / C-11), odd in a and in b, so rectangles anywhere add up by corners. */
static double corner_factor(double a, double b)
{
	double sa = sqrt(1.0 + a * a), sb = sqrt(1.0 + b * b);
	return (a / sa * atan(b / sa) + b / sb * atan(a / sb)) / (2.0 * M_PI);
}

/* The illuminance (lx) at (x, y, zw) from a Lambertian rectangle of luminance
 * L (cd/m^2) over [x0, x1] x [y0, y1] at height c above it, facing down. */
static double rect_lux(double L, double x0, double x1, double y0, double y1, double c, double x,
                       double y)
{
	double f = corner_factor((x1 - x) / c, (y1 - y) / c) - corner_factor((x0 - x) / c, (y1 - y) / c) -
	           corner_factor((x1 - x) / c, (y0 - y) / c) + corner_factor((x0 - x) / c, (y0 - y) / c);
	return M_PI * L * f;
}

/* A diffuse floor lit by one square lamp beside the field, rendered at 8 spp
 * with the first scene vertex's numbers random and stratified: per pixel RMS
 * error against the closed form. */
static void floor_under_square(bool random_first, uint64_t seed, uint64_t spp, double *rms, double *mean)
{
	struct pz_world w;
	double rho = 0.5, zw = -1000.0, c = 200.0, L = 1000.0, N = 16.0;
	double x0 = 100.0, x1 = 600.0, y0 = -250.0, y1 = 250.0;
	lambert_plane_world(&w, "floor", rho, zw);
	fill_flat_y_spectrum();
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_RECT, "lamp");
	l.pos[0] = 0.5 * (x0 + x1);
	l.pos[1] = 0.5 * (y0 + y1);
	l.pos[2] = zw + c;
	const double ax[3] = { 0, 0, -1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.width_mm = x1 - x0;
	l.height_mm = y1 - y0;
	l.unit = PZ_LIGHT_NITS;
	l.value = L;
	pz_spectrum_init_table(&l.spectrum, sw_w, sw_v, 471);
	cr_assert_geq(pz_world_add_light(&w, &l, NULL), 0);
	ideal_camera(&w, 50.0, N, 1.0, zw, 4, 4, 2.0, 2.0);
	w.max_depth = 1;   /* the lamp by next-event estimation and by the bounce, MIS */
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = spp;
	o.seed = seed;
	o.threads = 2;
	o.lt_photons = 0;
	o.first_vertex_random = random_first;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	double d = w.cam.sensor_z - w.cam.ideal.z_xp, rx_ = w.cam.ideal.r_xp;
	double mag = -zw / w.cam.sensor_z, ss = 0.0, sm = 0.0;
	for (int j = 0; j < 4; j++)
		for (int i = 0; i < 4; i++) {
			double ref = 0.0;
			int n = 40;
			for (int b = 0; b < n; b++)
				for (int a = 0; a < n; a++) {
					double x, y;
					pz_sensor_point(&w.sensor, i, j, (a + 0.5) / n, (b + 0.5) / n, &x, &y);
					double X = -x * mag, Y = -y * mag;
					double c2 = d * d / (d * d + x * x + y * y), nw = d / (2.0 * rx_);
					double Lf = rho / M_PI * rect_lux(L, x0, x1, y0, y1, c, X, Y);
					ref += M_PI * Lf * c2 * c2 / (4.0 * nw * nw) / (n * n);
				}
			double e = r.xyz[0][3 * (size_t)(j * 4 + i) + 1] / ref - 1.0;
			ss += e * e / 16.0;
			sm += e / 16.0;
		}
	*rms = sqrt(ss);
	*mean = sm;
	pz_render_result_release(&r);
	pz_world_release(&w);
}

Test(render, stratified_first_vertex)
{
	/* the closed form against a quadrature of cos cos / r^2 over the lamp */
	double q = 0.0;
	int n = 400;
	for (int b = 0; b < n; b++)
		for (int a = 0; a < n; a++) {
			double x = 100.0 + 500.0 * (a + 0.5) / n, y = -250.0 + 500.0 * (b + 0.5) / n;
			double r2 = x * x + y * y + 200.0 * 200.0;
			q += 1000.0 * 200.0 * 200.0 / (r2 * r2) * (500.0 * 500.0 / (n * n));
		}
	double cf = rect_lux(1000.0, 100.0, 600.0, -250.0, 250.0, 200.0, 0.0, 0.0);
	cr_assert(fabs(q / cf - 1.0) < 1e-4, "closed form %.6g lx, quadrature %.6g lx", cf, q);
	/* at 8 and 256 spp, 4 seeds each: the RMS over the 4 renders, and the
	 * mean error over all their pixels */
	const uint64_t spp[2] = { 8, 256 };
	const double gain[2] = { 1.5, 3.0 };
	for (int k = 0; k < 2; k++) {
		double r_rand = 0.0, r_strat = 0.0, m_rand = 0.0, m_strat = 0.0;
		for (uint64_t s = 1; s <= 4; s++) {
			double rms, mean;
			floor_under_square(true, s, spp[k], &rms, &mean);
			r_rand += rms * rms / 4.0;
			m_rand += mean / 4.0;
			floor_under_square(false, s, spp[k], &rms, &mean);
			r_strat += rms * rms / 4.0;
			m_strat += mean / 4.0;
		}
		r_rand = sqrt(r_rand);
		r_strat = sqrt(r_strat);
		cr_log_info("first scene vertex, %d spp: pixels off the closed form by %.4f RMS random, "
		            "%.4f stratified (%.1fx); mean %+.4f random, %+.4f stratified",
		            (int)spp[k], r_rand, r_strat, r_rand / r_strat, m_rand, m_strat);
		/* what stays at 8 spp: the bounce that finds the lamp (MIS), a hit or a
		 * miss, stratified but discontinuous; the smooth light-point term gains
		 * as the samples grow (0.099 / 0.053 at 8 spp, 0.016 / 0.0035 at 256) */
		cr_assert(r_strat * gain[k] < r_rand, "%d spp: stratified %.4f RMS against random %.4f",
		          (int)spp[k], r_strat, r_rand);
		/* unbiased: the mean of the 64 pixels is the closed form's within 3
		 * standard errors of each (sigma / 8) */
		cr_assert(fabs(m_strat) < 3.0 * r_strat / 8.0 && fabs(m_rand) < 3.0 * r_rand / 8.0,
		          "%d spp: mean errors %+.4f stratified, %+.4f random", (int)spp[k], m_strat,
		          m_rand);
	}
}
