/*
** The image render (render.h).
*/
#include "render.h"

#include <math.h>
#include <pthread.h>
#include <string.h>
#include <time.h>

#include "../core/alloc.h"
#include "../core/clock.h"
#include "../core/rng.h"
#include "../core/spectrum.h"
#include "../core/vec.h"
#include "path_qmc.h"

static const char *const layer_names[PZ_RENDER_LAYERS] = { "direct", "ghost", "scatter", "sum" };

const char *pz_render_layer_name(int layer)
{
	return layer >= 0 && layer < PZ_RENDER_LAYERS ? layer_names[layer] : "?";
}

void pz_render_opts_default(struct pz_render_opts *o)
{
	memset(o, 0, sizeof *o);
	o->spp = 16;
	o->seed = 1;
	o->threads = 1;
	o->lt_photons = 4096;
	o->lt_chunks_per_spp = 4.0;
	o->flux_photons = 256;
	o->sampling = PZ_SAMPLE_PUPIL;
}

#define NL PZ_LAYER__COUNT   /* the three path layers; the sum is derived */
#define TILE_ROWS 4
/* camera rays a batch of a tile's pixels (run_tile) */
#define BATCH_RAYS 2048

/* Per-pixel accumulators. */
struct acc {
	double s1[NL][3];        /* backward: sum of X, Y, Z per layer */
	double s2[NL + 1];       /* backward: sum of Y^2 per layer, and of the sum's */
	double f1[NL][3];        /* light tracing: sum over chunks of the chunk estimates */
	double f2[NL + 1];
	uint64_t n;              /* backward samples */
};

struct chunk_out {
	struct pz_lt_splats splats;
	struct pz_flux flux;
	struct pz_path_stats st;
	int photons;
	int failed;
};

struct ctx {
	const struct pz_world *w;
	const struct pz_render_opts *o;
	struct pz_camera cam;        /* a copy with the sampling mode of o */
	struct pz_world wv;          /* the world with that camera (shallow copy) */
	struct acc *acc;
	int nx, ny, n_tiles;
	/* the pass being run */
	uint64_t s0, ns;             /* samples [s0, s0 + ns) */
	uint64_t c0;                 /* first light chunk id */
	int n_chunks;
	struct chunk_out *chunks;
	struct pz_path_stats *tile_st;
	atomic_int next, done;
	atomic_int stop;
	int n_jobs;
	bool photometric;
	int failed;
};

/* Van der Corput radical inverse of s in base b. */
static double radical_inverse(unsigned b, uint64_t s)
{
	double inv = 1.0 / b, f = inv, r = 0.0;
	while (s > 0) {
		r += (double)(s % b) * f;
		s /= b;
		f *= inv;
	}
	return r;
}

/* The Halton dimensions of a camera sample (pixel x, y, pupil u, v,
 * wavelength), their bases, and the pixel's Cranley-Patterson rotations. */
enum { HALTON_DIMS = 5 };
static const unsigned halton_base[HALTON_DIMS] = { 2, 3, 5, 7, 11 };

static void halton_shifts(const struct ctx *c, uint64_t pix, double shift[HALTON_DIMS])
{
	for (int k = 0; k < HALTON_DIMS; k++)
		shift[k] = pz_rng_uniform(c->o->seed, 0x5a5a000000000000ull | pix, (uint64_t)k);
}

/* Halton dimension dim of sample s, rotated by the pixel's shift. */
static double halton(const double shift[HALTON_DIMS], int dim, uint64_t s)
{
	double r = radical_inverse(halton_base[dim], s) + shift[dim];
	return r >= 1.0 ? r - 1.0 : r;
}

/* Colour weights of wavelength wave: X, Y, Z per unit spectral irradiance. */
static void colour_weights(bool photometric, double wave, double inv_pdf, double cw[3])
{
	double xyz[3];
	pz_cie_xyz(wave, xyz);
	if (photometric) {
		for (int k = 0; k < 3; k++)
			cw[k] = PZ_KM * xyz[k] * inv_pdf;
	} else {
		double y = xyz[1] > 0.0 ? xyz[1] : 1.0;
		cw[0] = xyz[0] / y * inv_pdf;
		cw[1] = inv_pdf;
		cw[2] = xyz[2] / y * inv_pdf;
		if (!(xyz[1] > 0.0))
			cw[0] = cw[2] = 0.0;
	}
}

static int wave_node(const struct pz_world *w, double wave)
{
	int n = w->cam.n_waves;
	if (n <= 1)
		return 0;
	int j = (int)floor((wave - w->wave_lo) / (w->wave_hi - w->wave_lo) * n);
	return j < 0 ? 0 : j >= n ? n - 1 : j;
}

/* The solid-angle pdf with which a DEVICE camera ray from the sensor point p
 * (world) leaves along wi (world): the rear opening's disc (radius
 * housing_r at rear_z, device frame) sampled uniformly, so t^2 / (cos area)
 * where the ray crosses it, 0 elsewhere (pz_camera_ray: weight = cos / pdf). */
static double sensor_ray_pdf(const struct pz_world *w, const double p[3], const double wi[3])
{
	const struct pz_camera *cam = &w->cam;
	double pd[3], dd[3];
	pz_world_to_device(w, p, wi, pd, dd);
	double R = cam->housing_r, area = M_PI * R * R;
	if (!(dd[2] < 0.0) || !(area > 0.0))
		return 0.0;
	double t = (cam->rear_z - pd[2]) / dd[2];
	if (!(t > 0.0))
		return 0.0;
	double x = pd[0] + t * dd[0], y = pd[1] + t * dd[1];
	return x * x + y * y <= R * R ? t * t / (-dd[2] * area) : 0.0;
}

/*
** Next-event estimation from the sensor point p (world) of a DEVICE sample
** to an area light at wave: the light a bare sensor sees around the lens,
** unobstructed (no device event: the direct layer), weighted by the power
** heuristic against the camera ray that reaches it (pz_path_trace_camera).
** Without it a small lamp beside the lens is found only by the rare camera
** ray aimed at it, each such find a firefly (the double Gauss with a 2 cm
** bulb at 5 m, 16 deg: 3 pixels of 2e5 lx in 8 samples a pixel). Delta
** lights are not sampled (the light tracer's, lighttrace.h). Spectral
** irradiance, W m^-2 um^-1.
*/
static double sensor_nee(const struct pz_world *w, const double p[3], double wave,
                         struct pz_path_rng *rng, struct pz_path_stats *st)
{
	if (w->n_light == 0)
		return 0.0;
	double ps;
	int l = pz_world_pick_light(w, pz_path_rand(rng), &ps);
	double u[2] = { pz_path_rand(rng), pz_path_rand(rng) };
	struct pz_light_li s;
	if (l < 0 || pz_light_sample_li(&w->light[l], p, wave, u, &s) != 0 || !(s.li > 0.0) ||
	    s.delta || !(s.pdf > 0.0))
		return 0.0;
	double cs = -pz_dot3(s.wi, w->sensor_normal);   /* the sensor faces -normal, the lens */
	if (!(cs > 0.0))
		return 0.0;
	struct pz_ns_from fr = PZ_NS_FROM_NONE;
	fr.face = w->sensor_face;
	fr.side = pz_dot3(s.wi, w->sensor_normal) > 0.0 ? PZ_NS_FRONT : PZ_NS_BACK;
	st->nee++;
	if (!pz_path_visible(w, p, s.wi, s.dist_mm, &fr))
		return 0.0;
	double pl = ps * s.pdf, pc = sensor_ray_pdf(w, p, s.wi);
	double g = s.li * cs / pl * (pl * pl / (pl * pl + pc * pc));
	if (w->fill_medium >= 0)
		g *= pz_pmedium_transmittance(&w->media[w->fill_medium], wave, s.dist_mm);
	return g;
}

/* Wavelengths a sample carries (render.wavelengths, 1 .. PZ_PATH_MAXW). */
static int sample_waves(const struct pz_world *w)
{
	return w->hero_waves < 1 ? 1 : w->hero_waves > PZ_PATH_MAXW ? PZ_PATH_MAXW : w->hero_waves;
}

/* A tile's buffers for one batch of its pixels (run_tile). */
struct tile_buf {
	double *x, *y, (*u)[2], *wave, *ipdf;
	int *node;
	struct pz_cam_ray *r;
	struct pz_ray_batch b;
};

/*
** The samples of the pass for pixels p0 .. p1 - 1 of the band of rows from
** j0. A sample carries nw wavelengths (stratified over the spectrum,
** pz_spectrum_sample_waves): the ideal lens does not disperse, so one camera
** ray and one path evaluate the lights at all of them (hero wavelengths);
** through a real lens each wavelength has its own camera ray and path, and
** they cost as much as nw samples, so each is one: its own sensor point,
** pupil sample and first scene vertex, the nr paths of sample s taking the
** indices s nr .. s nr + nr - 1 of the pixel's sequences (with the same
** sensor point and pupil sample for all, the room's direct image had twice
** the variance).
*/
static int run_pixels(struct ctx *c, struct tile_buf *tb, int j0, size_t p0, size_t p1,
                      struct pz_path_stats *st)
{
	const struct pz_world *w = &c->wv;
	int nw = sample_waves(w);
	bool disp = w->model != PZ_MODEL_IDEAL;
	int nr = disp ? nw : 1;                  /* camera rays per sample */
	double *x = tb->x, *y = tb->y, (*u)[2] = tb->u, *wave = tb->wave, *ipdf = tb->ipdf;
	int *node = tb->node;
	struct pz_cam_ray *r = tb->r;
	/* Sample generation: pixel position, pupil, wavelengths */
	size_t k = 0;
	for (size_t p = p0; p < p1; p++) {
		int j = j0 + (int)(p / (size_t)c->nx), i = (int)(p % (size_t)c->nx);
		uint64_t pix = (uint64_t)j * (uint64_t)c->nx + (uint64_t)i;
		double sh[HALTON_DIMS];
		halton_shifts(c, pix, sh);
		for (uint64_t s = c->s0; s < c->s0 + c->ns; s++, k++) {
			double *wk = wave + k * (size_t)nw, *pk = ipdf + k * (size_t)nw;
			pz_spectrum_sample_waves(halton(sh, 4, s), nw, wk, pk);
			for (int q = 0; q < nw; q++)
				pk[q] = pk[q] > 0.0 ? 1.0 / pk[q] : 0.0;
			for (int q = 0; q < nr; q++) {
				/* each camera ray its own sensor point and pupil sample,
				 * index s nr + q of the pixel's sequence */
				uint64_t sq = s * (uint64_t)nr + (uint64_t)q;
				double px, py;
				pz_sensor_point(&w->sensor, i, j, halton(sh, 0, sq), halton(sh, 1, sq), &px, &py);
				double u0 = halton(sh, 2, sq), u1 = halton(sh, 3, sq);
				size_t kq = k * (size_t)nr + (size_t)q;
				x[kq] = px;
				y[kq] = py;
				u[kq][0] = u0;
				u[kq][1] = u1;
				node[kq] = wave_node(w, wk[q]);
			}
		}
	}
	if (pz_camera_rays(&w->cam, k * (size_t)nr, x, y, (const double (*)[2])u, node, r, &tb->b))
		return -1;
	/* Trace and accumulate, each pixel's samples in order */
	k = 0;
	for (size_t p = p0; p < p1; p++) {
		int j = j0 + (int)(p / (size_t)c->nx), i = (int)(p % (size_t)c->nx);
		uint64_t pix = (uint64_t)j * (uint64_t)c->nx + (uint64_t)i;
		struct acc *A = &c->acc[pix];
		struct pz_path_qmc qmc;
		pz_path_qmc_pixel(&qmc, c->o->seed, pix);
		qmc.light_only = c->o->first_vertex_random;
		for (uint64_t s = c->s0; s < c->s0 + c->ns; s++, k++) {
			double e[NL * PZ_PATH_MAXW] = { 0 };
			const double *wk = wave + k * (size_t)nw, *pk = ipdf + k * (size_t)nw;
			struct pz_path_rng rng = { .seed = c->o->seed, .stream = (pix << 32) | (s & 0xffffffffu) };
			bool from_sensor = w->model == PZ_MODEL_DEVICE && w->sensor_object >= 0;
			for (int q = 0; q < nr; q++) {
				/* through a real lens each wavelength's path is a scene
				 * sample of its own: its first vertex takes the next index
				 * of the pixel's sequence (the nr paths of sample s are
				 * indices s nr .. s nr + nr - 1), so the lamps, light points
				 * and directions are stratified over all its paths rather
				 * than repeated per wavelength */
				qmc.index = (uint32_t)(s * (uint64_t)nr + (uint64_t)q);
				const struct pz_cam_ray *rq = &r[k * (size_t)nr + (size_t)q];
				if (from_sensor) {
					/* the sensor point's own next-event estimate, whatever
					 * the camera ray */
					size_t kq = k * (size_t)nr + (size_t)q;
					const double sp[3] = { x[kq], y[kq], w->cam.sensor_z }, z[3] = { 0, 0, 1 };
					double ps[3], zs[3];
					pz_world_to_world(w, sp, z, ps, zs);
					e[PZ_LAYER_DIRECT * nw + q] += sensor_nee(w, ps, wk[q], &rng, st);
				}
				if (!(rq->weight > 0.0))
					continue;
				double o[3], d[3], eq[NL * PZ_PATH_MAXW] = { 0 };
				pz_world_to_world(w, rq->o, rq->d, o, d);
				if (!disp) {
					pz_path_trace_camera(w, o, d, rq->weight, 0.0, &qmc, wk, nw, &rng, e, st);
					continue;
				}
				/* from the sensor: the camera ray's pdf for the MIS weights */
				double cam_pdf = from_sensor ? fabs(rq->d[2]) / rq->weight : 0.0;
				pz_path_trace_camera(w, o, d, rq->weight, cam_pdf, &qmc, wk + q, 1, &rng, eq, st);
				for (int l = 0; l < NL; l++)
					e[l * nw + q] += eq[l];
			}
			double ysum = 0.0, col[NL][3] = { { 0 } };
			for (int q = 0; q < nw; q++) {
				double cw[3];
				colour_weights(c->photometric, wk[q], pk[q] / nw, cw);
				for (int l = 0; l < NL; l++)
					for (int mm = 0; mm < 3; mm++)
						col[l][mm] += e[l * nw + q] * cw[mm];
			}
			for (int l = 0; l < NL; l++) {
				for (int q = 0; q < 3; q++)
					A->s1[l][q] += col[l][q];
				A->s2[l] += col[l][1] * col[l][1];
				ysum += col[l][1];
			}
			A->s2[NL] += ysum * ysum;
			A->n++;
		}
	}
	return 0;
}

/*
** One band of rows for the samples of the pass, in batches of at most
** BATCH_RAYS camera rays (one pixel at least): a batch's arrays stay in the
** cache and are allocated once per tile (the whole band's, megabytes at 32
** samples a pixel, were fresh pages every pass and a trip through memory
** between the camera and the paths).
*/
static void run_tile(struct ctx *c, int tile)
{
	const struct pz_world *w = &c->wv;
	int j0 = tile * TILE_ROWS, j1 = j0 + TILE_ROWS < c->ny ? j0 + TILE_ROWS : c->ny;
	int nw = sample_waves(w);
	int nr = w->model != PZ_MODEL_IDEAL ? nw : 1;
	size_t tile_pix = (size_t)(j1 - j0) * (size_t)c->nx, per_pix = (size_t)c->ns * (size_t)nr;
	size_t bpix = per_pix < BATCH_RAYS ? BATCH_RAYS / per_pix : 1;
	if (bpix > tile_pix)
		bpix = tile_pix;
	size_t n = bpix * c->ns, m = n * (size_t)nr;
	struct tile_buf tb = { .x = pz_malloc(m * sizeof *tb.x), .y = pz_malloc(m * sizeof *tb.y),
	                       .u = pz_malloc(m * sizeof *tb.u),
	                       .wave = pz_malloc(n * (size_t)nw * sizeof *tb.wave),
	                       .ipdf = pz_malloc(n * (size_t)nw * sizeof *tb.ipdf),
	                       .node = pz_malloc(m * sizeof *tb.node),
	                       .r = pz_malloc(m * sizeof *tb.r) };
	if (!tb.x || !tb.y || !tb.u || !tb.wave || !tb.ipdf || !tb.node || !tb.r)
		c->failed = 1;
	/* the counts on the stack, then into the tile's slot: the slots of two
	 * threads' tiles share a cache line, and every segment counts */
	struct pz_path_stats st = c->tile_st[tile];
	for (size_t p0 = 0; p0 < tile_pix && !c->failed; p0 += bpix)
		if (run_pixels(c, &tb, j0, p0, p0 + bpix < tile_pix ? p0 + bpix : tile_pix, &st))
			c->failed = 1;
	c->tile_st[tile] = st;
	pz_free(tb.x); pz_free(tb.y); pz_free(tb.u); pz_free(tb.wave); pz_free(tb.ipdf);
	pz_free(tb.node); pz_free(tb.r);
	pz_ray_batch_release(&tb.b);
}

/* One light chunk: image photons and flux photons. */
static void run_chunk(struct ctx *c, int idx)
{
	const struct pz_world *w = &c->wv;
	struct chunk_out *co = &c->chunks[idx];
	uint64_t id = c->c0 + (uint64_t)idx;
	double rot = pz_rng_uniform(c->o->seed, 0x6b6b000000000000ull | id, 0);
	co->photons = pz_lt_needed(w) ? c->o->lt_photons : 0;
	for (int p = 0; p < co->photons; p++) {
		double uw = radical_inverse(2, (uint64_t)p) + rot, pdf;
		double wave = pz_spectrum_sample_wave(uw >= 1.0 ? uw - 1.0 : uw, &pdf);
		struct pz_path_rng rng = { .seed = c->o->seed,
		                           .stream = (1ull << 63) | (id << 24) | (uint64_t)p };
		if (pz_lt_image_photon(w, wave, pdf > 0.0 ? 1.0 / pdf : 0.0, &rng, &co->splats, &co->st))
			co->failed = 1;
	}
	if (w->n_light == 0)
		return;
	for (int p = 0; p < c->o->flux_photons; p++) {
		double uw = radical_inverse(3, (uint64_t)p) + rot, pdf;
		double wave = pz_spectrum_sample_wave(uw >= 1.0 ? uw - 1.0 : uw, &pdf);
		if (!(pdf > 0.0))
			continue;
		double unit;
		if (c->photometric)
			unit = PZ_KM * pz_cie_y(wave) / pdf;
		else
			unit = 1.0 / pdf;
		struct pz_path_rng rng = { .seed = c->o->seed,
		                           .stream = (3ull << 62) | (id << 24) | (uint64_t)p };
		pz_lt_flux_photon(w, wave, unit, &rng, &co->flux, &co->st);
	}
}

static void *worker(void *arg)
{
	struct ctx *c = arg;
	for (;;) {
		if (atomic_load(&c->stop))
			break;
		int j = atomic_fetch_add(&c->next, 1);
		if (j >= c->n_jobs)
			break;
		if (j < c->n_tiles)
			run_tile(c, j);
		else
			run_chunk(c, j - c->n_tiles);
		atomic_fetch_add(&c->done, 1);
	}
	return NULL;
}

static void add_stats(struct pz_path_stats *a, const struct pz_path_stats *b)
{
	a->segments += b->segments;
	a->nee += b->nee;
	a->splits += b->splits;
}

static void sleep_s(double s)
{
	struct timespec ts = { (time_t)s, (long)((s - floor(s)) * 1e9) };
	nanosleep(&ts, NULL);
}

int pz_render(const struct pz_world *w, const struct pz_render_opts *o, struct pz_render_result *r,
              struct pz_diag_list *dl)
{
	memset(r, 0, sizeof *r);
	struct ctx c;
	memset(&c, 0, sizeof c);
	c.w = w;
	c.o = o;
	c.wv = *w;
	/* the device integrates over its whole rear opening (docs/paper.md,
	 * model 3): light from mounts and housing arrives from outside the pupil;
	 * REAR_SURFACE narrows it to the rear surface (the benchmark baseline) */
	c.wv.cam.sampling = w->model != PZ_MODEL_DEVICE ? o->sampling
	                    : o->sampling == PZ_SAMPLE_REAR_SURFACE ? PZ_SAMPLE_REAR_SURFACE
	                                                            : PZ_SAMPLE_REAR;
	/* the effects the world cannot produce are skipped (world.h), unless asked */
	if (o->all_effects)
		c.wv.fx.ghosts = c.wv.fx.split = true;
	c.nx = w->sensor.nx;
	c.ny = w->sensor.ny;
	c.photometric = w->quantity == PZ_ILLUMINANCE;
	c.n_tiles = (c.ny + TILE_ROWS - 1) / TILE_ROWS;
	size_t np = (size_t)c.nx * (size_t)c.ny;
	r->nx = c.nx;
	r->ny = c.ny;
	r->photometric = c.photometric;
	c.acc = pz_calloc(np, sizeof *c.acc);
	c.tile_st = pz_calloc((size_t)c.n_tiles, sizeof *c.tile_st);
	double *scratch = pz_calloc(np * NL * 3, sizeof *scratch);
	unsigned char *touched = pz_calloc(np, 1);
	size_t *tlist = pz_malloc(np * sizeof *tlist);
	for (int l = 0; l < PZ_RENDER_LAYERS; l++) {
		r->xyz[l] = pz_calloc(np * 3, sizeof(double));
		r->err[l] = pz_calloc(np, sizeof(double));
	}
	bool mem = c.acc && c.tile_st && scratch && touched && tlist;
	for (int l = 0; l < PZ_RENDER_LAYERS; l++)
		mem = mem && r->xyz[l] && r->err[l];
	if (!mem) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, "<render>", 0, 0, "no memory for a %dx%d image",
		            c.nx, c.ny);
		pz_free(c.acc); pz_free(c.tile_st); pz_free(scratch); pz_free(touched); pz_free(tlist);
		pz_render_result_release(r);
		return PZ_ERR_NOMEM;
	}
	int nt = o->threads < 1 ? 1 : o->threads > 256 ? 256 : o->threads;
	double t0 = pz_now_s(), last_pass_per_spp = 0.0;
	uint64_t s_done = 0, chunks_total = 0;
	/* chunk ids (random streams) issued: every chunk that ran, with image
	 * photons or not, so that flux photons never repeat a stream; equal to
	 * chunks_total whenever the light tracer has image photons to trace */
	uint64_t chunk_ids = 0;
	uint64_t spp = o->spp > 0 ? o->spp : 1;
	struct pz_flux flux = { 0 };
	int status = PZ_OK;
	for (int pass = 0; s_done < spp; pass++) {
		/* passes of 1, 1, 2, 4, ... samples, up to a million paths or 8 per pixel */
		uint64_t cap = (uint64_t)(1e6 / (double)np);
		if (cap < 8)
			cap = 8;
		uint64_t ns = pass < 2 ? 1 : (1ull << (pass - 1 < 40 ? pass - 1 : 40));
		if (ns > cap)
			ns = cap;
		if (ns > spp - s_done)
			ns = spp - s_done;
		double elapsed = pz_now_s() - t0;
		if (o->time_s > 0.0 && pass > 0 && elapsed + last_pass_per_spp * (double)ns > o->time_s) {
			/* a smaller pass may still fit */
			while (ns > 1 && elapsed + last_pass_per_spp * (double)ns > o->time_s)
				ns /= 2;
			if (elapsed + last_pass_per_spp * (double)ns > o->time_s) {
				r->out_of_time = true;
				break;
			}
		}
		if (o->cancel && atomic_load(o->cancel)) {
			r->cancelled = true;
			break;
		}
		/* Jobs of this pass */
		double mp = (double)np / 1e6;
		int n_chunks = (int)ceil(o->lt_chunks_per_spp * (double)ns * mp);
		/* the light tracer's error is the spread of the chunk estimates:
		 * with C chunks its z-score is a Student t of C - 1 degrees of
		 * freedom, so C must not be small (2 chunks, a Cauchy z, gave a
		 * tenth of the error as often as not) */
		if (n_chunks < PZ_RENDER_MIN_CHUNKS)
			n_chunks = PZ_RENDER_MIN_CHUNKS;
		if (!pz_lt_needed(&c.wv) && w->n_light == 0)
			n_chunks = 0;
		c.s0 = s_done;
		c.ns = ns;
		c.c0 = chunk_ids;
		c.n_chunks = n_chunks;
		c.chunks = pz_calloc(n_chunks > 0 ? (size_t)n_chunks : 1, sizeof *c.chunks);
		if (!c.chunks) {
			status = PZ_ERR_NOMEM;
			break;
		}
		c.n_jobs = c.n_tiles + n_chunks;
		atomic_store(&c.next, 0);
		atomic_store(&c.done, 0);
		atomic_store(&c.stop, 0);
		double tp = pz_now_s();
		pthread_t tid[256];
		int started = 0;
		for (int t = 0; t < nt; t++)
			if (pthread_create(&tid[started], NULL, worker, &c) == 0)
				started++;
		if (started == 0)
			worker(&c);
		/* Wait, reporting progress, watching the budget and Ctrl-C */
		while (atomic_load(&c.done) < c.n_jobs && started > 0) {
			sleep_s(0.005);
			double el = pz_now_s() - t0;
			if ((o->cancel && atomic_load(o->cancel)) || (o->time_s > 0.0 && el > o->time_s * 1.02)) {
				atomic_store(&c.stop, 1);
				break;
			}
			if (o->progress) {
				double f = ((double)s_done + (double)ns * atomic_load(&c.done) / c.n_jobs) /
				           (double)spp;
				if (o->time_s > 0.0 && el / o->time_s > f)
					f = el / o->time_s;
				double left = f > 0.0 ? el * (1.0 - f) / f : (double)NAN;
				o->progress(o->progress_ud, f, el, left);
			}
		}
		for (int t = 0; t < started; t++)
			pthread_join(tid[t], NULL);
		bool complete = atomic_load(&c.done) == c.n_jobs;
		/* Reduce the light chunks in chunk order (those that ran) */
		for (int k = 0; k < n_chunks; k++) {
			struct chunk_out *co = &c.chunks[k];
			if (co->failed)
				status = PZ_ERR_NOMEM;
			add_stats(&r->stats, &co->st);
			/* a chunk that did not run (cancelled pass) is empty: it adds nothing */
			pz_flux_add(&flux, &co->flux);
			if (co->photons == 0 && co->flux.photons == 0) {
				pz_lt_splats_release(&co->splats);
				continue;
			}
			size_t nt2 = 0;
			r->lt_splats += co->splats.n;
			double inv_m = co->photons > 0 ? 1.0 / co->photons : 0.0;
			for (size_t q = 0; q < co->splats.n; q++) {
				const struct pz_lt_splat *sp = &co->splats.v[q];
				double cw[3];
				colour_weights(c.photometric, sp->wave_um, sp->wpdf, cw);
				double *sc = scratch + ((size_t)sp->pix * NL + (size_t)sp->layer) * 3;
				for (int m = 0; m < 3; m++)
					sc[m] += sp->e * cw[m] * inv_m;
				if (!touched[sp->pix]) {
					touched[sp->pix] = 1;
					tlist[nt2++] = (size_t)sp->pix;
				}
			}
			for (size_t q = 0; q < nt2; q++) {
				size_t p = tlist[q];
				struct acc *A = &c.acc[p];
				double ys = 0.0;
				for (int l = 0; l < NL; l++) {
					double *sc = scratch + (p * NL + (size_t)l) * 3;
					for (int m = 0; m < 3; m++)
						A->f1[l][m] += sc[m];
					A->f2[l] += sc[1] * sc[1];
					ys += sc[1];
					sc[0] = sc[1] = sc[2] = 0.0;
				}
				A->f2[NL] += ys * ys;
				touched[p] = 0;
			}
			pz_lt_splats_release(&co->splats);
			if (co->photons > 0)
				chunks_total++;
			chunk_ids++;
		}
		pz_free(c.chunks);
		c.chunks = NULL;
		if (c.failed)
			status = PZ_ERR_NOMEM;
		double dt = pz_now_s() - tp;
		last_pass_per_spp = dt / (double)ns;
		if (!complete) {
			if (o->cancel && atomic_load(o->cancel))
				r->cancelled = true;
			else
				r->out_of_time = true;
			break;
		}
		s_done += ns;
		if (status != PZ_OK)
			break;
	}
	for (int t = 0; t < c.n_tiles; t++)
		add_stats(&r->stats, &c.tile_st[t]);
	/* Means and standard errors */
	uint64_t least = UINT64_MAX;
	double C = (double)chunks_total;
	for (size_t p = 0; p < np; p++) {
		const struct acc *A = &c.acc[p];
		double n = (double)A->n;
		if (A->n < least)
			least = A->n;
		double var_sum = 0.0;
		for (int l = 0; l <= NL; l++) {
			double s1 = 0.0, f1 = 0.0, var = 0.0;
			if (l < NL) {
				s1 = A->s1[l][1];
				f1 = A->f1[l][1];
			} else {
				for (int m = 0; m < NL; m++) {
					s1 += A->s1[m][1];
					f1 += A->f1[m][1];
				}
			}
			if (n > 1.0)
				var += fmax(0.0, A->s2[l] - s1 * s1 / n) / (n * (n - 1.0));
			if (C > 1.0)
				var += fmax(0.0, A->f2[l] - f1 * f1 / C) / (C * (C - 1.0));
			if (l == NL)
				var_sum = var;
			else
				r->err[l][p] = sqrt(var);
			if (l < NL)
				for (int m = 0; m < 3; m++) {
					double v = (n > 0.0 ? A->s1[l][m] / n : 0.0) +
					           (C > 0.0 ? A->f1[l][m] / C : 0.0);
					r->xyz[l][3 * p + (size_t)m] = v;
					r->xyz[NL][3 * p + (size_t)m] += v;
				}
		}
		r->err[NL][p] = sqrt(var_sum);
	}
	for (int l = 0; l < PZ_RENDER_LAYERS; l++)
		for (size_t p = 0; p < np && !r->stochastic[l]; p++)
			r->stochastic[l] = r->err[l][p] > 0.0;
	r->spp_done = np > 0 ? least : 0;
	r->chunks_done = chunks_total;
	/* flux per photon: an estimate of each power */
	if (flux.photons > 0) {
		double inv = 1.0 / (double)flux.photons;
		r->flux.source = flux.source * inv;
		r->flux.detected = flux.detected * inv;
		r->flux.absorbed = flux.absorbed * inv;
		r->flux.escaped = flux.escaped * inv;
		r->flux.roulette = flux.roulette * inv;
	}
	r->flux.photons = flux.photons;
	r->time_s = pz_now_s() - t0;
	pz_free(c.acc); pz_free(c.tile_st); pz_free(scratch); pz_free(touched); pz_free(tlist);
	if (status != PZ_OK)
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, "<render>", 0, 0, "no memory during the render");
	return status;
}

void pz_render_result_release(struct pz_render_result *r)
{
	for (int l = 0; l < PZ_RENDER_LAYERS; l++) {
		pz_free(r->xyz[l]);
		pz_free(r->err[l]);
	}
	memset(r, 0, sizeof *r);
}

void pz_render_region_mean(const struct pz_render_result *r, int layer, int i0, int i1, int j0,
                           int j1, double *mean, double *se)
{
	double s = 0.0, v = 0.0;
	int n = 0;
	for (int j = j0; j < j1; j++)
		for (int i = i0; i < i1; i++) {
			size_t p = (size_t)j * (size_t)r->nx + (size_t)i;
			s += r->xyz[layer][3 * p + 1];
			v += r->err[layer][p] * r->err[layer][p];
			n++;
		}
	*mean = n ? s / n : (double)NAN;
	*se = n ? sqrt(v) / n : (double)NAN;
}
