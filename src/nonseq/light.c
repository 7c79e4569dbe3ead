/*
** Lights: photometric normalisation, next-event sampling, emission sampling
** and the emitted radiance of area lights (see light.h for units and frames).
*/
#include "nonseq/light.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/vec.h"

/* 1 mm = 1e-3 m: areas in mm^2 times MM2 are in m^2. */
#define MM2 1e-6

static void cross3(const double a[3], const double b[3], double c[3])
{
	c[0] = a[1] * b[2] - a[2] * b[1];
	c[1] = a[2] * b[0] - a[0] * b[2];
	c[2] = a[0] * b[1] - a[1] * b[0];
}

/* Column k of the light's rotation (local axis k in world). */
static void axis_of(const struct pz_light *l, int k, double v[3])
{
	v[0] = l->rot[k];
	v[1] = l->rot[3 + k];
	v[2] = l->rot[6 + k];
}

/* The local z (along the axis) of the world vector v: to_local's third
 * component alone. */
static double axis_z(const struct pz_light *l, const double v[3])
{
	return l->rot[2] * v[0] + l->rot[5] * v[1] + l->rot[8] * v[2];
}

/* World direction to local (R^T v) and back (R v). */
static void to_local(const struct pz_light *l, const double v[3], double o[3])
{
	for (int k = 0; k < 3; k++)
		o[k] = l->rot[k] * v[0] + l->rot[3 + k] * v[1] + l->rot[6 + k] * v[2];
}

static void to_world(const struct pz_light *l, const double v[3], double o[3])
{
	for (int r = 0; r < 3; r++)
		o[r] = l->rot[3 * r] * v[0] + l->rot[3 * r + 1] * v[1] + l->rot[3 * r + 2] * v[2];
}

void pz_light_init(struct pz_light *l, enum pz_light_kind kind, const char *name)
{
	memset(l, 0, sizeof *l);
	l->kind = kind;
	if (name)
		snprintf(l->name, sizeof l->name, "%s", name);
	l->rot[0] = l->rot[4] = l->rot[8] = 1.0;
	pz_spectrum_init(&l->spectrum, PZ_SPECTRUM_E);
	l->unit = PZ_LIGHT_LUMENS;
	l->cos_inner = 1.0;
	l->cos_outer = 0.0;
	l->gonio_scale = 1.0;
}

int pz_light_set_frame(struct pz_light *l, const double axis[3], const double ref_x[3])
{
	double z[3] = { axis[0], axis[1], axis[2] };
	double nz = sqrt(pz_dot3(z, z));
	if (!(nz > 0.0))
		return -1;
	for (int k = 0; k < 3; k++)
		z[k] /= nz;
	double d = pz_dot3(ref_x, z), x[3];
	for (int k = 0; k < 3; k++)
		x[k] = ref_x[k] - d * z[k];
	double nx = sqrt(pz_dot3(x, x));
	if (!(nx > 1e-12 * (sqrt(pz_dot3(ref_x, ref_x)) + 1e-300)))
		return -1;
	for (int k = 0; k < 3; k++)
		x[k] /= nx;
	double y[3];
	cross3(z, x, y);
	for (int r = 0; r < 3; r++) {
		l->rot[3 * r] = x[r];
		l->rot[3 * r + 1] = y[r];
		l->rot[3 * r + 2] = z[r];
	}
	return 0;
}

void pz_light_release(struct pz_light *l)
{
	if (!l)
		return;
	pz_free(l->tri_cdf);
	l->tri_cdf = NULL;
	pz_free(l->pick_cd);
	l->pick_cd = NULL;
}

/* Triangle k of a mesh light: vertices and the unnormalised winding normal. */
static void tri_get(const struct pz_light *l, size_t k, const double **v0, const double **v1,
                    const double **v2, double nrm[3])
{
	const double *t = l->tri + 9 * k;
	*v0 = t;
	*v1 = t + 3;
	*v2 = t + 6;
	double e1[3], e2[3];
	for (int c = 0; c < 3; c++) {
		e1[c] = t[3 + c] - t[c];
		e2[c] = t[6 + c] - t[c];
	}
	cross3(e1, e2, nrm);
}

/* The octahedral map of light.h: the unit direction d to (u, v) in [0, 1]^2,
 * and back (the direction of (u, v), unit). oct_decode(oct_encode(d)) = d. */
static void oct_encode(const double d[3], double *u, double *v)
{
	double s = fabs(d[0]) + fabs(d[1]) + fabs(d[2]);
	double px = d[0] / s, py = d[1] / s;
	if (d[2] < 0.0) {
		double fx = (1.0 - fabs(py)) * (px < 0.0 ? -1.0 : 1.0);
		double fy = (1.0 - fabs(px)) * (py < 0.0 ? -1.0 : 1.0);
		px = fx;
		py = fy;
	}
	*u = 0.5 * (px + 1.0);
	*v = 0.5 * (py + 1.0);
}

static void oct_decode(double u, double v, double d[3])
{
	double x = 2.0 * u - 1.0, y = 2.0 * v - 1.0, z = 1.0 - fabs(x) - fabs(y);
	if (z < 0.0) {
		double fx = (1.0 - fabs(y)) * (x < 0.0 ? -1.0 : 1.0);
		double fy = (1.0 - fabs(x)) * (y < 0.0 ? -1.0 : 1.0);
		x = fx;
		y = fy;
	}
	double n = sqrt(x * x + y * y + z * z);
	d[0] = x / n;
	d[1] = y / n;
	d[2] = z / n;
}

/* The pick table's floor (light.h) under its n values, peak their largest: a
 * lamp whose light all falls between the table's sample directions still has
 * flux, and its mean intensity stands in for the peak. */
static void pick_table_floor(struct pz_light *l, int n, double peak)
{
	if (!(peak > 0.0))
		peak = l->gonio.flux_lm / (4.0 * M_PI);
	double floor_cd = PZ_LIGHT_PICK_FLOOR * peak;
	for (int k = 0; k < n; k++)
		l->pick_cd[k] = fmax(l->pick_cd[k], floor_cd);
}

/* The gonio pick table (light.h): the distribution on the (N SUB + 1)^2
 * lattice of the square, each cell the largest of its (SUB + 1)^2 lattice
 * points, then the floor. 0, or -1 out of memory. */
static int build_pick_table(struct pz_light *l)
{
	enum { N = PZ_LIGHT_PICK_N, S = PZ_LIGHT_PICK_SUB, M = N * S + 1 };
	const struct pz_light_gonio *g = &l->gonio;
	double *lat = pz_malloc((size_t)M * M * sizeof *lat);
	l->pick_cd = pz_malloc((size_t)N * N * sizeof *l->pick_cd);
	if (!lat || !l->pick_cd) {
		pz_free(lat);
		pz_free(l->pick_cd);
		l->pick_cd = NULL;
		return -1;
	}
	for (int j = 0; j < M; j++)
		for (int i = 0; i < M; i++) {
			double d[3];
			oct_decode((double)i / (M - 1), (double)j / (M - 1), d);
			double c = g->intensity(g->ctx, d);
			lat[(size_t)j * M + i] = c > 0.0 ? c : 0.0;   /* NaN and negatives to 0 */
		}
	double peak = g->peak_cd > 0.0 ? g->peak_cd : 0.0;
	for (int cj = 0; cj < N; cj++)
		for (int ci = 0; ci < N; ci++) {
			double m = 0.0;
			for (int j = cj * S; j <= cj * S + S; j++)
				for (int i = ci * S; i <= ci * S + S; i++)
					m = fmax(m, lat[(size_t)j * M + i]);
			l->pick_cd[cj * N + ci] = m;
			peak = fmax(peak, m);
		}
	pz_free(lat);
	pick_table_floor(l, N * N, peak);
	return 0;
}

/* The 1-D pick table of a rotational distribution (light.h), each step the
 * largest of its SUB + 1 values of z (through the vertical plane of azimuth
 * 0), then the floor. 0, or -1 out of memory. */
static int build_pick_table_z(struct pz_light *l)
{
	enum { N = PZ_LIGHT_PICK_NZ, S = PZ_LIGHT_PICK_SUB };
	const struct pz_light_gonio *g = &l->gonio;
	l->pick_cd = pz_malloc((size_t)N * sizeof *l->pick_cd);
	if (!l->pick_cd)
		return -1;
	double peak = g->peak_cd > 0.0 ? g->peak_cd : 0.0;
	for (int k = 0; k < N; k++) {
		double m = 0.0;
		for (int j = 0; j <= S; j++) {
			double z = fmin(1.0, -1.0 + 2.0 * (k + (double)j / S) / N);
			double d[3] = { sqrt(fmax(0.0, 1.0 - z * z)), 0.0, z };
			double c = g->intensity(g->ctx, d);
			m = c > 0.0 ? fmax(m, c) : m;   /* NaN and negatives to 0 */
		}
		l->pick_cd[k] = m;
		peak = fmax(peak, m);
	}
	pick_table_floor(l, N, peak);
	return 0;
}

/* The 1-D table's value for the local z of a unit direction. */
static double pick_table_z_cd(const struct pz_light *l, double z)
{
	enum { N = PZ_LIGHT_PICK_NZ };
	double a = (z + 1.0) * (0.5 * N);   /* clamped as a double: also catches NaN */
	a = a >= 0.0 ? (a < N - 1 ? a : N - 1) : 0.0;
	return l->pick_cd[(int)a];
}

/* The pick table's value (cd, before i_v) of the cell holding the local unit
 * direction d. */
static double pick_table_cd(const struct pz_light *l, const double d[3])
{
	enum { N = PZ_LIGHT_PICK_N };
	double u, v;
	oct_encode(d, &u, &v);
	double a = u * N, b = v * N;   /* clamped as doubles: also catches NaN */
	a = a >= 0.0 ? (a < N - 1 ? a : N - 1) : 0.0;
	b = b >= 0.0 ? (b < N - 1 ? b : N - 1) : 0.0;
	return l->pick_cd[(int)b * N + (int)a];
}

/* Smooth falloff of a spot in cos(theta): 1 inside the inner cone, 0 outside
 * the outer, 3t^2 - 2t^3 between (t linear in cos theta). */
static double spot_falloff(const struct pz_light *l, double c)
{
	if (c >= l->cos_inner)
		return 1.0;
	if (c <= l->cos_outer)
		return 0.0;
	double t = (c - l->cos_outer) / (l->cos_inner - l->cos_outer);
	return t * t * (3.0 - 2.0 * t);
}

int pz_light_prepare(struct pz_light *l, char *why, size_t n)
{
	char dummy[8];
	if (!why) {
		why = dummy;
		n = sizeof dummy;
	}
	const char *nm = l->name;
#define FAIL(...) do { snprintf(why, n, __VA_ARGS__); return -1; } while (0)
	pz_free(l->tri_cdf);
	l->tri_cdf = NULL;
	pz_free(l->pick_cd);
	l->pick_cd = NULL;
	if (!(l->value >= 0.0 && isfinite(l->value)))
		FAIL("'%s': light value %g is not a non-negative number", nm, l->value);
	double ybar = pz_spectrum_y_integral(&l->spectrum);
	if (!(ybar > 0.0))
		FAIL("'%s': spectrum has no visible power", nm);
	l->norm = 1.0 / (PZ_KM * ybar);
	l->phi_v = l->i_v = l->l_v = l->area_mm2 = 0.0;
	double sides = l->two_sided ? 2.0 : 1.0;
	switch (l->kind) {
	case PZ_LIGHT_POINT:
		if (l->unit == PZ_LIGHT_LUMENS)
			l->i_v = l->value / (4.0 * M_PI);
		else if (l->unit == PZ_LIGHT_CANDELA)
			l->i_v = l->value;
		else
			FAIL("'%s': a point light takes lumens or candela", nm);
		l->phi_v = 4.0 * M_PI * l->i_v;
		break;
	case PZ_LIGHT_SPOT: {
		if (!(l->cos_outer >= -1.0 && l->cos_inner <= 1.0))
			FAIL("'%s': spot cone cosines outside [-1, 1]", nm);
		if (!(l->cos_inner >= l->cos_outer))
			FAIL("'%s': spot outer angle inside the inner one", nm);
		/* integral of the falloff over the sphere: 2 pi [(1 - ci) + (ci - co) / 2],
		 * the smoothstep averaging 1/2 over its interval */
		double omega = 2.0 * M_PI * ((1.0 - l->cos_inner) + 0.5 * (l->cos_inner - l->cos_outer));
		if (!(omega > 0.0))
			FAIL("'%s': spot cone is empty", nm);
		if (l->unit == PZ_LIGHT_LUMENS)
			l->i_v = l->value / omega;
		else if (l->unit == PZ_LIGHT_CANDELA)
			l->i_v = l->value;
		else
			FAIL("'%s': a spot light takes lumens or candela", nm);
		l->phi_v = l->i_v * omega;
		break;
	}
	case PZ_LIGHT_RECT:
	case PZ_LIGHT_MESH: {
		if (l->kind == PZ_LIGHT_RECT) {
			if (!(l->width_mm > 0.0 && l->height_mm > 0.0 && isfinite(l->width_mm) &&
			      isfinite(l->height_mm)))
				FAIL("'%s': rectangle light of size %g x %g mm", nm, l->width_mm,
				     l->height_mm);
			l->area_mm2 = l->width_mm * l->height_mm;
		} else {
			if (!l->tri || l->n_tri == 0)
				FAIL("'%s': mesh light without triangles", nm);
			l->tri_cdf = pz_malloc(l->n_tri * sizeof *l->tri_cdf);
			if (!l->tri_cdf)
				FAIL("'%s': out of memory", nm);
			double acc = 0.0;
			for (size_t k = 0; k < l->n_tri; k++) {
				const double *v0, *v1, *v2;
				double nr[3];
				tri_get(l, k, &v0, &v1, &v2, nr);
				double a = 0.5 * sqrt(pz_dot3(nr, nr));
				if (!isfinite(a))
					FAIL("'%s': triangle %zu has a non-finite vertex", nm, k);
				acc += a;
				l->tri_cdf[k] = acc;
			}
			if (!(acc > 0.0))
				FAIL("'%s': mesh light of zero area", nm);
			for (size_t k = 0; k < l->n_tri; k++)
				l->tri_cdf[k] /= acc;
			l->tri_cdf[l->n_tri - 1] = 1.0;
			l->area_mm2 = acc;
		}
		double a_m2 = l->area_mm2 * MM2;
		if (l->unit == PZ_LIGHT_LUMENS)
			l->l_v = l->value / (M_PI * a_m2 * sides);
		else if (l->unit == PZ_LIGHT_NITS)
			l->l_v = l->value;
		else
			FAIL("'%s': an area light takes lumens or cd/m^2", nm);
		l->phi_v = M_PI * a_m2 * sides * l->l_v;
		break;
	}
	case PZ_LIGHT_GONIO: {
		const struct pz_light_gonio *g = &l->gonio;
		if (!g->intensity || !g->sample || !g->pdf)
			FAIL("'%s': distribution without its functions", nm);
		if (!(g->flux_lm > 0.0 && isfinite(g->flux_lm)))
			FAIL("'%s': distribution of flux %g lm", nm, g->flux_lm);
		if (l->unit == PZ_LIGHT_TABLE) {
			if (!(l->gonio_scale >= 0.0))
				FAIL("'%s': candela scale %g is negative", nm, l->gonio_scale);
			l->i_v = l->gonio_scale;
		} else if (l->unit == PZ_LIGHT_LUMENS) {
			l->i_v = l->value / g->flux_lm;
		} else if (l->unit == PZ_LIGHT_CANDELA) {
			if (!(g->peak_cd > 0.0))
				FAIL("'%s': distribution without a peak intensity", nm);
			l->i_v = l->value / g->peak_cd;
		} else {
			FAIL("'%s': a measured distribution takes lumens, candela or its table", nm);
		}
		l->phi_v = l->i_v * g->flux_lm;
		if (g->rotational ? build_pick_table_z(l) : build_pick_table(l))
			FAIL("'%s': out of memory", nm);
		break;
	}
	default:
		FAIL("'%s': unknown light kind %d", nm, (int)l->kind);
	}
#undef FAIL
	if (why != dummy && n > 0)
		why[0] = '\0';
	return 0;
}

const char *pz_light_kind_name(enum pz_light_kind k)
{
	static const char *const names[] = { "point", "spot", "rect", "mesh", "gonio" };
	return (unsigned)k < sizeof names / sizeof names[0] ? names[k] : "unknown";
}

/* W/um (or W/(sr um), W/(m^2 sr um)) per lm (cd, cd/m^2) at wave_um. */
static double spectral(const struct pz_light *l, double wave_um)
{
	return pz_spectrum_eval(&l->spectrum, wave_um) * l->norm;
}

double pz_light_power(const struct pz_light *l, double wave_um)
{
	return l->phi_v * spectral(l, wave_um);
}

/* Luminous intensity (cd) of a delta light toward the world direction w (from
 * the light outward). */
static double delta_intensity(const struct pz_light *l, const double w[3])
{
	switch (l->kind) {
	case PZ_LIGHT_POINT:
		return l->i_v;
	case PZ_LIGHT_SPOT: {
		double ax[3];
		axis_of(l, 2, ax);
		return l->i_v * spot_falloff(l, pz_dot3(w, ax));
	}
	case PZ_LIGHT_GONIO: {
		if (l->gonio.intensity_z)
			return l->i_v * l->gonio.intensity_z(l->gonio.ctx, axis_z(l, w));
		double loc[3];
		to_local(l, w, loc);
		return l->i_v * l->gonio.intensity(l->gonio.ctx, loc);
	}
	default:
		return 0.0;
	}
}

/* The emitting normal of an area light at face (rect: the axis), unit, and
 * the face's area (mm^2). */
static void area_normal(const struct pz_light *l, size_t face, double nrm[3])
{
	if (l->kind == PZ_LIGHT_RECT) {
		axis_of(l, 2, nrm);
		return;
	}
	const double *v0, *v1, *v2;
	tri_get(l, face < l->n_tri ? face : 0, &v0, &v1, &v2, nrm);
	double s = sqrt(pz_dot3(nrm, nrm));
	for (int k = 0; k < 3; k++)
		nrm[k] = s > 0.0 ? nrm[k] / s : 0.0;
}

/* The cosine between the emitting side and w (from the light outward): |cos|
 * when two-sided, 0 behind a one-sided emitter. */
static double emit_cos(const struct pz_light *l, const double nrm[3], const double w[3])
{
	double c = pz_dot3(nrm, w);
	if (l->two_sided)
		return fabs(c);
	return c > 0.0 ? c : 0.0;
}

/* A uniform point on the area light from u[0..1]; its face index. */
static void area_point(const struct pz_light *l, const double u[2], double y[3], size_t *face)
{
	if (l->kind == PZ_LIGHT_RECT) {
		double ex[3], ey[3];
		axis_of(l, 0, ex);
		axis_of(l, 1, ey);
		double a = (u[0] - 0.5) * l->width_mm, b = (u[1] - 0.5) * l->height_mm;
		for (int k = 0; k < 3; k++)
			y[k] = l->pos[k] + a * ex[k] + b * ey[k];
		*face = 0;
		return;
	}
	/* the triangle by area (binary search in the cdf), u[0] reused inside it */
	size_t lo = 0, hi = l->n_tri - 1;
	while (lo < hi) {
		size_t mid = lo + (hi - lo) / 2;
		if (l->tri_cdf[mid] <= u[0])
			lo = mid + 1;
		else
			hi = mid;
	}
	double c0 = lo > 0 ? l->tri_cdf[lo - 1] : 0.0, c1 = l->tri_cdf[lo];
	double v = c1 > c0 ? (u[0] - c0) / (c1 - c0) : 0.5;
	if (v < 0.0)
		v = 0.0;
	if (v > 1.0)
		v = 1.0;
	const double *v0, *v1, *v2;
	double nr[3];
	tri_get(l, lo, &v0, &v1, &v2, nr);
	double sq = sqrt(v), b1 = 1.0 - sq, b2 = u[1] * sq;   /* uniform barycentrics */
	for (int k = 0; k < 3; k++)
		y[k] = (1.0 - b1 - b2) * v0[k] + b1 * v1[k] + b2 * v2[k];
	*face = lo;
}

/*
** Sampling a rectangle uniformly in the solid angle it subtends (Urena,
** Fajardo and King, "An area-preserving parametrization for spherical
** rectangles", EGSR 2013), written from the paper's equations. sph_rect_init
** sets up the spherical rectangle seen from o; it returns false (then the
** rectangle is sampled by area) when o is too near the rectangle's plane or
** the solid angle too small for the angles to be accurate: both sample_li and
** pdf_li make that choice from o alone, so they always agree.
*/
struct sph_rect {
	double o[3], x[3], y[3], z[3];
	double x0, y0, z0, x1, y1;
	double b0, b1, k, S;
};

static bool sph_rect_init(const struct pz_light *l, const double o[3], struct sph_rect *q)
{
	double ex[3], ey[3], ez[3];
	axis_of(l, 0, ex);
	axis_of(l, 1, ey);
	axis_of(l, 2, ez);
	double corner[3], d[3];
	for (int k = 0; k < 3; k++) {
		corner[k] = l->pos[k] - 0.5 * l->width_mm * ex[k] - 0.5 * l->height_mm * ey[k];
		d[k] = corner[k] - o[k];
	}
	memcpy(q->o, o, sizeof q->o);
	memcpy(q->x, ex, sizeof q->x);
	memcpy(q->y, ey, sizeof q->y);
	memcpy(q->z, ez, sizeof q->z);
	q->x0 = pz_dot3(d, ex);
	q->y0 = pz_dot3(d, ey);
	q->z0 = pz_dot3(d, ez);
	if (q->z0 > 0.0) {
		q->z0 = -q->z0;
		for (int k = 0; k < 3; k++)
			q->z[k] = -q->z[k];
	}
	q->x1 = q->x0 + l->width_mm;
	q->y1 = q->y0 + l->height_mm;
	double size = l->width_mm + l->height_mm;
	if (!(-q->z0 > 1e-6 * size))
		return false;
	/* the four corners seen from o, and the normals of the planes through o
	 * and each edge */
	double v[4][3] = { { q->x0, q->y0, q->z0 }, { q->x1, q->y0, q->z0 },
	                   { q->x1, q->y1, q->z0 }, { q->x0, q->y1, q->z0 } };
	double nn[4][3];
	for (int i = 0; i < 4; i++) {
		cross3(v[i], v[(i + 1) & 3], nn[i]);
		double m = sqrt(pz_dot3(nn[i], nn[i]));
		if (!(m > 0.0))
			return false;
		for (int k = 0; k < 3; k++)
			nn[i][k] /= m;
	}
	double g[4];
	for (int i = 0; i < 4; i++) {
		double c = -pz_dot3(nn[i], nn[(i + 1) & 3]);
		g[i] = acos(c < -1.0 ? -1.0 : (c > 1.0 ? 1.0 : c));
	}
	q->b0 = nn[0][2];
	q->b1 = nn[2][2];
	q->k = 2.0 * M_PI - g[2] - g[3];
	q->S = g[0] + g[1] - q->k;
	return q->S > 1e-3;
}

/* A point of the rectangle with uniform density 1/S in solid angle at o. */
static void sph_rect_sample(const struct sph_rect *q, const double u[2], double p[3])
{
	double au = u[0] * q->S + q->k;
	double fu = (cos(au) * q->b0 - q->b1) / sin(au);
	double cu = (fu >= 0.0 ? 1.0 : -1.0) / sqrt(fu * fu + q->b0 * q->b0);
	if (cu < -1.0)
		cu = -1.0;
	if (cu > 1.0)
		cu = 1.0;
	double xu = -(cu * q->z0) / sqrt(fmax(1e-300, 1.0 - cu * cu));
	if (xu < q->x0)
		xu = q->x0;
	if (xu > q->x1)
		xu = q->x1;
	double dd = sqrt(xu * xu + q->z0 * q->z0);
	double h0 = q->y0 / sqrt(dd * dd + q->y0 * q->y0);
	double h1 = q->y1 / sqrt(dd * dd + q->y1 * q->y1);
	double hv = h0 + u[1] * (h1 - h0), hv2 = hv * hv;
	double yv = hv2 < 1.0 - 1e-12 ? hv * dd / sqrt(1.0 - hv2) : q->y1;
	if (yv < q->y0)
		yv = q->y0;
	if (yv > q->y1)
		yv = q->y1;
	for (int k = 0; k < 3; k++)
		p[k] = q->o[k] + xu * q->x[k] + yv * q->y[k] + q->z0 * q->z[k];
}

int pz_light_sample_li(const struct pz_light *l, const double point[3], double wave_um,
                       const double u[2], struct pz_light_li *out)
{
	memset(out, 0, sizeof *out);
	double y[3];
	size_t face = 0;
	bool area = l->kind == PZ_LIGHT_RECT || l->kind == PZ_LIGHT_MESH;
	struct sph_rect q;
	bool sph = l->kind == PZ_LIGHT_RECT && sph_rect_init(l, point, &q);
	if (sph)
		sph_rect_sample(&q, u, y);
	else if (area)
		area_point(l, u, y, &face);
	else
		memcpy(y, l->pos, sizeof y);
	double d[3] = { y[0] - point[0], y[1] - point[1], y[2] - point[2] };
	double d2 = pz_dot3(d, d), dist = sqrt(d2);
	if (!(dist > 0.0))
		return -1;
	for (int k = 0; k < 3; k++)
		out->wi[k] = d[k] / dist;
	out->dist_mm = dist;
	memcpy(out->pos, y, sizeof out->pos);
	double back[3] = { -out->wi[0], -out->wi[1], -out->wi[2] };   /* light -> point */
	if (!area) {
		out->delta = true;
		out->pdf = 1.0;
		double iv = delta_intensity(l, back);
		out->li = iv * spectral(l, wave_um) / (d2 * MM2);
		return out->li > 0.0 ? 0 : -1;
	}
	double nrm[3];
	area_normal(l, face, nrm);
	double c = emit_cos(l, nrm, back);
	if (!(c > 0.0))
		return -1;
	out->pdf = sph ? 1.0 / q.S : d2 / (l->area_mm2 * c);
	out->li = l->l_v * spectral(l, wave_um);
	return out->li > 0.0 ? 0 : -1;
}

static inline double pick_weight(const struct pz_light *l, const double point[3], const double n[3])
{
	if (!pz_light_is_delta(l))
		return 0.0;
	double d[3] = { l->pos[0] - point[0], l->pos[1] - point[1], l->pos[2] - point[2] };
	double d2 = pz_dot3(d, d);
	if (!(d2 > 0.0))
		return 0.0;
	/* the cosine first: a lamp behind the face costs nothing more */
	double cn = n ? pz_dot3(n, d) : 1.0;
	if (!(cn > 0.0))
		return 0.0;
	/* one square root and one division: 1 / dist, then 1 / d2 from it */
	double inv = 1.0 / sqrt(d2), g = (n ? cn * inv : 1.0) * (inv * inv) * (1.0 / MM2);
	double back[3] = { -d[0], -d[1], -d[2] };   /* light -> point, length dist */
	if (l->kind == PZ_LIGHT_GONIO) {
		if (l->gonio.rotational) {
			return l->i_v * pick_table_z_cd(l, axis_z(l, back) * inv) * g;
		}
		double loc[3];
		to_local(l, back, loc);   /* the octahedral map needs no unit vector */
		return l->i_v * pick_table_cd(l, loc) * g;
	}
	for (int k = 0; k < 3; k++)
		back[k] *= inv;
	return delta_intensity(l, back) * g;
}

double pz_light_pick_weight(const struct pz_light *l, const double point[3], const double n[3])
{
	return pick_weight(l, point, n);
}

double pz_light_pick_weights(const struct pz_light *l, int n_light, const double point[3],
                             const double n[3], double *e)
{
	double sum = 0.0;
	for (int i = 0; i < n_light; i++) {
		e[i] = pick_weight(&l[i], point, n);
		sum += e[i];
	}
	return sum;
}

double pz_light_pdf_li(const struct pz_light *l, const double point[3], const double y[3],
                       size_t face)
{
	if (l->kind != PZ_LIGHT_RECT && l->kind != PZ_LIGHT_MESH)
		return 0.0;
	double d[3] = { point[0] - y[0], point[1] - y[1], point[2] - y[2] };
	double d2 = pz_dot3(d, d), dist = sqrt(d2);
	if (!(dist > 0.0))
		return 0.0;
	for (int k = 0; k < 3; k++)
		d[k] /= dist;
	double nrm[3];
	area_normal(l, face, nrm);
	double c = emit_cos(l, nrm, d);
	if (!(c > 0.0))
		return 0.0;
	struct sph_rect q;
	if (l->kind == PZ_LIGHT_RECT && sph_rect_init(l, point, &q))
		return 1.0 / q.S;
	return d2 / (l->area_mm2 * c);
}

double pz_light_le(const struct pz_light *l, const double y[3], size_t face, const double wo[3],
                   double wave_um)
{
	if (l->kind != PZ_LIGHT_RECT && l->kind != PZ_LIGHT_MESH)
		return 0.0;
	double nrm[3];
	area_normal(l, face, nrm);
	return emit_cos(l, nrm, wo) > 0.0 ? l->l_v * spectral(l, wave_um) : 0.0;
}

int pz_light_sample_emit(const struct pz_light *l, double wave_um, const double u[4],
                         struct pz_light_ray *ray)
{
	memset(ray, 0, sizeof *ray);
	double s = spectral(l, wave_um);
	switch (l->kind) {
	case PZ_LIGHT_POINT: {
		/* uniform over the sphere */
		double z = 1.0 - 2.0 * u[2], r = sqrt(fmax(0.0, 1.0 - z * z)), ph = 2.0 * M_PI * u[3];
		memcpy(ray->org, l->pos, sizeof ray->org);
		ray->dir[0] = r * cos(ph);
		ray->dir[1] = r * sin(ph);
		ray->dir[2] = z;
		ray->pdf_pos = 1.0;
		ray->pdf_dir = 1.0 / (4.0 * M_PI);
		ray->power = l->i_v * s / ray->pdf_dir;
		break;
	}
	case PZ_LIGHT_SPOT: {
		/* uniform over the outer cone's solid angle */
		double z = 1.0 - u[2] * (1.0 - l->cos_outer);
		double r = sqrt(fmax(0.0, 1.0 - z * z)), ph = 2.0 * M_PI * u[3];
		double loc[3] = { r * cos(ph), r * sin(ph), z };
		memcpy(ray->org, l->pos, sizeof ray->org);
		to_world(l, loc, ray->dir);
		ray->pdf_pos = 1.0;
		ray->pdf_dir = 1.0 / (2.0 * M_PI * (1.0 - l->cos_outer));
		ray->power = l->i_v * spot_falloff(l, z) * s / ray->pdf_dir;
		break;
	}
	case PZ_LIGHT_GONIO: {
		double loc[3], pdf = 0.0;
		l->gonio.sample(l->gonio.ctx, u + 2, loc, &pdf);
		memcpy(ray->org, l->pos, sizeof ray->org);
		to_world(l, loc, ray->dir);
		ray->pdf_pos = 1.0;
		ray->pdf_dir = pdf;
		if (!(pdf > 0.0))
			return -1;
		ray->power = l->i_v * l->gonio.intensity(l->gonio.ctx, loc) * s / pdf;
		break;
	}
	case PZ_LIGHT_RECT:
	case PZ_LIGHT_MESH: {
		double uu[2] = { u[0], u[1] }, side = 1.0, pside = 1.0;
		if (l->two_sided) {
			pside = 0.5;
			if (uu[0] < 0.5) {
				uu[0] *= 2.0;
			} else {
				uu[0] = 2.0 * uu[0] - 1.0;
				side = -1.0;
			}
		}
		size_t face;
		area_point(l, uu, ray->org, &face);
		double nrm[3];
		area_normal(l, face, nrm);
		for (int k = 0; k < 3; k++)
			ray->n[k] = side * nrm[k];
		/* cosine-weighted about the emitting face */
		double t1[3], t2[3];
		pz_tangent_frame(ray->n, t1, t2);
		double r = sqrt(u[2]), ph = 2.0 * M_PI * u[3], c = sqrt(fmax(0.0, 1.0 - u[2]));
		for (int k = 0; k < 3; k++)
			ray->dir[k] = r * cos(ph) * t1[k] + r * sin(ph) * t2[k] + c * ray->n[k];
		ray->pdf_pos = 1.0 / l->area_mm2;
		ray->pdf_dir = pside * c / M_PI;
		if (!(c > 0.0))
			return -1;
		/* L cos dA dw / (pdf_pos pdf_dir), with dA in m^2 */
		ray->power = l->l_v * s * c * MM2 / (ray->pdf_pos * ray->pdf_dir);
		break;
	}
	default:
		return -1;
	}
	return ray->power > 0.0 ? 0 : -1;
}
