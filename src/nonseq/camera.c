/*
** The three lens models as cameras (camera.h).
*/
#include "camera.h"

#include <math.h>
#include <string.h>

#include "../core/alloc.h"
#include "../lens/glass.h"

static const char *const model_names[] = { "auto", "ideal", "lens", "device" };

const char *pz_model_name(enum pz_model m)
{
	return (unsigned)m < 4 ? model_names[m] : "?";
}

int pz_model_parse(const char *s)
{
	for (int i = 0; i < 4; i++)
		if (strcmp(s, model_names[i]) == 0)
			return i;
	return -1;
}

void pz_ideal_lens_thin(struct pz_ideal_lens *il, double f_mm, double fno)
{
	memset(il, 0, sizeof *il);
	il->f = f_mm;
	il->r_ep = il->r_xp = f_mm / (2.0 * fno);
	il->transmission = 1.0;
	il->map = PZ_MAP_TAN;
}

/* Shirley and Chiu's concentric map of [0,1)^2 onto the unit disk (area-preserving). */
static void concentric_disk(const double u[2], double *x, double *y)
{
	double a = 2.0 * u[0] - 1.0, b = 2.0 * u[1] - 1.0;
	if (a == 0.0 && b == 0.0) {
		*x = *y = 0.0;
		return;
	}
	double r, phi;
	if (fabs(a) > fabs(b)) {
		r = a;
		phi = M_PI / 4.0 * (b / a);
	} else {
		r = b;
		phi = M_PI / 2.0 - M_PI / 4.0 * (a / b);
	}
	*x = r * cos(phi);
	*y = r * sin(phi);
}

/* ---- ideal ------------------------------------------------------------------- */

/* g(theta) of the mapping: image height over f at infinity. */
static double map_g(const struct pz_ideal_lens *il, double theta)
{
	if (il->map == PZ_MAP_TAN)
		return tan(theta);
	double v = il->map == PZ_MAP_POLY_TAN ? tan(theta) : theta;
	double s = 0.0, p = v, v2 = v * v;
	for (int k = 0; k < il->n_coef; k++, p *= v2)
		s += il->coef[k] * p;
	return s;
}

/* theta with g(theta) = h (h >= 0): bisection then Newton on a monotonic g. */
static double map_inv(const struct pz_ideal_lens *il, double h)
{
	if (il->map == PZ_MAP_TAN)
		return atan(h);
	double lo = 0.0, hi = il->map == PZ_MAP_POLY_TAN ? M_PI / 2.0 - 1e-9 : M_PI;
	if (map_g(il, hi) < h)
		return NAN;
	for (int i = 0; i < 200 && hi - lo > 1e-15; i++) {
		double m = 0.5 * (lo + hi);
		if (map_g(il, m) < h)
			lo = m;
		else
			hi = m;
	}
	return 0.5 * (lo + hi);
}

int pz_camera_init_ideal(struct pz_camera *c, const struct pz_ideal_lens *il, double obj_z,
                         double sensor_half_diag, struct pz_diag_list *dl)
{
	memset(c, 0, sizeof *c);
	c->model = PZ_MODEL_IDEAL;
	c->ideal = *il;
	if (!(c->ideal.transmission > 0.0))
		c->ideal.transmission = 1.0;
	c->sensor_half_diag = sensor_half_diag;
	if (!(il->f > 0.0) || !(il->r_ep > 0.0) || !(il->r_xp > 0.0)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, "<memory>", 0, 0,
		            "ideal lens: focal length and pupils must be positive");
		return PZ_ERR_ARG;
	}
	/* 1/a' - 1/a = 1/f' with a = obj_z - z_p (negative in front of the lens) */
	double ap;
	if (isinf(obj_z)) {
		ap = il->f;
		c->obj_z = -INFINITY;
	} else {
		double a = obj_z - il->z_p;
		if (!(a < -il->f)) {
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, "<memory>", 0, 0,
			            "ideal lens: object distance '%g' mm is not beyond the focal length "
			            "%g mm", -a, il->f);
			return PZ_ERR_ARG;
		}
		ap = 1.0 / (1.0 / il->f + 1.0 / a);
		c->obj_z = obj_z;
	}
	c->sensor_z = il->z_pp + ap;
	if (!(c->sensor_z > il->z_xp)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_ARG, "<memory>", 0, 0,
		            "ideal lens: the exit pupil is not in front of the sensor");
		return PZ_ERR_ARG;
	}
	c->prepared = true;
	return PZ_OK;
}

/* Object-space direction (unit, toward the scene) for the sensor point at
 * radius h and azimuth phi; false beyond the mapping. */
static bool ideal_object_dir(const struct pz_camera *c, double h, double cphi, double sphi,
                             double *theta, double dir[3])
{
	const struct pz_ideal_lens *il = &c->ideal;
	double ap = c->sensor_z - il->z_pp;
	double th = map_inv(il, h / ap);
	if (!isfinite(th))
		return false;
	*theta = th;
	/* the image is inverted: the object lies at the opposite azimuth */
	dir[0] = -sin(th) * cphi;
	dir[1] = -sin(th) * sphi;
	dir[2] = -cos(th);
	return true;
}

static bool ideal_ray(const struct pz_camera *c, double x, double y, const double u[2],
                      struct pz_cam_ray *r)
{
	const struct pz_ideal_lens *il = &c->ideal;
	double px, py;
	concentric_disk(u, &px, &py);
	/* weight: exit pupil area * d^2 / rho^4 */
	double X[3] = { il->r_xp * px, il->r_xp * py, il->z_xp };
	double d = c->sensor_z - il->z_xp;
	double dx = x - X[0], dy = y - X[1];
	double rho2 = dx * dx + dy * dy + d * d;
	r->weight = il->transmission * M_PI * il->r_xp * il->r_xp * d * d / (rho2 * rho2);
	/* object conjugate of the sensor point */
	double h = hypot(x, y), cphi = 1.0, sphi = 0.0;
	if (h > 0.0) {
		cphi = x / h;
		sphi = y / h;
	}
	double th, dir[3];
	if (!ideal_object_dir(c, h, cphi, sphi, &th, dir))
		return false;
	r->o[0] = il->r_ep * px;
	r->o[1] = il->r_ep * py;
	r->o[2] = il->z_ep;
	if (isinf(c->obj_z)) {
		memcpy(r->d, dir, sizeof dir);
		return true;
	}
	double D = il->z_ep - c->obj_z, P[3];
	if (il->map == PZ_MAP_POLY_THETA) {
		/* the focused surface of a fisheye: a sphere about the pupil */
		for (int k = 0; k < 3; k++)
			P[k] = D * dir[k];
		P[2] += il->z_ep;
	} else {
		double s = D / cos(th);
		for (int k = 0; k < 3; k++)
			P[k] = s * dir[k];
		P[2] = c->obj_z;
	}
	double v[3] = { P[0] - r->o[0], P[1] - r->o[1], P[2] - r->o[2] };
	double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
	for (int k = 0; k < 3; k++)
		r->d[k] = v[k] / n;
	return true;
}

static bool ideal_forward(const struct pz_camera *c, const double o[3], const double d[3],
                          double *x, double *y, double *t)
{
	const struct pz_ideal_lens *il = &c->ideal;
	if (!(d[2] > 0.0))
		return false;
	double s = (il->z_ep - o[2]) / d[2];
	double E[3] = { o[0] + s * d[0], o[1] + s * d[1], il->z_ep };
	if (E[0] * E[0] + E[1] * E[1] > il->r_ep * il->r_ep * (1.0 + 1e-12))
		return false;
	/* the object point this ray comes from, seen from the pupil centre */
	double v[3];
	if (isinf(c->obj_z)) {
		v[0] = -d[0]; v[1] = -d[1]; v[2] = -d[2];
	} else if (il->map == PZ_MAP_POLY_THETA) {
		/* the ray's point on the sphere |P - C| = D, on the object side */
		double D = il->z_ep - c->obj_z;
		double w[3] = { E[0], E[1], 0.0 };
		double b = w[0] * -d[0] + w[1] * -d[1];
		double cc = w[0] * w[0] + w[1] * w[1] - D * D;
		double tt = -b + sqrt(b * b - cc);
		for (int k = 0; k < 3; k++)
			v[k] = w[k] - tt * d[k];
	} else {
		double tt = (c->obj_z - E[2]) / d[2];
		v[0] = E[0] + tt * d[0];
		v[1] = E[1] + tt * d[1];
		v[2] = c->obj_z - il->z_ep;
	}
	double rr = hypot(v[0], v[1]);
	double th = atan2(rr, -v[2]);
	double g = map_g(il, th);
	if (!isfinite(g) || (il->map != PZ_MAP_POLY_THETA && th >= M_PI / 2.0))
		return false;
	double h = g * (c->sensor_z - il->z_pp);
	double cpsi = rr > 0.0 ? v[0] / rr : 1.0, spsi = rr > 0.0 ? v[1] / rr : 0.0;
	*x = -h * cpsi;
	*y = -h * spsi;
	*t = il->transmission;
	return true;
}

/* ---- lens and device -------------------------------------------------------- */

static double surf_radius(const struct pz_surface *s)
{
	double r = s->semi_diam;
	if (s->aper.kind == PZ_APER_CIRCULAR || s->aper.kind == PZ_APER_FLOAT)
		r = s->aper.kind == PZ_APER_CIRCULAR ? s->aper.b : s->aper.a;
	if (s->has_mema && s->mech_semi_diam > r)
		r = s->mech_semi_diam;
	return r;
}

/* Trace n rays backward from sensor points (lens units) to the rear plane
 * points; pass[i] true for rays that get through. */
static void trace_back(const struct pz_camera *c, size_t n, const double *sx, const double *sy,
                       const double *qx, const double *qy, int wave, struct pz_ray_batch *b,
                       bool *pass)
{
	double u = c->unit_mm;
	double zs = c->sensor_z / u, zr = c->rear_z / u;
	for (size_t i = 0; i < n; i++) {
		double p[3] = { sx[i], sy[i], zs };
		double d[3] = { qx[i] - sx[i], qy[i] - sy[i], zr - zs };
		pz_ray_batch_set(b, i, p, d, wave);
	}
	b->count = n;
	struct pz_trace_opts o = { 1, true, false, false };
	pz_trace_run(&c->sys, &c->back, &o, b);
	for (size_t i = 0; i < n; i++)
		pass[i] = b->status[i] == PZ_RAY_OK;
}

/* A probe of the pupil: rays from sensor points on +x (lens units) to the
 * rear-plane points (qx, qy) of a grid; any[i] whether the ray to point i
 * got through for one of the sensor points and wavelengths probe_band
 * tried. */
struct probe {
	size_t n;
	struct pz_ray_batch b;
	double *sx, *sy, *qx, *qy;
	bool *pass, *any;
};

static void probe_release(struct probe *p)
{
	pz_free(p->sx); pz_free(p->sy); pz_free(p->qx); pz_free(p->qy);
	pz_free(p->pass); pz_free(p->any);
	pz_ray_batch_release(&p->b);
}

static int probe_init(struct probe *p, size_t n)
{
	memset(p, 0, sizeof *p);
	p->n = n;
	p->sx = pz_malloc(n * sizeof *p->sx);
	p->sy = pz_calloc(n, sizeof *p->sy);
	p->qx = pz_malloc(n * sizeof *p->qx);
	p->qy = pz_malloc(n * sizeof *p->qy);
	p->pass = pz_malloc(n * sizeof *p->pass);
	p->any = pz_malloc(n * sizeof *p->any);
	if (pz_ray_batch_init(&p->b, n) || !p->sx || !p->sy || !p->qx || !p->qy || !p->pass ||
	    !p->any) {
		probe_release(p);
		return -1;
	}
	return 0;
}

/* Band k's probe: from the band's inner edge, middle and outer edge, at the
 * shortest, middle and longest wavelengths. */
static void probe_band(const struct pz_camera *c, struct probe *p, int k)
{
	int waves[3] = { 0, c->n_waves / 2, c->n_waves - 1 };
	memset(p->any, 0, p->n * sizeof *p->any);
	for (int e = 0; e < 3; e++) {
		double r = c->sensor_half_diag / c->unit_mm * (k + 0.5 * e) / PZ_CAMERA_BANDS;
		for (size_t i = 0; i < p->n; i++)
			p->sx[i] = r;
		for (int w = 0; w < 3; w++) {
			trace_back(c, p->n, p->sx, p->sy, p->qx, p->qy, waves[w], &p->b, p->pass);
			for (size_t i = 0; i < p->n; i++)
				p->any[i] |= p->pass[i];
		}
	}
}

/* pbrt-v4's exit-pupil bound: a grid over 1.5 times the rear aperture, probed
 * per band (probe_band); the box of the rays through, grown by two grid
 * cells. */
static int bound_exit_pupil(struct pz_camera *c)
{
	enum { G = 48 };
	double u = c->unit_mm;
	double R = 1.5 * c->rear_r / u;
	struct probe p;
	if (probe_init(&p, (size_t)G * G))
		return -1;
	double cell = 2.0 * R / G;
	for (int j = 0; j < G; j++)
		for (int i = 0; i < G; i++) {
			p.qx[j * G + i] = -R + (i + 0.5) * cell;
			p.qy[j * G + i] = -R + (j + 0.5) * cell;
		}
	int any = 0;
	for (int k = 0; k < PZ_CAMERA_BANDS; k++) {
		double lo[2] = { INFINITY, INFINITY }, hi[2] = { -INFINITY, -INFINITY };
		probe_band(c, &p, k);
		for (size_t i = 0; i < p.n; i++)
			if (p.any[i]) {
				lo[0] = fmin(lo[0], p.qx[i]); hi[0] = fmax(hi[0], p.qx[i]);
				lo[1] = fmin(lo[1], p.qy[i]); hi[1] = fmax(hi[1], p.qy[i]);
			}
		if (lo[0] > hi[0]) {
			c->band[k][0] = c->band[k][1] = c->band[k][2] = c->band[k][3] = 0.0;
			continue;
		}
		any = 1;
		c->band[k][0] = (lo[0] - 2.0 * cell) * u;
		c->band[k][1] = (hi[0] + 2.0 * cell) * u;
		c->band[k][2] = (lo[1] - 2.0 * cell) * u;
		c->band[k][3] = (hi[1] + 2.0 * cell) * u;
	}
	probe_release(&p);
	return any ? 0 : 1;
}

/*
** The rows of each band's box (camera.h): NC ray columns on each of the
** PZ_CAMERA_ROWS + 1 lines between the rows, probed as the box was
** (probe_band), then each line's leftmost and rightmost ray through moved out
** by bisection toward its failing neighbour column (EDGE_STEPS halvings: the
** edge to cw / 2^EDGE_STEPS, cw the column width). A row's span runs from the
** leftmost to the rightmost edge of its two lines, grown by cw / 16: a convex
** pupil's edge bulges past both lines by at most h^2 / (8 r) (row height h,
** edge radius of curvature r), about 1% of that margin here (computed, for
** the room's lens). A row whose lines see no ray takes a neighbour's span (a
** sliver of the pupil between two lines). The rest of the box, a third of it
** at the field's edge where the pupil is a cat's eye, is not sampled. Measured on the room's lens (random
** sensor points and pupil numbers), the share of the sampled rays that get
** through: 89% with 32 rows and a column as margin, 96% with these rows; the
** rays lost at a row's ends are noise: the room's direct image at 64 samples
** a pixel has 16% less variance with these rows (RMS error 0.0309 -> 0.0284,
** tests/bench/bench_render.c).
*/
#define EDGE_STEPS 7

static int narrow_bands(struct pz_camera *c)
{
	enum { NC = 32, NL = PZ_CAMERA_ROWS + 1 };
	double u = c->unit_mm;
	struct probe p, e;
	if (probe_init(&p, (size_t)NC * NL))
		return -1;
	if (probe_init(&e, 2 * (size_t)NL)) {
		probe_release(&p);
		return -1;
	}
	for (int k = 0; k < PZ_CAMERA_BANDS; k++) {
		const double *bx = c->band[k];
		double cw = (bx[1] - bx[0]) / NC, h = (bx[3] - bx[2]) / PZ_CAMERA_ROWS;
		double lo[NL], hi[NL];
		/* the failing and the passing side of each line's two edges */
		double out[2 * NL], in[2 * NL];
		for (int l = 0; l < NL; l++) {
			lo[l] = INFINITY;
			hi[l] = -INFINITY;
		}
		for (int l = 0; l < NL; l++)
			for (int i = 0; i < NC; i++) {
				p.qx[l * NC + i] = (bx[0] + (i + 0.5) * cw) / u;
				p.qy[l * NC + i] = (bx[2] + l * h) / u;
			}
		if (cw > 0.0) {
			probe_band(c, &p, k);
			for (int l = 0; l < NL; l++) {
				int i0 = -1, i1 = -1;
				for (int i = 0; i < NC; i++)
					if (p.any[l * NC + i]) {
						i0 = i0 < 0 ? i : i0;
						i1 = i;
					}
				if (i0 < 0)
					continue;
				/* the box edge (bx[0], bx[1]) when the first or last column passes */
				in[2 * l] = bx[0] + (i0 + 0.5) * cw;
				out[2 * l] = i0 > 0 ? in[2 * l] - cw : bx[0];
				in[2 * l + 1] = bx[0] + (i1 + 0.5) * cw;
				out[2 * l + 1] = i1 < NC - 1 ? in[2 * l + 1] + cw : bx[1];
				lo[l] = out[2 * l];
				hi[l] = out[2 * l + 1];
			}
			/* bisection of the edges found, all lines at once */
			for (int step = 0; step < EDGE_STEPS; step++) {
				for (int q = 0; q < 2 * NL; q++) {
					int l = q / 2;
					double x = isfinite(lo[l]) ? 0.5 * (in[q] + out[q]) : bx[0];
					e.qx[q] = x / u;
					e.qy[q] = (bx[2] + l * h) / u;
				}
				probe_band(c, &e, k);
				for (int q = 0; q < 2 * NL; q++)
					if (isfinite(lo[q / 2])) {
						double x = 0.5 * (in[q] + out[q]);
						if (e.any[q])
							in[q] = x;
						else
							out[q] = x;
					}
			}
			for (int l = 0; l < NL; l++)
				if (isfinite(lo[l])) {
					lo[l] = out[2 * l];
					hi[l] = out[2 * l + 1];
				}
		}
		double (*row)[2] = c->row[k];
		for (int j = 0; j < PZ_CAMERA_ROWS; j++) {
			double a = fmin(lo[j], lo[j + 1]), z = fmax(hi[j], hi[j + 1]);
			row[j][0] = row[j][1] = 0.0;
			if (a <= z) {
				row[j][0] = fmax(bx[0], a - cw / 16.0);
				row[j][1] = fmin(bx[1], z + cw / 16.0);
			}
		}
		/* the slivers: an empty row next to a full one takes its span */
		double tmp[PZ_CAMERA_ROWS][2];
		memcpy(tmp, row, sizeof tmp);
		for (int j = 0; j < PZ_CAMERA_ROWS; j++) {
			if (tmp[j][1] > tmp[j][0])
				continue;
			for (int q = j - 1; q <= j + 1; q += 2)
				if (q >= 0 && q < PZ_CAMERA_ROWS && tmp[q][1] > tmp[q][0]) {
					row[j][0] = row[j][1] > row[j][0] ? fmin(row[j][0], tmp[q][0]) : tmp[q][0];
					row[j][1] = fmax(row[j][1], tmp[q][1]);
				}
		}
		double sum = 0.0;
		c->row_cdf[k][0] = 0.0;
		for (int j = 0; j < PZ_CAMERA_ROWS; j++) {
			sum += (row[j][1] - row[j][0]) * h;
			c->row_cdf[k][j + 1] = sum;
		}
		c->band_area[k] = sum;
		for (int j = 1; j <= PZ_CAMERA_ROWS; j++)
			c->row_cdf[k][j] = sum > 0.0 ? c->row_cdf[k][j] / sum : 0.0;
	}
	probe_release(&p);
	probe_release(&e);
	return 0;
}

int pz_camera_init_lens(struct pz_camera *c, enum pz_model model, const struct pz_lens *lens,
                        const double *waves_um, int n_waves, double sensor_half_diag,
                        struct pz_diag_list *dl)
{
	memset(c, 0, sizeof *c);
	c->model = model;
	c->lens = lens;
	c->unit_mm = pz_unit_mm(lens->unit);
	c->sensor_half_diag = sensor_half_diag;
	c->sampling = PZ_SAMPLE_PUPIL;
	const char *file = lens->source ? lens->source : "<memory>";
	/* a copy of the lens at the render's wavelengths */
	c->spec = pz_lens_clone(lens);
	c->waves_um = pz_malloc((size_t)n_waves * sizeof *c->waves_um);
	if (!c->spec || !c->waves_um || pz_lens_set_waves(c->spec, n_waves)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, file, 0, 0, "no memory for the lens camera");
		pz_camera_release(c);
		return PZ_ERR_NOMEM;
	}
	c->n_waves = n_waves;
	for (int j = 0; j < n_waves; j++) {
		c->waves_um[j] = waves_um[j];
		c->spec->waves[j].um = waves_um[j];
		c->spec->waves[j].weight = 1.0;
	}
	c->spec->primary = n_waves / 2;
	pz_free(c->spec->index);
	c->spec->index = pz_malloc((size_t)lens->n_surf * (size_t)n_waves * sizeof(double));
	if (!c->spec->index) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, file, 0, 0, "no memory for the lens camera");
		pz_camera_release(c);
		return PZ_ERR_NOMEM;
	}
	for (int i = 0; i < lens->n_surf; i++)
		for (int j = 0; j < n_waves; j++)
			c->spec->index[(size_t)i * (size_t)n_waves + (size_t)j] =
				pz_lens_index_at(c->spec, i, waves_um[j]);
	if (pz_trace_sys_init(&c->sys, c->spec, dl) || pz_ray_path_reverse(&c->sys, &c->back) ||
	    pz_ray_path_sequential(&c->sys, &c->fwd)) {
		pz_camera_release(c);
		return PZ_ERR_TRACE;
	}
	int img = lens->n_surf - 1, rear = lens->n_surf - 2;
	c->sensor_z = c->sys.org[img][2] * c->unit_mm;
	c->rear_z = c->sys.org[rear][2] * c->unit_mm;
	c->rear_r = surf_radius(&lens->surf[rear]) * c->unit_mm;
	/* the device's rear opening: its housing, 1.2 times the largest clear
	 * semi-diameter (device.c's default housing radius) */
	for (int i = 1; i < lens->n_surf - 1; i++)
		c->housing_r = fmax(c->housing_r, 1.2 * surf_radius(&lens->surf[i]) * c->unit_mm);
	/* the rear surface's mechanical extent: the largest radius of the
	 * element it closes (the device's edge cylinder), MEMA included */
	c->rear_mech_r = c->rear_r;
	for (int i = rear - 1; i >= 1; i--) {
		const struct pz_medium *md = pz_lens_medium_after(lens, i);
		if (!md || md->kind == PZ_MEDIUM_AIR || md->kind == PZ_MEDIUM_MIRROR)
			break;
		c->rear_mech_r = fmax(c->rear_mech_r, surf_radius(&lens->surf[i]) * c->unit_mm);
	}
	c->front_z = c->sys.org[1][2] * c->unit_mm;
	c->front_r = surf_radius(&lens->surf[1]) * c->unit_mm;
	if (!(c->rear_r > 0.0) || !(c->front_r > 0.0)) {
		pz_diag_add(dl, PZ_ERROR, PZ_ERR_SURFACE, file, 0, 0,
		            "lens camera: the first and last surfaces need a semi-diameter");
		pz_camera_release(c);
		return PZ_ERR_SURFACE;
	}
	int st = bound_exit_pupil(c);
	if (st == 0 && narrow_bands(c))
		st = -1;
	if (st) {
		if (st < 0)
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_NOMEM, file, 0, 0, "no memory for the pupil bound");
		else
			pz_diag_add(dl, PZ_ERROR, PZ_ERR_TRACE, file, 0, 0,
			            "lens camera: no ray from the sensor passes the lens");
		pz_camera_release(c);
		return st < 0 ? PZ_ERR_NOMEM : PZ_ERR_TRACE;
	}
	c->prepared = true;
	return PZ_OK;
}

void pz_camera_release(struct pz_camera *c)
{
	if (c->model != PZ_MODEL_IDEAL) {
		pz_ray_path_release(&c->back);
		pz_ray_path_release(&c->fwd);
		pz_trace_sys_release(&c->sys);
		if (c->spec)
			pz_lens_free(c->spec);
		pz_free(c->waves_um);
	}
	memset(c, 0, sizeof *c);
}

/* The rear-plane sample for sensor point (x, y): a point q and area(B). */
static void rear_sample(const struct pz_camera *c, double x, double y, const double u[2],
                        double q[2], double *area)
{
	if (c->sampling == PZ_SAMPLE_REAR || c->sampling == PZ_SAMPLE_REAR_SURFACE) {
		double px, py, R = c->sampling == PZ_SAMPLE_REAR ? c->housing_r : c->rear_mech_r;
		concentric_disk(u, &px, &py);
		q[0] = R * px;
		q[1] = R * py;
		*area = M_PI * R * R;
		return;
	}
	double r = hypot(x, y);
	int k = (int)(r / c->sensor_half_diag * PZ_CAMERA_BANDS);
	if (k >= PZ_CAMERA_BANDS)
		k = PZ_CAMERA_BANDS - 1;
	/* the row by u[1] over the rows' areas, the point uniform in it: a
	 * monotone map of u, so stratified numbers stay stratified */
	const double *bx = c->band[k], *cdf = c->row_cdf[k];
	*area = c->band_area[k];
	int lo = 0, hi = PZ_CAMERA_ROWS;    /* cdf[lo] <= u[1] < cdf[hi] */
	while (hi - lo > 1) {
		int mid = (lo + hi) / 2;
		if (cdf[mid] <= u[1])
			lo = mid;
		else
			hi = mid;
	}
	double f = cdf[lo + 1] > cdf[lo] ? (u[1] - cdf[lo]) / (cdf[lo + 1] - cdf[lo]) : 0.5;
	f = fmin(fmax(f, 0.0), 1.0);
	double h = (bx[3] - bx[2]) / PZ_CAMERA_ROWS;
	double a = c->row[k][lo][0] + u[0] * (c->row[k][lo][1] - c->row[k][lo][0]);
	double b = bx[2] + (lo + f) * h;
	double cphi = r > 0.0 ? x / r : 1.0, sphi = r > 0.0 ? y / r : 0.0;
	q[0] = cphi * a - sphi * b;
	q[1] = sphi * a + cphi * b;
}

bool pz_camera_ray(const struct pz_camera *c, double x, double y, const double u[2], int wave,
                   struct pz_cam_ray *r)
{
	memset(r, 0, sizeof *r);
	r->wave = wave;
	if (c->model == PZ_MODEL_IDEAL)
		return ideal_ray(c, x, y, u, r);
	double q[2], area;
	rear_sample(c, x, y, u, q, &area);
	double d = c->sensor_z - c->rear_z;
	double dx = q[0] - x, dy = q[1] - y;
	double rho2 = dx * dx + dy * dy + d * d;
	double w = area * d * d / (rho2 * rho2);
	if (!(area > 0.0))
		return false;
	if (c->model == PZ_MODEL_DEVICE) {
		double n = sqrt(rho2);
		r->o[0] = x; r->o[1] = y; r->o[2] = c->sensor_z;
		r->d[0] = dx / n; r->d[1] = dy / n; r->d[2] = -d / n;
		r->weight = w;
		return true;
	}
	struct pz_ray_batch b;
	if (pz_ray_batch_init(&b, 1))
		return false;
	double u_mm = c->unit_mm;
	double sx = x / u_mm, sy = y / u_mm, qx = q[0] / u_mm, qy = q[1] / u_mm;
	bool pass;
	trace_back(c, 1, &sx, &sy, &qx, &qy, wave, &b, &pass);
	if (pass) {
		r->o[0] = b.x[0] * u_mm; r->o[1] = b.y[0] * u_mm; r->o[2] = b.z[0] * u_mm;
		r->d[0] = b.l[0]; r->d[1] = b.m[0]; r->d[2] = b.n[0];
		r->weight = w;
	}
	pz_ray_batch_release(&b);
	return pass;
}

int pz_camera_rays(const struct pz_camera *c, size_t n, const double *x, const double *y,
                   const double (*u)[2], const int *wave, struct pz_cam_ray *r,
                   struct pz_ray_batch *b)
{
	if (c->model == PZ_MODEL_IDEAL || c->model == PZ_MODEL_DEVICE) {
		for (size_t i = 0; i < n; i++)
			if (!pz_camera_ray(c, x[i], y[i], u[i], wave[i], &r[i]))
				r[i].weight = 0.0;
		return 0;
	}
	if (b->cap < n) {
		pz_ray_batch_release(b);
		if (pz_ray_batch_init(b, n))
			return -1;
	}
	double u_mm = c->unit_mm, zs = c->sensor_z / u_mm, zr = c->rear_z / u_mm;
	double d = c->sensor_z - c->rear_z;
	for (size_t i = 0; i < n; i++) {
		double q[2], area;
		rear_sample(c, x[i], y[i], u[i], q, &area);
		double dx = q[0] - x[i], dy = q[1] - y[i];
		double rho2 = dx * dx + dy * dy + d * d;
		r[i].weight = area > 0.0 ? area * d * d / (rho2 * rho2) : 0.0;
		r[i].wave = wave[i];
		double p[3] = { x[i] / u_mm, y[i] / u_mm, zs };
		double dd[3] = { dx / u_mm, dy / u_mm, zr - zs };
		pz_ray_batch_set(b, i, p, dd, wave[i]);
	}
	b->count = n;
	struct pz_trace_opts o = { 1, true, false, false };
	pz_trace_run(&c->sys, &c->back, &o, b);
	for (size_t i = 0; i < n; i++) {
		if (b->status[i] != PZ_RAY_OK || !(r[i].weight > 0.0)) {
			r[i].weight = 0.0;
			continue;
		}
		r[i].o[0] = b->x[i] * u_mm; r[i].o[1] = b->y[i] * u_mm; r[i].o[2] = b->z[i] * u_mm;
		r[i].d[0] = b->l[i]; r[i].d[1] = b->m[i]; r[i].d[2] = b->n[i];
	}
	return 0;
}

bool pz_camera_forward(const struct pz_camera *c, const double o[3], const double d[3], int wave,
                       double *x, double *y, double *t)
{
	if (c->model == PZ_MODEL_IDEAL)
		return ideal_forward(c, o, d, x, y, t);
	if (c->model != PZ_MODEL_LENS)
		return false;
	/* one ray, called per photon: a batch over stack storage, no allocation */
	double bx, by, bz, bl, bm, bn;
	int bw, bs;
	unsigned char bst;
	struct pz_ray_batch b = { .count = 1, .cap = 1, .x = &bx, .y = &by, .z = &bz, .l = &bl,
	                          .m = &bm, .n = &bn, .wave = &bw, .status = &bst, .surf = &bs };
	double u = c->unit_mm;
	double p[3] = { o[0] / u, o[1] / u, o[2] / u };
	pz_ray_batch_set(&b, 0, p, d, wave);
	struct pz_trace_opts op = { 1, true, false, false };
	pz_trace_run(&c->sys, &c->fwd, &op, &b);
	bool ok = bst == PZ_RAY_OK;
	if (ok) {
		*x = bx * u;
		*y = by * u;
		*t = 1.0;
	}
	return ok;
}

void pz_camera_entrance(const struct pz_camera *c, const double u[2], double q[3], double *area)
{
	double px, py;
	concentric_disk(u, &px, &py);
	if (c->model == PZ_MODEL_IDEAL) {
		q[0] = c->ideal.r_ep * px;
		q[1] = c->ideal.r_ep * py;
		q[2] = c->ideal.z_ep;
		*area = M_PI * c->ideal.r_ep * c->ideal.r_ep;
		return;
	}
	/* surface 1's vertex plane, 1.5 times its aperture: oblique rays that
	 * reach its rim cross the plane outside the aperture itself */
	double R = 1.5 * c->front_r;
	q[0] = R * px;
	q[1] = R * py;
	q[2] = c->front_z;
	*area = M_PI * R * R;
}

double pz_camera_working_fno(const struct pz_camera *c)
{
	if (c->model == PZ_MODEL_IDEAL)
		return (c->sensor_z - c->ideal.z_xp) / (2.0 * c->ideal.r_xp);
	return NAN;
}
