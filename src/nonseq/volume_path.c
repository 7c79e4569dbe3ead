/*
** Monte Carlo transport through a homogeneous medium: the slab estimator and
** the point-light halo with free-flight or equiangular sampling (volume_path.h).
*/
#include "nonseq/volume_path.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/rng.h"
#include "core/vec.h"

/* Roulette: below this weight a path survives with probability ROULETTE_P. */
#define ROULETTE_W 0.1
#define ROULETTE_P 0.5
/* A path stops after this many events whatever its weight (a guard only:
 * at albedo 1 and tau 1000 a path scatters about 10^6 times). */
#define MAX_EVENTS 100000000L

struct stream {
	uint64_t seed, path, k;
};

static double rnd(struct stream *s)
{
	return pz_rng_uniform(s->seed, s->path, s->k++);
}

/* Mean and standard error of n samples from their sum and sum of squares. */
static void mean_se(double sum, double sum2, long n, double *mean, double *se)
{
	double m = sum / (double)n;
	double var = sum2 / (double)n - m * m;
	*mean = m;
	*se = n > 1 && var > 0.0 ? sqrt(var / (double)(n - 1)) : 0.0;
}

enum pz_pmedium_method pz_vol_choose(const struct pz_pmedium *m, double wave_um, double size_mm,
                                     char *why, size_t n)
{
	struct pz_pmedium_coef c;
	pz_pmedium_coef(m, wave_um, &c);
	double str = c.sigma_a + c.sigma_s * (1.0 - c.g);
	double tau = str * size_mm;
	enum pz_pmedium_method r = m->method;
	const char *how = "forced by the scene";
	if (r == PZ_PMEDIUM_AUTO) {
		r = tau >= 10.0 && c.albedo >= 0.9 ? PZ_PMEDIUM_DIFFUSION : PZ_PMEDIUM_PATH;
		how = "chosen";
	}
	if (why && n)
		snprintf(why, n, "%s (%s): transport optical depth %.3g across %.4g mm, albedo %.4g, g %.3g",
		         r == PZ_PMEDIUM_DIFFUSION ? "diffusion random walk" : "path tracing", how, tau,
		         size_mm, c.albedo, c.g);
	return r;
}

double pz_vol_jump_radius(const struct pz_pmedium_coef *c, double r_boundary, double *survival)
{
	double str = c->sigma_a + c->sigma_s * (1.0 - c->g);
	if (!(str > 0.0))
		return 0.0;
	double R = r_boundary - PZ_VOL_JUMP_MARGIN / str;
	if (!(R >= PZ_VOL_JUMP_MIN / str))
		return 0.0;
	double k = sqrt(3.0 * c->sigma_a * str);
	double kr = k * R;
	*survival = kr < 1e-8 ? 1.0 : kr > 700.0 ? 0.0 : kr / sinh(kr);
	return R;
}

/* Mean displacement along the incoming direction of a walk after a collision:
 * sum over k >= 1 of g^k / sigma_t (albedo 1). */
static double jump_shift(const struct pz_pmedium_coef *c)
{
	return c->sigma_t > 0.0 && c->g > 0.0 ? c->g / ((1.0 - c->g) * c->sigma_t) : 0.0;
}

int pz_vol_slab_trace(const struct pz_pmedium *m, double wave_um, double thickness, double mu0,
                      long n, uint64_t seed, struct pz_vol_slab_result *out)
{
	return pz_vol_slab_trace_method(m, wave_um, thickness, mu0, n, seed, PZ_PMEDIUM_PATH, out);
}

int pz_vol_slab_trace_method(const struct pz_pmedium *m, double wave_um, double thickness,
                             double mu0, long n, uint64_t seed, enum pz_pmedium_method method,
                             struct pz_vol_slab_result *out)
{
	bool jumps = method == PZ_PMEDIUM_DIFFUSION;
	if (!m || !out || n < 1 || !(thickness > 0.0) || !(mu0 >= 0.0 && mu0 <= 1.0))
		return -1;
	struct pz_pmedium_coef c;
	pz_pmedium_coef(m, wave_um, &c);
	double sr = 0, sr2 = 0, st = 0, st2 = 0, sd = 0;
	double events = 0;
	for (long i = 0; i < n; i++) {
		struct stream s = { seed, (uint64_t)i, 0 };
		double d[3];
		if (mu0 > 0.0) {
			d[0] = sqrt(fmax(0.0, 1.0 - mu0 * mu0));
			d[1] = 0.0;
			d[2] = mu0;
		} else {
			/* cosine-weighted: mu = sqrt(u) */
			double mu = sqrt(rnd(&s)), phi = 2.0 * M_PI * rnd(&s);
			double sn = sqrt(fmax(0.0, 1.0 - mu * mu));
			d[0] = sn * cos(phi);
			d[1] = sn * sin(phi);
			d[2] = mu;
		}
		double z = 0.0, w = 1.0;
		long k = 0;
		for (;;) {
			double dist = pz_pmedium_sample_distance(c.sigma_t, rnd(&s));
			double zn = z + dist * d[2];
			if (zn <= 0.0 || zn >= thickness || !isfinite(zn)) {
				bool top = zn <= 0.0 && d[2] < 0.0;
				if (k == 0)
					sd += 1.0;
				else if (top) {
					sr += w;
					sr2 += w * w;
				} else {
					st += w;
					st2 += w * w;
				}
				break;
			}
			z = zn;
			k++;
			w *= c.albedo;
			if (w <= 0.0 || k >= MAX_EVENTS)
				break;
			if (w < ROULETTE_W) {
				if (rnd(&s) >= ROULETTE_P)
					break;
				w /= ROULETTE_P;
			}
			/* the sphere is centred where the walk's memory of its direction
			 * takes it on average: g / ((1 - g) sigma_t) further along d */
			double zc = jumps ? z + d[2] * jump_shift(&c) : z;
			double surv, R = jumps && zc > 0.0 && zc < thickness
			               ? pz_vol_jump_radius(&c, fmin(zc, thickness - zc), &surv) : 0.0;
			if (R > 0.0) {
				/* to a uniform point of the sphere, then an isotropic direction; the
				 * albedo weight of this collision stays (it happened) */
				double cz = 2.0 * rnd(&s) - 1.0;
				z = zc + R * cz;
				w *= surv;
				double mu = 2.0 * rnd(&s) - 1.0, phi = 2.0 * M_PI * rnd(&s);
				double sn = sqrt(fmax(0.0, 1.0 - mu * mu));
				d[0] = sn * cos(phi);
				d[1] = sn * sin(phi);
				d[2] = mu;
				continue;
			}
			double wi[3] = { d[0], d[1], d[2] };
			double u1 = rnd(&s), u2 = rnd(&s);
			pz_hg_sample(c.g, wi, u1, u2, d);
		}
		events += (double)k;
	}
	memset(out, 0, sizeof *out);
	mean_se(sr, sr2, n, &out->r, &out->r_se);
	mean_se(st, st2, n, &out->t, &out->t_se);
	mean_se(sd, sd, n, &out->t_direct, &out->t_direct_se);
	out->absorbed = 1.0 - out->r - out->t - out->t_direct;
	out->mean_events = events / (double)n;
	return 0;
}

double pz_vol_equiangular(const double o[3], const double d[3], double tmax, const double lp[3],
                          double u, double *pdf)
{
	double v[3] = { lp[0] - o[0], lp[1] - o[1], lp[2] - o[2] };
	double t0 = pz_dot3(v, d);
	double f[3] = { v[0] - t0 * d[0], v[1] - t0 * d[1], v[2] - t0 * d[2] };
	double h = sqrt(pz_dot3(f, f));
	if (!(h > 1e-12 * (fabs(t0) + 1.0))) {
		*pdf = isfinite(tmax) ? 1.0 / tmax : 0.0;   /* on the line: uniform fallback */
		return isfinite(tmax) ? u * tmax : 0.0;
	}
	double a = atan2(-t0, h);
	double b = isfinite(tmax) ? atan2(tmax - t0, h) : 0.5 * M_PI;
	double th = a + u * (b - a);
	double t = t0 + h * tan(th);
	if (t < 0.0)
		t = 0.0;
	if (t > tmax)
		t = tmax;
	double e = t - t0;
	*pdf = h / ((b - a) * (h * h + e * e));
	return t;
}

/* The ray parameter t0 of lp's foot on the ray's line and lp's distance h from it. */
static void foot(const double o[3], const double d[3], const double lp[3], double *t0, double *h)
{
	double v[3] = { lp[0] - o[0], lp[1] - o[1], lp[2] - o[2] };
	*t0 = pz_dot3(v, d);
	double f[3] = { v[0] - *t0 * d[0], v[1] - *t0 * d[1], v[2] - *t0 * d[2] };
	*h = sqrt(pz_dot3(f, f));
}

double pz_vol_equiangular_pdf(const double o[3], const double d[3], double tmax,
                              const double lp[3], double t)
{
	if (!(t >= 0.0 && t <= tmax))
		return 0.0;
	double t0, h;
	foot(o, d, lp, &t0, &h);
	if (!(h > 1e-12 * (fabs(t0) + 1.0)))
		return isfinite(tmax) ? 1.0 / tmax : 0.0;
	double a = atan2(-t0, h);
	double b = isfinite(tmax) ? atan2(tmax - t0, h) : 0.5 * M_PI;
	double e = t - t0;
	return h / ((b - a) * (h * h + e * e));
}

/* mu(t) = (t0 - t) / sqrt(h^2 + (t - t0)^2), decreasing in t. */
static double mu_at(double t0, double h, double t)
{
	if (isinf(t))
		return -1.0;
	double e = t0 - t;
	return e / sqrt(h * h + e * e);
}

double pz_vol_phase_line(const double o[3], const double d[3], double tmax, const double lp[3],
                         double g, double u, double *pdf)
{
	double t0, h;
	foot(o, d, lp, &t0, &h);
	*pdf = 0.0;
	if (!(h > 1e-12 * (fabs(t0) + 1.0)))
		return 0.0;
	double ma = mu_at(t0, h, 0.0), mb = mu_at(t0, h, tmax);
	double Fa = pz_hg_cdf(g, ma), Fb = pz_hg_cdf(g, mb);
	if (!(Fa > Fb))
		return 0.0;
	double mu = pz_hg_sample_mu(g, Fb + u * (Fa - Fb));
	if (mu > ma)
		mu = ma;
	if (mu < mb)
		mu = mb;
	double s2 = 1.0 - mu * mu;
	if (!(s2 > 0.0))
		return 0.0;
	double t = t0 - h * mu / sqrt(s2);
	if (t < 0.0)
		t = 0.0;
	if (t > tmax)
		t = tmax;
	*pdf = pz_vol_phase_line_pdf(o, d, tmax, lp, g, t);
	return t;
}

double pz_vol_phase_line_pdf(const double o[3], const double d[3], double tmax,
                             const double lp[3], double g, double t)
{
	if (!(t >= 0.0 && t <= tmax))
		return 0.0;
	double t0, h;
	foot(o, d, lp, &t0, &h);
	if (!(h > 1e-12 * (fabs(t0) + 1.0)))
		return 0.0;
	double Fa = pz_hg_cdf(g, mu_at(t0, h, 0.0)), Fb = pz_hg_cdf(g, mu_at(t0, h, tmax));
	if (!(Fa > Fb))
		return 0.0;
	double mu = mu_at(t0, h, t);
	/* density in mu 2 pi p(mu), |dmu/dt| = (1 - mu^2)^(3/2) / h */
	double s2 = fmax(0.0, 1.0 - mu * mu);
	return 2.0 * M_PI * pz_hg_eval(g, mu) / (Fa - Fb) * s2 * sqrt(s2) / h;
}

double pz_vol_point_line(const double o[3], const double d[3], double tmax, const double lp[3],
                         double g, double u0, double u1, double *pdf)
{
	double t, p;
	if (u0 < 0.5)
		t = pz_vol_equiangular(o, d, tmax, lp, u1, &p);
	else
		t = pz_vol_phase_line(o, d, tmax, lp, g, u1, &p);
	*pdf = 0.5 * (pz_vol_equiangular_pdf(o, d, tmax, lp, t) +
	              pz_vol_phase_line_pdf(o, d, tmax, lp, g, t));
	return t;
}

/* The phase table of pz_vol_phase_table: bin values v[0..N-1] and their sum;
 * false when lp is on the line or the range is empty. */
static bool phase_table(double t0, double h, double tmax, double g, double *a, double *b,
                        double v[PZ_VOL_TABLE_BINS], double *sum)
{
	if (!(h > 1e-12 * (fabs(t0) + 1.0)))
		return false;
	*a = atan2(-t0, h);
	*b = isfinite(tmax) ? atan2(tmax - t0, h) : 0.5 * M_PI;
	if (!(*b > *a))
		return false;
	double dth = (*b - *a) / PZ_VOL_TABLE_BINS, prev = pz_hg_eval(g, -sin(*a));
	/* sin at the bin edges by the angle-addition recurrence (no sin per bin) */
	double sn = sin(*a), cs = cos(*a), sd = sin(dth), cd = cos(dth);
	*sum = 0.0;
	for (int k = 0; k < PZ_VOL_TABLE_BINS; k++) {
		double s1 = sn * cd + cs * sd;
		cs = cs * cd - sn * sd;
		sn = s1;
		double next = pz_hg_eval(g, -fmax(-1.0, fmin(1.0, sn)));
		v[k] = fmax(prev, next);
		*sum += v[k];
		prev = next;
	}
	return *sum > 0.0;
}

/* Sample t from a built table (pz_vol_phase_table); its density in *pdf. */
static double table_sample(double t0, double h, double tmax, double a, double b, const double *v,
                           double sum, double u, double *pdf)
{
	double x = u * sum;
	int k = 0;
	while (k < PZ_VOL_TABLE_BINS - 1 && x >= v[k]) {
		x -= v[k];
		k++;
	}
	double f = v[k] > 0.0 ? fmin(1.0, fmax(0.0, x / v[k])) : 0.5;
	double dth = (b - a) / PZ_VOL_TABLE_BINS, th = a + (k + f) * dth;
	double t = t0 + h * tan(th);
	if (t < 0.0)
		t = 0.0;
	if (t > tmax)
		t = tmax;
	/* density in theta v_k / (sum dth); dt / dtheta = h / cos^2 */
	double c = cos(th);
	*pdf = v[k] / (sum * dth) * c * c / h;
	return t;
}

/* The density of a built table at t in [0, tmax]. */
static double table_pdf(double t0, double h, double a, double b, const double *v, double sum,
                        double t)
{
	double th = atan2(t - t0, h), dth = (b - a) / PZ_VOL_TABLE_BINS;
	int k = (int)floor((th - a) / dth);
	k = k < 0 ? 0 : k >= PZ_VOL_TABLE_BINS ? PZ_VOL_TABLE_BINS - 1 : k;
	double c = cos(th);
	return v[k] / (sum * dth) * c * c / h;
}

double pz_vol_phase_table(const double o[3], const double d[3], double tmax, const double lp[3],
                          double g, double u, double *pdf)
{
	double t0, h, a, b, v[PZ_VOL_TABLE_BINS], sum;
	foot(o, d, lp, &t0, &h);
	if (!phase_table(t0, h, tmax, g, &a, &b, v, &sum)) {
		*pdf = isfinite(tmax) ? 1.0 / tmax : 0.0;
		return isfinite(tmax) ? u * tmax : 0.0;
	}
	return table_sample(t0, h, tmax, a, b, v, sum, u, pdf);
}

double pz_vol_phase_table_pdf(const double o[3], const double d[3], double tmax,
                              const double lp[3], double g, double t)
{
	if (!(t >= 0.0 && t <= tmax))
		return 0.0;
	double t0, h, a, b, v[PZ_VOL_TABLE_BINS], sum;
	foot(o, d, lp, &t0, &h);
	if (!phase_table(t0, h, tmax, g, &a, &b, v, &sum))
		return isfinite(tmax) ? 1.0 / tmax : 0.0;
	return table_pdf(t0, h, a, b, v, sum, t);
}

double pz_vol_point_table(const double o[3], const double d[3], double tmax, const double lp[3],
                          double g, double u0, double u1, double *pdf)
{
	double t0, h, a, b, v[PZ_VOL_TABLE_BINS], sum, t, p;
	foot(o, d, lp, &t0, &h);
	if (!phase_table(t0, h, tmax, g, &a, &b, v, &sum)) {
		/* on the line: both are uniform */
		*pdf = isfinite(tmax) ? 1.0 / tmax : 0.0;
		return isfinite(tmax) ? u1 * tmax : 0.0;
	}
	/* one table for the sample and the mixture density */
	if (u0 < 0.75)
		t = table_sample(t0, h, tmax, a, b, v, sum, u1, &p);
	else
		t = pz_vol_equiangular(o, d, tmax, lp, u1, &p);
	*pdf = 0.75 * (t >= 0.0 && t <= tmax ? table_pdf(t0, h, a, b, v, sum, t) : 0.0) +
	       0.25 * pz_vol_equiangular_pdf(o, d, tmax, lp, t);
	return t;
}

/* NEE from x toward the point light: the radiance scattered at x into the
 * direction of travel -d (d the path's direction at x), per unit sigma_s. */
static double nee_point(const struct pz_pmedium_coef *c, const double x[3], const double d[3],
                        const struct pz_vol_point_light *l)
{
	double v[3] = { l->pos[0] - x[0], l->pos[1] - x[1], l->pos[2] - x[2] };
	double r2 = pz_dot3(v, v);
	double r = sqrt(r2);
	if (!(r > 0.0))
		return 0.0;
	/* light travels along -v/r, then toward the viewer along -d: cos = v.d / r */
	double mu = pz_dot3(v, d) / r;
	return pz_hg_eval(c->g, mu) * l->intensity * exp(-c->sigma_t * r) / r2;
}

int pz_vol_halo(const struct pz_pmedium *m, double wave_um, const double o[3], const double d[3],
                double tmax, const struct pz_vol_point_light *light, enum pz_vol_strategy strat,
                int max_bounces, long n, uint64_t seed, struct pz_vol_estimate *out)
{
	if (!m || !o || !d || !light || !out || n < 1 || max_bounces < 1 || !(tmax > 0.0))
		return -1;
	struct pz_pmedium_coef c;
	pz_pmedium_coef(m, wave_um, &c);
	if (!(c.sigma_t > 0.0)) {
		out->mean = out->se = 0.0;
		return 0;
	}
	double sum = 0.0, sum2 = 0.0;
	double pnone = -expm1(-c.sigma_t * tmax);   /* P(event in [0, tmax]) */
	for (long i = 0; i < n; i++) {
		struct stream s = { seed, (uint64_t)i, 0 };
		double t, pdf;
		double u = rnd(&s);
		if (strat == PZ_VOL_EQUIANGULAR) {
			t = pz_vol_equiangular(o, d, tmax, light->pos, u, &pdf);
		} else if (strat == PZ_VOL_EQUIANGULAR_PHASE) {
			t = pz_vol_point_line(o, d, tmax, light->pos, c.g, u, rnd(&s), &pdf);
		} else if (strat == PZ_VOL_EQUIANGULAR_TABLE) {
			t = pz_vol_point_table(o, d, tmax, light->pos, c.g, u, rnd(&s), &pdf);
		} else {
			/* free flight truncated to the segment */
			t = -log1p(-u * pnone) / c.sigma_t;
			if (t > tmax)
				t = tmax;
			pdf = c.sigma_t * exp(-c.sigma_t * t) / pnone;
		}
		if (!(pdf > 0.0))
			continue;
		/* throughput to the first vertex: T(t) sigma_s / pdf */
		double beta = exp(-c.sigma_t * t) * c.sigma_s / pdf;
		double x[3] = { o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2] };
		double dir[3] = { d[0], d[1], d[2] };
		double L = beta * nee_point(&c, x, dir, light);
		double beta0 = beta;
		for (int b = 1; b < max_bounces; b++) {
			double wi[3] = { dir[0], dir[1], dir[2] };
			double u1 = rnd(&s), u2 = rnd(&s);
			pz_hg_sample(c.g, wi, u1, u2, dir);   /* phase / pdf = 1 */
			double dist = pz_pmedium_sample_distance(c.sigma_t, rnd(&s));
			for (int k = 0; k < 3; k++)
				x[k] += dist * dir[k];
			beta *= c.albedo;   /* T sigma_s / (sigma_t T) */
			if (beta < ROULETTE_W * beta0) {
				if (rnd(&s) >= ROULETTE_P)
					break;
				beta /= ROULETTE_P;
			}
			L += beta * nee_point(&c, x, dir, light);
		}
		sum += L;
		sum2 += L * L;
	}
	mean_se(sum, sum2, n, &out->mean, &out->se);
	return 0;
}
