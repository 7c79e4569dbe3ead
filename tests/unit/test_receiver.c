/*
** Receivers (src/nonseq/receiver.h): both estimators against closed forms
** and against each other.
**
** - A Lambertian emitter of luminance L filling the meter's view: the
**   luminance is L and the illuminance within a cone of half-angle a is
**   pi L sin^2(a) (the projected solid angle of the cone), for the forward
**   light tracer and the backward meter alike.
** - Beer-Lambert: the same through an absorbing slab of optical depth tau with
**   index-matched faces: L times the cosine-weighted mean of exp(-tau / mu)
**   over the cone (quadrature here).
** - A scattering slab in a refracting solid (n 1.49, Fresnel, TIR): the two
**   estimators agree within their errors.
** - The choice: a medium in a refracting solid -> forward; no medium, or a
**   medium (thin or dense) in an index-matched solid -> backward; the scene
**   can force either.
** - Uniformity figures of a known map; thread-count independence; the
**   scene key's errors.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "io/scene.h"
#include "nonseq/pmedium.h"
#include "nonseq/receiver.h"
#include "nonseq/world.h"

/* A 40 x 40 mm emitter at z = 0 facing +z (1000 cd/m^2), an optional slab
 * over it (extra objects, materials and media), the receivers given. */
static char *scene_text(const char *mats, const char *objs, const char *media, const char *rcv)
{
	static char buf[8192];
	snprintf(buf, sizeof buf,
	         "{ \"units\": \"mm\","
	         "  \"materials\": { \"black\": { \"type\": \"absorber\" } %s },"
	         "  \"objects\": [ { \"name\": \"floor\", \"shape\": \"quad\", \"size\": [400, 400],"
	         "                   \"translate\": [0, 0, -50], \"material\": \"black\" } %s ],"
	         "  \"lights\": [ { \"name\": \"panel\", \"type\": \"rect\", \"position\": [0, 0, 0],"
	         "                  \"direction\": [0, 0, 1], \"x_direction\": [1, 0, 0],"
	         "                  \"size\": [40, 40], \"luminance\": 1000, \"spectrum\": \"D65\" } ],"
	         "  \"media\": [ %s ],"
	         "  \"receivers\": [ %s ],"
	         "  \"camera\": { \"ideal\": { \"focal_length_mm\": 50, \"f_number\": 8 },"
	         "              \"position\": [0, 0, 300], \"look_at\": [0, 0, 0], \"up\": [0, 1, 0] },"
	         "  \"sensor\": { \"width_mm\": 24, \"height_mm\": 24, \"pixels\": [8, 8] },"
	         "  \"render\": { \"max_depth\": 100 } }",
	         mats, objs, media, rcv);
	return buf;
}

struct setup {
	struct pz_scene *s;
	struct pz_world w;
	struct pz_receiver *r;
	int n;
};

static void setup_from(struct setup *u, const char *text)
{
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	int rc = pz_scene_read_buffer(text, strlen(text), "t.json", &u->s, &dl);
	if (rc != PZ_OK || dl.n_errors)
		for (size_t i = 0; i < dl.n; i++)
			fprintf(stderr, "%s: %s\n", dl.v[i].file, dl.v[i].detail);
	cr_assert_eq(rc, PZ_OK);
	cr_assert_eq(pz_scene_load_assets(u->s, &dl), PZ_OK);
	cr_assert_eq(pz_world_from_scene(&u->w, u->s, NULL, PZ_MODEL_IDEAL, &dl), 0);
	cr_assert_eq(pz_receivers_from_scene(u->s, &u->r, &u->n, &dl), 0);
	pz_diag_list_release(&dl);
}

static void teardown(struct setup *u)
{
	pz_free(u->r);
	pz_world_release(&u->w);
	pz_scene_free(u->s);
}

/* Run receiver k with estimator e; the mean over its bins and its error. */
static void run_one(struct setup *u, int k, enum pz_rcv_estimator e, uint64_t photons,
                    uint64_t spp, double *mean, double *err, struct pz_receiver_result *keep)
{
	struct pz_receiver r = u->r[k];
	r.estimator = e;
	struct pz_receiver_opts o;
	pz_receiver_opts_default(&o);
	o.photons = photons;
	o.spp = spp;
	o.seed = 7;
	struct pz_receiver_result res;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_receiver_run(&u->w, &r, 1, &o, &res, &dl), PZ_OK);
	pz_diag_list_release(&dl);
	cr_assert_eq(res.used, e);
	struct pz_uniformity un;
	pz_receiver_uniformity(&res, &un);
	*mean = un.mean;
	*err = un.mean_err;
	if (keep)
		*keep = res;
	else
		pz_receiver_result_release(&res);
}

#define FREE_RCV(name, qty, cone)                                                          \
	"{ \"name\": \"" name "\", \"position\": [0, 0, 5], \"normal\": [0, 0, 1],"         \
	"  \"x_direction\": [1, 0, 0], \"size\": [10, 10], \"bins\": [1, 1], \"cone\": " cone \
	", \"quantity\": \"" qty "\" }"

Test(receiver, emitter_luminance_and_illuminance)
{
	struct setup u;
	setup_from(&u, scene_text("", "", "",
	                          FREE_RCV("lum", "luminance", "30") ","
	                          FREE_RCV("ill", "illuminance", "30") ","
	                          "{ \"name\": \"tilt\", \"position\": [0, 0, 5], \"normal\": [0, 0, 1],"
	                          "  \"x_direction\": [1, 0, 0], \"size\": [10, 10], \"bins\": [1, 1],"
	                          "  \"cone\": 20, \"view\": [0.5, 0, 0.8660254037844386] }"));
	double want_l = 1000.0, want_e = 1000.0 * M_PI * pow(sin(30.0 * M_PI / 180.0), 2);
	for (int e = PZ_RCV_FORWARD; e <= PZ_RCV_BACKWARD; e++) {
		double m, se;
		run_one(&u, 0, (enum pz_rcv_estimator)e, 1000000, 1024, &m, &se, NULL);
		cr_assert(se > 0.0 && se < 0.015 * m, "%g +- %g", m, se);
		cr_log_info("emitter %s: %g +- %g cd/m^2", pz_rcv_estimator_name((enum pz_rcv_estimator)e),
		            m, se);
		cr_assert(fabs(m - want_l) < 4.0 * se + 1e-3 * want_l, "%s luminance %g +- %g, want %g",
		          pz_rcv_estimator_name((enum pz_rcv_estimator)e), m, se, want_l);
		run_one(&u, 1, (enum pz_rcv_estimator)e, 1000000, 1024, &m, &se, NULL);
		cr_assert(fabs(m - want_e) < 4.0 * se + 1e-3 * want_e, "%s illuminance %g +- %g, want %g",
		          pz_rcv_estimator_name((enum pz_rcv_estimator)e), m, se, want_e);
		/* a view 30 deg off the normal: a Lambertian emitter has the same luminance */
		run_one(&u, 2, (enum pz_rcv_estimator)e, 1000000, 1024, &m, &se, NULL);
		cr_assert(se < 0.03 * m && fabs(m - want_l) < 4.0 * se + 1e-3 * want_l,
		          "%s tilted luminance %g +- %g, want %g",
		          pz_rcv_estimator_name((enum pz_rcv_estimator)e), m, se, want_l);
	}
	/* nothing between: no medium, so the choice is the meter */
	char why[400];
	cr_assert_eq(pz_receiver_choose(&u.w, &u.r[0], why, sizeof why), PZ_RCV_BACKWARD);
	cr_assert(strstr(why, "no medium"), "%s", why);
	teardown(&u);
}

/* The cosine-weighted mean of exp(-tau / mu) over mu in [cos a, 1]. */
static double beer_cone(double tau, double a_deg)
{
	double c = cos(a_deg * M_PI / 180.0), num = 0.0, den = 0.0;
	int n = 2000;
	for (int i = 0; i < n; i++) {
		double mu = c + (1.0 - c) * (i + 0.5) / n;
		num += exp(-tau / mu) * mu;
		den += mu;
	}
	return num / den;
}

Test(receiver, beer_lambert_through_an_absorbing_slab)
{
	struct setup u;
	setup_from(&u, scene_text(", \"clear\": { \"type\": \"dielectric\", \"index\": 1.0 }",
	                          ", { \"name\": \"slab\", \"shape\": \"box\", \"size\": [40, 40, 2],"
	                          "    \"translate\": [0, 0, 2.5], \"material\": \"clear\" }",
	                          "{ \"inside\": \"slab\", \"extinction\": 0.5, \"albedo\": 0 }",
	                          FREE_RCV("lum", "luminance", "20")));
	double want = 1000.0 * beer_cone(1.0, 20.0);
	for (int e = PZ_RCV_FORWARD; e <= PZ_RCV_BACKWARD; e++) {
		double m, se;
		run_one(&u, 0, (enum pz_rcv_estimator)e, 1000000, 4096, &m, &se, NULL);
		cr_assert(se < 0.03 * m, "%g +- %g", m, se);
		cr_log_info("beer-lambert %s: %g +- %g cd/m^2, want %g",
		            pz_rcv_estimator_name((enum pz_rcv_estimator)e), m, se, want);
		cr_assert(fabs(m - want) < 4.0 * se + 1e-3 * want, "%s %g +- %g, want %g (exp(-1) %g)",
		          pz_rcv_estimator_name((enum pz_rcv_estimator)e), m, se, want, 1000 * exp(-1.0));
	}
	/* a free receiver over the slab: the scene's medium (none) decides: backward */
	cr_assert_eq(pz_receiver_choose(&u.w, &u.r[0], NULL, 0), PZ_RCV_BACKWARD);
	teardown(&u);
}

Test(receiver, estimators_agree_on_a_scattering_slab_in_glass)
{
	struct setup u;
	setup_from(&u, scene_text(", \"pmma\": { \"type\": \"dielectric\", \"index\": 1.49 }",
	                          ", { \"name\": \"slab\", \"shape\": \"box\", \"size\": [40, 40, 2],"
	                          "    \"translate\": [0, 0, 1.5], \"material\": \"pmma\" }",
	                          "{ \"inside\": \"slab\", \"extinction\": 0.5, \"albedo\": 0.9, \"g\": 0.5 }",
	                          "{ \"name\": \"top\", \"object\": \"slab\", \"face\": \"+z\","
	                          "  \"size\": [10, 10], \"bins\": [1, 1], \"cone\": 30 }"));
	/* the receiver lies on the slab's top face */
	cr_assert_float_eq(u.r[0].c[2], 2.5, 1e-12);
	cr_assert_float_eq(u.r[0].n[2], 1.0, 1e-12);
	cr_assert_float_eq(u.r[0].width, 10.0, 1e-12);
	char why[400];
	cr_assert_eq(pz_receiver_choose(&u.w, &u.r[0], why, sizeof why), PZ_RCV_FORWARD);
	cr_assert(strstr(why, "refracting solid"), "%s", why);
	double mf, ef, mb, eb;
	run_one(&u, 0, PZ_RCV_FORWARD, 1000000, 0, &mf, &ef, NULL);
	run_one(&u, 0, PZ_RCV_BACKWARD, 0, 6000, &mb, &eb, NULL);
	double sig = sqrt(ef * ef + eb * eb);
	cr_log_info("scattering slab: forward %g +- %g, backward %g +- %g cd/m^2", mf, ef, mb, eb);
	cr_assert(ef < 0.03 * mf && eb < 0.03 * mb, "forward %g +- %g, backward %g +- %g", mf, ef,
	          mb, eb);
	cr_assert(fabs(mf - mb) < 4.0 * sig, "forward %g +- %g, backward %g +- %g", mf, ef, mb, eb);
	/* lower than the bare emitter (absorption, Fresnel, scattering out of the cone) */
	cr_assert(mf < 1000.0 && mf > 100.0, "%g", mf);
	teardown(&u);
}

Test(receiver, choice_dense_medium_and_forced)
{
	struct setup u;
	setup_from(&u, scene_text(", \"clear\": { \"type\": \"dielectric\", \"index\": 1.0 }",
	                          ", { \"name\": \"slab\", \"shape\": \"box\", \"size\": [40, 40, 2],"
	                          "    \"translate\": [0, 0, 2.5], \"material\": \"clear\" }",
	                          "{ \"inside\": \"slab\", \"extinction\": 100, \"albedo\": 0.99, \"g\": 0.5 }",
	                          "{ \"name\": \"a\", \"object\": \"slab\", \"face\": \"+z\" },"
	                          "{ \"name\": \"b\", \"object\": \"slab\", \"face\": \"-z\","
	                          "  \"estimator\": \"backward\", \"quantity\": \"irradiance\" },"
	                          "{ \"name\": \"c\", \"object\": \"slab\", \"face\": \"+x\","
	                          "  \"offset\": [5, 0], \"size\": [10, 1] }"));
	char why[400];
	/* dense, but the lights are seen from it: the meter, with the diffusion jumps */
	cr_assert_eq(pz_receiver_choose(&u.w, &u.r[0], why, sizeof why), PZ_RCV_BACKWARD);
	cr_assert(strstr(why, "the lights are seen from the medium") &&
	          strstr(why, "diffusion random walk (chosen): transport optical depth 101 across 2 mm"),
	          "%s", why);
	cr_assert_eq(pz_receiver_choose(&u.w, &u.r[1], why, sizeof why), PZ_RCV_BACKWARD);
	cr_assert(strstr(why, "asked for"), "%s", why);
	/* the whole face by default, 20 x 20 bins; the -z face looks down, its map's
	 * y still along the object's y; illuminance-type: a 90 deg cone */
	cr_assert_float_eq(u.r[0].width, 40.0, 1e-12);
	cr_assert_eq(u.r[0].nx, 20);
	cr_assert_float_eq(u.r[1].n[2], -1.0, 1e-12);
	cr_assert_float_eq(u.r[1].ey[1], 1.0, 1e-12);
	cr_assert_float_eq(u.r[1].c[2], 1.5, 1e-12);
	cr_assert_float_eq(u.r[1].cone_deg, 90.0, 1e-12);
	cr_assert_float_eq(u.r[0].cone_deg, 10.0, 1e-12);
	/* the +x face: centre (20, 0, 2.5) moved 5 mm along the map's x (the
	 * object's y), normal +x, the map's y along z */
	const struct pz_receiver *c = &u.r[2];
	cr_assert(fabs(c->c[0] - 20.0) < 1e-12 && fabs(c->c[1] - 5.0) < 1e-12 &&
	          fabs(c->c[2] - 2.5) < 1e-12, "(%g, %g, %g)", c->c[0], c->c[1], c->c[2]);
	cr_assert_float_eq(c->n[0], 1.0, 1e-12);
	cr_assert_float_eq(c->ex[1], 1.0, 1e-12);
	cr_assert_float_eq(c->ey[2], 1.0, 1e-12);
	cr_assert_float_eq(c->height, 1.0, 1e-12);
	teardown(&u);
}

Test(receiver, forward_independent_of_threads)
{
	struct setup u;
	setup_from(&u, scene_text("", "", "", FREE_RCV("lum", "luminance", "10")));
	struct pz_receiver_result a[2];
	for (int t = 0; t < 2; t++) {
		struct pz_receiver_opts o;
		pz_receiver_opts_default(&o);
		o.photons = 100000;
		o.threads = t + 1;
		u.r[0].estimator = PZ_RCV_FORWARD;
		cr_assert_eq(pz_receiver_run(&u.w, &u.r[0], 1, &o, &a[t], NULL), PZ_OK);
	}
	cr_assert_eq(a[0].samples, 100000u);
	cr_assert(memcmp(a[0].value, a[1].value, sizeof(double)) == 0);
	cr_assert(memcmp(a[0].err, a[1].err, sizeof(double)) == 0);
	pz_receiver_result_release(&a[0]);
	pz_receiver_result_release(&a[1]);
	teardown(&u);
}

Test(receiver, uniformity_of_a_known_map)
{
	/* 6 x 6 bins, value 10 + bx + 6 by, error 1 each */
	double v[36], e[36];
	for (int b = 0; b < 36; b++) {
		v[b] = 10.0 + b;
		e[b] = 1.0;
	}
	struct pz_receiver_result r = { .nx = 6, .ny = 6, .value = v, .err = e };
	struct pz_uniformity u;
	pz_receiver_uniformity(&r, &u);
	cr_assert_float_eq(u.lo, 10.0, 1e-12);
	cr_assert_float_eq(u.hi, 45.0, 1e-12);
	cr_assert_float_eq(u.minmax, 10.0 / 45.0, 1e-12);
	cr_assert_float_eq(u.minmax_err, 10.0 / 45.0 * sqrt(0.01 + 1.0 / (45.0 * 45.0)), 1e-12);
	cr_assert_float_eq(u.mean, 27.5, 1e-12);
	cr_assert_float_eq(u.mean_err, 1.0 / 6.0, 1e-12);
	/* the 9 points: bins 1, 3, 5 along each axis */
	cr_assert_float_eq(u.pt[0], 10.0 + 1 + 6 * 1, 1e-12);
	cr_assert_float_eq(u.pt[4], 10.0 + 3 + 6 * 3, 1e-12);
	cr_assert_float_eq(u.pt[8], 10.0 + 5 + 6 * 5, 1e-12);
	cr_assert_float_eq(u.nine, 17.0 / 45.0, 1e-12);
}

static void expect_error(const char *rcv, const char *msg)
{
	const char *t = scene_text("", ", { \"name\": \"ball\", \"shape\": \"sphere\", \"radius\": 5,"
	                               "    \"translate\": [0, 0, 100], \"material\": \"black\" }",
	                           "", rcv);
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_scene *s = NULL;
	pz_scene_read_buffer(t, strlen(t), "t.json", &s, &dl);
	bool found = false;
	for (size_t i = 0; i < dl.n && !found; i++)
		found = dl.v[i].level == PZ_ERROR && strstr(dl.v[i].detail, msg) &&
		        strstr(dl.v[i].file, "/receivers/0");
	if (!found)
		for (size_t i = 0; i < dl.n; i++)
			fprintf(stderr, "%s: %s\n", dl.v[i].file, dl.v[i].detail);
	cr_assert(found, "no error '%s'", msg);
	cr_assert_null(s);
	pz_diag_list_release(&dl);
}

Test(receiver, scene_key_errors)
{
	expect_error("{ \"object\": \"nothing\" }", "no object named 'nothing'");
	expect_error("{ \"object\": \"ball\" }", "is not a box or a quad");
	expect_error("{ \"object\": \"floor\", \"face\": \"+x\" }", "a quad has the faces '+z' and '-z' only");
	expect_error("{ \"position\": [0, 0, 1], \"normal\": [0, 0, 1], \"size\": [1, 1] }",
	             "missing key 'x_direction' (or 'object')");
	expect_error("{ \"object\": \"floor\", \"cone\": 95 }", "expected a number in [0.001, 90], got 95");
	expect_error("{ \"object\": \"floor\", \"estimator\": \"sideways\" }",
	             "unknown value 'sideways' (expected 'auto', 'forward', 'backward')");
	/* a geometric error found when the receivers are placed */
	const char *t = scene_text("", "", "",
	                           "{ \"name\": \"tilted\", \"object\": \"floor\", \"view\": [1, 0, 0.2],"
	                           "  \"cone\": 30 }");
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_scene *s = NULL;
	cr_assert_eq(pz_scene_read_buffer(t, strlen(t), "t.json", &s, &dl), PZ_OK);
	struct pz_receiver *r;
	int n;
	cr_assert_eq(pz_receivers_from_scene(s, &r, &n, &dl), -1);
	cr_assert_eq(dl.n_errors, 1u);
	cr_assert_str_eq(dl.v[dl.n - 1].file, "t.json: /receivers/0");
	cr_assert(strstr(dl.v[dl.n - 1].detail, "receiver 'tilted': the view direction 78.7 deg off "
	                 "the normal with a cone of 30 deg reaches behind the face"),
	          "%s", dl.v[dl.n - 1].detail);
	pz_diag_list_release(&dl);
	pz_scene_free(s);
}

/*
** The dense-media estimator in the forward light tracer: a diffuser slab in
** glass (n 1.49, Fresnel, TIR) over the panel, optical depth 60 across its
** 3 mm (mean free path 0.05 mm, albedo 0.9999, isotropic: transport optical
** depth 60), traced with analogue collisions ("method": "path") and with the
** diffusion jumps ("diffusion"). The illuminance through its top face agrees
** within the errors (the jump is the diffusion approximation inside a sphere
** kept 2 transport mean free paths from the faces: measured 0.9 sigma apart
** here: 122.0 +- 4.1 and 117.2 +- 4.1 lx, 242 and 57 collisions per photon), and
** the jumps happen and replace collisions.
*/
static void dense_forward(const char *method, double *mean, double *err,
                          struct pz_path_stats *st, uint64_t *photons)
{
	char media[200];
	snprintf(media, sizeof media,
	         "{ \"inside\": \"slab\", \"extinction\": 20, \"albedo\": 0.9999, \"g\": 0,"
	         "  \"method\": \"%s\" }", method);
	struct setup u;
	setup_from(&u, scene_text(", \"pmma\": { \"type\": \"dielectric\", \"index\": 1.49 }",
	                          ", { \"name\": \"slab\", \"shape\": \"box\", \"size\": [40, 40, 3],"
	                          "    \"translate\": [0, 0, 2], \"material\": \"pmma\" }",
	                          media,
	                          "{ \"name\": \"top\", \"object\": \"slab\", \"face\": \"+z\","
	                          "  \"size\": [20, 20], \"bins\": [1, 1], \"quantity\": \"illuminance\" }"));
	cr_assert_eq(u.w.medium_method[0],
	             strcmp(method, "path") ? PZ_PMEDIUM_DIFFUSION : PZ_PMEDIUM_PATH);
	struct pz_receiver_result res;
	run_one(&u, 0, PZ_RCV_FORWARD, 131072, 0, mean, err, &res);
	*st = res.stats;
	*photons = res.samples;
	pz_receiver_result_release(&res);
	teardown(&u);
}

Test(receiver, dense_slab_forward_jumps_agree_with_analogue)
{
	double mp, ep, md, ed;
	struct pz_path_stats sp, sd;
	uint64_t np, nd;
	dense_forward("path", &mp, &ep, &sp, &np);
	dense_forward("diffusion", &md, &ed, &sd, &nd);
	double cp = (double)sp.vol_events / (double)np, cd = (double)sd.vol_events / (double)nd;
	cr_log_info("dense slab: analogue %g +- %g lx (%.0f collisions per photon), jumps %g +- %g lx "
	            "(%.0f collisions, %.2f jumps per photon)", mp, ep, cp, md, ed, cd,
	            (double)sd.jumps / (double)nd);
	cr_assert(ep < 0.05 * mp && ed < 0.05 * md, "errors %g of %g, %g of %g", ep, mp, ed, md);
	cr_assert(fabs(mp - md) < 4.0 * sqrt(ep * ep + ed * ed), "analogue %g +- %g, jumps %g +- %g",
	          mp, ep, md, ed);
	/* hundreds of collisions per photon without jumps; the jumps replace most */
	cr_assert(cp > 100.0, "%g collisions per photon", cp);
	cr_assert_eq(sp.jumps, 0);
	cr_assert(sd.jumps > 0 && cd < 0.6 * cp, "%g collisions with jumps, %g without", cd, cp);
	/* and fewer rays, probes included (flights inside a probed ball cast none;
	 * measured 246 and 188: the probes cost most of what the jumps save here) */
	double rp = (double)sp.segments / (double)np, rd = (double)sd.segments / (double)nd;
	cr_log_info("rays per photon: analogue %.0f, jumps %.0f", rp, rd);
	cr_assert(rd < 0.9 * rp, "rays per photon: jumps %g, analogue %g", rd, rp);
	/* less than the bare panel's pi L = 3142 lx (absorption, reflection back) */
	cr_assert(md < 3142.0 && md > 0.0, "%g", md);
}
