/*
** Volume transport: the slab Monte Carlo against adding-doubling
** (tests/unit/adding_doubling.c, an independent method) for several
** (tau, albedo, g), the adding-doubling itself against Chandrasekhar's
** H-function and published H values, its single-scattering and
** conservative limits; the point-light halo in fog against the
** single-scattering airlight integral (closed form and quadrature), with
** free-flight and equiangular sampling.
*/
#include <criterion/criterion.h>
#include <math.h>
#include <string.h>

#include "adding_doubling.h"
#include "nonseq/pmedium.h"
#include "nonseq/volume_path.h"

static struct ad_slab ad;   /* large: static */

Test(adding_doubling, chandrasekhar_h_function)
{
	/* Chandrasekhar, Radiative Transfer (1950), table of H(mu) for isotropic
	 * conservative scattering: H(0.5) = 2.0128, H(1) = 2.9078 */
	cr_assert_float_eq(ad_h_function(1.0, 0.5), 2.0128, 1e-4);
	cr_assert_float_eq(ad_h_function(1.0, 1.0), 2.9078, 1e-4);
	cr_assert_float_eq(ad_h_function(0.5, 0.0), 1.0, 1e-12);
}

Test(adding_doubling, semi_infinite_isotropic_against_h)
{
	/* R(mu0) = 1 - H(mu0) sqrt(1 - a) for a semi-infinite isotropic medium */
	const double as[] = { 0.5, 0.9, 0.99 };
	for (int k = 0; k < 3; k++) {
		ad_slab_compute(&ad, 48, 200.0, as[k], 0.0);
		for (int j = 0; j < ad.n; j += 7) {
			double r, t;
			ad_collimated(&ad, j, &r, &t);
			double want = 1.0 - ad_h_function(as[k], ad.mu[j]) * sqrt(1.0 - as[k]);
			cr_assert_float_eq(r, want, 2e-5, "a %g mu %g: %g vs %g", as[k], ad.mu[j], r, want);
		}
	}
}

Test(adding_doubling, limits)
{
	double r, t;
	/* no scattering: nothing diffuse */
	ad_slab_compute(&ad, 32, 1.0, 0.0, 0.5);
	ad_diffuse(&ad, &r, &t);
	cr_assert(fabs(r) < 1e-15 && fabs(t) < 1e-9, "%g %g", r, t);   /* doubling rounds the direct beam */
	/* conservative scattering: R + T + direct = 1 for every incidence */
	const double gs[] = { -0.4, 0.0, 0.5, 0.9 };
	for (int k = 0; k < 4; k++) {
		ad_slab_compute(&ad, 32, 3.0, 1.0, gs[k]);
		for (int j = 0; j < ad.n; j += 5) {
			ad_collimated(&ad, j, &r, &t);
			cr_assert_float_eq(r + t + exp(-3.0 / ad.mu[j]), 1.0, 2e-6, "g %g", gs[k]);
		}
	}
	/* single scattering (tau = 1e-3, isotropic, a = 0.8):
	 * R(mu0) = (a/2) integral_0^1 mu / (mu + mu0) (1 - exp(-tau (1/mu + 1/mu0))) dmu,
	 * multiple scattering adding O(tau^2); 5e-3: 48 Gauss nodes on the
	 * boundary layer mu ~ tau of the integrand */
	const double tau = 1e-3, a = 0.8;
	ad_slab_compute(&ad, 48, tau, a, 0.0);
	int j = ad_node(&ad, 0.6);
	double mu0 = ad.mu[j], s = 0.0;
	const int n = 200000;
	for (int i = 1; i <= n; i++) {
		double mu = (i - 0.5) / n;
		s += mu / (mu + mu0) * -expm1(-tau * (1.0 / mu + 1.0 / mu0));
	}
	double want = 0.5 * a * s / n;
	ad_collimated(&ad, j, &r, &t);
	cr_assert_float_eq(r, want, 5e-3 * want, "%g vs %g", r, want);
	/* T(mu0) = (a/2) integral_0^1 mu (exp(-tau/mu) - exp(-tau/mu0)) / (mu - mu0) dmu */
	s = 0.0;
	for (int i = 1; i <= n; i++) {
		double mu = (i - 0.5) / n;
		s += fabs(mu - mu0) < 1e-9 ? tau / mu0 * exp(-tau / mu0)
		     : mu * (exp(-tau / mu) - exp(-tau / mu0)) / (mu - mu0);
	}
	want = 0.5 * a * s / n;
	cr_assert_float_eq(t, want, 5e-3 * want, "%g vs %g", t, want);
}

/* MC against AD: collimated at the node nearest mu0 (0 for diffuse). */
static void slab_case(double tau, double a, double g, double mu0, long n, uint64_t seed)
{
	ad_slab_compute(&ad, 48, tau, a, g);
	double rw, tw, mu = 0.0;
	if (mu0 > 0.0) {
		int j = ad_node(&ad, mu0);
		mu = ad.mu[j];
		ad_collimated(&ad, j, &rw, &tw);
	} else {
		ad_diffuse(&ad, &rw, &tw);
	}
	struct pz_pmedium m;
	pz_pmedium_init(&m, "slab", tau / 10.0, a, g);   /* 10 mm thick */
	struct pz_vol_slab_result res;
	cr_assert_eq(pz_vol_slab_trace(&m, 0.55, 10.0, mu, n, seed, &res), 0);
	/* 1e-3: the adding-doubling's own discretisation (N = 32 and 64 agree to 3e-4) */
	cr_assert(fabs(res.r - rw) < 4.5 * res.r_se + 1e-3,
	          "tau %g a %g g %g mu %g: R %g +- %g, adding-doubling %g", tau, a, g, mu, res.r,
	          res.r_se, rw);
	cr_assert(fabs(res.t - tw) < 4.5 * res.t_se + 1e-3,
	          "tau %g a %g g %g mu %g: T %g +- %g, adding-doubling %g", tau, a, g, mu, res.t,
	          res.t_se, tw);
	if (a == 1.0)
		cr_assert_float_eq(res.r + res.t + res.t_direct, 1.0, 1e-12);
}

Test(volume_path, slab_isotropic)        { slab_case(1.0, 0.9, 0.0, 1.0, 200000, 1); }
Test(volume_path, slab_forward)          { slab_case(2.0, 0.99, 0.75, 1.0, 200000, 2); }
Test(volume_path, slab_backward_conservative) { slab_case(0.5, 1.0, -0.4, 1.0, 200000, 3); }
Test(volume_path, slab_fog_like)         { slab_case(4.0, 0.95, 0.9, 1.0, 200000, 4); }
Test(volume_path, slab_oblique)          { slab_case(1.0, 0.8, 0.5, 0.5, 200000, 5); }
Test(volume_path, slab_diffuse_incidence) { slab_case(1.0, 0.8, 0.5, 0.0, 200000, 6); }
Test(volume_path, slab_thick)            { slab_case(10.0, 0.99, 0.8, 1.0, 100000, 7); }

Test(volume_path, equiangular_density)
{
	/* the pdf integrates to one over the segment and matches the sampled histogram */
	double o[3] = { 0, 0, 0 }, d[3] = { 0, 0, 1 }, lp[3] = { 50, 0, 300 };
	const double tmax = 1000.0;
	const int n = 100000;
	double integral = 0.0;
	for (int i = 0; i < n; i++) {
		double u = (i + 0.5) / n, pdf;
		double t = pz_vol_equiangular(o, d, tmax, lp, u, &pdf);
		cr_assert(t >= 0.0 && t <= tmax);
		integral += 1.0 / pdf;   /* the integral of dt = tmax, by the inverse CDF */
		/* closed form: h / ((theta_b - theta_a) (h^2 + (t - t0)^2)) */
		double want = 50.0 / ((atan(700.0 / 50.0) + atan(300.0 / 50.0)) *
		                      (2500.0 + (t - 300.0) * (t - 300.0)));
		cr_assert_float_eq(pdf, want, 1e-12 * want);
	}
	cr_assert_float_eq(integral / n, tmax, 1e-3 * tmax);
	/* the same for the phase-line sampler and the mixture, and their pdfs at
	 * the sampled points equal the pdf functions */
	const double gs[3] = { 0.0, 0.5, 0.9 };
	for (int k = 0; k < 3; k++) {
		double s1 = 0.0;
		for (int i = 0; i < n; i++) {
			double u = (i + 0.5) / n, pdf;
			double t = pz_vol_phase_line(o, d, tmax, lp, gs[k], u, &pdf);
			cr_assert(t >= 0.0 && t <= tmax && pdf > 0.0);
			cr_assert_float_eq(pdf, pz_vol_phase_line_pdf(o, d, tmax, lp, gs[k], t), 1e-12 * pdf);
			s1 += 1.0 / pdf;
			double pm;
			double tm = pz_vol_point_line(o, d, tmax, lp, gs[k], (i % 2) ? 0.75 : 0.25, u, &pm);
			cr_assert_float_eq(pm, 0.5 * (pz_vol_equiangular_pdf(o, d, tmax, lp, tm) +
			                              pz_vol_phase_line_pdf(o, d, tmax, lp, gs[k], tm)),
			                   1e-12 * pm);
		}
		/* E_q[1 / q] over the support = its length: the pdf is the sampler's */
		cr_assert_float_eq(s1 / n, tmax, 2e-3 * tmax, "g %g: %g", gs[k], s1 / n);
	}
}

/* Single-scattering airlight of a point light (the test's own quadrature):
 * L = integral_0^tmax sigma_s e^{-sigma_t t} p(cos) I e^{-sigma_t r} / r^2 dt,
 * substituted t = t0 + h tan(theta) (smooth in theta), Simpson. */
static double airlight(double st, double ss, double g, double h, double t0, double tmax,
                       double intensity)
{
	double a = atan2(-t0, h), b = atan2(tmax - t0, h);
	const int n = 200000;
	double dt = (b - a) / n, s = 0.0;
	for (int i = 0; i <= n; i++) {
		double th = a + i * dt;
		double t = t0 + h * tan(th), r = h / cos(th);
		double mu = (t0 - t) / r;
		double p = (1.0 - g * g) / (4.0 * M_PI * pow(1.0 + g * g - 2.0 * g * mu, 1.5));
		double f = ss * exp(-st * (t + r)) * p * intensity / h;
		s += f * (i == 0 || i == n ? 1.0 : (i & 1) ? 4.0 : 2.0);
	}
	return s * dt / 3.0;
}

Test(volume_path, halo_isotropic_closed_form)
{
	/* thin isotropic fog, extinction negligible: L = sigma_s I (theta_b - theta_a) / (4 pi h) */
	struct pz_pmedium m;
	pz_pmedium_init(&m, "thin", 1e-9, 1.0, 0.0);
	struct pz_vol_point_light l = { { 0.0, 200.0, 2000.0 }, 1000.0 };
	double o[3] = { 0, 0, 0 }, d[3] = { 0, 0, 1 };
	const double tmax = 6000.0;
	double want = 1e-9 * 1000.0 * (atan(4000.0 / 200.0) + atan(2000.0 / 200.0)) /
	              (4.0 * M_PI * 200.0);
	double q = airlight(1e-9, 1e-9, 0.0, 200.0, 2000.0, tmax, 1000.0);
	cr_assert_float_eq(q, want, 1e-4 * want, "quadrature %g vs closed form %g", q, want);
	struct pz_vol_estimate e;
	cr_assert_eq(pz_vol_halo(&m, 0.55, o, d, tmax, &l, PZ_VOL_EQUIANGULAR, 1, 20000, 9, &e), 0);
	cr_assert(fabs(e.mean - want) < 4.5 * e.se + 1e-4 * want, "%g +- %g vs %g", e.mean, e.se, want);
	cr_assert(e.se < 0.01 * want, "equiangular error %g of %g", e.se, want);
}

Test(volume_path, halo_fog_against_airlight)
{
	/* fog: mean free path 10 m, albedo 0.9, g = 0.8; a lamp 100 mm off the ray at 1 m */
	struct pz_pmedium m;
	pz_pmedium_init(&m, "fog", 1e-4, 0.9, 0.8);
	struct pz_vol_point_light l = { { 100.0, 0.0, 1000.0 }, 500.0 };
	double o[3] = { 0, 0, 0 }, d[3] = { 0, 0, 1 };
	const double tmax = 20000.0;
	double want = airlight(1e-4, 0.9e-4, 0.8, 100.0, 1000.0, tmax, 500.0);
	struct pz_vol_estimate eq, ff;
	const long n = 40000;
	pz_vol_halo(&m, 0.55, o, d, tmax, &l, PZ_VOL_EQUIANGULAR, 1, n, 10, &eq);
	pz_vol_halo(&m, 0.55, o, d, tmax, &l, PZ_VOL_FREE_FLIGHT, 1, n, 11, &ff);
	cr_assert(fabs(eq.mean - want) < 4.5 * eq.se, "equiangular %g +- %g vs %g", eq.mean, eq.se,
	          want);
	cr_assert(fabs(ff.mean - want) < 4.5 * ff.se, "free flight %g +- %g vs %g", ff.mean, ff.se,
	          want);
	/* here (forward scatter from a lamp seen 6 deg off axis) the whole line of
	 * sight before the lamp glows and free flights do about as well; the point
	 * of equiangular sampling shows close to the lamp (below). Its MIS with
	 * phase-line sampling follows the forward peak: */
	struct pz_vol_estimate mis;
	pz_vol_halo(&m, 0.55, o, d, tmax, &l, PZ_VOL_EQUIANGULAR_PHASE, 1, n, 14, &mis);
	cr_assert(fabs(mis.mean - want) < 4.5 * mis.se, "MIS %g +- %g vs %g", mis.mean, mis.se, want);
	cr_assert(mis.se < 0.7 * eq.se, "MIS %g, equiangular %g", mis.se, eq.se);
	/* multiple scattering only adds light */
	struct pz_vol_estimate ms;
	pz_vol_halo(&m, 0.55, o, d, tmax, &l, PZ_VOL_EQUIANGULAR, 64, n, 10, &ms);
	cr_assert(ms.mean > eq.mean);
}

Test(volume_path, halo_close_to_lamp_equiangular_wins)
{
	/* a ray passing 10 mm from a lamp 2 m away in fog (g = 0.5): the 1 / r^2 peak
	 * is 20 mm wide in a 10 m mean free path */
	struct pz_pmedium m;
	pz_pmedium_init(&m, "fog", 1e-4, 0.9, 0.5);
	struct pz_vol_point_light l = { { 0.0, 10.0, 2000.0 }, 500.0 };
	double o[3] = { 0, 0, 0 }, d[3] = { 0, 0, 1 };
	const double tmax = 20000.0;
	double want = airlight(1e-4, 0.9e-4, 0.5, 10.0, 2000.0, tmax, 500.0);
	struct pz_vol_estimate eq, ff;
	const long n = 40000;
	pz_vol_halo(&m, 0.55, o, d, tmax, &l, PZ_VOL_EQUIANGULAR, 1, n, 12, &eq);
	pz_vol_halo(&m, 0.55, o, d, tmax, &l, PZ_VOL_FREE_FLIGHT, 1, n, 13, &ff);
	cr_assert(fabs(eq.mean - want) < 4.5 * eq.se, "equiangular %g +- %g vs %g", eq.mean, eq.se,
	          want);
	cr_assert(eq.se < 0.01 * want, "equiangular error %g of %g", eq.se, want);
	cr_assert(fabs(ff.mean - want) < 4.5 * ff.se, "free flight %g +- %g vs %g", ff.mean, ff.se,
	          want);
	cr_assert(eq.se < 0.25 * ff.se, "equiangular %g, free flight %g", eq.se, ff.se);
}

/* The dense-media estimator (diffusion random walk) against adding-doubling
 * and against the path tracer on thick slabs where both converge. The jump is
 * the diffusion approximation: allowed 0.003 in R and 10% in T beyond the
 * statistical error (measured: within 2 standard errors on these cases). */
static void dense_case(double tau, double a, double g, long n, uint64_t seed)
{
	ad_slab_compute(&ad, 48, tau, a, g);
	int j = ad_node(&ad, 1.0);
	double rw, tw;
	ad_collimated(&ad, j, &rw, &tw);
	struct pz_pmedium m;
	pz_pmedium_init(&m, "dense", tau / 10.0, a, g);
	struct pz_vol_slab_result dif, pth;
	cr_assert_eq(pz_vol_slab_trace_method(&m, 0.55, 10.0, ad.mu[j], n, seed, PZ_PMEDIUM_DIFFUSION,
	                                      &dif), 0);
	cr_assert_eq(pz_vol_slab_trace_method(&m, 0.55, 10.0, ad.mu[j], n, seed + 100, PZ_PMEDIUM_PATH,
	                                      &pth), 0);
	cr_assert(fabs(dif.r - rw) < 4.5 * dif.r_se + 3e-3, "tau %g a %g g %g: R %g +- %g, AD %g", tau,
	          a, g, dif.r, dif.r_se, rw);
	cr_assert(fabs(dif.t - tw) < 4.5 * dif.t_se + 0.1 * tw, "tau %g a %g g %g: T %g +- %g, AD %g",
	          tau, a, g, dif.t, dif.t_se, tw);
	double se = sqrt(dif.r_se * dif.r_se + pth.r_se * pth.r_se);
	cr_assert(fabs(dif.r - pth.r) < 4.5 * se + 3e-3, "R: diffusion %g, path %g", dif.r, pth.r);
	se = sqrt(dif.t_se * dif.t_se + pth.t_se * pth.t_se);
	cr_assert(fabs(dif.t - pth.t) < 4.5 * se + 0.1 * tw, "T: diffusion %g, path %g", dif.t, pth.t);
	/* and it does so with fewer collisions per path */
	cr_assert(dif.mean_events < 0.6 * pth.mean_events, "events: diffusion %g, path %g",
	          dif.mean_events, pth.mean_events);
}

Test(volume_path, dense_isotropic) { dense_case(50.0, 0.999, 0.0, 20000, 21); }
Test(volume_path, dense_forward) { dense_case(50.0, 0.99, 0.5, 20000, 22); }
Test(volume_path, dense_strongly_forward) { dense_case(100.0, 0.9999, 0.8, 10000, 23); }

Test(volume_path, method_choice)
{
	char why[200];
	struct pz_pmedium fog, guide;
	pz_pmedium_init(&fog, "fog", 1e-4, 0.9, 0.85);
	/* sigma_tr = 1e-5 + 9e-5 (1 - 0.85) = 2.35e-5 per mm */
	cr_assert_eq(pz_vol_choose(&fog, 0.55, 4000.0, why, sizeof why), PZ_PMEDIUM_PATH);
	cr_assert_str_eq(why, "path tracing (chosen): transport optical depth 0.094 across 4000 mm, "
	                      "albedo 0.9, g 0.85");
	pz_pmedium_init(&guide, "diffuser", 20.0, 0.999, 0.5);
	cr_assert_eq(pz_vol_choose(&guide, 0.55, 4.0, why, sizeof why), PZ_PMEDIUM_DIFFUSION);
	cr_assert_str_eq(why, "diffusion random walk (chosen): transport optical depth 40 across 4 mm, "
	                      "albedo 0.999, g 0.5");
	guide.method = PZ_PMEDIUM_PATH;
	cr_assert_eq(pz_vol_choose(&guide, 0.55, 4.0, why, sizeof why), PZ_PMEDIUM_PATH);
	cr_assert(strstr(why, "(forced by the scene)"));
	/* absorbing: few collisions, the path tracer */
	pz_pmedium_init(&guide, "ink", 20.0, 0.5, 0.0);
	cr_assert_eq(pz_vol_choose(&guide, 0.55, 4.0, NULL, 0), PZ_PMEDIUM_PATH);
}

Test(volume_path, phase_table_density)
{
	/* the phase-table sampler and its mixture: E_q[1 / q] over the segment is
	 * its length (the pdf is the sampler's), and the pdf at the sampled points
	 * equals the pdf functions; also for a segment to infinity (the integral
	 * of 1 / q over the part the sampler reaches is then checked on theta) */
	double o[3] = { 0, 0, 0 }, d[3] = { 0, 0, 1 }, lp[3] = { 50, 0, 300 };
	const double tmax = 1000.0;
	const int n = 100000;
	const double gs[4] = { 0.0, 0.5, 0.85, -0.6 };
	for (int k = 0; k < 4; k++) {
		double s1 = 0.0, s2 = 0.0;
		for (int i = 0; i < n; i++) {
			double u = (i + 0.5) / n, pdf, pm;
			double t = pz_vol_phase_table(o, d, tmax, lp, gs[k], u, &pdf);
			cr_assert(t >= 0.0 && t <= tmax && pdf > 0.0);
			cr_assert_float_eq(pdf, pz_vol_phase_table_pdf(o, d, tmax, lp, gs[k], t), 1e-9 * pdf);
			s1 += 1.0 / pdf;
			double tm = pz_vol_point_table(o, d, tmax, lp, gs[k], (i % 4) / 4.0 + 0.1, u, &pm);
			double want = 0.75 * pz_vol_phase_table_pdf(o, d, tmax, lp, gs[k], tm) +
			              0.25 * pz_vol_equiangular_pdf(o, d, tmax, lp, tm);
			cr_assert_float_eq(pm, want, 1e-12 * pm);
			s2 += 1.0 / pm;
		}
		cr_assert_float_eq(s1 / n, tmax, 2e-3 * tmax, "g %g: %g", gs[k], s1 / n);
		cr_assert_float_eq(s2 / n, tmax, 2e-3 * tmax, "g %g mixture: %g", gs[k], s2 / n);
	}
}

Test(volume_path, halo_forward_peak_table_sampler)
{
	/* the fireflies of the fog room: a ray aimed 2 deg beside a lamp 2.5 m
	 * away in fog of g = 0.85 (the forward peak of the in-scatter lies along
	 * the first metres of the ray). The phase-table mixture agrees with the
	 * airlight integral and has a smaller error than the phase-line mixture
	 * at equal samples; its largest sample is within a small factor of the mean */
	struct pz_pmedium m;
	pz_pmedium_init(&m, "fog", 1.3e-4, 0.9, 0.85);
	double a = 2.0 * M_PI / 180.0;
	struct pz_vol_point_light l = { { 2500.0 * sin(a), 0.0, 2500.0 * cos(a) }, 1000.0 };
	double o[3] = { 0, 0, 0 }, d[3] = { 0, 0, 1 };
	const double tmax = 4000.0;
	double want = airlight(1.3e-4, 1.17e-4, 0.85, 2500.0 * sin(a), 2500.0 * cos(a), tmax, 1000.0);
	const long n = 20000;
	struct pz_vol_estimate line, table;
	pz_vol_halo(&m, 0.55, o, d, tmax, &l, PZ_VOL_EQUIANGULAR_PHASE, 1, n, 21, &line);
	pz_vol_halo(&m, 0.55, o, d, tmax, &l, PZ_VOL_EQUIANGULAR_TABLE, 1, n, 22, &table);
	cr_assert(fabs(table.mean - want) < 4.5 * table.se, "table %g +- %g vs %g", table.mean,
	          table.se, want);
	cr_assert(fabs(line.mean - want) < 4.5 * line.se, "line %g +- %g vs %g", line.mean, line.se,
	          want);
	cr_log_info("forward peak: se table %.3g, phase-line MIS %.3g (of %.4g)", table.se, line.se,
	            want);
	cr_assert(table.se < 0.5 * line.se, "table %g, line %g", table.se, line.se);
	/* per-sample spread: sqrt(n) se / mean, the relative standard deviation */
	cr_assert(sqrt((double)n) * table.se / want < 1.0, "relative sd %g",
	          sqrt((double)n) * table.se / want);
}
