/*
** Surface materials: energy split, sampling, evaluation and pdf at one
** wavelength (see material.h for the conventions).
*/
#include "nonseq/material.h"
#include "core/vec.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* ---------------------------------------------------------------- vectors */

/* The local geometry of one incidence: ns faces the incident side. */
struct incid {
	double ns[3];
	double cos_i;        /* dot(-wi, ns), in [0, 1] */
	double wr[3];        /* mirror direction */
	double wt[3];        /* refracted direction (= wr when tir) */
	double cos_t;
	bool tir;
};

static int incidence(const double wi[3], const double n[3], double n1, double n2,
                     struct incid *g)
{
	double c = -pz_dot3(wi, n);
	double sgn = c >= 0.0 ? 1.0 : -1.0;
	for (int k = 0; k < 3; k++)
		g->ns[k] = sgn * n[k];
	c = fabs(c);
	if (c > 1.0)
		c = 1.0;
	g->cos_i = c;
	for (int k = 0; k < 3; k++)
		g->wr[k] = wi[k] + 2.0 * c * g->ns[k];
	double eta = (n1 > 0.0 && n2 > 0.0) ? n1 / n2 : 1.0;
	double s2t = eta * eta * (1.0 - c * c);
	if (s2t >= 1.0) {
		g->tir = true;
		g->cos_t = 0.0;
		memcpy(g->wt, g->wr, sizeof g->wt);
	} else {
		g->tir = false;
		g->cos_t = sqrt(1.0 - s2t);
		for (int k = 0; k < 3; k++)
			g->wt[k] = eta * wi[k] + (eta * c - g->cos_t) * g->ns[k];
	}
	return c > 0.0 ? 0 : -1;
}

/* ---------------------------------------------------------------- optics */

double pz_fresnel(double n1, double n2, double cos_i, double *rs, double *rp)
{
	if (cos_i < 0.0)
		cos_i = 0.0;
	if (cos_i > 1.0)
		cos_i = 1.0;
	double s2t = (n1 / n2) * (n1 / n2) * (1.0 - cos_i * cos_i);
	double Rs = 1.0, Rp = 1.0;
	if (s2t < 1.0) {
		double ct = sqrt(1.0 - s2t);
		double as = (n1 * cos_i - n2 * ct) / (n1 * cos_i + n2 * ct);
		double ap = (n2 * cos_i - n1 * ct) / (n2 * cos_i + n1 * ct);
		Rs = as * as;
		Rp = ap * ap;
	}
	if (rs)
		*rs = Rs;
	if (rp)
		*rp = Rp;
	return 0.5 * (Rs + Rp);
}

/* cos(theta) in a medium of index nj for the invariant s = n1 sin(theta_1):
 * real when propagating, -i sqrt(..) when evanescent (the decaying branch of
 * the exp(-i delta) convention). */
static double complex cos_in(double s, double nj)
{
	double q = 1.0 - (s / nj) * (s / nj);
	return q >= 0.0 ? CMPLX(sqrt(q), 0.0) : CMPLX(0.0, -sqrt(-q));
}

/*
** One layer between two media (Born and Wolf 1.6; Macleod, Thin-Film Optical
** Filters, ch. 2): with the tilted admittances eta = n cos(theta) (s) and
** n / cos(theta) (p), r = (r01 + r12 e^(-2 i delta)) / (1 + r01 r12 e^(-2 i delta)),
** delta = 2 pi nl d cos(theta_l) / lambda.
*/
double pz_thin_film(double n1, double nl, double n2, double d_um, double cos_i, double wave_um,
                    double *rs, double *rp)
{
	if (cos_i < 0.0)
		cos_i = 0.0;
	if (cos_i > 1.0)
		cos_i = 1.0;
	double s = n1 * sqrt(1.0 - cos_i * cos_i);
	double Rs = 1.0, Rp = 1.0;
	if (s < n2) {
		double complex c0 = cos_i, cl = cos_in(s, nl), c2 = cos_in(s, n2);
		double complex e = cexp(CMPLX(0.0, -4.0 * M_PI * nl * d_um / wave_um) * cl);
		double complex es[3] = { n1 * c0, nl * cl, n2 * c2 };
		double complex ep[3] = { n1 / c0, nl / cl, n2 / c2 };
		for (int pol = 0; pol < 2; pol++) {
			const double complex *y = pol == 0 ? es : ep;
			double complex r01 = (y[0] - y[1]) / (y[0] + y[1]);
			double complex r12 = (y[1] - y[2]) / (y[1] + y[2]);
			double complex r = (r01 + r12 * e) / (1.0 + r01 * r12 * e);
			double R = creal(r * conj(r));
			if (R > 1.0)
				R = 1.0;
			if (pol == 0)
				Rs = R;
			else
				Rp = R;
		}
		if (cos_i == 0.0)
			Rs = Rp = 1.0;     /* grazing: the p admittance n / cos is infinite */
	}
	if (rs)
		*rs = Rs;
	if (rp)
		*rp = Rp;
	return 0.5 * (Rs + Rp);
}

/* ---------------------------------------------------------------- ABg */

/* The ABg radial integrand r BSDF(r) = A r / (B + r^g). */
static double abg_radial(const struct pz_material *m, double r)
{
	return m->abg_a * r / (m->abg_b + pow(r, m->abg_g));
}

/* Simpson's rule with 2k panels on [a, b]. */
static double abg_simpson(const struct pz_material *m, double a, double b, int k)
{
	int np = 2 * k;
	double h = (b - a) / np, s = abg_radial(m, a) + abg_radial(m, b);
	for (int i = 1; i < np; i++)
		s += (i & 1 ? 4.0 : 2.0) * abg_radial(m, a + i * h);
	return s * h / 3.0;
}

/* Table bin k with rad[k] <= r < rad[k + 1] (clamped). */
static int abg_bin(const struct pz_material *m, double r)
{
	int lo = 0, hi = PZ_ABG_TABLE;
	if (r >= m->abg_rad[hi])
		return hi - 1;
	while (hi - lo > 1) {
		int mid = (lo + hi) / 2;
		if (m->abg_rad[mid] <= r)
			lo = mid;
		else
			hi = mid;
	}
	return lo;
}

/* integral_0^r A r' / (B + r'^g) dr', exactly to the quadrature's precision. */
static double abg_cum_at(const struct pz_material *m, double r)
{
	if (r <= 0.0)
		return 0.0;
	int k = abg_bin(m, r);
	return m->abg_cum[k] + abg_simpson(m, m->abg_rad[k], fmin(r, m->abg_rad[k + 1]), 4);
}

/* Distance from beta0 = (s, 0) to the unit circle along the direction phi. */
static double disc_reach(double s, double phi)
{
	double c = cos(phi);
	double q = s * s * c * c + 1.0 - s * s;
	return -s * c + sqrt(q > 0.0 ? q : 0.0);
}

double pz_material_abg_tis_exact(const struct pz_material *m, double sin_i)
{
	if (m->kind != PZ_MAT_ABG || !(m->abg_a > 0.0))
		return 0.0;
	if (sin_i < 0.0)
		sin_i = 0.0;
	if (sin_i > 1.0)
		sin_i = 1.0;
	/* Symmetric in phi about the plane of incidence: 2 * integral over [0, pi],
	 * Simpson on 256 panels (the integrand is smooth and periodic). */
	const int np = 256;
	double h = M_PI / np, s = 0.0;
	for (int i = 0; i <= np; i++) {
		double w = (i == 0 || i == np) ? 1.0 : (i & 1 ? 4.0 : 2.0);
		s += w * abg_cum_at(m, disc_reach(sin_i, i * h));
	}
	return 2.0 * s * h / 3.0;
}

double pz_material_abg_tis(const struct pz_material *m, double sin_i)
{
	if (m->kind != PZ_MAT_ABG)
		return 0.0;
	if (sin_i < 0.0)
		sin_i = 0.0;
	if (sin_i > 1.0)
		sin_i = 1.0;
	double x = asin(sin_i) * (180.0 / M_PI);
	int k = (int)x;
	if (k >= PZ_ABG_TIS)
		k = PZ_ABG_TIS - 1;
	double f = x - k;
	return (1.0 - f) * m->abg_tis[k] + f * m->abg_tis[k + 1];
}

/* Radial density of the ABg sampler at r (per unit r), from the table. */
static double abg_radial_pdf(const struct pz_material *m, double r)
{
	double tot = m->abg_cum[PZ_ABG_TABLE];
	if (!(tot > 0.0) || r < 0.0 || r >= m->abg_rad[PZ_ABG_TABLE])
		return 0.0;
	int k = abg_bin(m, r);
	return (m->abg_cum[k + 1] - m->abg_cum[k]) / (tot * (m->abg_rad[k + 1] - m->abg_rad[k]));
}

/* The length of the arc of directions phi about beta0 (|beta0| = s) along which
 * beta0 + r (cos phi, sin phi) stays inside the unit disc: 2 pi while r <= 1 - s,
 * 0 from r >= 1 + s; the sampler draws phi uniformly on it. */
static double abg_arc(double s, double r)
{
	if (r <= 1.0 - s)
		return 2.0 * M_PI;
	if (r >= 1.0 + s)
		return 0.0;
	double c = (1.0 - s * s - r * r) / (2.0 * s * r);     /* inside when cos phi < c */
	if (c >= 1.0)
		return 2.0 * M_PI;
	if (c <= -1.0)
		return 0.0;
	return 2.0 * M_PI - 2.0 * acos(c);
}

/* ---------------------------------------------------------------- constructors */

static void mat_base(struct pz_material *m, enum pz_material_kind kind, const char *name)
{
	memset(m, 0, sizeof *m);
	m->kind = kind;
	if (name)
		snprintf(m->name, sizeof m->name, "%s", name);
}

void pz_material_init_absorber(struct pz_material *m, const char *name)
{
	mat_base(m, PZ_MAT_ABSORBER, name);
}

void pz_material_init_dielectric(struct pz_material *m, const char *name)
{
	mat_base(m, PZ_MAT_DIELECTRIC, name);
}

void pz_material_init_fixed(struct pz_material *m, const char *name, double r, double t)
{
	mat_base(m, PZ_MAT_FIXED, name);
	m->r = r;
	m->t = t;
}

void pz_material_init_coated(struct pz_material *m, const char *name, double coat_n,
                             double coat_um)
{
	mat_base(m, PZ_MAT_COATED, name);
	m->coat_n = coat_n;
	m->coat_um = coat_um;
}

void pz_material_init_mirror(struct pz_material *m, const char *name, double r)
{
	mat_base(m, PZ_MAT_MIRROR, name);
	m->r = r;
}

void pz_material_init_lambert(struct pz_material *m, const char *name, double rho_r,
                              double rho_t)
{
	mat_base(m, PZ_MAT_LAMBERT, name);
	m->r = rho_r;
	m->t = rho_t;
}

/*
** The radial grid: 0, then log-spaced from 1e-4 of the lobe's knee B^(1/g)
** (where the BSDF falls to half its peak) to 2, the largest |beta - beta0|
** inside the unit disc; the cumulative integral bin by bin with Simpson.
*/
void pz_material_init_abg(struct pz_material *m, const char *name, double a, double b, double g,
                          double r)
{
	mat_base(m, PZ_MAT_ABG, name);
	m->abg_a = a;
	m->abg_b = b;
	m->abg_g = g;
	m->r = r;
	if (!(a > 0.0 && b > 0.0 && g >= 0.0 && g <= 4.0))
		return;
	double knee = g > 0.0 ? pow(b, 1.0 / g) : 1.0;
	double r0 = fmin(1e-4 * knee, 1e-3);
	double lr0 = log(r0), lr1 = log(2.0);
	m->abg_rad[0] = 0.0;
	for (int k = 1; k <= PZ_ABG_TABLE; k++)
		m->abg_rad[k] = exp(lr0 + (lr1 - lr0) * (k - 1) / (PZ_ABG_TABLE - 1));
	m->abg_rad[PZ_ABG_TABLE] = 2.0;
	m->abg_cum[0] = 0.0;
	for (int k = 0; k < PZ_ABG_TABLE; k++)
		m->abg_cum[k + 1] = m->abg_cum[k] + abg_simpson(m, m->abg_rad[k], m->abg_rad[k + 1], 8);
	for (int k = 0; k <= PZ_ABG_TIS; k++)
		m->abg_tis[k] = pz_material_abg_tis_exact(m, sin(k * M_PI / 180.0));
}

const char *pz_material_kind_name(enum pz_material_kind k)
{
	static const char *const names[PZ_MAT__COUNT] = {
		"absorber", "dielectric", "fixed", "coated", "mirror", "lambert", "abg"
	};
	return (unsigned)k < PZ_MAT__COUNT ? names[k] : "unknown";
}

/* ---------------------------------------------------------------- split */

static void split_at(const struct pz_material *m, const struct incid *g, double n1, double n2,
                     double wave_um, struct pz_split *o)
{
	o->spec_r = o->spec_t = o->diff_r = o->diff_t = o->absorbed = 0.0;
	o->tir = g->tir;
	memcpy(o->wo_r, g->wr, sizeof o->wo_r);
	memcpy(o->wo_t, g->wt, sizeof o->wo_t);
	switch (m->kind) {
	case PZ_MAT_ABSORBER:
		o->absorbed = 1.0;
		break;
	case PZ_MAT_DIELECTRIC: {
		double R = g->tir ? 1.0 : pz_fresnel(n1, n2, g->cos_i, NULL, NULL);
		o->spec_r = R;
		o->spec_t = 1.0 - R;
		break;
	}
	case PZ_MAT_FIXED:
		if (g->tir) {
			o->spec_r = m->r + m->t;
		} else {
			o->spec_r = m->r;
			o->spec_t = m->t;
		}
		o->absorbed = 1.0 - m->r - m->t;
		break;
	case PZ_MAT_COATED: {
		double R = g->tir ? 1.0
		                  : pz_thin_film(n1, m->coat_n, n2, m->coat_um / (4.0 * m->coat_n),
		                                 g->cos_i, wave_um, NULL, NULL);
		o->spec_r = R;
		o->spec_t = 1.0 - R;
		break;
	}
	case PZ_MAT_MIRROR:
		o->spec_r = m->r;
		o->absorbed = 1.0 - m->r;
		break;
	case PZ_MAT_LAMBERT:
		o->diff_r = m->r;
		o->diff_t = m->t;
		o->absorbed = 1.0 - m->r - m->t;
		break;
	case PZ_MAT_ABG: {
		double tis = pz_material_abg_tis(m, sqrt(fmax(0.0, 1.0 - g->cos_i * g->cos_i)));
		o->diff_r = tis;
		o->spec_r = m->r - tis;
		o->absorbed = 1.0 - m->r;
		break;
	}
	default:
		o->absorbed = 1.0;
		break;
	}
	if (o->spec_t == 0.0)
		memcpy(o->wo_t, g->wr, sizeof o->wo_t);
}

void pz_material_split(const struct pz_material *m, const double wi[3], const double n[3],
                       double n1, double n2, double wave_um, struct pz_split *out)
{
	struct incid g;
	incidence(wi, n, n1, n2, &g);
	split_at(m, &g, n1, n2, wave_um, out);
}

/* ---------------------------------------------------------------- check */

int pz_material_check(const struct pz_material *m, char *why, size_t n)
{
	char dummy[8];
	if (!why) {
		why = dummy;
		n = sizeof dummy;
	}
	const char *nm = m->name;
#define FAIL(...) do { snprintf(why, n, __VA_ARGS__); return -1; } while (0)
	if ((unsigned)m->kind >= PZ_MAT__COUNT)
		FAIL("'%s': unknown material kind %d", nm, (int)m->kind);
	switch (m->kind) {
	case PZ_MAT_FIXED:
	case PZ_MAT_LAMBERT:
		if (!(m->r >= 0.0 && m->r <= 1.0))
			FAIL("'%s': reflectance %g outside [0, 1]", nm, m->r);
		if (!(m->t >= 0.0 && m->t <= 1.0))
			FAIL("'%s': transmittance %g outside [0, 1]", nm, m->t);
		if (m->r + m->t > 1.0 + 1e-12)
			FAIL("'%s': r + t = %g exceeds 1", nm, m->r + m->t);
		break;
	case PZ_MAT_MIRROR:
		if (!(m->r >= 0.0 && m->r <= 1.0))
			FAIL("'%s': reflectance %g outside [0, 1]", nm, m->r);
		break;
	case PZ_MAT_COATED:
		if (!(m->coat_n >= 1.0 && m->coat_n < 10.0))
			FAIL("'%s': coating index %g outside [1, 10)", nm, m->coat_n);
		if (!(m->coat_um > 0.0 && m->coat_um < 100.0))
			FAIL("'%s': coating design wavelength %g um not in (0, 100)", nm, m->coat_um);
		break;
	case PZ_MAT_ABG:
		if (!(m->r >= 0.0 && m->r <= 1.0))
			FAIL("'%s': reflectance %g outside [0, 1]", nm, m->r);
		if (!(m->abg_a >= 0.0 && isfinite(m->abg_a)))
			FAIL("'%s': ABg A = %g is not a non-negative number", nm, m->abg_a);
		if (!(m->abg_b > 0.0 && isfinite(m->abg_b)))
			FAIL("'%s': ABg B = %g is not positive", nm, m->abg_b);
		if (!(m->abg_g >= 0.0 && m->abg_g <= 4.0))
			FAIL("'%s': ABg g = %g outside [0, 4]", nm, m->abg_g);
		for (int k = 0; k <= PZ_ABG_TIS; k++)
			if (m->abg_tis[k] > m->r + 1e-12)
				FAIL("'%s': ABg scatter %.6g at %d deg exceeds the reflectance %g", nm,
				     m->abg_tis[k], k, m->r);
		break;
	default:
		break;
	}
	static const double sides[2][2] = { { 1.0, 1.5 }, { 1.5, 1.0 } };
	static const double waves[3] = { 0.38, 0.55, 0.78 };
	static const double nrm[3] = { 0.0, 0.0, 1.0 };
	for (int sd = 0; sd < 2; sd++)
		for (int w = 0; w < 3; w++)
			for (int a = 0; a <= 90; a += 5) {
				double th = (a == 90 ? 89.9 : a) * M_PI / 180.0;
				double wi[3] = { sin(th), 0.0, -cos(th) };
				struct pz_split s;
				pz_material_split(m, wi, nrm, sides[sd][0], sides[sd][1], waves[w], &s);
				const double f[5] = { s.spec_r, s.spec_t, s.diff_r, s.diff_t, s.absorbed };
				double sum = 0.0;
				for (int k = 0; k < 5; k++) {
					if (!(f[k] >= -1e-12 && f[k] <= 1.0 + 1e-12))
						FAIL("'%s': fraction %g outside [0, 1] at %.1f deg, %g um", nm,
						     f[k], th * 180.0 / M_PI, waves[w]);
					sum += f[k];
				}
				if (fabs(sum - 1.0) > 1e-9)
					FAIL("'%s': R + T + A = %.12g at %.1f deg, %g um", nm, sum,
					     th * 180.0 / M_PI, waves[w]);
			}
#undef FAIL
	if (why != dummy && n > 0)
		why[0] = '\0';
	return 0;
}

/* ---------------------------------------------------------------- sampling */

/* Cosine-weighted direction about the unit vector z (Malley's method). */
static void cosine_dir(const double z[3], double u1, double u2, double wo[3])
{
	double t1[3], t2[3];
	pz_tangent_frame(z, t1, t2);
	double r = sqrt(u1), phi = 2.0 * M_PI * u2;
	double x = r * cos(phi), y = r * sin(phi), c = sqrt(fmax(0.0, 1.0 - u1));
	for (int k = 0; k < 3; k++)
		wo[k] = x * t1[k] + y * t2[k] + c * z[k];
}

/* ABg: beta0 in the frame (t1, t2) of ns, and the BSDF at beta. */
static double abg_bsdf(const struct pz_material *m, double r)
{
	return m->abg_a / (m->abg_b + pow(r, m->abg_g));
}

/* pz_material_sample for a Lambert material: the same event choice and
 * direction (the same numbers) without the refraction and split of the
 * general path, which a Lambert face does not need. */
static int lambert_sample(const struct pz_material *m, const double wi[3], const double n[3],
                          const double u[3], struct pz_bsdf_sample *s)
{
	double c = -pz_dot3(wi, n);
	if (!(fabs(c) > 0.0))
		return -1;   /* in the face's plane (or NaN), as incidence() refuses it */
	double keep = m->r + m->t;
	if (!(keep > 0.0))
		return 0;
	bool refl = u[0] * keep < m->r || m->t <= 0.0;
	double sg = (c > 0.0 ? 1.0 : -1.0) * (refl ? 1.0 : -1.0), z[3];
	for (int k = 0; k < 3; k++)
		z[k] = sg * n[k];
	s->event = refl ? PZ_EV_DIFF_R : PZ_EV_DIFF_T;
	cosine_dir(z, u[1], u[2], s->wo);
	double cw = fabs(pz_dot3(s->wo, z));
	s->pdf = (refl ? m->r : m->t) / keep * cw / M_PI;
	s->weight = keep;      /* (rho / pi) c / (prob c / pi) */
	if (!(cw > 0.0)) {
		s->event = PZ_EV_ABSORB;
		s->weight = 0.0;
	}
	return 0;
}

int pz_material_sample(const struct pz_material *m, const double wi[3], const double n[3],
                       double n1, double n2, double wave_um, const double u[3],
                       struct pz_bsdf_sample *s)
{
	struct incid g;
	memset(s, 0, sizeof *s);
	s->event = PZ_EV_ABSORB;
	if (m->kind == PZ_MAT_LAMBERT)
		return lambert_sample(m, wi, n, u, s);
	if (incidence(wi, n, n1, n2, &g) != 0)
		return -1;
	struct pz_split f;
	split_at(m, &g, n1, n2, wave_um, &f);
	double keep = f.spec_r + f.spec_t + f.diff_r + f.diff_t;
	if (!(keep > 0.0))
		return 0;
	/* Choose the event by its share of the non-absorbed fractions. */
	double x = u[0] * keep;
	enum pz_event ev;
	double p;
	if (x < f.spec_r) {
		ev = PZ_EV_SPEC_R;
		p = f.spec_r;
	} else if (x < f.spec_r + f.spec_t) {
		ev = PZ_EV_SPEC_T;
		p = f.spec_t;
	} else if (x < f.spec_r + f.spec_t + f.diff_r || f.diff_t <= 0.0) {
		ev = f.diff_r > 0.0 ? PZ_EV_DIFF_R : (f.spec_t > 0.0 ? PZ_EV_SPEC_T : PZ_EV_SPEC_R);
		p = ev == PZ_EV_DIFF_R ? f.diff_r : (ev == PZ_EV_SPEC_T ? f.spec_t : f.spec_r);
	} else {
		ev = PZ_EV_DIFF_T;
		p = f.diff_t;
	}
	double prob = p / keep;
	s->event = ev;
	switch (ev) {
	case PZ_EV_SPEC_R:
	case PZ_EV_SPEC_T:
		memcpy(s->wo, ev == PZ_EV_SPEC_R ? f.wo_r : f.wo_t, sizeof s->wo);
		s->delta = true;
		s->pdf = prob;
		s->weight = keep;      /* fraction / probability */
		return 0;
	case PZ_EV_DIFF_R:
	case PZ_EV_DIFF_T:
		break;
	default:
		return 0;
	}
	if (m->kind == PZ_MAT_LAMBERT) {
		double z[3];
		double sg = ev == PZ_EV_DIFF_R ? 1.0 : -1.0;
		for (int k = 0; k < 3; k++)
			z[k] = sg * g.ns[k];
		cosine_dir(z, u[1], u[2], s->wo);
		double c = fabs(pz_dot3(s->wo, z));
		s->pdf = prob * c / M_PI;
		s->weight = keep;      /* (rho / pi) c / (prob c / pi) */
		if (!(c > 0.0)) {
			s->event = PZ_EV_ABSORB;
			s->weight = 0.0;
		}
		return 0;
	}
	/* ABg: radius from the table, angle uniform, about beta0 in direction-cosine space. */
	double t1[3], t2[3];
	pz_tangent_frame(g.ns, t1, t2);
	double b0x = pz_dot3(g.wr, t1), b0y = pz_dot3(g.wr, t2);
	double tot = m->abg_cum[PZ_ABG_TABLE];
	double target = u[1] * tot;
	int lo = 0, hi = PZ_ABG_TABLE;
	while (hi - lo > 1) {
		int mid = (lo + hi) / 2;
		if (m->abg_cum[mid] <= target)
			lo = mid;
		else
			hi = mid;
	}
	double dc = m->abg_cum[lo + 1] - m->abg_cum[lo];
	double fr = dc > 0.0 ? (target - m->abg_cum[lo]) / dc : 0.5;
	double r = m->abg_rad[lo] + fr * (m->abg_rad[lo + 1] - m->abg_rad[lo]);
	double s0 = sqrt(b0x * b0x + b0y * b0y);
	double arc = abg_arc(s0, r);
	if (!(arc > 0.0) || !(r > 0.0)) {
		s->event = PZ_EV_ABSORB;   /* r beyond the disc: the sample carries nothing */
		s->weight = 0.0;
		return 0;
	}
	/* phi measured from the direction of beta0, uniform over the arc inside the disc */
	double e0x = 1.0, e0y = 0.0;
	if (s0 > 1e-12) {
		e0x = b0x / s0;
		e0y = b0y / s0;
	}
	double phi = 0.5 * (2.0 * M_PI - arc) + u[2] * arc;
	double cx = r * cos(phi), cy = r * sin(phi);
	double bx = b0x + cx * e0x - cy * e0y, by = b0y + cx * e0y + cy * e0x;
	double q = 1.0 - bx * bx - by * by;
	if (!(q > 0.0)) {
		s->event = PZ_EV_ABSORB;   /* on the rim to rounding */
		s->weight = 0.0;
		return 0;
	}
	double c = sqrt(q);
	for (int k = 0; k < 3; k++)
		s->wo[k] = bx * t1[k] + by * t2[k] + c * g.ns[k];
	double pb = abg_radial_pdf(m, r) / (arc * r);   /* per unit beta area */
	if (!(pb > 0.0)) {
		s->event = PZ_EV_ABSORB;
		s->weight = 0.0;
		return 0;
	}
	s->pdf = prob * pb * c;                /* dbeta = cos dw */
	s->weight = abg_bsdf(m, r) / (prob * pb);
	return 0;
}

double pz_material_eval(const struct pz_material *m, const double wi[3], const double wo[3],
                        const double n[3], double n1, double n2, double wave_um, double *pdf)
{
	if (pdf)
		*pdf = 0.0;
	if (m->kind != PZ_MAT_LAMBERT && m->kind != PZ_MAT_ABG)
		return 0.0;
	struct incid g;
	if (incidence(wi, n, n1, n2, &g) != 0)
		return 0.0;
	struct pz_split f;
	split_at(m, &g, n1, n2, wave_um, &f);
	double keep = f.spec_r + f.spec_t + f.diff_r + f.diff_t;
	if (!(keep > 0.0))
		return 0.0;
	double co = pz_dot3(wo, g.ns);    /* > 0: back into the incident side */
	if (m->kind == PZ_MAT_LAMBERT) {
		double frac = co > 0.0 ? f.diff_r : f.diff_t;
		double c = fabs(co);
		if (pdf)
			*pdf = (frac / keep) * c / M_PI;
		return frac / M_PI * c;
	}
	if (!(co > 0.0) || !(f.diff_r > 0.0))
		return 0.0;
	double t1[3], t2[3];
	pz_tangent_frame(g.ns, t1, t2);
	double bx = pz_dot3(wo, t1) - pz_dot3(g.wr, t1), by = pz_dot3(wo, t2) - pz_dot3(g.wr, t2);
	double r = sqrt(bx * bx + by * by);
	double s0 = sqrt(fmax(0.0, 1.0 - g.cos_i * g.cos_i));
	double arc = abg_arc(s0, r);
	if (pdf && r > 0.0 && arc > 0.0)
		*pdf = (f.diff_r / keep) * abg_radial_pdf(m, r) / (arc * r) * co;
	return abg_bsdf(m, r) * co;
}

int pz_material_init_named(struct pz_material *m, const char *name)
{
	if (strcmp(name, "dielectric") == 0)
		pz_material_init_dielectric(m, name);
	else if (strcmp(name, "paper-ar") == 0)
		pz_material_init_fixed(m, name, 0.01, 0.99);
	else if (strcmp(name, "mirror") == 0)
		pz_material_init_mirror(m, name, 1.0);
	else if (strcmp(name, "lens-edge") == 0)
		pz_material_init_lambert(m, name, 0.5, 0.5);
	else if (strcmp(name, "mount") == 0 || strcmp(name, "housing") == 0)
		pz_material_init_lambert(m, name, 0.01, 0.0);
	else if (strcmp(name, "absorber") == 0 || strcmp(name, "black") == 0)
		pz_material_init_absorber(m, name);
	else
		return -1;
	return 0;
}
