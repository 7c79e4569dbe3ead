/*
** What the benchmarks share: the median of repeated runs, the load they ran
** under, and the receivers' per-bin efficiency.
*/
#ifndef PZ_BENCH_STATS_H
#define PZ_BENCH_STATS_H
#include "nonseq/receiver.h"

/* The median of v[0..n) (v is left as it was; the mean of the middle two for
 * even n), NAN for n <= 0. */
double bench_median(const double *v, int n);
/* The 1-minute load average (/proc/loadavg), NAN where there is none. */
double bench_loadavg(void);
/* The median over a receiver's bins of 1 / (rel. error^2 x time), a bin
 * without an estimate counting 0: the efficiency at equal error. */
double bench_receiver_efficiency(const struct pz_receiver_result *r);
/* From the sums of nphot photons' bin values (sum) and squares (sum2, both
 * per bin, nx x ny, turned into the mean and its error in place), print the
 * top face's uniformity as the light-guide benches report it. */
void bench_print_uniformity(const char *label, double nphot, int nx, int ny, double *sum,
                            double *sum2);

#endif
