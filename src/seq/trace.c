/*
** Sequential real-ray trace: the prepared system, ray paths, the per-ray
** loop (transform, intersect, aperture, refract or reflect) and its threads.
** Frames are frame.c's, apertures aperture.c's, the geometry surface.c's.
*/
#include "trace.h"

#include <math.h>
#include <pthread.h>
#include <string.h>

#include "../core/alloc.h"
#include "aperture.h"
#include "paraxial.h"

const char *pz_ray_status_name(enum pz_ray_status s)
{
	switch (s) {
	case PZ_RAY_OK: return "ok";
	case PZ_RAY_MISSED: return "missed";
	case PZ_RAY_TIR: return "total internal reflection";
	case PZ_RAY_VIGNETTED: return "vignetted";
	case PZ_RAY_NOCONV: return "no convergence";
	}
	return "unknown";
}

/* ---- ray batches ------------------------------------------------------------ */

int pz_ray_batch_init(struct pz_ray_batch *b, size_t count)
{
	memset(b, 0, sizeof *b);
	size_t n = count ? count : 1;
	b->x = pz_calloc(n, 6 * sizeof(double));
	b->wave = pz_calloc(n, sizeof *b->wave);
	b->surf = pz_calloc(n, sizeof *b->surf);
	b->status = pz_calloc(n, sizeof *b->status);
	if (!b->x || !b->wave || !b->surf || !b->status) {
		pz_ray_batch_release(b);
		return -1;
	}
	b->y = b->x + n;
	b->z = b->x + 2 * n;
	b->l = b->x + 3 * n;
	b->m = b->x + 4 * n;
	b->n = b->x + 5 * n;
	for (size_t i = 0; i < n; i++) {
		b->n[i] = 1.0;
		b->surf[i] = -1;
	}
	b->count = count;
	b->cap = n;
	return 0;
}

void pz_ray_batch_release(struct pz_ray_batch *b)
{
	if (!b)
		return;
	pz_free(b->x);
	pz_free(b->wave);
	pz_free(b->surf);
	pz_free(b->status);
	memset(b, 0, sizeof *b);
}

void pz_ray_batch_set(struct pz_ray_batch *b, size_t i, const double pos[3], const double dir[3], int w)
{
	double len = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
	b->x[i] = pos[0];
	b->y[i] = pos[1];
	b->z[i] = pos[2];
	b->l[i] = dir[0] / len;
	b->m[i] = dir[1] / len;
	b->n[i] = dir[2] / len;
	b->wave[i] = w;
	b->status[i] = PZ_RAY_OK;
	b->surf[i] = -1;
}

/* ---- the prepared system ---------------------------------------------------- */

/* 3x3 matrices row-major: m[r * 3 + c] (the per-ray transforms of a path step). */
static void mat_vec(const double m[9], const double v[3], double o[3])
{
	double t0 = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
	double t1 = m[3] * v[0] + m[4] * v[1] + m[5] * v[2];
	double t2 = m[6] * v[0] + m[7] * v[1] + m[8] * v[2];
	o[0] = t0; o[1] = t1; o[2] = t2;
}

int pz_trace_sys_init(struct pz_trace_sys *sys, const struct pz_lens *lens, struct pz_diag_list *dl)
{
	const char *src = lens->source ? lens->source : "<memory>";
	memset(sys, 0, sizeof *sys);
	if (lens->n_surf < 2 || lens->n_waves < 1 || !lens->index) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, src, 0, 0,
		            "trace needs at least 2 surfaces and the refractive index table");
		return -1;
	}
	sys->lens = lens;
	sys->n_surf = lens->n_surf;
	sys->n_waves = lens->n_waves;
	size_t n = (size_t)lens->n_surf, nw = (size_t)lens->n_waves;
	sys->geom = pz_calloc(n, sizeof *sys->geom);
	sys->frame = pz_calloc(n, sizeof *sys->frame);
	sys->rot = pz_calloc(n, sizeof *sys->rot);
	sys->org = pz_calloc(n, sizeof *sys->org);
	sys->n_eff = pz_calloc(n * nw, sizeof *sys->n_eff);
	if (!sys->geom || !sys->frame || !sys->rot || !sys->org || !sys->n_eff) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, src, 0, 0, "out of memory");
		pz_trace_sys_release(sys);
		return -1;
	}
	int bad = 0;
	/* Surface geometry (surface 0 stays a plane: rays start in object space) */
	sys->geom[0].plane = true;
	sys->geom[0].rn = 1.0;
	for (int i = 1; i < lens->n_surf; i++) {
		char why[96];
		if (pz_surf_geom_init(&sys->geom[i], &lens->surf[i], why, sizeof why)) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_SURFACE, src, lens->surf[i].line, 0,
			            "surface %d: %s '%s'", i, why, lens->surf[i].type_name);
			bad = 1;
		}
	}
	/* Index table: a CB or a mirror keeps the medium before it */
	for (int i = 0; i < lens->n_surf; i++) {
		const struct pz_surface *s = &lens->surf[i];
		bool keep = i > 0 && (s->type == PZ_SURF_COORDBRK || s->medium.kind == PZ_MEDIUM_MIRROR);
		for (size_t j = 0; j < nw; j++) {
			double v = keep ? sys->n_eff[(size_t)(i - 1) * nw + j] : lens->index[(size_t)i * nw + j];
			if (!(v > 0) || !isfinite(v)) {
				pz_diag_add(dl, PZ_ERROR, PZ_ERR_GLASS, src, s->line, 0,
				            "surface %d: no refractive index at wavelength %zu", i, j + 1);
				bad = 1;
				v = 1.0;
			}
			sys->n_eff[(size_t)i * nw + j] = v;
		}
	}
	if (bad) {
		pz_trace_sys_release(sys);
		return -1;
	}
	/* Frames (frame.h); rot and org repeat them for the existing users */
	pz_frames_compute(lens, sys->frame);
	for (int i = 0; i < lens->n_surf; i++) {
		memcpy(sys->rot[i], sys->frame[i].rot, sizeof sys->rot[i]);
		memcpy(sys->org[i], sys->frame[i].org, sizeof sys->org[i]);
	}
	return 0;
}

void pz_trace_sys_release(struct pz_trace_sys *sys)
{
	if (!sys)
		return;
	pz_free(sys->geom);
	pz_free(sys->frame);
	pz_free(sys->rot);
	pz_free(sys->org);
	pz_free(sys->n_eff);
	memset(sys, 0, sizeof *sys);
}

/* ---- ray paths -------------------------------------------------------------- */

/* The transform from frame a (NULL: global) to surface st->surf's frame. */
static void step_transform(const struct pz_trace_sys *sys, struct pz_path_step *st,
                           const struct pz_frame *a)
{
	static const double id[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
	pz_frame_relative(a, &sys->frame[st->surf], st->rot, st->off);
	st->shift_only = memcmp(st->rot, id, sizeof id) == 0 && st->off[0] == 0.0 && st->off[1] == 0.0;
}

static enum pz_step_kind step_kind(const struct pz_trace_sys *sys, int s, int row_in, int row_out)
{
	const struct pz_surface *sf = &sys->lens->surf[s];
	if (sf->medium.kind == PZ_MEDIUM_MIRROR)
		return PZ_STEP_REFLECT;
	if (sf->type == PZ_SURF_PARAXIAL)
		return PZ_STEP_PARAXIAL;
	size_t nw = (size_t)sys->n_waves;
	for (size_t j = 0; j < nw; j++)
		if (sys->n_eff[(size_t)row_in * nw + j] != sys->n_eff[(size_t)row_out * nw + j])
			return PZ_STEP_REFRACT;
	return PZ_STEP_DUMMY;
}

static int build_path(const struct pz_trace_sys *sys, struct pz_ray_path *path, bool reverse)
{
	memset(path, 0, sizeof *path);
	int n = sys->n_surf;
	path->step = pz_calloc((size_t)n, sizeof *path->step);
	if (!path->step)
		return -1;
	path->reverse = reverse;
	const struct pz_frame *prev = NULL;   /* the global frame */
	for (int k = 1; k < n; k++) {
		int s = reverse ? n - k : k;
		if (sys->lens->surf[s].type == PZ_SURF_COORDBRK)
			continue;
		struct pz_path_step *st = &path->step[path->n++];
		st->surf = s;
		st->row_in = reverse ? s : s - 1;
		st->row_out = reverse ? s - 1 : s;
		st->kind = step_kind(sys, s, st->row_in, st->row_out);
		step_transform(sys, st, prev);
		prev = &sys->frame[s];
	}
	return 0;
}

int pz_ray_path_sequential(const struct pz_trace_sys *sys, struct pz_ray_path *path)
{
	return build_path(sys, path, false);
}

int pz_ray_path_reverse(const struct pz_trace_sys *sys, struct pz_ray_path *path)
{
	return build_path(sys, path, true);
}

/*
** Ghost path (i < j): the forward steps 1..j-1, a reflection at j (the ray stays
** in the medium before j), the backward steps j-1..i+1, a reflection at i (in
** the medium after i), then the forward steps i+1..image. Steps at other
** surfaces keep the kinds of the sequential paths, so a mirror between i and j
** reflects on every pass. Coordinate breaks are skipped as in build_path; the
** frame transforms chain the global frames, so tilts carry over.
*/
static void ghost_step(const struct pz_trace_sys *sys, struct pz_ray_path *path, int s, bool rev,
                       bool reflect, const struct pz_frame **prev)
{
	struct pz_path_step *st = &path->step[path->n++];
	st->surf = s;
	if (reflect) {
		st->row_in = st->row_out = rev ? s : s - 1;
		st->kind = PZ_STEP_REFLECT;
	} else {
		st->row_in = rev ? s : s - 1;
		st->row_out = rev ? s - 1 : s;
		st->kind = step_kind(sys, s, st->row_in, st->row_out);
	}
	step_transform(sys, st, *prev);
	*prev = &sys->frame[s];
}

int pz_ray_path_ghost(const struct pz_trace_sys *sys, int i, int j, struct pz_ray_path *path)
{
	memset(path, 0, sizeof *path);
	int n = sys->n_surf;
	if (i < 1 || j <= i || j >= n - 1 || sys->lens->surf[i].type == PZ_SURF_COORDBRK ||
	    sys->lens->surf[j].type == PZ_SURF_COORDBRK)
		return -1;
	path->step = pz_calloc((size_t)(n + 2 * (j - i)), sizeof *path->step);
	if (!path->step)
		return -1;
	const struct pz_frame *prev = NULL;   /* the global frame */
	for (int s = 1; s <= j; s++)
		if (sys->lens->surf[s].type != PZ_SURF_COORDBRK)
			ghost_step(sys, path, s, false, s == j, &prev);
	for (int s = j - 1; s >= i; s--)
		if (sys->lens->surf[s].type != PZ_SURF_COORDBRK)
			ghost_step(sys, path, s, true, s == i, &prev);
	for (int s = i + 1; s < n; s++)
		if (sys->lens->surf[s].type != PZ_SURF_COORDBRK)
			ghost_step(sys, path, s, false, false, &prev);
	return 0;
}

void pz_ray_path_release(struct pz_ray_path *path)
{
	if (!path)
		return;
	pz_free(path->step);
	memset(path, 0, sizeof *path);
}

/* ---- direction changes ------------------------------------------------------ */

/*
** Vector Snell (Welford sec. 4.4; Heckbert's form): with the normal turned
** along the ray, cos i = d.N, mu = n1/n2, k = 1 - mu^2 (1 - cos^2 i);
** d' = mu d + (sqrt(k) - mu cos i) N; k < 0 is total internal reflection.
*/
bool pz_trace_refract(double d[3], const double nrm[3], double n1, double n2)
{
	double ci = d[0] * nrm[0] + d[1] * nrm[1] + d[2] * nrm[2];
	double sg = ci < 0.0 ? -1.0 : 1.0;
	ci *= sg;
	double mu = n1 / n2;
	double k = 1.0 - mu * mu * (1.0 - ci * ci);
	if (k < 0.0)
		return false;
	double g = (sqrt(k) - mu * ci) * sg;
	d[0] = mu * d[0] + g * nrm[0];
	d[1] = mu * d[1] + g * nrm[1];
	d[2] = mu * d[2] + g * nrm[2];
	return true;
}

/* Mirror: d' = d - 2 (d.N) N. */
void pz_trace_reflect(double d[3], const double nrm[3])
{
	double c2 = 2.0 * (d[0] * nrm[0] + d[1] * nrm[1] + d[2] * nrm[2]);
	d[0] -= c2 * nrm[0];
	d[1] -= c2 * nrm[1];
	d[2] -= c2 * nrm[2];
}

/*
** Ideal thin lens of focal length f on its vertex plane, on the slopes
** (dx/dz, dy/dz) with signed indices (paraxial.h): n_s' u' = n_s u - h / f,
** exact for every ray, so parallel rays meet exactly in the focal plane.
*/
static bool thin_lens(double d[3], double x, double y, double f, double n1, double n2)
{
	if (d[2] == 0.0)
		return false;
	double sg = d[2] > 0.0 ? 1.0 : -1.0;
	double ux = d[0] / d[2], uy = d[1] / d[2];
	double a = sg * n1, b = sg * n2;
	ux = (a * ux - x / f) / b;
	uy = (a * uy - y / f) / b;
	double inv = sg / sqrt(1.0 + ux * ux + uy * uy);
	d[0] = ux * inv;
	d[1] = uy * inv;
	d[2] = inv;
	return true;
}

/* ---- the trace -------------------------------------------------------------- */

/* Rays of one chunk, in registers' reach: traced surface-outer, ray-inner so
 * that the independent rays of a chunk overlap in the pipeline. */
#define CHUNK 64

struct chunk {
	double x[CHUNK], y[CHUNK], z[CHUNK], l[CHUNK], m[CHUNK], n[CHUNK];
	int w[CHUNK];
	unsigned char status[CHUNK];
	bool dead[CHUNK];       /* stopped: coordinates frozen in the frame of step kend */
	int fsurf[CHUNK];
	int kend[CHUNK];
};

/* The aperture test at the hit (hx, hy) of surface s (sf) for ray i: a
 * blocked ray is marked vignetted there (if nothing stopped it before);
 * true when it must stop (the trace does not keep vignetted rays). */
static bool vignetted(const struct pz_surface *sf, int s, const struct pz_trace_opts *o,
                      struct chunk *c, int i, double hx, double hy)
{
	if (sf->aper.kind == PZ_APER_NONE) {
		/* the semi-diameter's test of pz_aperture_blocks, without the call */
		if (!o->clip_semi_diam || !(sf->semi_diam > 0.0) ||
		    !(hx * hx + hy * hy > sf->semi_diam * sf->semi_diam * (1.0 + PZ_APERTURE_SD_SLACK)))
			return false;
	} else if (!pz_aperture_blocks(sf, hx, hy, o->clip_semi_diam)) {
		return false;
	}
	if (c->status[i] == PZ_RAY_OK) {
		c->status[i] = PZ_RAY_VIGNETTED;
		c->fsurf[i] = s;
	}
	return !o->keep_vignetted;
}

/*
** One ray through one step (the general case): change frame, intersect
** (surface.h), test the aperture, change the direction. A ray that stops is
** marked dead at this step with its position and direction before the surface.
*/
static void step_general(const struct pz_trace_sys *sys, const struct pz_path_step *st, int k,
                         const struct pz_trace_opts *o, struct chunk *c, int i)
{
	const struct pz_surface *sf = &sys->lens->surf[st->surf];
	size_t nw = (size_t)sys->n_waves, w = (size_t)c->w[i];
	int s = st->surf;
	double p[3] = { c->x[i], c->y[i], c->z[i] }, d[3] = { c->l[i], c->m[i], c->n[i] };
	/* Into the surface's frame */
	if (st->shift_only) {
		p[2] += st->off[2];
	} else {
		mat_vec(st->rot, p, p);
		p[0] += st->off[0]; p[1] += st->off[1]; p[2] += st->off[2];
		mat_vec(st->rot, d, d);
	}
	int fail = PZ_RAY_OK;
	/* Intersect */
	double t, h[3], nrm[3];
	enum pz_hit hit = pz_surf_intersect(&sys->geom[s], p, d, &t, h, nrm);
	if (hit != PZ_HIT_OK) {
		fail = hit == PZ_HIT_NOCONV ? PZ_RAY_NOCONV : PZ_RAY_MISSED;
		goto stop;
	}
	/* Aperture */
	if (vignetted(sf, s, o, c, i, h[0], h[1])) {
		fail = PZ_RAY_VIGNETTED;
		goto stop;
	}
	p[0] = h[0]; p[1] = h[1]; p[2] = h[2];
	/* Refract, reflect or bend */
	double n1 = sys->n_eff[(size_t)st->row_in * nw + w];
	double n2 = sys->n_eff[(size_t)st->row_out * nw + w];
	bool ok = true;
	switch (st->kind) {
	case PZ_STEP_REFRACT:
		if (n1 != n2)
			ok = pz_trace_refract(d, nrm, n1, n2);
		break;
	case PZ_STEP_REFLECT:
		pz_trace_reflect(d, nrm);
		break;
	case PZ_STEP_PARAXIAL:
		ok = thin_lens(d, p[0], p[1], sys->geom[s].focal, n1, n2);
		break;
	case PZ_STEP_DUMMY:
		break;
	}
	if (!ok) {
		fail = st->kind == PZ_STEP_REFRACT ? PZ_RAY_TIR : PZ_RAY_MISSED;
		goto stop;
	}
stop:
	c->x[i] = p[0]; c->y[i] = p[1]; c->z[i] = p[2];
	c->l[i] = d[0]; c->m[i] = d[1]; c->n[i] = d[2];
	c->kend[i] = k;
	if (fail != PZ_RAY_OK) {
		c->dead[i] = true;
		if (c->status[i] == PZ_RAY_OK) {
			c->status[i] = (unsigned char)fail;
			c->fsurf[i] = s;
		}
	}
}

/*
** The common step, a sphere or plane (c = 0 gives t = -z/n) between two media
** with no tilt: the same formulas as conic_intersect (surface.c) with k = 0 and a unit
** direction (A = c), the normal (-c x, -c y, 1 - c z) already unit on the
** sphere, the aperture test of step_general (pz_aperture_blocks at the hit,
** in the surface's frame) when the surface has one or the semi-diameters
** clip, and Snell with mu = n1/n2 from a table. Rays it cannot settle
** (the far branch) go to step_general.
*/
static void step_sphere(const struct pz_trace_sys *sys, const struct pz_path_step *st, int k,
                        const struct pz_trace_opts *o, struct chunk *ch, int cnt, const double *mu_tab)
{
	double c = sys->geom[st->surf].c, oz = st->off[2];
	bool refr = st->kind == PZ_STEP_REFRACT;
	const struct pz_surface *sf = &sys->lens->surf[st->surf];
	for (int i = 0; i < cnt; i++) {
		if (ch->dead[i])
			continue;
		double x = ch->x[i], y = ch->y[i], z = ch->z[i] + oz;
		double l = ch->l[i], m = ch->m[i], n = ch->n[i];
		double b = c * (x * l + y * m + z * n) - n;
		double cc = c * (x * x + y * y + z * z) - 2.0 * z;
		double disc = b * b - c * cc;
		double den = b + copysign(sqrt(fabs(disc)), b);
		double t = -cc / den;
		double hx = x + t * l, hy = y + t * m, hz = z + t * n;
		double wz = 1.0 - c * hz;
		if (!(disc >= 0.0) || !(wz >= 0.0) || den == 0.0) {
			step_general(sys, st, k, o, ch, i);
			continue;
		}
		ch->x[i] = hx; ch->y[i] = hy; ch->z[i] = hz;
		ch->kend[i] = k;
		if (vignetted(sf, st->surf, o, ch, i, hx, hy)) {
			ch->dead[i] = true;
			continue;
		}
		if (!refr)
			continue;
		double nx = -c * hx, ny = -c * hy, nz = wz;
		double ci = l * nx + m * ny + n * nz;
		double sg = ci < 0.0 ? -1.0 : 1.0;
		ci *= sg;
		double mu = mu_tab[ch->w[i]];
		double q = 1.0 - mu * mu * (1.0 - ci * ci);
		if (q < 0.0) {
			/* total internal reflection: the ray stops on the surface */
			ch->dead[i] = true;
			if (ch->status[i] == PZ_RAY_OK) {
				ch->status[i] = PZ_RAY_TIR;
				ch->fsurf[i] = st->surf;
			}
			continue;
		}
		double g = (sqrt(q) - mu * ci) * sg;
		ch->l[i] = mu * l + g * nx;
		ch->m[i] = mu * m + g * ny;
		ch->n[i] = mu * n + g * nz;
	}
}

/* Whether step st takes step_sphere: a sphere or plane, only shifted, refracting or dummy. */
static bool fast_step(const struct pz_trace_sys *sys, const struct pz_path_step *st)
{
	const struct pz_surf_geom *g = &sys->geom[st->surf];
	return st->shift_only && g->type == PZ_SURF_STANDARD && g->k == 0.0 &&
	       (st->kind == PZ_STEP_REFRACT || st->kind == PZ_STEP_DUMMY);
}

/* Trace rays [lo, hi) of b, CHUNK at a time. */
static void trace_range(const struct pz_trace_sys *sys, const struct pz_ray_path *path,
                        const struct pz_trace_opts *o, struct pz_ray_batch *b, size_t lo, size_t hi)
{
	struct chunk ch;
	size_t nw = (size_t)sys->n_waves;
	/* n1 / n2 of each fast step at the wavelengths the rays carry (w0 .. w1:
	 * one for a single photon through the camera), once for all the chunks */
	size_t w0 = nw, w1 = 0;
	for (size_t r = lo; r < hi; r++) {
		w0 = (size_t)b->wave[r] < w0 ? (size_t)b->wave[r] : w0;
		w1 = (size_t)b->wave[r] > w1 ? (size_t)b->wave[r] : w1;
	}
	double *mu = pz_malloc((size_t)path->n * nw * sizeof *mu);   /* NULL: the general way */
	for (int k = 0; mu && k < path->n; k++) {
		const struct pz_path_step *st = &path->step[k];
		if (fast_step(sys, st))
			for (size_t j = w0; j <= w1 && j < nw; j++)
				mu[(size_t)k * nw + j] = sys->n_eff[(size_t)st->row_in * nw + j] /
				                         sys->n_eff[(size_t)st->row_out * nw + j];
	}
	for (size_t base = lo; base < hi; base += CHUNK) {
		int cnt = (int)(hi - base < CHUNK ? hi - base : CHUNK);
		for (int i = 0; i < cnt; i++) {
			size_t r = base + (size_t)i;
			ch.x[i] = b->x[r]; ch.y[i] = b->y[r]; ch.z[i] = b->z[r];
			ch.l[i] = b->l[r]; ch.m[i] = b->m[r]; ch.n[i] = b->n[r];
			ch.w[i] = b->wave[r];
			ch.status[i] = PZ_RAY_OK;
			ch.dead[i] = false;
			ch.fsurf[i] = -1;
			ch.kend[i] = -1;
		}
		for (int k = 0; k < path->n; k++) {
			const struct pz_path_step *st = &path->step[k];
			if (mu && fast_step(sys, st)) {
				step_sphere(sys, st, k, o, &ch, cnt, mu + (size_t)k * nw);
			} else {
				for (int i = 0; i < cnt; i++)
					if (!ch.dead[i])
						step_general(sys, st, k, o, &ch, i);
			}
		}
		/* Write back: global coordinates from the frame each ray ended in */
		for (int i = 0; i < cnt; i++) {
			size_t r = base + (size_t)i;
			double p[3] = { ch.x[i], ch.y[i], ch.z[i] }, d[3] = { ch.l[i], ch.m[i], ch.n[i] };
			int k = ch.kend[i];
			bool to_global = !(o->local_out && !ch.dead[i]);
			if (k < 0 && ch.dead[i])
				to_global = false;       /* stopped before any frame change: still global */
			if (k >= 0 && to_global) {
				int s = path->step[k].surf;
				pz_frame_point_to_global(&sys->frame[s], p, p);
				pz_frame_dir_to_global(&sys->frame[s], d, d);
			}
			b->x[r] = p[0]; b->y[r] = p[1]; b->z[r] = p[2];
			b->l[r] = d[0]; b->m[r] = d[1]; b->n[r] = d[2];
			b->status[r] = ch.status[i];
			b->surf[r] = ch.fsurf[i];
		}
	}
	pz_free(mu);
}

struct job {
	const struct pz_trace_sys *sys;
	const struct pz_ray_path *path;
	const struct pz_trace_opts *opts;
	struct pz_ray_batch *b;
	size_t lo, hi;
};

static void *run_job(void *arg)
{
	struct job *j = arg;
	trace_range(j->sys, j->path, j->opts, j->b, j->lo, j->hi);
	return NULL;
}

#define MAX_THREADS 256

/*
** Split the batch into n_threads contiguous parts; the calling thread takes
** the first. A thread that cannot be started is run inline: the result is the
** same, only slower.
*/
int pz_trace_run(const struct pz_trace_sys *sys, const struct pz_ray_path *path,
                 const struct pz_trace_opts *opts, struct pz_ray_batch *b)
{
	if (!sys || !path || !b || !sys->geom)
		return -1;
	struct pz_trace_opts def = { 1, false, false, false };
	if (!opts)
		opts = &def;
	for (size_t i = 0; i < b->count; i++)
		if (b->wave[i] < 0 || b->wave[i] >= sys->n_waves)
			return -1;
	int nt = opts->n_threads < 1 ? 1 : opts->n_threads > MAX_THREADS ? MAX_THREADS : opts->n_threads;
	if ((size_t)nt > b->count)
		nt = b->count ? (int)b->count : 1;
	struct job jobs[MAX_THREADS];
	pthread_t tid[MAX_THREADS];
	bool started[MAX_THREADS];
	for (int t = 0; t < nt; t++) {
		jobs[t] = (struct job){ sys, path, opts, b, b->count * (size_t)t / (size_t)nt,
		                        b->count * (size_t)(t + 1) / (size_t)nt };
		started[t] = false;
	}
	for (int t = 1; t < nt; t++)
		started[t] = pthread_create(&tid[t], NULL, run_job, &jobs[t]) == 0;
	run_job(&jobs[0]);
	for (int t = 1; t < nt; t++) {
		if (started[t])
			pthread_join(tid[t], NULL);
		else
			run_job(&jobs[t]);
	}
	return 0;
}

/* ---- field and pupil to ray ------------------------------------------------- */

int pz_trace_aim_init(struct pz_trace_aim *aim, const struct pz_lens *lens,
                      const struct pz_paraxial *par, struct pz_diag_list *dl)
{
	memset(aim, 0, sizeof *aim);
	if (lens->field_type != PZ_FIELD_ANGLE && lens->field_type != PZ_FIELD_OBJECT_HEIGHT) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, lens->source ? lens->source : "<memory>", 0, 0,
		            "ray aiming: field type %d is not supported", (int)lens->field_type);
		return -1;
	}
	aim->infinite = par->infinite;
	aim->field_type = lens->field_type;
	for (int i = 0; i < lens->n_fields; i++)
		aim->max_field = fmax(aim->max_field, hypot(lens->fields[i].x, lens->fields[i].y));
	aim->epd = par->epd;
	aim->epl = par->epl;
	aim->obj_z = aim->infinite ? 0.0 : -lens->surf[0].thickness;
	if (aim->infinite && aim->field_type != PZ_FIELD_ANGLE) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, lens->source ? lens->source : "<memory>", 0, 0,
		            "ray aiming: object height field with the object at infinity");
		return -1;
	}
	return 0;
}

/*
** The ray through the pupil point E = (px EPD/2, py EPD/2, EPL) (global).
** Infinite object: direction (tan thx, tan thy, 1) normalised, started where
** it crosses z = 0. Finite: from the object point to E.
*/
void pz_trace_aim_ray(const struct pz_trace_aim *aim, double hx, double hy, double px, double py,
                      double pos[3], double dir[3])
{
	double e[3] = { 0.5 * px * aim->epd, 0.5 * py * aim->epd, aim->epl };
	double deg = M_PI / 180.0;
	if (aim->infinite) {
		double tx = tan(hx * aim->max_field * deg), ty = tan(hy * aim->max_field * deg);
		double inv = 1.0 / sqrt(tx * tx + ty * ty + 1.0);
		dir[0] = tx * inv; dir[1] = ty * inv; dir[2] = inv;
		pos[0] = e[0] - e[2] * tx;
		pos[1] = e[1] - e[2] * ty;
		pos[2] = 0.0;
		return;
	}
	double ox, oy;
	if (aim->field_type == PZ_FIELD_ANGLE) {
		double dz = e[2] - aim->obj_z;
		ox = -dz * tan(hx * aim->max_field * deg);
		oy = -dz * tan(hy * aim->max_field * deg);
	} else {
		ox = hx * aim->max_field;
		oy = hy * aim->max_field;
	}
	pos[0] = ox; pos[1] = oy; pos[2] = aim->obj_z;
	double v[3] = { e[0] - ox, e[1] - oy, e[2] - aim->obj_z };
	double inv = 1.0 / sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
	dir[0] = v[0] * inv; dir[1] = v[1] * inv; dir[2] = v[2] * inv;
}
