/*
** The command-line front end: shared helpers of the subcommands. Only src/cli
** prints, exits and reads the environment.
*/
#ifndef PZ_CLI_CLI_H
#define PZ_CLI_CLI_H

#include <stdbool.h>
#include <stdio.h>

#include "core/diag.h"
#include "lens/lens.h"
#include "sampling.h"

/* Exit statuses (documented in man/petzval.1). */
enum {
	EXIT_OK = 0,        /* success; warnings may have been printed */
	EXIT_INPUT = 1,     /* the input has errors, or the job cannot be done on it */
	EXIT_USAGE = 2,     /* bad command line */
	EXIT_SYSTEM = 3     /* cannot read or write a file, out of memory */
};

/* One subcommand: git's builtin table. */
struct cli_command {
	const char *name;
	int (*run)(int argc, char **argv);
	const char *summary;
};
extern const struct cli_command cli_commands[];

/* The subcommands, one file each (src/cli/cmd_<name>.c). */
int cmd_lens(int argc, char **argv);
int cmd_distortion(int argc, char **argv);
int cmd_lateral_color(int argc, char **argv);
int cmd_field_curvature(int argc, char **argv);
int cmd_spot(int argc, char **argv);
int cmd_converge(int argc, char **argv);
int cmd_bench(int argc, char **argv);
int cmd_focus(int argc, char **argv);
int cmd_refocus(int argc, char **argv);
int cmd_pupils(int argc, char **argv);
int cmd_ideal(int argc, char **argv);
int cmd_ies(int argc, char **argv);
int cmd_ghosts(int argc, char **argv);
int cmd_stray(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_receivers(int argc, char **argv);

/* Field fi of L as a table shows it: "14 deg", or "(1, 2) deg" off the y axis. */
void cli_field_text(const struct pz_lens *L, int fi, char *buf, size_t n);
/* A coordinate for a table: no "-0.000000" for a value that rounds to zero. */
double cli_clean(double v);

extern const char *cli_progname;

/* Wrap stdout and stderr (src/cli/output.c): control characters from the input
 * are printed escaped; stdout's write errors are kept. */
void cli_init_output(void);
/* Flush stdout; -1 after printing "cannot write the standard output" if any
 * write to it failed. */
int cli_finish_output(void);
/* Escape n bytes of in into out (NUL-terminated, truncated to size): C0 controls
 * but LF and TAB, DEL and UTF-8 C1 controls; *c2 carries a split 0xC2 between
 * calls (start false). Returns the bytes written. */
size_t cli_escape(const char *in, size_t n, char *out, size_t size, bool *c2);

/* Check an output named on the command line before the work (-o: a file that
 * may be replaced; plot: also a known extension). EXIT_OK, or the exit status
 * after the message: EXIT_USAGE for a plot format, EXIT_SYSTEM for a target that
 * is not a regular file. NULL path: EXIT_OK. */
int cli_check_output(const char *path, bool plot);

/* The most rays a command traces for one figure (one field and wavelength, or one
 * bench run): with the trace's structure-of-arrays batches (about 100 bytes a ray
 * with its path) and up to a dozen figures held at once, a few GB at most. */
#define CLI_MAX_RAYS 4194304

/* Parse the density of a pupil sampling option (--rings, --grid, --random,
 * --gauss) into *density and bound it at parse time by CLI_MAX_RAYS rays per
 * field and wavelength. EXIT_OK or EXIT_USAGE after the message. */
int cli_check_sampling(const char *cmd, const char *opt, enum pz_sampling_kind kind,
                       const char *v, int *density);

/* A statistic (an RMS, a centroid, a best focus) from fewer than a tenth of the
 * rays traced for it, or from fewer than CLI_MIN_RAYS, is printed with a
 * warning: "FILE: warning: WHAT from 1 of 127 rays; too few for a reliable
 * figure". None with --quiet, none when no ray arrived (the table says so). */
#define CLI_MIN_RAYS 4
bool cli_few_rays(size_t used, size_t traced);
struct cli_lens_opts;
void cli_warn_few_rays(const struct cli_lens_opts *o, const char *what, size_t used,
                       size_t traced);

/* Print every diagnostic to stderr ("file:line:col: level: message"). */
void cli_print_diags(const struct pz_diag_list *dl);
/* Map a library status to an exit status. */
int cli_exit_status(int pz_status);
/* Print "petzval CMD: message" to stderr. */
void cli_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Options every lens-reading command shares. */
struct cli_lens_opts {
	const char *path;
	int config;                /* 0: as stored */
	const char *glass_dirs[16];
	int n_glass_dirs;
	bool json;
	bool quiet;                /* no warnings on stderr */
	bool verbose;              /* also the glass catalogues' own messages */
	const char *aim;           /* --aim off|paraxial|real|lens, NULL: lens */
};

/* Try to take a shared option at argv[*i] (--config N, --glass-dir DIR, --json,
 * --quiet, --verbose, --aim MODE); returns 1 if taken, 0 if not one of them, -1 on a usage error (printed). */
int cli_lens_option(const char *cmd, int argc, char **argv, int *i, struct cli_lens_opts *o);

/* What cli_arg returns when the command line goes on. */
enum { CLI_NEXT = -1 };

/* Take argv[*i], which is none of the command's own options: a shared lens option
 * (cli_lens_option), --help or -h (help to stdout, EXIT_OK), an unknown option
 * ("unknown option 'X'" and help to stderr, EXIT_USAGE) or the lens path (a
 * second one: EXIT_USAGE); "--" ends the options, the arguments after it being
 * the lens path (*i moves past them). Returns CLI_NEXT, or the exit status to return now.
 * help NULL: the caller takes --help itself, an unknown option shows no help. */
int cli_arg(const char *cmd, int argc, char **argv, int *i, struct cli_lens_opts *o,
            void (*help)(FILE *));

/* The value of option argv[*i], moving *i onto it; NULL after "option 'X' needs
 * WHAT" (what: "a value", "a file name", ...) when there is none. */
const char *cli_value(const char *cmd, int argc, char **argv, int *i, const char *what);

/* The ray-aiming mode of --aim as enum pz_aim_mode (seq/aim.h). */
int cli_aim_mode(const struct cli_lens_opts *o);
/* Its name for the reports: "off (paraxial entrance pupil)" etc. */
const char *cli_aim_name(const struct cli_lens_opts *o, const struct pz_lens *lens);

/* The process's glass library (loaded on first use: --glass-dir, then
 * PETZVAL_GLASS_PATH, then the shipped catalogues; the catalogues' errors
 * printed); status (may be NULL) gets EXIT_OK or the catalogues' failure. */
struct pz_glass_library;
struct pz_glass_library *cli_glass_library(const struct cli_lens_opts *o, int *status);

/* Read the lens, resolve its glasses (catalogue directories: --glass-dir, then
 * PETZVAL_GLASS_PATH, then the shipped catalogues), print the diagnostics.
 * Returns the lens, or NULL with *status set to the exit status. */
struct pz_lens *cli_load_lens(const char *cmd, const struct cli_lens_opts *o, int *status);

/* cli_load_lens for the commands that need a lens without errors: no path is a
 * usage error (help to stderr), a lens whose glasses are not all found is freed.
 * Returns the lens (*status EXIT_OK), or NULL with *status the exit status. */
struct pz_lens *cli_open_lens(const char *cmd, const struct cli_lens_opts *o,
                              void (*help)(FILE *), int *status);

/* The value of an option such as --time at argv[*i]: a positive number of
 * seconds into *s, *i advanced. EXIT_OK, or EXIT_USAGE with the message said. */
int cli_seconds_option(const char *cmd, int argc, char **argv, int *i, double *s);

/* Read the scene file o->path with its meshes and, with_lens, the lens it
 * names (NULL when it names none), resolve its materials' catalogue glasses
 * (the lens's GCAT catalogues first), print the diagnostics. EXIT_OK with
 * *s (and *lens) set, or the exit status with nothing to free. */
struct pz_scene;
int cli_open_scene(const char *cmd, const struct cli_lens_opts *o, bool with_lens,
                   struct pz_scene **s, struct pz_lens **lens);

/* The exit status of a failed computation: from its status, or from the first
 * error of its diagnostics (none: EXIT_INPUT). The library's bad-argument errors
 * are about this lens, so they are input errors, not usage errors. */
int cli_input_status(int pz_status);
int cli_failure_status(const struct pz_diag_list *dl);

/* Print a run's diagnostics (with --quiet only when there is an error), then
 * release the list. */
void cli_finish_diags(const struct cli_lens_opts *o, struct pz_diag_list *dl);

/* Print a JSON document to stdout, then delete it (NULL: nothing). */
struct cJSON;
void cli_print_json(struct cJSON *j);
/* Add a number to a JSON object; null when not finite (JSON has no infinity). */
void cli_json_num(struct cJSON *o, const char *key, double v);

/* The lens unit as printed: "mm", "cm", "in", "m". */
const char *cli_unit_name(enum pz_unit u);

/* Find a file shipped with petzval (rel like "prescriptions/codev_double_gauss.zmx")
 * in the build tree or the installed share/petzval; its real path into out. 0 or -1. */
int cli_shipped_file(const char *rel, char *out, size_t size);

/* Print a man page ("petzval-lens") through man(1), or a short note if absent. */
int cli_show_manual(const char *page);

/* Parse a number option; false and a usage message when it is not a number. */
bool cli_parse_double(const char *cmd, const char *opt, const char *s, double *out);
bool cli_parse_int(const char *cmd, const char *opt, const char *s, int *out);

#endif
