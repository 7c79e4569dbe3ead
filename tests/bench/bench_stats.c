#include "bench_stats.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

double bench_median(const double *v, int n)
{
	double *t = n > 0 ? malloc((size_t)n * sizeof *t) : NULL;
	if (!t)
		return NAN;
	memcpy(t, v, (size_t)n * sizeof *t);
	qsort(t, (size_t)n, sizeof *t, cmp);
	double m = n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
	free(t);
	return m;
}

double bench_loadavg(void)
{
	FILE *f = fopen("/proc/loadavg", "r");
	double l = NAN;
	if (f) {
		if (fscanf(f, "%lf", &l) != 1)
			l = NAN;
		fclose(f);
	}
	return l;
}

double bench_receiver_efficiency(const struct pz_receiver_result *r)
{
	int n = r->nx * r->ny;
	double *e = n > 0 ? malloc((size_t)n * sizeof *e) : NULL;
	if (!e)
		return NAN;
	for (int b = 0; b < n; b++) {
		double rel = r->value[b] > 0.0 ? r->err[b] / r->value[b] : HUGE_VAL;
		e[b] = rel > 0.0 && isfinite(rel) && r->time_s > 0.0 ? 1.0 / (rel * rel * r->time_s) : 0.0;
	}
	double m = bench_median(e, n);
	free(e);
	return m;
}

void bench_print_uniformity(const char *label, double nphot, int nx, int ny, double *sum,
                            double *sum2)
{
	for (int b = 0; b < nx * ny; b++) {
		sum[b] /= nphot;
		sum2[b] = sqrt(sum2[b]) / nphot;
	}
	struct pz_receiver_result mr = { .nx = nx, .ny = ny, .value = sum, .err = sum2 };
	struct pz_uniformity u;
	pz_receiver_uniformity(&mr, &u);
	printf("uniformity of the top face (%s, %.0f photons): mean %.5g +- %.2g cd/m^2, "
	       "min/max %.4f +- %.4f, 9-point %.4f +- %.4f, median bin error %.1f%%\n", label, nphot,
	       u.mean, u.mean_err, u.minmax, u.minmax_err, u.nine, u.nine_err, 100.0 * u.rel_err_median);
}
