/*
** The ghost table (analysis/ghosts.h) against the light tracer of the device
** (src/nonseq/lighttrace.h) on the CODE V double Gauss
** (prescriptions/codev_double_gauss.zmx), issue 7, in a controlled case: the
** device alone (no mounts), one wavelength (the table's primary, 0.5876 um),
** a point lamp 10 km away at the lens's 10 deg field, the field's vignetting
** factors removed so the table traces its full aimed pupil and clips at the
** clear semi-diameters as the device's solids do, a black baffle in front of
** the lens passing exactly the table's beam (the real aimed rays' footprint),
** and a sensor larger than the image surface's clear disc; both sides count
** what lands inside that disc (the table clips at the image's DIAM too).
**
** Asserted: with R = 1 % at every lens surface whatever the angle (the
** tracer's "fixed" material, the table's fixed coating), the ghost layer's
** flux over the direct layer's equals the sum of the table's ghost powers
** within 3 Monte Carlo errors + 3 % (the table's pupil grid); uncoated, the
** tracer's exact unpolarised Fresnel R(theta) exceeds the table's
** normal-incidence R, so its agreement ratio is at least the fixed-R one and
** at most 10 % above it; the brightest ghost's centroid (by the ghost id of
** its splats, the first two reflections' surfaces) lies within 3 errors of the
** table's.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/spectrum.h"
#include "ghosts.h"
#include "lens/glass.h"
#include "lens/zmx.h"
#include "nonseq/lighttrace.h"
#include "nonseq/render.h"
#include "nonseq/world.h"
#include "seq/aim.h"
#include "seq/paraxial.h"
#include "seq/trace.h"

#define NSURF 16

static struct pz_lens *load_dgauss(struct pz_glass_library **lib)
{
	struct pz_diag_list dl;
	struct pz_lens *L = NULL;
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_zmx_read_file("prescriptions/codev_double_gauss.zmx", NULL, &L, &dl), 0);
	*lib = pz_glass_library_new();
	cr_assert_eq(pz_glass_library_add_dir(*lib, "prescriptions/catalogs", &dl), 0);
	cr_assert_eq(pz_lens_resolve_media(L, *lib, &dl), 0);
	pz_diag_list_release(&dl);
	return L;
}

/* Sums of the light-traced image photons per layer inside radius rmax of the
 * sensor centre: flux, flux x, flux y, and the per-photon second moments of
 * the flux (for the Monte Carlo error). */
struct lt_sums {
	double f[2], fx[2], fy[2];
	double f2[2], g2, fg;          /* sum of squares per photon, cross ghost x direct */
	double outside[2];             /* flux beyond rmax */
	double rect[2];                /* flux inside |x| < 12.5, |y| < 25 mm (the example scenes' sensor, its long side along the field) */
	/* the ghost layer by its first two reflections (i < j; [0][0]: other) */
	double gf[NSURF][NSURF], gx[NSURF][NSURF], gy[NSURF][NSURF], gx2[NSURF][NSURF], gy2[NSURF][NSURF];
	/* per-photon moments of ghost ti-tj (its centroid's Monte Carlo error):
	 * sums over photons of a = flux, bx = flux x, by = flux y, and products */
	int ti, tj;
	double aa, abx, aby, bxbx, byby;
};

/* Monte Carlo standard error of the centroid of ghost S->ti-tj along x (0) or
 * y (1): the ratio estimator sum b / sum a, by the delta method. */
static double centroid_se(const struct lt_sums *S, int axis, uint64_t n)
{
	double A = S->gf[S->ti][S->tj], B = axis ? S->gy[S->ti][S->tj] : S->gx[S->ti][S->tj];
	double c = B / A, ab = axis ? S->aby : S->abx, bb = axis ? S->byby : S->bxbx;
	double v = bb - 2.0 * c * ab + c * c * S->aa;    /* sum over photons of (b - c a)^2 */
	(void)n;
	return sqrt(fmax(0.0, v)) / A;
}

static void run_photons(const struct pz_world *w, double wave, uint64_t n, double rmax, int ti,
                        int tj, struct lt_sums *S)
{
	memset(S, 0, sizeof *S);
	S->ti = ti;
	S->tj = tj;
	struct pz_lt_splats sp = { 0 };
	struct pz_path_stats st = { 0 };
	const struct pz_sensor *s = &w->sensor;
	double pa = pz_sensor_pixel_area(s) * 1e-6;
	for (uint64_t k = 0; k < n; k++) {
		struct pz_path_rng rng = { .seed = 7, .stream = k };
		sp.n = 0;
		cr_assert_eq(pz_lt_image_photon(w, wave, 1.0, &rng, &sp, &st), 0);
		double pf[2] = { 0, 0 }, ta = 0, tbx = 0, tby = 0;
		for (size_t q = 0; q < sp.n; q++) {
			const struct pz_lt_splat *z = &sp.v[q];
			int L = z->layer == PZ_LAYER_DIRECT ? 0 : z->layer == PZ_LAYER_GHOST ? 1 : -1;
			if (L < 0)
				continue;
			int i = z->pix % s->nx, j = z->pix / s->nx;
			/* the pixel centre (sensor.c's mapping) */
			double x = s->off_x - ((i + 0.5) / s->nx - 0.5) * s->width;
			double y = s->off_y + ((j + 0.5) / s->ny - 0.5) * s->height;
			double f = z->e * pa;
			if (fabs(x) < 12.5 && fabs(y) < 25.0)
				S->rect[L] += f;
			if (hypot(x, y) > rmax) {
				S->outside[L] += f;
				continue;
			}
			pf[L] += f;
			S->f[L] += f;
			if (L == 1) {
				int a = z->refl[0], b = z->refl[1];
				int gi = a < b ? a : b, gj = a < b ? b : a;
				if (gi < 1 || gj >= NSURF)
					gi = gj = 0;
				S->gf[gi][gj] += f;
				S->gx[gi][gj] += f * x;
				S->gy[gi][gj] += f * y;
				S->gx2[gi][gj] += f * x * x;
				S->gy2[gi][gj] += f * y * y;
				if (gi == ti && gj == tj) {
					ta += f;
					tbx += f * x;
					tby += f * y;
				}
			}
			S->fx[L] += f * x;
			S->fy[L] += f * y;
		}
		S->f2[0] += pf[0] * pf[0];
		S->f2[1] += pf[1] * pf[1];
		S->fg += pf[0] * pf[1];
		S->aa += ta * ta;
		S->abx += ta * tbx;
		S->aby += ta * tby;
		S->bxbx += tbx * tbx;
		S->byby += tby * tby;
	}
	pz_lt_splats_release(&sp);
}

/* A black annulus in the plane z = z0 (device frame, mm) with a hole of
 * half-axes ax, ay centred at (0, cy), out to 2 m: only light through the hole
 * reaches the device (a photon that meets it has left the device's paths). */
static void add_baffle(struct pz_world *w, double z0, double cy, double ax, double ay)
{
	enum { NS = 128 };
	static double v[2 * NS * 3];
	static unsigned t[2 * NS * 3];
	struct pz_material m;
	pz_material_init_absorber(&m, "baffle");
	int mat = pz_world_add_material(w, &m);
	cr_assert_geq(mat, 0);
	for (int k = 0; k < NS; k++) {
		double a = 2.0 * M_PI * k / NS;
		v[3 * k] = ax * cos(a);
		v[3 * k + 1] = cy + ay * sin(a);
		v[3 * k + 2] = z0;
		v[3 * (NS + k)] = 2000.0 * cos(a);
		v[3 * (NS + k) + 1] = 2000.0 * sin(a);
		v[3 * (NS + k) + 2] = z0;
	}
	for (int k = 0; k < NS; k++) {
		unsigned a = (unsigned)k, b = (unsigned)((k + 1) % NS);
		unsigned *q = t + 6 * k;
		q[0] = a; q[1] = b; q[2] = NS + b;
		q[3] = a; q[4] = NS + b; q[5] = NS + a;
	}
	cr_assert_geq(pz_world_add_mesh(w, "baffle", v, 2 * NS, t, 2 * NS, mat, -1), 0);
}

Test(ghost_render, dgauss_table_vs_light_tracer)
{
	struct pz_glass_library *lib;
	struct pz_lens *L = load_dgauss(&lib);
	const int fld = 1;                     /* 10 deg */
	struct pz_field *F = &L->fields[fld];
	{
		/* for the report: the table with the lens's own vignetting factors */
		struct pz_ghost_opts g0;
		pz_ghost_opts_default(&g0);
		g0.fields = &fld;
		g0.n_fields = 1;
		g0.rings = 32;
		struct pz_ghost_result r0;
		cr_assert_eq(pz_ghosts_compute(L, &g0, &r0, NULL), PZ_OK);
		double p0 = 0;
		for (int g = 0; g < r0.n_ghosts; g++)
			p0 += r0.ghost[g].field[0].power;
		cr_log_info("table with the .zmx vignetting factors: sum of power %.5f, main %zu of %zu",
		            p0, r0.main[0].ok, r0.main[0].traced);
		pz_ghost_result_release(&r0);
	}
	F->vdx = F->vdy = F->vcx = F->vcy = F->van = 0.0;
	double theta = F->y * M_PI / 180.0;
	double wave = L->waves[L->primary].um;
	cr_assert_float_eq(wave, 0.5876, 1e-9);

	/* the table at that field */
	struct pz_ghost_opts go;
	pz_ghost_opts_default(&go);
	go.fields = &fld;
	go.n_fields = 1;
	go.rings = 32;
	struct pz_ghost_result gr;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	cr_assert_eq(pz_ghosts_compute(L, &go, &gr, &dl), PZ_OK);
	double P = 0, Px = 0, Py = 0;
	for (int g = 0; g < gr.n_ghosts; g++) {
		const struct pz_ghost_field *G = &gr.ghost[g].field[0];
		if (!G->ok)
			continue;
		P += G->power;
		Px += G->power * G->cx;
		Py += G->power * G->cy;
	}
	const struct pz_ghost *B = &gr.ghost[0];
	cr_log_info("table: %d ghosts, sum of power %.5f, centroid (%.3f, %.3f); main (%.3f, %.3f) "
	            "%zu of %zu rays; brightest %d-%d power %.5f at (%.3f, %.3f) rms %.3f",
	            gr.n_ghosts, P, Px / P, Py / P, gr.main[0].cx, gr.main[0].cy, gr.main[0].ok,
	            gr.main[0].traced, B->i, B->j, B->field[0].power, B->field[0].cx, B->field[0].cy,
	            B->field[0].rms);

	struct pz_paraxial par;
	cr_assert_eq(pz_paraxial_compute(L, L->primary, NULL, &par, &dl), 0);
	/* the table's beam: its real aimed rays at the pupil's centre and edges,
	 * where they cross the plane z = -1 mm in front of the lens */
	struct pz_trace_sys sys;
	struct pz_aimer aim;
	cr_assert_eq(pz_trace_sys_init(&sys, L, &dl), 0);
	cr_assert_eq(pz_aimer_init(&aim, &sys, &par, go.aim, &dl), 0);
	const double ppx[4] = { 1, -1, 0, 0 }, ppy[4] = { 0, 0, 1, -1 };
	double bx[4], by[4];
	for (int k = 0; k < 4; k++) {
		double pos[3], dir[3];
		cr_assert_eq(pz_aimer_ray(&aim, fld, L->primary, ppx[k], ppy[k], pos, dir), PZ_AIM_OK);
		double t = (-1.0 - pos[2]) / dir[2];
		bx[k] = pos[0] + t * dir[0];
		by[k] = pos[1] + t * dir[1];
	}
	double b_cy = 0.5 * (by[2] + by[3]), b_ay = 0.5 * (by[2] - by[3]), b_ax = 0.5 * (bx[0] - bx[1]);
	cr_log_info("the table's beam at z = -1: centre y %.3f, half-axes %.3f %.3f", b_cy, b_ax, b_ay);
	pz_aimer_release(&aim);
	pz_trace_sys_release(&sys);
	pz_paraxial_release(&par);
	double rimg = L->surf[L->n_surf - 1].semi_diam;
	uint64_t n = 20000;
	struct lt_sums S[4];
	/* 0: the bare device; 1: a baffle at the front clear aperture; 2: a baffle
	 * passing the entrance pupil's beam (the table's rays); 3: as 2 with every
	 * lens surface reflecting 1 % whatever the angle (the table's fixed R) */
	for (int cas = 0; cas < 4; cas++) {
		struct pz_world w;
		cr_assert_eq(pz_world_init(&w, NULL), 0);
		if (cas == 1)
			add_baffle(&w, -1.0, 0.0, L->surf[1].semi_diam, L->surf[1].semi_diam);
		if (cas >= 2)
			add_baffle(&w, -1.0, b_cy, fabs(b_ax), fabs(b_ay));
		struct pz_light p;
		pz_light_init(&p, PZ_LIGHT_POINT, "lamp");
		/* far away at the field angle: ray direction cosine m = sin(theta) */
		double D = 1e7;
		p.pos[1] = -D * sin(theta);
		p.pos[2] = -D * cos(theta);
		p.unit = PZ_LIGHT_CANDELA;
		p.value = 1e12;
		pz_spectrum_init(&p.spectrum, PZ_SPECTRUM_E);
		cr_assert_geq(pz_world_add_light(&w, &p, NULL), 0);
		struct pz_camera c;
		const double wv[1] = { wave };
		cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_DEVICE, L, wv, 1, 40.0, NULL), PZ_OK);
		struct pz_sensor s;
		pz_sensor_init(&s, 400, 400, 80.0, 80.0, 0.0);
		cr_assert_eq(pz_world_set_camera(&w, &c, NULL, &s, NULL, NULL), 0);
		cr_assert_eq(pz_world_commit(&w, NULL), 0);
		if (cas == 3)
			for (int k = 0; k < w.n_mat; k++)
				if (w.mat[k].kind == PZ_MAT_DIELECTRIC)
					pz_material_init_fixed(&w.mat[k], "one percent", 0.01, 0.99);
		run_photons(&w, wave, n, rimg, B->i, B->j, &S[cas]);
		pz_world_release(&w);
	}
	double ratio[4], se[4];
	for (int cas = 0; cas < 4; cas++) {
		const struct lt_sums *T = &S[cas];
		ratio[cas] = T->f[1] / T->f[0];
		/* delta method on the per-photon sums */
		double N = (double)n, mg = T->f[1] / N, md = T->f[0] / N;
		double vg = T->f2[1] / N - mg * mg, vd = T->f2[0] / N - md * md, cgd = T->fg / N - mg * md;
		se[cas] = ratio[cas] * sqrt(fmax(0.0, vg / (mg * mg) + vd / (md * md) - 2 * cgd / (mg * md)) / N);
		cr_log_info("case %d: ghost / direct %.5f +- %.5f; direct %.5g at (%.3f, %.3f); ghost %.5g "
		            "at (%.3f, %.3f); beyond r %.2f: direct %.4g ghost %.4g",
		            cas, ratio[cas], se[cas], T->f[0], T->fx[0] / T->f[0], T->fy[0] / T->f[0],
		            T->f[1], T->fx[1] / T->f[1], T->fy[1] / T->f[1], rimg, T->outside[0],
		            T->outside[1]);
		cr_log_info("case %d: inside a 50 x 25 mm sensor: ghost / direct %.5f (%.3f of the ghost "
		            "flux within r)", cas, T->rect[1] / T->rect[0], T->rect[1] / T->f[1]);
	}
	/* ghost by ghost, case 2 (Fresnel) against the table */
	for (int g = 0; g < gr.n_ghosts && g < 12; g++) {
		const struct pz_ghost *G = &gr.ghost[g];
		const struct lt_sums *T = &S[2];
		double f = T->gf[G->i][G->j];
		double my = f > 0 ? T->gy[G->i][G->j] / f : 0.0;
		double sy = f > 0 ? sqrt(fmax(0.0, T->gy2[G->i][G->j] / f - my * my)) : 0.0;
		cr_log_info("ghost %d-%d: table power %.6f y %.3f rms %.3f; tracer %.6f y %.3f rms_y %.3f",
		            G->i, G->j, G->field[0].power, G->field[0].cy, G->field[0].rms,
		            f / T->f[0], my, sy);
	}
	cr_log_info("ghost flux of other paths (case 2): %.3g of the direct", S[2].gf[0][0] / S[2].f[0]);
	/* the table with R = 1 % at every interface */
	struct pz_ghost_result gf;
	go.coating = PZ_COATING_FIXED;
	go.fixed_r = 0.01;
	cr_assert_eq(pz_ghosts_compute(L, &go, &gf, &dl), PZ_OK);
	double Pf = 0;
	for (int g = 0; g < gf.n_ghosts; g++)
		Pf += gf.ghost[g].field[0].power;
	/* the brightest ghost (the Fresnel table's) in the R = 1 % run */
	const struct pz_ghost_field *Bt = NULL;
	for (int g = 0; g < gf.n_ghosts; g++)
		if (gf.ghost[g].i == B->i && gf.ghost[g].j == B->j)
			Bt = &gf.ghost[g].field[0];
	cr_assert_not_null(Bt);
	const struct lt_sums *T3 = &S[3];
	double bf = T3->gf[B->i][B->j], bxm = T3->gx[B->i][B->j] / bf, bym = T3->gy[B->i][B->j] / bf;
	/* the table's centroid error: the spread over the rays that arrive (its
	 * pupil grid is no random sample, so this is an estimate) */
	double tse = Bt->rms / sqrt((double)Bt->ok);
	double sx = hypot(centroid_se(T3, 0, n), tse), sy = hypot(centroid_se(T3, 1, n), tse);
	cr_log_info("R = 1 %%: table %.6f, tracer %.6f +- %.6f; ghost %d-%d: table power %.3g at "
	            "(%.3f, %.3f) (%zu rays), tracer %.3g at (%.3f, %.3f) +- (%.3f, %.3f)",
	            Pf, ratio[3], se[3], B->i, B->j, Bt->power, Bt->cx, Bt->cy, Bt->ok, bf / T3->f[0],
	            bxm, bym, sx, sy);

	/* 1. Angle-independent R: the same physics on both sides; the table's
	 * pupil grid (32 rings) is good to about 3 % in the vignetted fraction. */
	cr_assert(fabs(ratio[3] - Pf) <= 3.0 * se[3] + 0.03 * Pf,
	          "R = 1 %%: tracer ghost / direct %.6f +- %.6f, table %.6f", ratio[3], se[3], Pf);
	/* 2. Uncoated Fresnel: the tracer's R(theta) (exact unpolarised Fresnel)
	 * exceeds the table's normal-incidence R at oblique incidence, so the
	 * ratio of the two sides must be above its R = 1 % value, by less than
	 * 10 % here (ghost rays meet the surfaces at up to about 35 deg). */
	double q2 = ratio[2] / P, q3 = ratio[3] / Pf;
	double sq = q2 / q3 * hypot(se[2] / ratio[2], se[3] / ratio[3]);
	cr_log_info("angle-dependent Fresnel: (tracer / table) uncoated %.4f, R = 1 %% %.4f, ratio "
	            "%.4f +- %.4f", q2, q3, q2 / q3, sq);
	cr_assert(q2 / q3 >= 1.0 - 3.0 * sq && q2 / q3 <= 1.10,
	          "uncoated / fixed-R agreement ratio %.4f +- %.4f", q2 / q3, sq);
	/* 3. The brightest ghost's centroid */
	cr_assert(fabs(bxm - Bt->cx) <= 3.0 * sx && fabs(bym - Bt->cy) <= 3.0 * sy,
	          "ghost %d-%d at (%.3f, %.3f) in the tracer, (%.3f, %.3f) in the table, +- (%.3f, %.3f)",
	          B->i, B->j, bxm, bym, Bt->cx, Bt->cy, sx, sy);
	/* 4. The brightest ghost's size: RMS radius about its centroid. The
	 * tracer's photons of that ghost carry equal weight at R = 1 % (its
	 * Monte Carlo error is about rms / sqrt(2 n), under 1 % here); the
	 * table's 32-ring grid and its clipping at the rims are good to a few
	 * per cent, so 5 % is the model tolerance. */
	double brms = sqrt(fmax(0.0, T3->gx2[B->i][B->j] / bf - bxm * bxm +
	                            T3->gy2[B->i][B->j] / bf - bym * bym));
	cr_log_info("ghost %d-%d RMS radius: tracer %.3f mm, table %.3f mm", B->i, B->j, brms, Bt->rms);
	cr_assert(fabs(brms - Bt->rms) <= 0.05 * Bt->rms,
	          "ghost %d-%d RMS radius %.3f in the tracer, %.3f in the table", B->i, B->j, brms,
	          Bt->rms);
	/* and the main image lands where the table puts it */
	cr_assert(fabs(S[3].fy[0] / S[3].f[0] - gr.main[0].cy) <= 0.2, "main image y %.3f vs %.3f",
	          S[3].fy[0] / S[3].f[0], gr.main[0].cy);
	pz_ghost_result_release(&gf);
	pz_ghost_result_release(&gr);
	pz_diag_list_release(&dl);
	pz_lens_free(L);
	pz_glass_library_free(lib);
}

/*
** The rendered ghost layer against the ghost table, through pz_render with
** the camera placed in the world (rotated and moved, as a scene file places
** it): the thick singlet of prescriptions/singlet_17mm_f4.zmx, its glass
** made dispersionless (n = 1.5168 at every wavelength, so the spectral render
** and the table's one wavelength see the same lens), R = 1 % at both surfaces
** whatever the angle (the tracer's fixed material, the table's fixed
** coating), a point lamp 100 m away at 12 deg (not 10 km: Embree decides a
** triangle hit in float relative to the ray's origin, about 1 mm at 10 km,
** which blurs the baffle's hole), a black baffle at z = -1 mm passing the
** table's beam (the 4.25 mm entrance pupil on the front surface, the stop),
** and a sensor larger than the ghost. The lens has one two-reflection ghost,
** 1-2 (the 4-reflection ones carry R^2 = 1e-4 of it), so the ghost layer's
** centroid must be the table's within 3 Monte Carlo errors (pixel errors
** taken as independent) + 0.05 mm, and its RMS radius about it within 3 %
** (the pixels' box, p / sqrt(12) per axis, removed; the table's 32-ring
** hexapolar grid puts (N + 1) / (2 N) of the pupil's r^2 where a uniform disc
** has 1/2, about 1.5 % on a radius that scales with the pupil). The ghost's
** power relative to the main image and the main image's centroid must be the
** table's too. With the light tracer's entrance disc in the device's frame
** instead of the world's (the bug this catches), nothing reached the sensor.
*/
Test(ghost_render, singlet_rendered_layer_vs_table)
{
	struct pz_glass_library *lib;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_lens *L = NULL;
	cr_assert_eq(pz_zmx_read_file("prescriptions/singlet_17mm_f4.zmx", NULL, &L, &dl), 0);
	lib = pz_glass_library_new();
	cr_assert_eq(pz_glass_library_add_dir(lib, "prescriptions/catalogs", &dl), 0);
	L->surf[1].medium.kind = PZ_MEDIUM_MODEL;
	L->surf[1].medium.nd = 1.5168;
	L->surf[1].medium.vd = 1e12;
	L->surf[1].medium.dpgf = 0.0;
	cr_assert_eq(pz_lens_resolve_media(L, lib, &dl), 0);
	const int fld = 1;
	struct pz_field *F = &L->fields[fld];
	F->x = 0.0;
	F->y = 12.0;
	F->vdx = F->vdy = F->vcx = F->vcy = F->van = 0.0;
	double theta = F->y * M_PI / 180.0;
	struct pz_ghost_opts go;
	pz_ghost_opts_default(&go);
	go.fields = &fld;
	go.n_fields = 1;
	go.rings = 32;
	go.coating = PZ_COATING_FIXED;
	go.fixed_r = 0.01;
	struct pz_ghost_result gr;
	cr_assert_eq(pz_ghosts_compute(L, &go, &gr, &dl), PZ_OK);
	cr_assert_eq(gr.n_ghosts, 1);
	const struct pz_ghost_field *G = &gr.ghost[0].field[0];
	cr_assert(G->ok == G->traced && G->valid, "table: %zu of %zu rays", G->ok, G->traced);
	cr_log_info("table: ghost %d-%d power %.5f at (%.3f, %.3f) rms %.3f; main at (%.3f, %.3f)",
	            gr.ghost[0].i, gr.ghost[0].j, G->power, G->cx, G->cy, G->rms, gr.main[0].cx,
	            gr.main[0].cy);

	/* the camera's frame: device z along world +y, device y along world +z,
	 * device x along world -x, moved to (100, 50, -30) mm */
	struct pz_ns_frame place;
	pz_ns_frame_identity(&place);
	const double rot[9] = { -1, 0, 0, 0, 0, 1, 0, 1, 0 };
	memcpy(place.rot, rot, sizeof rot);
	place.org[0] = 100.0;
	place.org[1] = 50.0;
	place.org[2] = -30.0;
	struct pz_world w;
	cr_assert_eq(pz_world_init(&w, NULL), 0);
	{
		/* the baffle in the device frame at z = -1, its hole the pupil's
		 * footprint there, placed in the world */
		enum { NB = 128 };
		static double v[2 * NB * 3];
		static unsigned t[2 * NB * 3];
		double rp = 0.5 * L->aper_value, cy = -tan(theta);
		for (int k = 0; k < NB; k++) {
			double a = 2.0 * M_PI * k / NB, pl[2][3] = {
				{ rp * cos(a), cy + rp * sin(a), -1.0 },
				{ 500.0 * cos(a), 500.0 * sin(a), -1.0 } };
			for (int q = 0; q < 2; q++)
				pz_ns_frame_point_to_world(&place, pl[q], v + 3 * (q * NB + k));
		}
		for (int k = 0; k < NB; k++) {
			unsigned a = (unsigned)k, b = (unsigned)((k + 1) % NB), *q = t + 6 * k;
			q[0] = a; q[1] = b; q[2] = NB + b;
			q[3] = a; q[4] = NB + b; q[5] = NB + a;
		}
		struct pz_material m;
		pz_material_init_absorber(&m, "baffle");
		int mat = pz_world_add_material(&w, &m);
		cr_assert_geq(mat, 0);
		cr_assert_geq(pz_world_add_mesh(&w, "baffle", v, 2 * NB, t, 2 * NB, mat, -1), 0);
	}
	struct pz_light p;
	pz_light_init(&p, PZ_LIGHT_POINT, "lamp");
	const double D = 1e5, pl[3] = { 0.0, -D * sin(theta), -D * cos(theta) };
	pz_ns_frame_point_to_world(&place, pl, p.pos);
	p.unit = PZ_LIGHT_CANDELA;
	p.value = 1e12;
	pz_spectrum_init(&p.spectrum, PZ_SPECTRUM_E);
	cr_assert_geq(pz_world_add_light(&w, &p, NULL), 0);
	struct pz_camera c;
	const double wv[1] = { L->waves[L->primary].um };
	cr_assert_eq(pz_camera_init_lens(&c, PZ_MODEL_DEVICE, L, wv, 1, 30.0, NULL), PZ_OK);
	struct pz_sensor s;
	const int NPX = 120;
	const double WMM = 36.0;
	pz_sensor_init(&s, NPX, NPX, WMM, WMM, 0.0);
	cr_assert_eq(pz_world_set_camera(&w, &c, &place, &s, NULL, NULL), 0);
	cr_assert_eq(pz_world_commit(&w, NULL), 0);
	for (int k = 0; k < w.n_mat; k++)
		if (w.mat[k].kind == PZ_MAT_DIELECTRIC)
			pz_material_init_fixed(&w.mat[k], "one percent", 0.01, 0.99);
	struct pz_render_opts o;
	pz_render_opts_default(&o);
	o.spp = 1;
	o.threads = 2;
	o.lt_photons = 50000;
	o.lt_chunks_per_spp = 16.0 / (NPX * NPX * 1e-6);
	o.flux_photons = 16;
	struct pz_render_result r;
	cr_assert_eq(pz_render(&w, &o, &r, NULL), PZ_OK);
	/* moments of the ghost and direct layers over the sensor */
	double m0[2] = { 0 }, mx[2] = { 0 }, my[2] = { 0 }, mxx = 0, myy = 0;
	for (int j = 0; j < NPX; j++)
		for (int i = 0; i < NPX; i++) {
			size_t q = (size_t)j * NPX + (size_t)i;
			double x, y;
			pz_sensor_point(&w.sensor, i, j, 0.5, 0.5, &x, &y);
			for (int l = 0; l < 2; l++) {
				double e = r.xyz[l == 0 ? PZ_LAYER_GHOST : PZ_LAYER_DIRECT][3 * q + 1];
				m0[l] += e;
				mx[l] += e * x;
				my[l] += e * y;
				if (l == 0) {
					mxx += e * x * x;
					myy += e * y * y;
				}
			}
		}
	cr_assert(m0[0] > 0.0 && m0[1] > 0.0, "ghost %g, direct %g lx summed", m0[0], m0[1]);
	double cx = mx[0] / m0[0], cy = my[0] / m0[0];
	double px = WMM / NPX;
	double rms = sqrt(fmax(0.0, mxx / m0[0] - cx * cx + myy / m0[0] - cy * cy - px * px / 6.0));
	/* the centroid's error: sum b / sum a with pixel errors independent */
	double vx = 0, vy = 0;
	for (int j = 0; j < NPX; j++)
		for (int i = 0; i < NPX; i++) {
			size_t q = (size_t)j * NPX + (size_t)i;
			double x, y, e = r.err[PZ_LAYER_GHOST][q];
			pz_sensor_point(&w.sensor, i, j, 0.5, 0.5, &x, &y);
			vx += (x - cx) * (x - cx) * e * e;
			vy += (y - cy) * (y - cy) * e * e;
		}
	double sx = sqrt(vx) / m0[0], sy = sqrt(vy) / m0[0];
	double dx = mx[1] / m0[1], dy = my[1] / m0[1];
	cr_log_info("render: ghost / direct %.5f, ghost at (%.3f, %.3f) +- (%.3f, %.3f) rms %.3f; "
	            "direct at (%.3f, %.3f)", m0[0] / m0[1], cx, cy, sx, sy, rms, dx, dy);
	/* the sensor's x runs opposite to the device's (pz_sensor_point), its y along it */
	cr_assert(fabs(dy - gr.main[0].cy) < 0.1 && fabs(dx + gr.main[0].cx) < 0.1,
	          "main image at (%.3f, %.3f), the table's (%.3f, %.3f)", dx, dy, -gr.main[0].cx,
	          gr.main[0].cy);
	cr_assert(fabs(cx + G->cx) <= 3.0 * sx + 0.05 && fabs(cy - G->cy) <= 3.0 * sy + 0.05,
	          "ghost centroid (%.3f, %.3f) +- (%.3f, %.3f), the table's (%.3f, %.3f)", cx, cy, sx,
	          sy, -G->cx, G->cy);
	cr_assert(fabs(rms - G->rms) <= 0.03 * G->rms, "ghost rms radius %.3f, the table's %.3f", rms,
	          G->rms);
	/* and its power, R1 R2 = 1e-4 on both sides (the 4-reflection ghosts
	 * add 1e-4 of it) */
	cr_assert(fabs(m0[0] / m0[1] / G->power - 1.0) < 0.02, "ghost / direct %.5f, table %.5f",
	          m0[0] / m0[1], G->power);
	pz_render_result_release(&r);
	pz_world_release(&w);
	pz_ghost_result_release(&gr);
	pz_diag_list_release(&dl);
	pz_lens_free(L);
	pz_glass_library_free(lib);
}
