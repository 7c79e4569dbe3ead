/*
** The dense light guide (examples/scenes/lightguide-dense.json): what the
** dense-media estimator (the Fleck-Canfield diffusion jumps of
** src/nonseq/volume_path.h) itself contributes, on the top-face receiver at
** equal error. Three estimators of the same map, the medium's method forced
** in the world for each:
**
** - forward + jumps: light tracing with the diffusion jumps (petzval's
**   choice for this scene);
** - forward, no jumps: the same light tracing with analogue collisions only;
** - backward path tracing: the luminance meter, no jumps (plain path
**   tracing, the baseline the issue names).
**
** Efficiency of a bin = 1 / (relative error^2 x time); a bin without an
** estimate counts 0. Per run the median over the bins of each, and the
** ratios against forward + jumps (speed-up at equal RMSE per bin). Runs
** alternate the three with different seeds (same-run baselines), one thread
** each; the figures are medians over the runs; the load average is printed
** before and after. Also: collisions and jumps per photon (the proof that a
** path scatters hundreds of times), and the agreement of the two forward
** maps bin by bin (chi^2 per bin and the mean). Figures only, nothing
** asserted (the unbiasedness is tested in tests/unit/test_receiver.c).
**
** Usage: build/bench-dense [SCENE [SECONDS [RUNS [RECEIVER]]]] (the receiver
** by name, default "edge", else the first; seconds: the forward
** passes of one run; the backward pass gets twice; default 10 s, 3 runs:
** about 2 minutes).
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "bench_stats.h"
#include "io/scene.h"
#include "nonseq/pmedium.h"
#include "nonseq/volume_path.h"
#include "nonseq/receiver.h"
#include "nonseq/world.h"

#define MAX_RUNS 9
#define NEST 3

static const char *const est_name[NEST] = { "forward + jumps", "forward, no jumps",
                                            "backward path tracing" };

int main(int argc, char **argv)
{
	const char *path = argc > 1 ? argv[1] : "examples/scenes/lightguide-dense.json";
	double secs = argc > 2 ? atof(argv[2]) : 10.0;
	int runs = argc > 3 ? atoi(argv[3]) : 3;
	const char *rname = argc > 4 ? argv[4] : "edge";
	if (!(secs > 0.0) || runs < 1 || runs > MAX_RUNS) {
		fprintf(stderr, "bench-dense: usage: bench-dense [SCENE [SECONDS [RUNS (1..%d) [RECEIVER]]]]\n",
		        MAX_RUNS);
		return 2;
	}
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_scene *s;
	if (pz_scene_read_file(path, &s, &dl) != PZ_OK || pz_scene_load_assets(s, &dl) != PZ_OK) {
		fprintf(stderr, "bench-dense: cannot read %s\n", path);
		return 1;
	}
	struct pz_world w;
	struct pz_receiver *rv;
	int nr;
	if (pz_world_from_scene(&w, s, NULL, PZ_MODEL_IDEAL, &dl) ||
	    pz_receivers_from_scene(s, &rv, &nr, &dl) || nr < 1 || w.n_media < 1 ||
	    !w.medium_method) {
		fprintf(stderr, "bench-dense: %s: no world, medium or receiver\n", path);
		return 1;
	}
	int ri = 0;
	for (int i = 0; i < nr; i++)
		if (!strcmp(rv[i].name, rname))
			ri = i;
	struct pz_receiver r = rv[ri];
	char why[400];
	pz_receiver_choose(&w, &r, why, sizeof why);
	printf("dense light guide %s, receiver '%s' (%d x %d bins of %.3g x %.3g mm, %s within %g deg)\n",
	       path, r.name, r.nx, r.ny, r.width / r.nx, r.height / r.ny,
	       pz_rcv_quantity_name(r.quantity), r.cone_deg);
	printf("  petzval's choice: %s\n", why);
	for (int m = 0; m < w.n_media; m++) {
		char mw[300];
		pz_vol_choose(&w.media[m], 0.55, w.medium_size[m], mw, sizeof mw);
		printf("  medium '%s': %s\n", w.media[m].name, mw);
	}
	int saved[16];
	for (int m = 0; m < w.n_media && m < 16; m++)
		saved[m] = w.medium_method[m];
	double load0 = bench_loadavg();
	printf("  load average before: %.2f (2 cores); %d runs, each forward %.1f s twice then "
	       "backward %.1f s, one thread\n", load0, runs, secs, 2.0 * secs);
	int nb = r.nx * r.ny;
	double *msum = pz_calloc((size_t)nb, sizeof *msum), *mvar = pz_calloc((size_t)nb, sizeof *mvar);
	if (!msum || !mvar)
		return 1;
	double eff[NEST][MAX_RUNS], rat[NEST][MAX_RUNS], mean[NEST][MAX_RUNS], mean_e[NEST][MAX_RUNS];
	double effm[NEST][MAX_RUNS], ratm[NEST][MAX_RUNS];
	double rate[2][MAX_RUNS], rate_r[MAX_RUNS];
	double coll[2][MAX_RUNS], jumps[2][MAX_RUNS], chi2[MAX_RUNS];
	double nphot = 0.0;
	for (int k = 0; k < runs; k++) {
		struct pz_receiver_result res[NEST];
		for (int e = 0; e < NEST; e++) {
			for (int m = 0; m < w.n_media && m < 16; m++)
				w.medium_method[m] = e == 0 ? saved[m] : PZ_PMEDIUM_PATH;
			struct pz_receiver q = r;
			q.estimator = e < 2 ? PZ_RCV_FORWARD : PZ_RCV_BACKWARD;
			struct pz_receiver_opts o;
			pz_receiver_opts_default(&o);
			o.photons = UINT64_MAX / 2;
			o.spp = UINT64_MAX / 2;
			o.time_s = e < 2 ? secs : 2.0 * secs;
			o.seed = 1000 + 10 * (uint64_t)k + (uint64_t)e;
			o.threads = 1;
			if (pz_receiver_run(&w, &q, 1, &o, &res[e], &dl) != PZ_OK) {
				fprintf(stderr, "bench-dense: the %s run failed\n", est_name[e]);
				return 1;
			}
			struct pz_uniformity u;
			pz_receiver_uniformity(&res[e], &u);
			eff[e][k] = bench_receiver_efficiency(&res[e]);
			mean[e][k] = u.mean;
			mean_e[e][k] = u.mean_err;
			{
				double rel = u.mean > 0.0 ? u.mean_err / u.mean : 0.0;
				effm[e][k] = rel > 0.0 && res[e].time_s > 0.0
				           ? 1.0 / (rel * rel * res[e].time_s) : 0.0;
			}
			if (e < 2) {
				double n = (double)res[e].samples;
				coll[e][k] = (double)res[e].stats.vol_events / fmax(n, 1.0);
				jumps[e][k] = (double)res[e].stats.jumps / fmax(n, 1.0);
				rate[e][k] = res[e].time_s > 0.0 ? n / res[e].time_s : 0.0;
			}
			int lit = 0;
			for (int b = 0; b < nb; b++)
				lit += res[e].value[b] > 0.0;
			printf("  run %d %-22s %10llu %s in %5.1f s, median bin error %6.2f%%, %d of %d "
			       "bins lit", k + 1, est_name[e], (unsigned long long)res[e].samples,
			       e < 2 ? "photons" : "spp    ", res[e].time_s, 100.0 * u.rel_err_median, lit,
			       nb);
			if (e < 2)
				printf(", %.0f collisions, %.2f jumps and %.0f rays per photon", coll[e][k],
				       jumps[e][k], (double)res[e].stats.segments / fmax((double)res[e].samples, 1.0));
			printf("\n");
		}
		for (int e = 0; e < NEST; e++)
		{
			rat[e][k] = eff[e][k] > 0.0 ? eff[0][k] / eff[e][k] : HUGE_VAL;
			ratm[e][k] = effm[e][k] > 0.0 ? effm[0][k] / effm[e][k] : HUGE_VAL;
		}
		rate_r[k] = rate[1][k] > 0.0 ? rate[0][k] / rate[1][k] : HUGE_VAL;
		/* bin by bin: the two forward maps */
		double c2 = 0.0;
		int nc = 0;
		for (int b = 0; b < nb; b++) {
			double v = res[0].err[b] * res[0].err[b] + res[1].err[b] * res[1].err[b];
			if (v > 0.0) {
				double dd = res[0].value[b] - res[1].value[b];
				c2 += dd * dd / v;
				nc++;
			}
		}
		chi2[k] = nc ? c2 / nc : (double)NAN;
		printf("  run %d: photons per s with / without jumps %.0f / %.0f = %.2fx; forward with / "
		       "without jumps chi^2 per bin %.2f over %d bins; efficiency of forward + jumps against: no jumps %.2fx (face mean), %.2fx "
		       "(median bin), backward %.1fx (face mean), %.1fx (median bin)\n", k + 1,
		       rate[0][k], rate[1][k], rate_r[k], chi2[k], nc, ratm[1][k], rat[1][k], ratm[2][k], rat[2][k]);
		double n = (double)res[0].samples;
		for (int b = 0; b < nb; b++) {
			msum[b] += n * res[0].value[b];
			mvar[b] += n * n * res[0].err[b] * res[0].err[b];
		}
		nphot += n;
		for (int e = 0; e < NEST; e++)
			pz_receiver_result_release(&res[e]);
	}
	for (int m = 0; m < w.n_media && m < 16; m++)
		w.medium_method[m] = saved[m];
	printf("  mean luminance over the face (all three must agree):\n");
	for (int k = 0; k < runs; k++) {
		printf("    run %d:", k + 1);
		for (int e = 0; e < NEST; e++)
			printf(" %s %.5g +- %.2g%s", est_name[e], mean[e][k], mean_e[e][k],
			       e + 1 < NEST ? "," : "");
		printf(" cd/m^2 (no jumps %.1f sigma, backward %.1f sigma from forward + jumps)\n",
		       fabs(mean[0][k] - mean[1][k]) / hypot(mean_e[0][k], mean_e[1][k]),
		       fabs(mean[0][k] - mean[2][k]) / hypot(mean_e[0][k], mean_e[2][k]));
	}
	printf("  load average after: %.2f\n", bench_loadavg());
	printf("dense guide, median of %d runs: %.0f collisions per photon without jumps, %.0f with "
	       "%.2f jumps; at equal RMSE of the face's mean luminance forward + jumps against "
	       "forward without jumps %.2fx, against backward path tracing %.1fx (efficiency "
	       "1/(rel. error^2 s): %.3g, %.3g, %.3g); median bin: %.2fx, %.1fx (inf: most bins "
	       "unlit); photons per s with jumps against without %.2fx\n",
	       runs, bench_median(coll[1], runs), bench_median(coll[0], runs), bench_median(jumps[0], runs),
	       bench_median(ratm[1], runs), bench_median(ratm[2], runs), bench_median(effm[0], runs),
	       bench_median(effm[1], runs), bench_median(effm[2], runs), bench_median(rat[1], runs),
	       bench_median(rat[2], runs), bench_median(rate_r, runs));
	bench_print_uniformity("forward + jumps", nphot, r.nx, r.ny, msum, mvar);
	pz_free(msum);
	pz_free(mvar);
	pz_free(rv);
	pz_world_release(&w);
	pz_scene_free(s);
	pz_diag_list_release(&dl);
	return 0;
}
