/*
** The report, long-run and scale-out options of petzval stray: stray-light
** images, the PST plot, the HTML report, the off-field cone, progress,
** checkpoints and resume, MPI ranks and the plan of a run. cmd_stray.c calls
** these at five places; everything else lives here.
*/
#ifndef PZ_CLI_STRAY_REPORT_H
#define PZ_CLI_STRAY_REPORT_H
#include <stdbool.h>
#include <stdio.h>

#include "cli.h"
#include "pst.h"

struct stray_report_opts {
	const char *image;         /* --image FILE.exr (a PNG preview beside it) */
	int image_px;              /* --image-px N (default 128) */
	const char *plot;          /* --plot FILE.png|svg|pdf */
	const char *report;        /* --report FILE.html */
	const char *compare;       /* --compare LENS.zmx: a second device, on the plot and report */
	double cone;               /* --cone DEG: off-field cone half-angle (0: none) */
	double field;              /* --field DEG: the field's half-angle (< 0: from the lens) */
	const char *checkpoint;    /* --checkpoint FILE */
	const char *mount;         /* the mount file read, or NULL: part of the checkpoint key */
	double checkpoint_s;       /* --checkpoint-every S (default 60) */
	bool resume;               /* --resume */
	bool plan_only;            /* --plan: print the plan and stop */
	bool progress;             /* stderr is a terminal (not with --json... only stderr) */
	int rank, n_ranks;         /* MPI */
	int n_points;
	/* internal */
	struct pz_pst_point *pre;  /* points computed by the chunk driver, or NULL */
	struct pz_pst_point cone_pt;
	bool have_cone;
	double plan_rays;          /* > 0: the plan's rays per point */
	double plan_pt[256];       /* the plan of each point (0: none), for the progress bar */
	const char *cmd_lens;
};

void stray_report_opts_init(struct stray_report_opts *ro);
void stray_report_help(FILE *f);
/* Take one of these options at argv[*i]: CLI_NEXT when not one of them, 0
 * when taken, else an exit status (a usage error, printed). */
int stray_report_option(int argc, char **argv, int *i, struct stray_report_opts *ro);
/* Before pz_pst_setup: MPI start-up, the image size and progress hooks in po.
 * CLI_NEXT to go on, or an exit status. */
int stray_report_prepare(struct stray_report_opts *ro, struct pz_pst_opts *po, bool json);
/* After pz_pst_setup: the plan (with --error), the cone, and the runs that go
 * through the chunk driver (checkpoints, resume, several ranks). CLI_NEXT to
 * go on (rank 0), or an exit status to return at once (other ranks: 0). */
int stray_report_run(struct stray_report_opts *ro, struct pz_pst *ps, const struct cli_lens_opts *lo,
                     const double *angles, int n_ang, const double *az, int n_az,
                     struct pz_diag_list *dl);
/* The point n_res: computed by the driver, or run now by pz_pst_run_point. 0 or -1. */
int stray_report_point(struct stray_report_opts *ro, const struct pz_pst *ps, int n_res,
                       double angle, double azimuth, struct pz_pst_point *p, struct pz_diag_list *dl);
/* After the tables: images, plot, the compared device, the report. 0 or -1. */
int stray_report_finish(struct stray_report_opts *ro, struct pz_pst *ps, const struct cli_lens_opts *lo,
                        const struct pz_pst_opts *po, const double *angles, int n_ang,
                        const double *az, int n_az, const struct pz_pst_point *res, int n_res,
                        int show, struct pz_diag_list *dl);
/* Release what the driver left. */
void stray_report_release(struct stray_report_opts *ro);

/* MPI (src/cli/stray_mpi.c; a stub without MPI). */
struct pz_split_transport;
/* Under mpirun (OMPI_COMM_WORLD_SIZE set): MPI_Init, rank and size, and
 * MPI_Finalize at exit. Else rank 0 of 1. 0, or -1 (MPI asked for but not
 * built in, or its start failed: printed). */
int stray_mpi_init(int *rank, int *size);
const struct pz_split_transport *stray_mpi_transport(void);
#endif
