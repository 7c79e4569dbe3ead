/*
** Media inside lens elements (src/nonseq/lensmedia.h, device.h): a window
** (a plane-parallel plate of index n, thickness d) holding a medium of
** extinction sigma, in the device model.
**
** - Beer-Lambert with Fresnel: a collimated beam's unscattered (direct-layer)
**   irradiance behind the plate is E0 (1 - R)^2 exp(-sigma d), R the normal
**   Fresnel reflectance; its ghost (two more passes through the glass)
**   relative to the direct beam is R^2 e^(-2 tau) / (1 - R^2 e^(-2 tau)) for
**   tau = sigma d (the incoherent sum of the even reflections).
** - Scattered light goes to the scatter layer: with albedo 1 and a forward
**   phase function (g = 0.999: 99.5% of the scattered light within 10 deg),
**   what the direct layer loses reappears in the scatter layer, and the sum
**   of the layers equals the clear plate's (energy).
** - The backward tracer: a uniform wall seen through the plate, whose direct
**   layer falls by the cos-weighted mean of exp(-tau / cos(theta_t)) over
**   the wall (quadrature here).
** - The flux bookkeeping still adds up; the element numbering; located errors.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/spectrum.h"
#include "io/scene.h"
#include "lens/glass.h"
#include "lens/zmx.h"
#include "nonseq/lensmedia.h"
#include "nonseq/material.h"
#include "nonseq/render.h"
#include "nonseq/world.h"
#include "seq/paraxial.h"
#include "seq/trace.h"

#define PLATE_D 4.0        /* mm */
#define PLATE_R 10.0       /* clear radius, mm */

/* OBJ, the plate (surfaces 1-2, index n, no dispersion), gap mm of air, IMA. */
static struct pz_lens *plate_lens(double n, double gap)
{
	struct pz_lens *L = pz_lens_new();
	cr_assert_not_null(L);
	pz_lens_set_defaults(L);
	L->aper_type = PZ_APERTURE_ENPD;
	L->aper_value = 16.0;
	const double t[4] = { INFINITY, PLATE_D, gap, 0.0 };
	for (int i = 0; i < 4; i++) {
		struct pz_surface *s = pz_lens_add_surface(L);
		cr_assert_not_null(s);
		s->thickness = t[i];
		s->semi_diam = i == 1 || i == 2 ? PLATE_R : 12.0;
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
	return L;
}

/* The device camera of the plate on a 20 x 20 px, 24 mm sensor, its stop
 * plate out to 100 mm (so the camera's rays that miss the plate end on it); a medium
 * (sigma_t, albedo, g) in the plate unless sigma < 0. Commits the world. */
static void plate_world_px(struct pz_world *w, const struct pz_lens *L, double sigma,
                           double albedo, double g, int px, double size)
{
	int mi = -1;
	if (sigma >= 0.0) {
		struct pz_pmedium m;
		pz_pmedium_init(&m, "milk", sigma, albedo, g);
		cr_assert_eq(pz_pmedium_check(&m, NULL, 0), 0);
		m.method = PZ_PMEDIUM_PATH;
		mi = pz_world_add_medium(w, &m);
		cr_assert_geq(mi, 0);
	}
	struct pz_camera c;
	const double wv[1] = { 0.55 };
	cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_DEVICE, L, wv, 1, 20.0, NULL), PZ_OK);
	struct pz_sensor s;
	pz_sensor_init(&s, px, px, size, size, 0.0);
	/* the stop plate out to 100 mm: no light passes around the plate */
	struct pz_mount mount;
	memset(&mount, 0, sizeof mount);
	mount.housing_radius = 100.0;
	cr_assert_eq(pz_world_set_camera(w, &c, NULL, &s, &mount, NULL), 0);
	if (mi >= 0) {
		cr_assert_eq(pz_device_set_medium(&w->dev, 1, mi), 0);
		cr_assert(pz_world_medium_in_lens(w, mi));
	}
	cr_assert_eq(pz_world_commit(w, NULL), 0);
}

static void plate_world(struct pz_world *w, const struct pz_lens *L, double sigma, double albedo,
                        double g)
{
	plate_world_px(w, L, sigma, albedo, g, 20, 24.0);
}

static void check_flux(const struct pz_render_result *r)
{
	const struct pz_flux *f = &r->flux;
	double sum = f->detected + f->absorbed + f->escaped + f->roulette;
	cr_assert(f->photons > 0);
	cr_assert(fabs(sum - f->source) <= 1e-9 * f->source,
	          "flux: source %.12g, detected + absorbed + escaped + roulette %.12g", f->source, sum);
}

struct layers {
	double m[4], se[4];
};

static void region(const struct pz_render_result *r, int i0, int i1, struct layers *out)
{
	for (int l = 0; l < 4; l++)
		pz_render_region_mean(r, l, i0, i1, i0, i1, &out->m[l], &out->se[l]);
}

/* A point lamp of 1e12 cd 10 km away on the axis: a collimated beam of
 * 1e4 lx at the plate; light tracing only (spp 1 for the backward part). */
static void lamp_run(const struct pz_lens *L, double sigma, double albedo, double g, long photons,
                     struct layers *centre, double *pix_direct, double *pix_err)
{
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	struct pz_light p;
	pz_light_init(&p, PZ_LIGHT_POINT, "lamp");
	p.pos[2] = -1e7;
	p.unit = PZ_LIGHT_CANDELA;
	p.value = 1e12;
	pz_spectrum_init(&p.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(&w, &p, NULL), 0);
	plate_world(&w, L, sigma, albedo, g);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 1;
	o.threads = 2;
	o.lt_photons = photons;
	o.flux_photons = 64;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	check_flux(&r);
	/* inside the plate's clear aperture (light from the entrance disc that
	 * passes outside the plate reaches the sensor's corners) */
	region(&r, 5, 15, centre);
	if (pix_direct) {
		size_t pc = 10 * 20 + 10;
		*pix_direct = r.xyz[PZ_LAYER_DIRECT][3 * pc + 1];
		*pix_err = r.err[PZ_LAYER_DIRECT][pc];
	}
	pz_render_result_release(&r);
	pz_world_release(&w);
}

/* Beer-Lambert with Fresnel in the direct layer, and the ghost's three passes */
Test(lensmedia, lamp_plate_beer_lambert)
{
	double n = 1.5, sigma = 0.125, tau = sigma * PLATE_D;
	struct pz_lens *L = plate_lens(n, 6.0);
	struct layers c;
	double pd, pe;
	lamp_run(L, sigma, 0.0, 0.0, 200000, &c, &pd, &pe);
	double R = (n - 1) / (n + 1) * ((n - 1) / (n + 1));
	double E0 = 1e12 / (1e7 * 1e7 * 1e-6);
	double want = E0 * (1.0 - R) * (1.0 - R) * exp(-tau);
	cr_log_info("plate tau %g: direct %.6g lx +- %.3g, E0 (1-R)^2 e^-tau %.6g", tau, c.m[0],
	            c.se[0], want);
	cr_assert(c.se[0] < 0.01 * want);
	cr_assert(fabs(c.m[0] - want) <= 3.0 * c.se[0] + 1e-3 * want,
	          "direct %.6g lx (+- %.3g), E0 (1 - R)^2 exp(-tau) %.6g lx", c.m[0], c.se[0], want);
	cr_assert(fabs(pd - want) <= 3.0 * pe + 1e-3 * want, "centre pixel %.6g (+- %.3g), want %.6g",
	          pd, pe, want);
	/* the ghost crosses the glass three times */
	double a = R * R * exp(-2.0 * tau), gw = a / (1.0 - a), got = c.m[1] / c.m[0];
	double gse = got * sqrt(pow(c.se[1] / c.m[1], 2) + pow(c.se[0] / c.m[0], 2));
	cr_log_info("ghost/direct %.4g +- %.2g, R^2 e^-2tau / (1 - R^2 e^-2tau) %.4g", got, gse, gw);
	cr_assert(gse < 0.1 * gw);
	cr_assert(fabs(got - gw) <= 3.0 * gse, "ghost / direct %.5g (+- %.3g), analytic %.5g", got,
	          gse, gw);
	pz_lens_free(L);
}

/* What the direct layer loses to a conservative forward medium reappears in
 * the scatter layer; the layers' sum is the clear plate's */
Test(lensmedia, lamp_plate_scatter_layer)
{
	double n = 1.5, sigma = 0.125, tau = sigma * PLATE_D;
	struct pz_lens *L = plate_lens(n, 6.0);
	struct layers c0, c1;
	lamp_run(L, -1.0, 0.0, 0.0, 100000, &c0, NULL, NULL);
	lamp_run(L, sigma, 1.0, 0.999, 100000, &c1, NULL, NULL);
	cr_log_info("clear: direct %.6g ghost %.4g scatter %.4g sum %.6g", c0.m[0], c0.m[1], c0.m[2],
	            c0.m[3]);
	cr_log_info("milk:  direct %.6g ghost %.4g scatter %.4g sum %.6g (+- %.3g)", c1.m[0], c1.m[1],
	            c1.m[2], c1.m[3], c1.se[3]);
	/* unscattered: exp(-tau) of the clear direct beam */
	double want = c0.m[0] * exp(-tau);
	double se = sqrt(c1.se[0] * c1.se[0] + pow(c0.se[0] * exp(-tau), 2));
	cr_assert(fabs(c1.m[0] - want) <= 3.0 * se + 1e-3 * want, "direct %.6g, clear e^-tau %.6g",
	          c1.m[0], want);
	/* the scattered light is in the scatter layer (the clear plate's scatter
	 * is the rims' and the edge's, the same in both) */
	double lost = c0.m[0] + c0.m[1] - c1.m[0] - c1.m[1], gained = c1.m[2] - c0.m[2];
	double gse = sqrt(c1.se[2] * c1.se[2] + c0.se[2] * c0.se[2] + c1.se[0] * c1.se[0]);
	cr_log_info("direct + ghost lost %.5g, scatter gained %.5g +- %.3g", lost, gained, gse);
	cr_assert(fabs(gained - lost) <= 3.0 * gse + 0.01 * lost, "lost %.6g, scatter gained %.6g",
	          lost, gained);
	/* energy: the sum of the layers (0.5% of the scattered light leaves the
	 * forward cone the plate transmits) */
	double tse = sqrt(c1.se[3] * c1.se[3] + c0.se[3] * c0.se[3]);
	cr_assert(fabs(c1.m[3] - c0.m[3]) <= 3.0 * tse + 0.005 * (1.0 - exp(-tau)) * c0.m[3],
	          "sum of layers %.6g (+- %.3g), clear %.6g", c1.m[3], tse, c0.m[3]);
	pz_lens_free(L);
}

/* A deep absorber (tau 2): Beer-Lambert still, the flux photons' bookkeeping
 * adds up (check_flux), and no light is scattered: the scatter layer (the
 * stop plate's and the rims') does not grow */
Test(lensmedia, lamp_plate_deep_absorber)
{
	double n = 1.5, tau = 2.0;
	struct pz_lens *L = plate_lens(n, 6.0);
	struct layers c0, c1;
	lamp_run(L, -1.0, 0.0, 0.0, 50000, &c0, NULL, NULL);
	lamp_run(L, tau / PLATE_D, 0.0, 0.0, 100000, &c1, NULL, NULL);
	double R = (n - 1) / (n + 1) * ((n - 1) / (n + 1));
	double want = 1e12 / (1e7 * 1e7 * 1e-6) * (1.0 - R) * (1.0 - R) * exp(-tau);
	cr_log_info("tau 2: direct %.5g +- %.3g, E0 (1-R)^2 e^-2 %.5g", c1.m[0], c1.se[0], want);
	cr_assert(fabs(c1.m[0] - want) <= 3.0 * c1.se[0] + 1e-3 * want,
	          "direct %.6g lx (+- %.3g), E0 (1 - R)^2 exp(-tau) %.6g lx", c1.m[0], c1.se[0], want);
	double se = sqrt(c0.se[2] * c0.se[2] + c1.se[2] * c1.se[2]);
	cr_assert(c1.m[2] <= c0.m[2] + 3.0 * se, "scatter %.5g with an absorber, %.5g clear",
	          c1.m[2], c0.m[2]);
	pz_lens_free(L);
}

/*
** The backward tracer: a uniform wall of 1000 cd/m^2 at 1 m filling 30 deg
** around the axis, seen from a sensor of 8 x 8 pixels (9.6 mm) 60 mm behind
** the plate, so every direction toward the plate's rear face (within 14 deg)
** ends on the wall. The direct layer at a sensor point p is L times the
** integral over the rear face's points q, for the rays that cross the front
** face inside the clear radius too, of T(theta)^2 exp(-tau / cos(theta_t))
** cos(theta)^2 / |q - p|^2 dA (T = 1 - R, Fresnel unpolarised at the angle
** theta of p -> q, theta_t in the glass); the ratio with the clear plate,
** averaged over the sensor, is computed here by midpoint quadrature.
*/
#define WALL_GAP 60.0
#define WALL_PX 8
#define WALL_SIZE 9.6

static void wall_run(const struct pz_lens *L, double sigma, double albedo, double g, struct layers *c)
{
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_RECT, "wall");
	l.pos[2] = -1000.0;
	const double ax[3] = { 0, 0, 1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.width_mm = l.height_mm = 2.0 * 1000.0 * tan(30.0 * M_PI / 180.0);
	l.unit = PZ_LIGHT_NITS;
	l.value = 1000.0;
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(&w, &l, NULL), 0);
	plate_world_px(&w, L, sigma, albedo, g, WALL_PX, WALL_SIZE);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 2048;
	o.threads = 2;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	region(&r, 0, WALL_PX, c);
	pz_render_result_release(&r);
	pz_world_release(&w);
}

static double wall_ratio(double n, double tau)
{
	double num = 0.0, den = 0.0;
	int np = 8, nr = 100, nphi = 90;
	/* a quarter of the sensor (symmetry) times the rear face in polar cells */
	for (int j = 0; j < np; j++)
		for (int i = 0; i < np; i++) {
			double px = 0.5 * WALL_SIZE * (i + 0.5) / np, py = 0.5 * WALL_SIZE * (j + 0.5) / np;
			for (int a = 0; a < nr; a++)
				for (int b = 0; b < nphi; b++) {
					double r = PLATE_R * (a + 0.5) / nr, phi = 2.0 * M_PI * (b + 0.5) / nphi;
					double qx = r * cos(phi), qy = r * sin(phi);
					double vx = qx - px, vy = qy - py, rho = hypot(vx, vy);
					double d2 = rho * rho + WALL_GAP * WALL_GAP, c = WALL_GAP / sqrt(d2);
					double st = rho / sqrt(d2) / n, ct = sqrt(1.0 - st * st);
					double sh = rho > 0.0 ? PLATE_D * st / ct / rho : 0.0;
					if (hypot(qx + sh * vx, qy + sh * vy) > PLATE_R)
						continue;   /* leaves through the edge */
					double R = pz_fresnel(1.0, n, c, NULL, NULL);
					double wgt = c * c / d2 * (1.0 - R) * (1.0 - R) * r;
					num += wgt * exp(-tau / ct);
					den += wgt;
				}
		}
	return num / den;
}

Test(lensmedia, backward_wall_through_milky_plate)
{
	double n = 1.5, sigma = 0.125, tau = sigma * PLATE_D;
	struct pz_lens *L = plate_lens(n, WALL_GAP);
	struct layers c0, ca, c1;
	wall_run(L, -1.0, 0.0, 0.0, &c0);
	wall_run(L, sigma, 0.0, 0.0, &ca);
	wall_run(L, sigma, 1.0, 0.999, &c1);
	double want = wall_ratio(n, tau);
	for (int k = 0; k < 4; k++)
		cr_log_info("layer %d: clear %.5g +- %.3g, absorbing %.5g +- %.3g, milky %.5g +- %.3g", k,
		            c0.m[k], c0.se[k], ca.m[k], ca.se[k], c1.m[k], c1.se[k]);
	double got = ca.m[0] / c0.m[0];
	double se = got * sqrt(pow(ca.se[0] / ca.m[0], 2) + pow(c0.se[0] / c0.m[0], 2));
	cr_log_info("wall: clear %.5g, absorbing %.5g, ratio %.5f +- %.4f, quadrature %.5f "
	            "(exp(-tau) %.5f)", c0.m[0], ca.m[0], got, se, want, exp(-tau));
	cr_assert(se < 0.01 * want);
	cr_assert(fabs(got - want) <= 3.0 * se, "direct ratio %.5f (+- %.4f), quadrature %.5f", got,
	          se, want);
	/* albedo 0: nothing scattered (the edges' scatter, the only scatter, is
	 * absorbed too on its way through the glass); albedo 1: the same unscattered light, the
	 * scattered in the scatter layer, the sum as clear (99.9% of the light
	 * scattered with g = 0.999 stays within the 20 deg margin to the wall's
	 * edge) */
	cr_assert(ca.m[2] <= c0.m[2] + 3.0 * sqrt(ca.se[2] * ca.se[2] + c0.se[2] * c0.se[2]),
	          "albedo 0: scatter %.4g, clear %.4g (the edges' only)", ca.m[2], c0.m[2]);
	double d1 = c1.m[0] / c0.m[0];
	double se1 = d1 * sqrt(pow(c1.se[0] / c1.m[0], 2) + pow(c0.se[0] / c0.m[0], 2));
	cr_assert(fabs(d1 - want) <= 3.0 * se1, "albedo 1: direct ratio %.5f (+- %.4f), want %.5f",
	          d1, se1, want);
	double tse = sqrt(c1.se[3] * c1.se[3] + c0.se[3] * c0.se[3]);
	cr_log_info("albedo 1: scatter %.5g, sum %.6g +- %.3g, clear sum %.6g", c1.m[2], c1.m[3], tse,
	            c0.m[3]);
	cr_assert(c1.m[2] - c0.m[2] > 0.9 * (c0.m[0] - c1.m[0]));
	cr_assert(fabs(c1.m[3] - c0.m[3]) <= 3.0 * tse + 0.005 * c0.m[3],
	          "sum of layers %.6g (+- %.3g), clear %.6g", c1.m[3], tse, c0.m[3]);
	pz_lens_free(L);
}

/* Element numbering: a singlet, a cemented doublet behind it, a coordinate
 * break inside the doublet's second glass; mirrors and air do not count */
Test(lensmedia, element_numbering)
{
	struct pz_lens *L = pz_lens_new();
	cr_assert_not_null(L);
	pz_lens_set_defaults(L);
	/* 0 OBJ, 1-2 singlet, 3 air, 4-5-7 doublet (6 a coordinate break), 8 IMA */
	for (int i = 0; i < 9; i++) {
		struct pz_surface *s = pz_lens_add_surface(L);
		cr_assert_not_null(s);
		s->thickness = 2.0;
		if (i == 1 || i == 4 || i == 5 || i == 6) {
			s->medium.kind = PZ_MEDIUM_MODEL;
			s->medium.nd = 1.5;
			s->medium.vd = 60;
		}
		if (i == 6)
			s->type = PZ_SURF_COORDBRK;
	}
	cr_assert_eq(pz_device_element_count(L), 3);
	int f, l;
	cr_assert_eq(pz_device_element(L, 1, &f, &l), 0);
	cr_assert(f == 1 && l == 2);
	cr_assert_eq(pz_device_element(L, 2, &f, &l), 0);
	cr_assert(f == 4 && l == 5);
	cr_assert_eq(pz_device_element(L, 3, &f, &l), 0);
	cr_assert(f == 5 && l == 7, "element 3: %d-%d", f, l);
	cr_assert_eq(pz_device_element(L, 4, &f, &l), -1);
	cr_assert_eq(pz_device_element(L, 0, &f, &l), -1);
	cr_assert_eq(pz_device_element_of(L, 4, 5), 2);
	cr_assert_eq(pz_device_element_of(L, 5, 7), 3);
	cr_assert_eq(pz_device_element_of(L, 2, 4), -1);   /* air between */
	cr_assert_eq(pz_device_element_of(L, 4, 7), -1);   /* two elements */
	pz_lens_free(L);
}

/* ---- the scene file ------------------------------------------------------------ */

static const char *diag_text(const struct pz_diag_list *dl, size_t i)
{
	static char buf[512];
	pz_diag_format(&dl->v[i], buf, sizeof buf);
	return buf;
}

#define SCENE_HEAD "{\"units\": \"mm\", \"lights\": [{\"type\": \"point\", \"position\": " \
                   "[0, 0, -1000], \"power\": 100}], \"camera\": {\"lens\": \"plate.zmx\", " \
                   "\"position\": [0, 0, 0], \"look_at\": [0, 0, -1000], \"up\": [0, 1, 0]}, " \
                   "\"sensor\": {\"width_mm\": 24, \"height_mm\": 24, \"pixels\": [8, 8]}, "

/* Read the scene; the world with the plate lens: its status, model and diagnostics. */
static int scene_world(const char *media, enum pz_model model, struct pz_world *w,
                       struct pz_diag_list *dl)
{
	char text[2048];
	snprintf(text, sizeof text, SCENE_HEAD "\"media\": %s}", media);
	struct pz_scene *s = NULL;
	int rc = pz_scene_read_buffer(text, strlen(text), "milk.json", &s, dl);
	if (rc != PZ_OK)
		return -2;
	struct pz_lens *L = plate_lens(1.5, 6.0);
	int r = pz_world_from_scene(w, s, L, model, dl);
	pz_scene_free(s);
	pz_lens_free(L);
	return r;
}

static void scene_error(const char *media, const char *want)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_world w;
	int r = scene_world(media, PZ_MODEL_AUTO, &w, &dl);
	cr_assert_neq(r, 0, "no error for %s", media);
	if (r != -2)
		pz_world_release(&w);
	cr_assert_geq(dl.n, 1);
	size_t k = 0;
	while (k + 1 < dl.n && dl.v[k].level != PZ_ERROR)
		k++;
	cr_assert_str_eq(diag_text(&dl, k), want, "for %s", media);
	pz_diag_list_release(&dl);
}

Test(lensmedia, scene_places_medium_and_chooses_device)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_world w;
	int r = scene_world("[{\"name\": \"milk\", \"surfaces\": [1, 2], \"extinction\": 0.1, "
	                    "\"albedo\": 0.9, \"g\": 0.8}]", PZ_MODEL_AUTO, &w, &dl);
	cr_assert_eq(r, 0, "%s", dl.n ? diag_text(&dl, 0) : "");
	cr_assert_eq(w.model, PZ_MODEL_DEVICE);
	cr_assert_eq(w.dev.medium[1], 0);
	cr_assert(pz_world_medium_in_lens(&w, 0));
	/* the size for the estimator: the plate's 4 mm */
	cr_assert_float_eq(w.medium_size[0], PLATE_D, 1e-12);
	cr_assert_eq(w.medium_method[0], PZ_PMEDIUM_PATH);
	char rep[400];
	pz_world_medium_report(&w, 0, rep, sizeof rep);
	cr_assert(strstr(rep, "medium 'milk' (inside lens element 1, surfaces 1-2)") == rep, "%s", rep);
	pz_world_release(&w);
	pz_diag_list_release(&dl);
	/* the lens model has no solids: the medium is ignored, with a warning */
	pz_diag_list_init(&dl);
	r = scene_world("[{\"name\": \"milk\", \"element\": 1, \"extinction\": 0.1}]", PZ_MODEL_LENS,
	                &w, &dl);
	cr_assert_eq(r, 0);
	cr_assert_eq(w.model, PZ_MODEL_LENS);
	cr_assert_eq(dl.n, 1);
	cr_assert_str_eq(diag_text(&dl, 0), "milk.json: /media/0/element: warning: medium 'milk' in "
	                 "lens element 1 is ignored by model 'lens' (it needs 'device')");
	pz_world_release(&w);
	pz_diag_list_release(&dl);
}

Test(lensmedia, scene_errors_located)
{
	scene_error("[{\"element\": 2, \"extinction\": 0.1}]",
	            "milk.json: /media/0/element: error: element 2 is not an element of the lens "
	            "(1 to 1)");
	scene_error("[{\"surfaces\": [2, 3], \"extinction\": 0.1}]",
	            "milk.json: /media/0/surfaces: error: surfaces 2 and 3 are not the two faces of "
	            "one lens element");
	scene_error("[{\"name\": \"a\", \"element\": 1, \"extinction\": 0.1}, {\"name\": \"b\", "
	            "\"surfaces\": [1, 2], \"extinction\": 0.2}]",
	            "milk.json: /media/1/surfaces: error: lens element 1 (surfaces 1-2) holds medium "
	            "'a' already");
	scene_error("[{\"element\": 0, \"extinction\": 0.1}]",
	            "milk.json: /media/0/element: error: expected a number in [1, 1e+06], got 0");
	scene_error("[{\"surfaces\": [2, 1], \"extinction\": 0.1}]",
	            "milk.json: /media/0/surfaces: error: expected two increasing surface numbers, "
	            "got [2, 1]");
	scene_error("[{\"element\": 1, \"extinction\": 0.1, \"albedo\": 1.5}]",
	            "milk.json: /media/0/albedo: error: expected a number in [0, 1], got 1.5");
	scene_error("[{\"element\": 1, \"surfaces\": [1, 2], \"extinction\": 0.1}]",
	            "milk.json: /media/0: error: give one of 'inside', 'element', 'surfaces'");
}

/* ---- a real lens: the double Gauss's front element -------------------------- */

/*
** The CODE V double Gauss (prescriptions/codev_double_gauss.zmx) with a
** medium of extinction sigma in its front element (surfaces 1-2, a positive
** element 8.75 mm thick on the axis, thinner toward its rim), as a device in
** a black barrel, looking at a uniform wall far away. On the axis the direct layer falls by
** the mean of exp(-sigma L) over the rays of the axial beam, L each ray's
** path length in the element: here from the sequential tracer, a grid over
** the entrance pupil traced to surfaces 1 and 2 (the rays the whole lens
** passes, clipped at the semi-diameters as the device's clear radii are),
** each ray weighted alike (the flux per area of the entrance pupil of an
** object at infinity; the Fresnel factors' change over the pupil is left
** out, a second-order effect here).
*/
static double dgauss_axial_transmittance(const struct pz_lens *L, double sigma, double *l_min,
                                         double *l_max)
{
	struct pz_trace_sys sys;
	cr_assert_eq(pz_trace_sys_init(&sys, L, NULL), 0);
	struct pz_paraxial par;
	cr_assert_eq(pz_paraxial_compute(L, L->primary, NULL, &par, NULL), 0);
	struct pz_trace_aim aim;
	cr_assert_eq(pz_trace_aim_init(&aim, L, &par, NULL), 0);
	struct pz_ray_path full, p1, p2;
	cr_assert_eq(pz_ray_path_sequential(&sys, &full), 0);
	cr_assert_eq(pz_ray_path_sequential(&sys, &p1), 0);
	cr_assert_eq(pz_ray_path_sequential(&sys, &p2), 0);
	p1.n = 1;   /* to surface 1 */
	p2.n = 2;   /* to surface 2 */
	int m = 101;
	struct pz_ray_batch b[3];
	for (int k = 0; k < 3; k++)
		cr_assert_eq(pz_ray_batch_init(&b[k], (size_t)(m * m)), 0);
	size_t n = 0;
	for (int j = 0; j < m; j++)
		for (int i = 0; i < m; i++) {
			double px = 2.0 * (i + 0.5) / m - 1.0, py = 2.0 * (j + 0.5) / m - 1.0;
			if (px * px + py * py > 1.0)
				continue;
			double pos[3], dir[3];
			pz_trace_aim_ray(&aim, 0.0, 0.0, px, py, pos, dir);
			for (int k = 0; k < 3; k++)
				pz_ray_batch_set(&b[k], n, pos, dir, L->primary);
			n++;
		}
	struct pz_trace_opts o = { .n_threads = 1, .clip_semi_diam = true };
	const struct pz_ray_path *pp[3] = { &full, &p1, &p2 };
	for (int k = 0; k < 3; k++) {
		b[k].count = n;
		cr_assert_eq(pz_trace_run(&sys, pp[k], &o, &b[k]), 0);
	}
	double sum = 0.0;
	size_t ok = 0;
	*l_min = INFINITY;
	*l_max = 0.0;
	for (size_t r = 0; r < n; r++) {
		if (b[0].status[r] != PZ_RAY_OK)
			continue;
		double dx = b[2].x[r] - b[1].x[r], dy = b[2].y[r] - b[1].y[r], dz = b[2].z[r] - b[1].z[r];
		double len = sqrt(dx * dx + dy * dy + dz * dz);   /* lens units: mm */
		*l_min = fmin(*l_min, len);
		*l_max = fmax(*l_max, len);
		sum += exp(-sigma * len);
		ok++;
	}
	cr_assert_gt(ok, n / 2);
	for (int k = 0; k < 3; k++)
		pz_ray_batch_release(&b[k]);
	pz_ray_path_release(&full);
	pz_ray_path_release(&p1);
	pz_ray_path_release(&p2);
	pz_paraxial_release(&par);
	pz_trace_sys_release(&sys);
	return sum / (double)ok;
}

static void dgauss_wall_run(const struct pz_lens *L, double sigma, struct layers *c)
{
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	struct pz_light l;
	pz_light_init(&l, PZ_LIGHT_RECT, "wall");
	l.pos[2] = -1e6;
	const double ax[3] = { 0, 0, 1 }, rx[3] = { 1, 0, 0 };
	cr_assert_eq(pz_light_set_frame(&l, ax, rx), 0);
	l.width_mm = l.height_mm = 1e6;
	l.unit = PZ_LIGHT_NITS;
	l.value = 1000.0;
	pz_spectrum_init(&l.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(&w, &l, NULL), 0);
	int mi = -1;
	if (sigma > 0.0) {
		struct pz_pmedium m;
		pz_pmedium_init(&m, "milk", sigma, 0.0, 0.0);
		m.method = PZ_PMEDIUM_PATH;
		mi = pz_world_add_medium(&w, &m);
	}
	struct pz_camera cam;
	const double wv[1] = { 0.5876 };
	cr_assert_eq(pz_camera_init_lens(&cam, PZ_MODEL_DEVICE, L, wv, 1, 3.0, NULL), PZ_OK);
	struct pz_sensor s;
	pz_sensor_init(&s, 8, 8, 4.0, 4.0, 0.0);
	/* the barrel of examples/mounts/dgauss-barrel.mount.json: no light around the glass */
	struct pz_mount *mount = NULL;
	cr_assert_eq(pz_mount_read_file("examples/mounts/dgauss-barrel.mount.json", &mount, NULL), PZ_OK);
	cr_assert_eq(pz_world_set_camera(&w, &cam, NULL, &s, mount, NULL), 0);
	pz_mount_free(mount);
	if (mi >= 0)
		cr_assert_eq(pz_device_set_medium(&w.dev, 1, mi), 0);
	cr_assert_eq(pz_world_commit(&w, NULL), 0);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 4096;
	o.threads = 2;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	region(&r, 0, 8, c);
	pz_render_result_release(&r);
	pz_world_release(&w);
}

Test(lensmedia, dgauss_front_element_against_sequential_path_lengths)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_lens *L = NULL;
	cr_assert_eq(pz_zmx_read_file("prescriptions/codev_double_gauss.zmx", NULL, &L, &dl), 0);
	struct pz_glass_library *lib = pz_glass_library_new();
	cr_assert_eq(pz_glass_library_add_dir(lib, "prescriptions/catalogs", &dl), 0);
	cr_assert_eq(pz_lens_resolve_media(L, lib, &dl), 0);
	pz_diag_list_release(&dl);
	int f, l;
	cr_assert_eq(pz_device_element_count(L), 6);
	cr_assert_eq(pz_device_element(L, 1, &f, &l), 0);
	cr_assert(f == 1 && l == 2);
	double sigma = 1.0 / 30.0, lmin, lmax;
	double want = dgauss_axial_transmittance(L, sigma, &lmin, &lmax);
	struct layers c0, c1;
	dgauss_wall_run(L, -1.0, &c0);
	dgauss_wall_run(L, sigma, &c1);
	double got = c1.m[0] / c0.m[0];
	double se = got * sqrt(pow(c1.se[0] / c1.m[0], 2) + pow(c0.se[0] / c0.m[0], 2));
	cr_log_info("double Gauss: path in the front element %.3f to %.3f mm; direct clear %.5g, "
	            "milky %.5g, ratio %.4f +- %.4f, sequential mean exp(-sigma L) %.4f "
	            "(exp(-sigma t_axis) %.4f)", lmin, lmax, c0.m[0], c1.m[0], got, se, want,
	            exp(-sigma * 8.75));
	cr_assert(se < 0.012 * want, "error %.3g", se);
	cr_assert(fabs(got - want) <= 3.0 * se + 0.002, "direct ratio %.4f (+- %.4f), sequential %.4f",
	          got, se, want);
	pz_lens_free(L);
	pz_glass_library_free(lib);
}
