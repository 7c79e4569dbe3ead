/*
** petzval: the command table (git style: one file per subcommand) and dispatch.
*/
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "core/file.h"
#include "core/version.h"

static int cmd_help(int argc, char **argv);
static int cmd_version(int argc, char **argv);

const struct cli_command cli_commands[] = {
	{ "lens", cmd_lens, "print a prescription: system, surfaces, glasses; write it as .zmx" },
	{ "spot", cmd_spot, "spot diagrams: RMS and GEO radius per field and wavelength; plot" },
	{ "converge", cmd_converge, "spot RMS against the ray count for each pupil sampling scheme" },
	{ "distortion", cmd_distortion, "distortion against field (f-tan, f-theta, paraxial) and on a grid" },
	{ "lateral-color", cmd_lateral_color, "lateral colour against field, longitudinal colour against wavelength" },
	{ "field-curvature", cmd_field_curvature, "sagittal and tangential foci against field, Petzval curvature" },
	{ "focus", cmd_focus, "paraxial and best focus over all fields; write the lens at best focus" },
	{ "refocus", cmd_refocus, "refocus to an object distance by moving the image, a group or the lens" },
	{ "pupils", cmd_pupils, "real entrance pupils per field and the pupil map for fast real ray aiming" },
	{ "ghosts", cmd_ghosts, "every two-reflection ghost: focus, size on the sensor, relative irradiance" },
	{ "ideal", cmd_ideal, "the ideal-lens model: paraxial data and the distortion mapping per wavelength" },
	{ "ies", cmd_ies, "an IES LM-63 lamp file: flux from its candela table, peak, beam and field angles; plot" },
	{ "render", cmd_render, "render a scene through the lens to a multi-layer EXR of the sensor's illuminance" },
	{ "receivers", cmd_receivers, "luminance maps on a scene's receivers (light guides): forward or backward, uniformity" },
	{ "stray", cmd_stray, "stray light: point source transmittance against angle, path analysis, flux bookkeeping" },
	{ "bench", cmd_bench, "speed against a baseline: intersections/s, spot, best focus, reading" },
	{ "help", cmd_help, "show the manual page of petzval or of a command" },
	{ "version", cmd_version, "print the version" },
	{ NULL, NULL, NULL },
};

static void usage(FILE *f)
{
	fprintf(f, "usage: %s [--version] [--help] <command> [<args>]\n\ncommands:\n", cli_progname);
	for (const struct cli_command *c = cli_commands; c->name; c++)
		fprintf(f, "  %-16s %s\n", c->name, c->summary);
	fprintf(f, "\n'%s help <command>' shows the manual page of a command;\n"
	           "'%s <command> --help' a summary of its options.\n", cli_progname, cli_progname);
}

static const struct cli_command *find_command(const char *name)
{
	for (const struct cli_command *c = cli_commands; c->name; c++)
		if (!strcmp(c->name, name))
			return c;
	return NULL;
}

static int cmd_version(int argc, char **argv)
{
	(void)argc;
	(void)argv;
	printf("petzval %s\n", PZ_VERSION_STRING);
	return EXIT_OK;
}

static int cmd_help(int argc, char **argv)
{
	if (argc < 2)
		return cli_show_manual("petzval");
	if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
		printf("usage: %s help [<command>]\n", cli_progname);
		return EXIT_OK;
	}
	if (!strcmp(argv[1], "zmx"))
		return cli_show_manual("petzval-zmx");
	if (!find_command(argv[1])) {
		fprintf(stderr, "%s: '%s' is not a command; see '%s --help'\n", cli_progname,
		        argv[1], cli_progname);
		return EXIT_USAGE;
	}
	char page[64];
	snprintf(page, sizeof page, "petzval-%s", argv[1]);
	return cli_show_manual(page);
}

/* SIGINT, SIGTERM, SIGHUP: remove the temporary files of outputs under way, then
 * die of the signal as if it had not been caught. */
static void on_signal(int sig)
{
	pz_file_remove_temporaries();
	signal(sig, SIG_DFL);
	raise(sig);
}

static void catch_signals(void)
{
	static const int sigs[] = { SIGINT, SIGTERM, SIGHUP };
	for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; i++) {
		struct sigaction sa = { .sa_handler = on_signal };
		sigemptyset(&sa.sa_mask);
		struct sigaction old;
		/* a signal ignored by the parent (nohup) stays ignored */
		if (sigaction(sigs[i], NULL, &old) == 0 && old.sa_handler == SIG_IGN)
			continue;
		sigaction(sigs[i], &sa, NULL);
	}
}

/* Tests only (tests/cli.sh): PETZVAL_TEST_WRITE_FAULT=STEP:ERRNO fails that step
 * of every output file (write, sync, close, rename) with that errno; ERRNO
 * "pause" waits there for a signal instead. */
static const char *fault_step;
static int fault_errno;

static int test_fault(enum pz_file_step step, const char *tmp)
{
	static const char *const names[] = { "write", "sync", "close", "rename" };
	(void)tmp;
	if (strcmp(fault_step, names[step]))
		return 0;
	if (fault_errno == 0) {
		pause();
		return EINTR;
	}
	return fault_errno;
}

static void test_faults(void)
{
	static char step[16];
	const char *f = getenv("PETZVAL_TEST_WRITE_FAULT");
	const char *colon = f ? strchr(f, ':') : NULL;
	if (!colon || (size_t)(colon - f) >= sizeof step)
		return;
	memcpy(step, f, (size_t)(colon - f));
	step[colon - f] = 0;
	fault_step = step;
	fault_errno = strcmp(colon + 1, "pause") ? atoi(colon + 1) : 0;
	pz_file_set_fault_hook(test_fault);
}

/* Results on stdout are outputs too: a failed write (a full disk, a closed
 * pipe) is an error, exit status 3, not a silent truncation. */
static int finish_stdout(int status)
{
	return cli_finish_output() ? EXIT_SYSTEM : status;
}

int main(int argc, char **argv)
{
	catch_signals();
	test_faults();
	cli_init_output();
	if (argc < 2) {
		usage(stderr);
		return EXIT_USAGE;
	}
	const char *name = argv[1];
	if (!strcmp(name, "--help") || !strcmp(name, "-h")) {
		usage(stdout);
		return finish_stdout(EXIT_OK);
	}
	if (!strcmp(name, "--version") || !strcmp(name, "-V"))
		return finish_stdout(cmd_version(0, NULL));
	const struct cli_command *c = find_command(name);
	if (!c) {
		fprintf(stderr, "%s: '%s' is not a command; see '%s --help'\n", cli_progname, name,
		        cli_progname);
		return EXIT_USAGE;
	}
	return finish_stdout(c->run(argc - 1, argv + 1));
}
