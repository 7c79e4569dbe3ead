/*
** The LCD light guide (examples/scenes/lightguide.json): the speed of the two
** receiver estimators of the product (src/nonseq/receiver.h) on its top-face
** receiver at equal error:
**
** - forward: light tracing from the LEDs through Fresnel, TIR, the volume
**   scatter and the reflector (the estimator petzval chooses here), and
** - backward: the virtual luminance meter, backward path tracing through the
**   medium from each bin (a camera ray refracts into the guide, scatters and
**   must leave through the edge onto an LED: a rare event).
**
** Efficiency of a bin = 1 / (relative error^2 x time); a bin without an
** estimate counts as efficiency 0. Per run: the median over the bins of each
** estimator, and their ratio (the speed-up at equal RMSE per bin); also the
** ratio from the map's RMS relative error over the bins both lit. Runs
** alternate the two estimators with different seeds (same-run baseline), on
** one thread each; the figures are the medians over the runs. The machine's
** load average is printed before and after. Figures only, nothing asserted.
** Then the uniformity of the forward maps of all runs merged.
**
** Usage: build/bench-lightguide [examples/scenes/lightguide.json [seconds [runs]]]
** (seconds: the backward pass of one run; the forward pass gets half; default
** 16 s and 3 runs: about 75 s).
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "bench_stats.h"
#include "io/scene.h"
#include "nonseq/receiver.h"
#include "nonseq/world.h"

#define MAX_RUNS 9

/* RMS relative error over the bins both maps have an estimate in. */
static void rms_rel(const struct pz_receiver_result *a, const struct pz_receiver_result *b,
                    double *ra, double *rb)
{
	double sa = 0.0, sb = 0.0;
	int n = 0;
	for (int i = 0; i < a->nx * a->ny; i++)
		if (a->value[i] > 0.0 && b->value[i] > 0.0) {
			sa += (a->err[i] / a->value[i]) * (a->err[i] / a->value[i]);
			sb += (b->err[i] / b->value[i]) * (b->err[i] / b->value[i]);
			n++;
		}
	*ra = n ? sqrt(sa / n) : HUGE_VAL;
	*rb = n ? sqrt(sb / n) : HUGE_VAL;
}

int main(int argc, char **argv)
{
	const char *path = argc > 1 ? argv[1] : "examples/scenes/lightguide.json";
	double secs = argc > 2 ? atof(argv[2]) : 16.0;
	int runs = argc > 3 ? atoi(argv[3]) : 3;
	if (!(secs > 0.0) || runs < 1 || runs > MAX_RUNS) {
		fprintf(stderr, "bench-lightguide: usage: bench-lightguide [SCENE [SECONDS [RUNS (1..%d)]]]\n",
		        MAX_RUNS);
		return 2;
	}
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_scene *s;
	if (pz_scene_read_file(path, &s, &dl) != PZ_OK || pz_scene_load_assets(s, &dl) != PZ_OK) {
		fprintf(stderr, "bench-lightguide: cannot read %s\n", path);
		return 1;
	}
	struct pz_world w;
	struct pz_receiver *rv;
	int nr;
	if (pz_world_from_scene(&w, s, NULL, PZ_MODEL_IDEAL, &dl) ||
	    pz_receivers_from_scene(s, &rv, &nr, &dl) || nr < 1) {
		fprintf(stderr, "bench-lightguide: %s: no world or no receiver\n", path);
		return 1;
	}
	struct pz_receiver r = rv[0];
	char why[400];
	enum pz_rcv_estimator chosen = pz_receiver_choose(&w, &r, why, sizeof why);
	printf("light guide %s, receiver '%s' (%d x %d bins of %.3g x %.3g mm, %s within %g deg)\n",
	       path, r.name, r.nx, r.ny, r.width / r.nx, r.height / r.ny,
	       pz_rcv_quantity_name(r.quantity), r.cone_deg);
	printf("  petzval's choice: %s\n", why);
	double load0 = bench_loadavg();
	printf("  load average before: %.2f (2 cores); %d runs, each forward %.1f s then backward "
	       "%.1f s, one thread\n", load0, runs, 0.5 * secs, secs);
	int nb = r.nx * r.ny;
	double *msum = pz_calloc((size_t)nb, sizeof *msum), *mvar = pz_calloc((size_t)nb, sizeof *mvar);
	double ratio_med[MAX_RUNS], ratio_rms[MAX_RUNS], ef_run[MAX_RUNS], eb_run[MAX_RUNS];
	double mean_f[MAX_RUNS], mean_fe[MAX_RUNS], mean_b[MAX_RUNS], mean_be[MAX_RUNS];
	double nphot = 0.0;
	if (!msum || !mvar)
		return 1;
	for (int k = 0; k < runs; k++) {
		struct pz_receiver_result res[2];
		for (int e = 0; e < 2; e++) {
			struct pz_receiver q = r;
			q.estimator = e == 0 ? PZ_RCV_FORWARD : PZ_RCV_BACKWARD;
			struct pz_receiver_opts o;
			pz_receiver_opts_default(&o);
			o.photons = UINT64_MAX / 2;
			o.spp = UINT64_MAX / 2;
			o.time_s = e == 0 ? 0.5 * secs : secs;
			o.seed = 1000 + (uint64_t)k;
			o.threads = 1;
			if (pz_receiver_run(&w, &q, 1, &o, &res[e], &dl) != PZ_OK) {
				fprintf(stderr, "bench-lightguide: the %s run failed\n",
				        e == 0 ? "forward" : "backward");
				return 1;
			}
		}
		ef_run[k] = bench_receiver_efficiency(&res[0]);
		eb_run[k] = bench_receiver_efficiency(&res[1]);
		ratio_med[k] = eb_run[k] > 0.0 ? ef_run[k] / eb_run[k] : HUGE_VAL;
		double rf, rb;
		rms_rel(&res[0], &res[1], &rf, &rb);
		ratio_rms[k] = (rb * rb * res[1].time_s) / (rf * rf * res[0].time_s);
		struct pz_uniformity uf, ub;
		pz_receiver_uniformity(&res[0], &uf);
		pz_receiver_uniformity(&res[1], &ub);
		mean_f[k] = uf.mean;
		mean_fe[k] = uf.mean_err;
		mean_b[k] = ub.mean;
		mean_be[k] = ub.mean_err;
		int lit = 0;
		for (int b = 0; b < nb; b++)
			lit += res[1].value[b] > 0.0;
		printf("  run %d: forward %llu photons in %.1f s, median bin error %.1f%%; backward %llu "
		       "samples per bin in %.1f s, median bin error %.1f%%, %d of %d bins lit; "
		       "efficiency ratio %.1fx (median over bins), %.1fx (RMS relative error)\n",
		       k + 1, (unsigned long long)res[0].samples, res[0].time_s,
		       100.0 * uf.rel_err_median, (unsigned long long)res[1].samples, res[1].time_s,
		       100.0 * ub.rel_err_median, lit, nb, ratio_med[k], ratio_rms[k]);
		/* merge the forward maps, weighted by their photon counts */
		double n = (double)res[0].samples;
		for (int b = 0; b < nb; b++) {
			msum[b] += n * res[0].value[b];
			mvar[b] += n * n * res[0].err[b] * res[0].err[b];
		}
		nphot += n;
		pz_receiver_result_release(&res[0]);
		pz_receiver_result_release(&res[1]);
	}
	double load1 = bench_loadavg();
	printf("  mean luminance over the face (the two estimators must agree):\n");
	for (int k = 0; k < runs; k++)
		printf("    run %d: forward %.5g +- %.2g, backward %.5g +- %.2g cd/m^2 (%.1f sigma apart)\n",
		       k + 1, mean_f[k], mean_fe[k], mean_b[k], mean_be[k],
		       fabs(mean_f[k] - mean_b[k]) / sqrt(mean_fe[k] * mean_fe[k] + mean_be[k] * mean_be[k]));
	printf("  load average after: %.2f\n", load1);
	double m1 = bench_median(ratio_med, runs), m2 = bench_median(ratio_rms, runs);
	printf("forward light tracing against the backward luminance meter at equal RMSE, median of %d "
	       "runs: %.1fx (median bin efficiency: forward %.3g, backward %.3g per s), %.1fx (RMS "
	       "relative error over the lit bins)%s\n", runs, m1, bench_median(ef_run, runs),
	       bench_median(eb_run, runs), m2, chosen == PZ_RCV_FORWARD ? "" : " [petzval chose backward]");
	/* the merged forward map's uniformity */
	bench_print_uniformity("forward", nphot, r.nx, r.ny, msum, mvar);
	pz_free(msum);
	pz_free(mvar);
	pz_free(rv);
	pz_world_release(&w);
	pz_scene_free(s);
	pz_diag_list_release(&dl);
	return 0;
}
