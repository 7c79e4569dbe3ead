/*
** The lens models (src/nonseq/camera.h) through the render:
** - the ideal camera's backward and forward maps are inverse (a property);
** - through the real lens (the CODE V double Gauss, prescriptions/), the
**   relative illumination of a uniform wall at infinity across the field
**   matches a sequential computation of the same quantity that shares no
**   code with the camera: parallel beams at each field angle traced forward
**   through the lens give the beam's passing cross-section A(theta), and the
**   chief-ray mapping h(theta) gives dOmega/dA, so E(theta) = L A(theta)
**   sin(theta) dtheta / (h dh) (flux through the pupil over the image area
**   it lands on);
** - a point lamp at infinity through the lens model forms the sequential
**   tracer's spot (analysis/spot.h): centroid and RMS radius within the
**   estimated Monte Carlo error.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <string.h>

#include "core/rng.h"
#include "core/spectrum.h"
#include "lens/glass.h"
#include "lens/zmx.h"
#include "nonseq/render.h"
#include "nonseq/world.h"
#include "seq/trace.h"
#include "spot.h"

static struct pz_glass_library *g_lib;

static struct pz_lens *load(const char *path)
{
	struct pz_diag_list dl;
	struct pz_lens *L;
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_zmx_read_file(path, NULL, &L, &dl), 0, "cannot read %s", path);
	g_lib = pz_glass_library_new();
	cr_assert_eq(pz_glass_library_add_dir(g_lib, "prescriptions/catalogs", &dl), 0);
	cr_assert_eq(pz_lens_resolve_media(L, g_lib, &dl), 0);
	pz_diag_list_release(&dl);
	return L;
}

static void done(struct pz_lens *L)
{
	pz_lens_free(L);
	pz_glass_library_free(g_lib);
	g_lib = NULL;
}

static double *node_waves(int n)
{
	static double w[64];
	for (int j = 0; j < n; j++)
		w[j] = PZ_SPECTRUM_MIN_UM + (PZ_SPECTRUM_MAX_UM - PZ_SPECTRUM_MIN_UM) * (j + 0.5) / n;
	return w;
}

Test(camera, ideal_round_trip)
{
	struct pz_ideal_lens il;
	pz_ideal_lens_thin(&il, 35.0, 2.0);
	il.z_ep = -5.0;
	il.z_xp = 3.0;
	il.r_xp = 9.0;
	struct pz_camera c;
	cr_assert_eq(pz_camera_init_ideal(&c, &il, -1500.0, 20.0, NULL), PZ_OK);
	for (int k = 0; k < 200; k++) {
		double x = 15.0 * sin(k * 1.3), y = 10.0 * cos(k * 0.7);
		double u[2] = { fmod(k * 0.618034, 1.0), fmod(k * 0.414214, 1.0) };
		struct pz_cam_ray r;
		cr_assert(pz_camera_ray(&c, x, y, u, 0, &r));
		/* forward along the reversed ray from a point far out on it */
		double o[3], d[3] = { -r.d[0], -r.d[1], -r.d[2] }, xs, ys, t;
		for (int q = 0; q < 3; q++)
			o[q] = r.o[q] + 2000.0 * r.d[q];
		cr_assert(pz_camera_forward(&c, o, d, 0, &xs, &ys, &t));
		cr_assert(fabs(xs - x) < 1e-9 && fabs(ys - y) < 1e-9, "(%g, %g) -> (%g, %g)", x, y, xs, ys);
	}
	pz_camera_release(&c);
}

/* Sequential relative illumination at field angle th (deg) about +y: the
 * passing cross-section of a parallel beam (grid of G x G over a square of
 * side 2 R normal to the beam) and the centroid height of its image. */
static void beam(const struct pz_trace_sys *sys, const struct pz_ray_path *path, double th,
                 double R, int G, double *area, double *h)
{
	struct pz_ray_batch b;
	cr_assert_eq(pz_ray_batch_init(&b, (size_t)G * G), 0);
	double t = th * M_PI / 180.0;
	double d[3] = { 0.0, sin(t), cos(t) }, e1[3] = { 1, 0, 0 }, e2[3] = { 0, cos(t), -sin(t) };
	double cell = 2.0 * R / G;
	for (int j = 0; j < G; j++)
		for (int i = 0; i < G; i++) {
			double a = -R + (i + 0.5) * cell, bb = -R + (j + 0.5) * cell;
			double p[3];
			for (int k = 0; k < 3; k++)
				p[k] = a * e1[k] + bb * e2[k] - 60.0 * d[k];
			pz_ray_batch_set(&b, (size_t)j * G + i, p, d, 0);
		}
	struct pz_trace_opts o = { 2, true, false, false };
	pz_trace_run(sys, path, &o, &b);
	size_t n = 0;
	double sy = 0.0;
	for (size_t i = 0; i < b.count; i++)
		if (b.status[i] == PZ_RAY_OK) {
			n++;
			sy += b.y[i];
		}
	*area = n * cell * cell;
	*h = n ? sy / (double)n : (double)NAN;
	pz_ray_batch_release(&b);
}

Test(camera, lens_relative_illumination)
{
	struct pz_lens *L = load("prescriptions/codev_double_gauss.zmx");
	/* one wavelength node, 0.5876 um: the lens does not disperse in this
	 * render, so the wall's spectrum does not matter and the reference is
	 * monochromatic */
	int nwv = 1;
	const double wv[1] = { 0.5876 };
	struct pz_camera c;
	cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_LENS, L, wv, nwv, 25.0, NULL), PZ_OK);
	const double th[4] = { 0.0, 4.0, 8.0, 12.0 };
	double A[4], H[4], E[4];
	for (int k = 0; k < 4; k++)
		beam(&c.sys, &c.fwd, th[k], 40.0, 600, &A[k], &H[k]);
	for (int k = 1; k < 4; k++) {
		double a1, h1, a2, h2;
		beam(&c.sys, &c.fwd, th[k] - 0.05, 0.05, 2, &a1, &h1);
		beam(&c.sys, &c.fwd, th[k] + 0.05, 0.05, 2, &a2, &h2);
		(void)a1; (void)a2;
		/* chief-ray-like heights from a tiny central beam: derivative */
		double dh = (h2 - h1) / (0.1 * M_PI / 180.0);
		E[k] = A[k] * sin(th[k] * M_PI / 180.0) / (fabs(H[k]) * fabs(dh));
	}
	/* on axis: the limit sin(theta) dtheta / (h dh) -> 1 / (dh/dtheta)^2 */
	{
		double a2, h2;
		beam(&c.sys, &c.fwd, 0.05, 0.05, 2, &a2, &h2);
		double dh = h2 / (0.05 * M_PI / 180.0);
		E[0] = A[0] / (dh * dh);
	}
	/* the render: a uniform wall, one small pixel at each field's image
	 * (inverted: +theta images at -y); the camera is reused for each */
	double v[4], ve[4];
	for (int k = 0; k < 4; k++) {
		struct pz_world w;
		cr_assert_eq(pz_world_init(&w, NULL), 0);
		struct pz_light l;
		pz_light_init(&l, PZ_LIGHT_RECT, "wall");
		l.pos[2] = -1e5;
		const double ax[3] = { 0, 0, 1 }, rx[3] = { 1, 0, 0 };
		cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
		l.width_mm = l.height_mm = 1e6;
		l.unit = PZ_LIGHT_NITS;
		l.value = 100.0;
		pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
		cr_assert_geq(pz_world_add_light(&w, &l, NULL), 0);
		struct pz_sensor s;
		pz_sensor_init(&s, 1, 1, 0.02, 0.02, 0.0);
		s.off_y = -H[k];
		struct pz_camera ck;
		cr_assert_eq(pz_camera_init_lens(&ck, PZ_MODEL_LENS, L, wv, nwv, 25.0, NULL), PZ_OK);
		cr_assert_eq(pz_world_set_camera(&w, &ck, NULL, &s, NULL, NULL), 0);
		w.hero_waves = 1;
		cr_assert_eq(pz_world_commit(&w, NULL), 0);
		struct pz_render_opts o;
		pz_render_opts_default(&o);
		o.spp = 32768;
		o.threads = 2;
		struct pz_render_result r;
		cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
		v[k] = r.xyz[0][1];
		ve[k] = r.err[0][0];
		cr_assert(v[k] > 0.0);
		pz_render_result_release(&r);
		pz_world_release(&w);
	}
	for (int k = 1; k < 4; k++) {
		double ri = v[k] / v[0], ref = E[k] / E[0];
		double se = ri * sqrt(pow(ve[k] / v[k], 2) + pow(ve[0] / v[0], 2));
		cr_log_info("%.0f deg: RI %.5f +- %.5f, sequential %.5f", th[k], ri, se, ref);
		cr_assert(se < 0.01, "%.0f deg: error %.3g", th[k], se);
		/* 3 errors, and 0.3% for the reference's grid (600^2 rays) */
		cr_assert(fabs(ri - ref) <= 3.0 * se + 0.003 * ref,
		          "%.0f deg: relative illumination %.5f (+- %.5f), sequential %.5f", th[k], ri, se,
		          ref);
	}
	cr_assert(E[3] / E[0] < 0.9, "the test sees the fall-off: %.3f", E[3] / E[0]);
	pz_camera_release(&c);
	done(L);
}

/*
** A point lamp at infinity, 7 degrees off axis, through the lens model: the
** light tracer's image has the polychromatic spot's centroid and RMS radius.
** The reference pools the camera's wavelength nodes weighted by the
** integral of ybar over each node's band (an equal-energy lamp seen in lux).
*/
Test(camera, lens_point_spot)
{
	struct pz_lens *L = load("prescriptions/codev_double_gauss.zmx");
	int nwv = 16;
	const double *wv = node_waves(nwv);
	struct pz_camera c;
	cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_LENS, L, wv, nwv, 25.0, NULL), PZ_OK);
	/* reference: the spot of the camera's own lens copy (its nodes) */
	struct pz_lens *S = pz_lens_clone(c.spec);
	cr_assert_not_null(S);
	double band = (PZ_SPECTRUM_MAX_UM - PZ_SPECTRUM_MIN_UM) / nwv;
	for (int j = 0; j < nwv; j++) {
		double sum = 0.0;
		for (int q = 0; q < 200; q++)
			sum += pz_cie_y(wv[j] - 0.5 * band + (q + 0.5) * band / 200) * band / 200;
		S->waves[j].weight = sum;
	}
	double th = 7.0;
	cr_assert_eq(pz_lens_set_fields(S, 1), 0);
	S->field_type = PZ_FIELD_ANGLE;
	S->fields[0].x = 0.0;
	S->fields[0].y = th;
	S->fields[0].weight = 1.0;
	struct pz_spot_opts so;
	pz_spot_opts_default(&so);
	so.density = 24;
	so.clip_semi_diam = true;
	so.aim = 1;   /* real: the pupil is the stop's, as for rays from the lamp */
	so.ref = PZ_SPOT_CENTROID;
	struct pz_spot_result sr;
	cr_assert_eq(pz_spot_compute(S, &so, &sr, NULL), PZ_OK);
	double cy = sr.field[0].poly.cy, rms = sr.field[0].poly.rms_c;
	/* the render: a sensor patch around the reference centroid */
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_POINT, "star");
	double t = th * M_PI / 180.0, D = 1e7;
	l.pos[1] = -D * sin(t);
	l.pos[2] = -D * cos(t);
	l.unit = PZ_LIGHT_CANDELA;
	l.value = 1e12;
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(&w, &l, NULL), 0);
	double half = fmax(5.0 * rms, 0.02);
	int n = 100;
	struct pz_sensor s;
	pz_sensor_init(&s, n, n, 2.0 * half, 2.0 * half, 0.0);
	s.off_y = cy;
	s.off_x = 0.0;
	cr_assert_eq(pz_world_set_camera(&w, &c, NULL, &s, NULL, NULL), 0);
	cr_assert_eq(pz_world_commit(&w, NULL), 0);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 1;
	o.threads = 2;
	o.lt_photons = 20000;
	o.flux_photons = 16;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	double s0 = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0, px = 2.0 * half / n;
	for (int j = 0; j < n; j++)
		for (int i = 0; i < n; i++) {
			double x, y, e = r.xyz[0][3 * ((size_t)j * n + i) + 1];
			pz_sensor_point(&w.sensor, i, j, 0.5, 0.5, &x, &y);
			s0 += e; sx += e * x; sy += e * y; sxx += e * x * x; syy += e * y * y;
		}
	double mx = sx / s0, my = sy / s0;
	double var = sxx / s0 - mx * mx + syy / s0 - my * my - px * px / 6.0;
	double rms_m = sqrt(var);
	/* errors: photons that landed N; centroid rms / sqrt(N), the RMS radius
	 * rms / sqrt(2 N) for a near-Gaussian spot (twice that allowed: the
	 * spot is not Gaussian), the pixel pitch's rounding of moments */
	double N = (double)r.lt_splats;
	cr_assert(N > 1000.0, "%g photons landed", N);
	double se_c = rms / sqrt(N), se_r = 2.0 * rms / sqrt(2.0 * N);
	cr_log_info("spot: centroid %.6f (ref %.6f) rms %.6f (ref %.6f) se %.2g %.2g N %g", my, cy, rms_m, rms, se_c, se_r, N);
	cr_assert(fabs(mx) <= 4.0 * se_c + 1e-9, "centroid x %.6g mm (se %.2g)", mx, se_c);
	cr_assert(fabs(my - cy) <= 4.0 * se_c + 0.01 * px,
	          "centroid y %.6f mm, spot %.6f mm (se %.2g)", my, cy, se_c);
	cr_assert(fabs(rms_m - rms) <= 4.0 * se_r + 0.01 * rms,
	          "RMS radius %.6f mm, spot %.6f mm (se %.2g)", rms_m, rms, se_r);
	pz_render_result_release(&r);
	pz_world_release(&w);
	pz_spot_release(&sr);
	pz_lens_free(S);
	done(L);
}

/*
** Plain Monte Carlo toward the whole rear surface (the speed benchmark's
** baseline, tests/bench/bench_render.c) against the ray path, through the
** Olympus Zuiko 100 mm f/2.8 focused at infinity, on a uniform wall at
** infinity:
** - the lens model's camera toward the rear surface's disc (REAR_SURFACE)
**   passes the fraction of rays the area ratio says: on axis the rays that
**   pass fill a disc on the rear vertex plane whose radius is found here by
**   bisection with the sequential tracer alone, and the fraction is its area
**   over the rear surface's mechanical disc (13.15 mm, the rear element's
**   largest semi-diameter);
** - the device model toward the same disc, traced nonsequentially through the
**   Embree solids without a ray path (faces lossless, every other part
**   absorbing in a light-tight housing, no Fresnel splitting), gives the lens
**   model's image with rays into its exit-pupil bound along the ray path:
**   two transports that share no tracing code agree within their errors.
** The wall's spectrum is the wavelength sampling density over ybar, so that
** every sample carries the same luminance: the images' noise is the lens's
** transport alone.
*/
static const char zuiko_housing[] =
	"{ \"version\": 1, \"edge_material\": \"absorber\", \"stop_material\": \"absorber\",\n"
	"  \"parts\": [\n"
	/* the barrel at the default housing radius, 1.2 x 18.31, from the front to
	 * past the sensor (z 92.84: light-tight, or the sensor's own next-event
	 * estimate finds the wall around the lens), and one cell per element from
	 * its edge to the barrel between its rim planes (the rims' sags at the
	 * semi-diameters, surface frames of the element's first surface) */
	"  { \"type\": \"tube\", \"material\": \"absorber\", \"surface\": 1, \"r_in\": 21.972,"
	"    \"r_out\": 23.07, \"z0\": -0.5, \"z1\": 94.0 },\n"
	"  { \"type\": \"tube\", \"material\": \"absorber\", \"surface\": 1, \"r_in\": 18.31,"
	"    \"r_out\": 21.972, \"z0\": 4.42308363, \"z1\": 5.44269465 },\n"
	"  { \"type\": \"tube\", \"material\": \"absorber\", \"surface\": 3, \"r_in\": 17.26,"
	"    \"r_out\": 21.972, \"z0\": 5.02964391, \"z1\": 6.42309989 },\n"
	"  { \"type\": \"tube\", \"material\": \"absorber\", \"surface\": 5, \"r_in\": 15.98,"
	"    \"r_out\": 21.972, \"z0\": 3.98138301, \"z1\": 8.79220598 },\n"
	"  { \"type\": \"tube\", \"material\": \"absorber\", \"surface\": 7, \"r_in\": 13.185,"
	"    \"r_out\": 21.972, \"z0\": 1.0350027, \"z1\": 7.35326009 },\n"
	"  { \"type\": \"tube\", \"material\": \"absorber\", \"surface\": 10, \"r_in\": 13.15,"
	"    \"r_out\": 21.972, \"z0\": 1.34703203, \"z1\": 2.95089119 } ] }\n";

/* The wall's spectrum table: sampling density / ybar where ybar > 1e-3. */
static double flat_w[471], flat_v[471];

static void wall_world(struct pz_world *w, struct pz_camera *c, const struct pz_sensor *s,
                       const struct pz_mount *m)
{
	cr_assert_eq(pz_world_init(w, NULL), 0);
	for (int i = 0; i < 471; i++) {
		flat_w[i] = 0.360 + 0.001 * i;
		double y = pz_cie_y(flat_w[i]);
		flat_v[i] = y > 1e-3 ? pz_spectrum_wave_pdf(flat_w[i]) / y : 0.0;
	}
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_RECT, "wall");
	l.pos[2] = -1e5;
	const double ax[3] = { 0, 0, 1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.width_mm = l.height_mm = 1e6;
	l.unit = PZ_LIGHT_NITS;
	l.value = 100.0;
	pz_spectrum_init_table(&l.spectrum, flat_w, flat_v, 471);
	cr_assert_geq(pz_world_add_light(w, &l, NULL), 0);
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_world_set_camera(w, c, NULL, s, m, &dl), 0);
	pz_diag_list_release(&dl);
	w->hero_waves = 1;
	w->split_depth = 0;
	/* the device's faces lossless, as the lens model (it has no Fresnel loss) */
	for (int i = 0; i < w->n_mat; i++)
		if (strcmp(w->mat[i].name, "dielectric") == 0)
			pz_material_init_fixed(&w->mat[i], "dielectric", 0.0, 1.0);
	cr_assert_eq(pz_world_commit(w, NULL), 0);
}

Test(camera, plain_mc_matches_ray_path)
{
	struct pz_lens *L = load("prescriptions/olympus_zuiko_100mm_f2.8.zmx");
	const double wv[1] = { 0.5876 };
	struct pz_camera cl, cd;
	cr_assert_eq(pz_camera_init_lens(&cl, PZ_MODEL_LENS, L, wv, 1, 21.63, NULL), PZ_OK);
	cr_assert_eq(pz_camera_init_lens(&cd, PZ_MODEL_DEVICE, L, wv, 1, 21.63, NULL), PZ_OK);
	cr_assert_float_eq(cl.rear_mech_r, 13.15, 1e-9, "rear disc radius %g", cl.rear_mech_r);

	/* the passing disc on axis: bisection on the rear-plane radius with the
	 * sequential tracer along the camera's backward ray path */
	double lo = 0.0, hi = cl.rear_mech_r;
	struct pz_ray_batch b;
	cr_assert_eq(pz_ray_batch_init(&b, 1), 0);
	struct pz_trace_opts to = { 1, true, false, false };
	for (int it = 0; it < 50; it++) {
		double q = 0.5 * (lo + hi);
		double p[3] = { 0, 0, cl.sensor_z }, d[3] = { q, 0, cl.rear_z - cl.sensor_z };
		pz_ray_batch_set(&b, 0, p, d, 0);
		b.count = 1;
		pz_trace_run(&cl.sys, &cl.back, &to, &b);
		if (b.status[0] == PZ_RAY_OK)
			lo = q;
		else
			hi = q;
	}
	pz_ray_batch_release(&b);
	double area_ratio = lo * lo / (cl.rear_mech_r * cl.rear_mech_r);
	cl.sampling = PZ_SAMPLE_REAR_SURFACE;
	int n = 200000, pass = 0;
	for (int i = 0; i < n; i++) {
		double u[2] = { fmod(0.5 + i * 0.7548776662466927, 1.0),
		                fmod(0.5 + i * 0.5698402909980532, 1.0) };
		struct pz_cam_ray r;
		pass += pz_camera_ray(&cl, 0.0, 0.0, u, 0, &r);
	}
	double frac = (double)pass / n;
	cr_log_info("on axis: passing disc %.4f mm, area ratio %.5f, fraction passing %.5f", lo,
	            area_ratio, frac);
	cr_assert(area_ratio > 0.2 && area_ratio < 0.6, "area ratio %g", area_ratio);
	/* binomial error (an upper bound for the quasi-random points), 4 of them */
	cr_assert(fabs(frac - area_ratio) < 4.0 * sqrt(area_ratio * (1.0 - area_ratio) / n),
	          "fraction passing %.5f, area ratio %.5f", frac, area_ratio);
	cl.sampling = PZ_SAMPLE_PUPIL;

	/* the images: 6 pixels across the field, x from -18 to 18 mm */
	struct pz_sensor s;
	pz_sensor_init(&s, 6, 1, 36.0, 2.0, 0.0);
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_mount *m;
	cr_assert_eq(pz_mount_read_buffer(zuiko_housing, sizeof zuiko_housing - 1, "housing", &m,
	                                  &dl), PZ_OK);
	pz_diag_list_release(&dl);
	struct pz_world wl, wd;
	wall_world(&wl, &cl, &s, NULL);
	wall_world(&wd, &cd, &s, m);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.threads = 2;
	o.lt_photons = 0;
	o.flux_photons = 0;
	struct pz_render_result rl, rd;
	o.spp = 16384;
	cr_assert_eq(pz_render(&wl, &o, &rl, NULL), PZ_OK);
	o.spp = 32768;
	o.seed = 2;
	o.sampling = PZ_SAMPLE_REAR_SURFACE;
	cr_assert_eq(pz_render(&wd, &o, &rd, NULL), PZ_OK);
	for (int i = 0; i < 6; i++) {
		double a = rl.xyz[0][3 * i + 1], ea = rl.err[0][i];
		double c = rd.xyz[0][3 * i + 1], ec = rd.err[0][i];
		double se = sqrt(ea * ea + ec * ec);
		cr_log_info("pixel %d: ray path %.6g +- %.2g, plain MC %.6g +- %.2g (%.4f)", i, a, ea,
		            c, ec, c / a);
		cr_assert(a > 0.0 && se < 0.02 * a, "pixel %d: %g +- %g", i, a, se);
		cr_assert(fabs(c - a) <= 4.0 * se, "pixel %d: plain MC %.6g, ray path %.6g (se %.2g)",
		          i, c, a, se);
	}
	/* the corner pixels are vignetted: the test sees the field */
	cr_assert(rl.xyz[0][1] < 0.9 * rl.xyz[0][3 * 2 + 1], "no fall-off across the field");
	pz_render_result_release(&rl);
	pz_render_result_release(&rd);
	pz_world_release(&wl);
	pz_world_release(&wd);
	pz_mount_free(m);
	done(L);
}

/*
** The lens model's pupil bound (camera.c narrow_bands) must hold every ray
** that gets through: a ray outside it is never sampled and its light is lost
** (a bias, not noise). For the Zuiko 100 mm f/2.8 and the CODE V double Gauss,
** sensor points at random radii and azimuths out to the bound's half
** diagonal, at random wavelength nodes (32 across the spectrum), trace a
** 128 x 128 grid over 1.5 times the rear aperture backward through the lens;
** every ray through must lie in its band's row spans (rotated to the point's
** azimuth), and no ray aimed just outside a row's span (by 1e-4 of the box,
** at four heights in each row of each point's band) may get through. The
** rows must also be tight: rays through over the bound's area is the sampled
** pass fraction, which the box alone held at 64% (Zuiko), 32 rows with a
** column's margin 89%, and the rows of now 96%.
*/
static bool in_bound(const struct pz_camera *c, double x, double y, double qx, double qy)
{
	double r = hypot(x, y), cp = r > 0.0 ? x / r : 1.0, sp = r > 0.0 ? y / r : 0.0;
	double a = cp * qx + sp * qy, b = -sp * qx + cp * qy;
	int k = (int)(r / c->sensor_half_diag * PZ_CAMERA_BANDS);
	k = k >= PZ_CAMERA_BANDS ? PZ_CAMERA_BANDS - 1 : k;
	const double *bx = c->band[k];
	double h = (bx[3] - bx[2]) / PZ_CAMERA_ROWS;
	if (!(h > 0.0) || b < bx[2] || b >= bx[3])
		return false;
	int j = (int)((b - bx[2]) / h);
	j = j >= PZ_CAMERA_ROWS ? PZ_CAMERA_ROWS - 1 : j;
	return a >= c->row[k][j][0] && a <= c->row[k][j][1];
}

Test(camera, pupil_bound_holds_every_ray)
{
	const char *lens[2] = { "prescriptions/olympus_zuiko_100mm_f2.8.zmx",
	                        "prescriptions/codev_double_gauss.zmx" };
	const double hd[2] = { 21.6, 21.6 };
	for (int m = 0; m < 2; m++) {
		struct pz_lens *L = load(lens[m]);
		enum { NW = 32, G = 128, NP = 48 };
		struct pz_camera c;
		cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_LENS, L, node_waves(NW), NW, hd[m], NULL),
		             PZ_OK);
		struct pz_ray_batch b;
		cr_assert_eq(pz_ray_batch_init(&b, (size_t)G * G), 0);
		double u = c.unit_mm, R = 1.5 * c.rear_r, cell = 2.0 * R / G;
		double zs = c.sensor_z / u, zr = c.rear_z / u;
		size_t through = 0, outside = 0, edge_rays = 0, edge_through = 0;
		double area = 0.0;
		const struct pz_trace_opts opt = { 1, true, false, false };
		for (int p = 0; p < NP; p++) {
			double r = hd[m] * sqrt(pz_rng_uniform(11, 0, (uint64_t)p));
			double phi = 2.0 * M_PI * pz_rng_uniform(11, 1, (uint64_t)p);
			int wv = (int)(NW * pz_rng_uniform(11, 2, (uint64_t)p));
			double x = r * cos(phi), y = r * sin(phi);
			for (int j = 0; j < G; j++)
				for (int i = 0; i < G; i++) {
					double q[2] = { -R + (i + 0.5) * cell, -R + (j + 0.5) * cell };
					double o[3] = { x / u, y / u, zs }, d[3] = { (q[0] - x) / u, (q[1] - y) / u, zr - zs };
					pz_ray_batch_set(&b, (size_t)j * G + (size_t)i, o, d, wv);
				}
			b.count = (size_t)G * G;
			pz_trace_run(&c.sys, &c.back, &opt, &b);
			for (int j = 0; j < G; j++)
				for (int i = 0; i < G; i++)
					if (b.status[(size_t)j * G + (size_t)i] == PZ_RAY_OK) {
						through++;
						outside += !in_bound(&c, x, y, -R + (i + 0.5) * cell, -R + (j + 0.5) * cell);
					}
			int k = (int)(r / hd[m] * PZ_CAMERA_BANDS);
			k = k >= PZ_CAMERA_BANDS ? PZ_CAMERA_BANDS - 1 : k;
			area += c.band_area[k];
			/* just outside every row's span, at four heights in the row: where
			 * the grid above is too coarse to see a pupil edge beyond it */
			const double *bx = c.band[k];
			double h = (bx[3] - bx[2]) / PZ_CAMERA_ROWS, eps = 1e-4 * (bx[1] - bx[0]);
			double cp = r > 0.0 ? x / r : 1.0, sp = r > 0.0 ? y / r : 0.0;
			size_t ne = 0;
			for (int j = 0; j < PZ_CAMERA_ROWS; j++) {
				if (!(c.row[k][j][1] > c.row[k][j][0]))
					continue;
				for (int f = 0; f < 4; f++)
					for (int side = 0; side < 2; side++) {
						double a = side ? c.row[k][j][1] + eps : c.row[k][j][0] - eps;
						double bb = bx[2] + (j + 0.125 + 0.25 * f) * h;
						double q[2] = { cp * a - sp * bb, sp * a + cp * bb };
						double o[3] = { x / u, y / u, zs }, d[3] = { (q[0] - x) / u, (q[1] - y) / u, zr - zs };
						pz_ray_batch_set(&b, ne++, o, d, wv);
					}
			}
			b.count = ne;
			pz_trace_run(&c.sys, &c.back, &opt, &b);
			for (size_t q = 0; q < ne; q++)
				edge_through += b.status[q] == PZ_RAY_OK;
			edge_rays += ne;
		}
		double pass = (double)through * cell * cell / area;
		cr_log_info("%s: %zu of %zu rays through outside the bound; sampled pass fraction %.3f",
		            lens[m], outside, through, pass);
		cr_assert_eq(outside, 0, "%s: %zu of %zu rays through lie outside the bound", lens[m],
		             outside, through);
		cr_assert_eq(edge_through, 0, "%s: %zu of %zu rays just outside the rows get through",
		             lens[m], edge_through, edge_rays);
		cr_assert(pass > 0.94 && pass <= 1.0, "%s: pass fraction %.3f", lens[m], pass);
		pz_ray_batch_release(&b);
		pz_camera_release(&c);
		done(L);
	}
}
