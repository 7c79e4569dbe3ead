/*
** petzval stray: point source transmittance against off-axis angle and
** azimuth, the path table of each angle, the critical and illuminated objects
** and the flux bookkeeping (analysis/pst.h). The mount sidecar LENS.mount.json
** is read when present.
*/
#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "core/alloc.h"
#include "nonseq/mount.h"
#include "pst.h"
#include "stray_report.h"

static const char *const CMD = "stray";

#define MAX_LIST 64

static void help(FILE *f)
{
	fprintf(f,
	        "usage: petzval stray [options] LENS.zmx\n"
	        "  --angles LIST       off-axis angles in degrees, comma separated (default 0)\n"
	        "  --azimuth LIST      azimuths in degrees (default 0)\n"
	        "  --ring              each ray draws its azimuth: a cone of directions per angle\n"
	        "  --rays N            source rays per angle (default 100000; with --error the most)\n"
	        "  --error E           stop at relative standard error E (at most --rays, default 1e7 then)\n"
	        "  --seed S            random seed (default 1)\n"
	        "  --threads N         threads (default 1); the numbers do not depend on it\n"
	        "  --no-importance     no importance sampling of scatter\n"
	        "  --ghost-order N     split at partial reflectors up to N ghost events (default 2)\n"
	        "  --max-scatter N     scatter events per path (default 3)\n"
	        "  --paths N           paths shown per angle (default 10; 0: all)\n"
	        "  --mount FILE        mount description (default: LENS.mount.json when present)\n"
	        "  --no-mount          ignore the sidecar\n"
	        "  --detector-radius R detector radius in mm (default: the image semi-diameter)\n"
	        "  --wave UM           wavelength in um (default: the primary)\n"
	        "  --json              print JSON instead of tables\n"
	        "  -q, --quiet         do not print warnings\n");
	stray_report_help(f);
}

static int parse_list(const char *opt, const char *v, double *out, int *n)
{
	char buf[1024];
	snprintf(buf, sizeof buf, "%s", v);
	*n = 0;
	for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
		if (*n >= MAX_LIST) {
			cli_error(CMD, "option '%s' takes at most %d values", opt, MAX_LIST);
			return -1;
		}
		if (!cli_parse_double(CMD, opt, tok, &out[*n]))
			return -1;
		(*n)++;
	}
	if (*n == 0) {
		cli_error(CMD, "option '%s' needs a list of numbers", opt);
		return -1;
	}
	return 0;
}

static bool parse_ll(const char *opt, const char *v, long long *out)
{
	char *end;
	errno = 0;
	double d = strtod(v, &end);
	if (errno || end == v || *end || !(d >= 1) || d > 1e15 || d != floor(d)) {
		cli_error(CMD, "option '%s' needs a whole number >= 1, not '%s'", opt, v);
		return false;
	}
	*out = (long long)d;
	return true;
}

static void events_string(const struct pz_pst *ps, const struct pz_pst_path *p, char *buf, size_t n)
{
	size_t len = 0;
	buf[0] = 0;
	int k = p->n_ev < PZ_PST_MAX_EV ? p->n_ev : PZ_PST_MAX_EV;
	for (int i = 0; i < k && len + 1 < n; i++) {
		int w = snprintf(buf + len, n - len, "%s%s:%c", i ? " > " : "",
		                 pz_pst_object_name(ps, p->ev[i].object),
		                 pz_pst_ev_letter((enum pz_pst_ev)p->ev[i].kind));
		if (w < 0)
			break;
		len += (size_t)w;
	}
	if (p->n_ev > k && len + 1 < n)
		snprintf(buf + len, n - len, " > ... (%d events)", p->n_ev);
}

static void print_point_tables(const struct pz_pst *ps, const struct pz_pst_point *p, int show)
{
	const struct pz_pst_tally *t = &p->tally;
	double all = 0.0;
	for (int c = 0; c < PZ_PST_NCLASS; c++)
		all += t->det[c];
	char az[48];
	if (ps->opts.azimuth_ring)
		snprintf(az, sizeof az, "every azimuth (ring)");
	else
		snprintf(az, sizeof az, "azimuth %g deg", p->azimuth_deg);
	printf("\npaths at %g deg, %s: %d paths, detected %.6g of %lld source rays\n", p->angle_deg, az,
	       t->n_path, all, t->rays);
	printf("  %4s  %-11s %-7s %9s %8s %-7s  %s\n", "rank", "PST", "share", "rays", "rel.err", "class",
	       "events (M reflect, T refract, S scatter-r, D scatter-t, G ghost)");
	int n = show > 0 && show < t->n_path ? show : t->n_path;
	char ev[2048];
	for (int i = 0; i < n; i++) {
		const struct pz_pst_path *q = &t->path[i];
		events_string(ps, q, ev, sizeof ev);
		printf("  %4d  %-11.4e %6.2f%% %9lld %8.3f %-7s  %s\n", i + 1, q->pst, 100.0 * q->share,
		       q->rays, q->rel_err, pz_pst_class_name((enum pz_pst_class)q->cls), ev);
	}
	/* critical objects: where detected light comes from last */
	printf("  critical objects (the last object before the detector):\n");
	int no = t->n_obj;
	int *ord = pz_malloc(((size_t)no + 1) * sizeof *ord);
	if (!ord)
		return;
	for (int pass = 0; pass < 3; pass++) {
		const double *v = pass == 0 ? t->critical : pass == 1 ? t->lit : t->absorbed;
		if (pass == 1)
			printf("  illuminated objects (first hit of the source rays, fraction of the source):\n");
		if (pass == 2)
			continue;
		int m = 0;
		for (int i = 0; i <= no; i++)
			if (v[i] > 0.0)
				ord[m++] = i;
		for (int a = 1; a < m; a++)
			for (int b = a; b > 0 && v[ord[b]] > v[ord[b - 1]]; b--) {
				int x = ord[b];
				ord[b] = ord[b - 1];
				ord[b - 1] = x;
			}
		for (int i = 0; i < m && i < 12; i++) {
			double f = v[ord[i]];
			const char *name = ord[i] < no ? pz_pst_object_name(ps, ord[i]) : "(other)";
			const char *kind = ord[i] < no ? pz_pst_object_kind(ps, ord[i]) : "";
			if (pass == 0)
				printf("    %-28s %-13s PST %.4e  %6.2f%%\n", name, kind,
				       f / (double)t->rays * p->e_in_scale, 100.0 * f / all);
			else
				printf("    %-28s %-13s %.4e\n", name, kind, f / (double)t->rays);
		}
	}
	pz_free(ord);
	/* bookkeeping */
	double absorbed = 0.0;
	for (int i = 0; i <= no; i++)
		absorbed += t->absorbed[i];
	double sum = all + absorbed + t->escaped + t->roulette + t->floor + t->truncated + t->reweight;
	double r = (double)t->rays;
	printf("  flux (fraction of the source): detected %.6e, absorbed %.6e, escaped %.6e, roulette %.3e,"
	       " floor %.3e, truncated %.3e, reweight %+.3e; sum %.9f\n",
	       all / r, absorbed / r, t->escaped / r, t->roulette / r, t->floor / r, t->truncated / r,
	       t->reweight / r, sum / r);
	printf("  absorbed by object:");
	int shown = 0;
	for (int i = 0; i <= no; i++)
		if (t->absorbed[i] > 1e-4 * r) {
			printf("%s %s %.4e", shown ? "," : "", i < no ? pz_pst_object_name(ps, i) : "(other)",
			       t->absorbed[i] / r);
			shown++;
		}
	printf("%s\n", shown ? "" : " none above 1e-4");
}

static cJSON *point_json(const struct pz_pst *ps, const struct pz_pst_point *p, int show)
{
	const struct pz_pst_tally *t = &p->tally;
	cJSON *o = cJSON_CreateObject();
	cli_json_num(o, "angle_deg", p->angle_deg);
	cli_json_num(o, "azimuth_deg", p->azimuth_deg);
	cli_json_num(o, "pst", p->pst);
	cli_json_num(o, "pst_err", p->pst_err);
	for (int c = 0; c < PZ_PST_NCLASS; c++) {
		char k[32];
		snprintf(k, sizeof k, "pst_%s", pz_pst_class_name((enum pz_pst_class)c));
		cli_json_num(o, k, p->pst_class[c]);
		snprintf(k, sizeof k, "err_%s", pz_pst_class_name((enum pz_pst_class)c));
		cli_json_num(o, k, p->err_class[c]);
	}
	cli_json_num(o, "rays", (double)t->rays);
	cli_json_num(o, "segments", (double)t->segments);
	cli_json_num(o, "seconds", p->seconds);
	cJSON_AddBoolToObject(o, "converged", p->converged);
	double all = 0.0, absorbed = 0.0, r = (double)t->rays;
	for (int c = 0; c < PZ_PST_NCLASS; c++)
		all += t->det[c];
	for (int i = 0; i <= t->n_obj; i++)
		absorbed += t->absorbed[i];
	cJSON *f = cJSON_AddObjectToObject(o, "flux");
	cli_json_num(f, "detected", all / r);
	cli_json_num(f, "absorbed", absorbed / r);
	cli_json_num(f, "escaped", t->escaped / r);
	cli_json_num(f, "roulette", t->roulette / r);
	cli_json_num(f, "floor", t->floor / r);
	cli_json_num(f, "truncated", t->truncated / r);
	cli_json_num(f, "reweight", t->reweight / r);
	cli_json_num(f, "sum", (all + absorbed + t->escaped + t->roulette + t->floor + t->truncated +
	                        t->reweight) / r);
	cJSON *objs = cJSON_AddArrayToObject(o, "objects");
	for (int i = 0; i < t->n_obj; i++) {
		if (!(t->absorbed[i] > 0 || t->lit[i] > 0 || t->critical[i] > 0))
			continue;
		cJSON *b = cJSON_CreateObject();
		cJSON_AddNumberToObject(b, "id", i);
		cJSON_AddStringToObject(b, "name", pz_pst_object_name(ps, i));
		cJSON_AddStringToObject(b, "kind", pz_pst_object_kind(ps, i));
		cli_json_num(b, "absorbed", t->absorbed[i] / r);
		cli_json_num(b, "lit", t->lit[i] / r);
		cli_json_num(b, "critical_pst", t->critical[i] / r * p->e_in_scale);
		cJSON_AddItemToArray(objs, b);
	}
	cJSON *pa = cJSON_AddArrayToObject(o, "paths");
	int n = show > 0 && show < t->n_path ? show : t->n_path;
	char hx[20];
	for (int i = 0; i < n; i++) {
		const struct pz_pst_path *q = &t->path[i];
		cJSON *b = cJSON_CreateObject();
		snprintf(hx, sizeof hx, "%016llx", (unsigned long long)q->hash);
		cJSON_AddStringToObject(b, "hash", hx);
		cli_json_num(b, "pst", q->pst);
		cli_json_num(b, "share", q->share);
		cli_json_num(b, "rays", (double)q->rays);
		cli_json_num(b, "rel_err", q->rel_err);
		cJSON_AddStringToObject(b, "class", pz_pst_class_name((enum pz_pst_class)q->cls));
		cJSON *ev = cJSON_AddArrayToObject(b, "events");
		int k = q->n_ev < PZ_PST_MAX_EV ? q->n_ev : PZ_PST_MAX_EV;
		for (int e = 0; e < k; e++) {
			cJSON *x = cJSON_CreateObject();
			cJSON_AddStringToObject(x, "object", pz_pst_object_name(ps, q->ev[e].object));
			cJSON_AddNumberToObject(x, "face", q->ev[e].face);
			cJSON_AddStringToObject(x, "event", pz_pst_ev_name((enum pz_pst_ev)q->ev[e].kind));
			cJSON_AddItemToArray(ev, x);
		}
		cJSON_AddNumberToObject(b, "n_events", q->n_ev);
		cJSON_AddItemToArray(pa, b);
	}
	return o;
}

int cmd_stray(int argc, char **argv)
{
	struct cli_lens_opts lo = { 0 };
	struct pz_pst_opts po;
	pz_pst_opts_default(&po);
	double angles[MAX_LIST] = { 0 }, az[MAX_LIST] = { 0 };
	int n_ang = 1, n_az = 1, show = 10;
	bool rays_given = false, no_mount = false;
	const char *mount_path = NULL;
	struct stray_report_opts ro;   /* reports, checkpoints, MPI: stray_report.c */
	stray_report_opts_init(&ro);
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i], *v;
		int rc;
		if (!strcmp(a, "--angles") || !strcmp(a, "--azimuth")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) ||
			    parse_list(a, v, a[3] == 'n' ? angles : az, a[3] == 'n' ? &n_ang : &n_az) < 0)
				return EXIT_USAGE;
		} else if (!strcmp(a, "--rays")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) || !parse_ll(a, v, &po.rays))
				return EXIT_USAGE;
			rays_given = true;
		} else if (!strcmp(a, "--error")) {
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) ||
			    !cli_parse_double(CMD, a, v, &po.target_error))
				return EXIT_USAGE;
			if (!(po.target_error > 0 && po.target_error < 1)) {
				cli_error(CMD, "option '--error' needs a relative error between 0 and 1, not '%s'", v);
				return EXIT_USAGE;
			}
		} else if (!strcmp(a, "--seed")) {
			long long s;
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")))
				return EXIT_USAGE;
			if (!strcmp(v, "0"))
				s = 0;
			else if (!parse_ll(a, v, &s))
				return EXIT_USAGE;
			po.seed = (uint64_t)s;
		} else if (!strcmp(a, "--threads") || !strcmp(a, "--ghost-order") ||
		           !strcmp(a, "--max-scatter") || !strcmp(a, "--paths")) {
			int x;
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) || !cli_parse_int(CMD, a, v, &x))
				return EXIT_USAGE;
			if (x < 0 || (a[2] == 't' && x < 1) || x > 1000) {
				cli_error(CMD, "option '%s' needs a number from %d to 1000, not '%s'", a,
				          a[2] == 't' ? 1 : 0, v);
				return EXIT_USAGE;
			}
			if (a[2] == 't')
				po.threads = x;
			else if (a[2] == 'g')
				po.ghost_order = x;
			else if (a[2] == 'm')
				po.max_scatter = x;
			else
				show = x;
		} else if (!strcmp(a, "--no-importance")) {
			po.importance = false;
		} else if (!strcmp(a, "--ring")) {
			po.azimuth_ring = true;
		} else if (!strcmp(a, "--mount")) {
			if (!(mount_path = cli_value(CMD, argc, argv, &i, "a file name")))
				return EXIT_USAGE;
		} else if (!strcmp(a, "--no-mount")) {
			no_mount = true;
		} else if (!strcmp(a, "--detector-radius") || !strcmp(a, "--wave")) {
			double x;
			if (!(v = cli_value(CMD, argc, argv, &i, "a value")) || !cli_parse_double(CMD, a, v, &x))
				return EXIT_USAGE;
			if (!(x > 0)) {
				cli_error(CMD, "option '%s' needs a positive number, not '%s'", a, v);
				return EXIT_USAGE;
			}
			if (a[2] == 'd')
				po.detector_radius = x;
			else
				po.wave_um = x;
		} else if ((rc = stray_report_option(argc, argv, &i, &ro)) != CLI_NEXT) {
			if (rc)
				return rc;
		} else if ((rc = cli_arg(CMD, argc, argv, &i, &lo, help)) != CLI_NEXT) {
			return rc;
		}
	}
	for (int k = 0; k < n_ang; k++)
		if (!(angles[k] >= 0 && angles[k] < 90)) {
			cli_error(CMD, "option '--angles' needs angles from 0 to below 90 degrees, not '%g'",
			          angles[k]);
			return EXIT_USAGE;
		}
	if (po.target_error > 0 && !rays_given)
		po.rays = 10000000;
	int status;
	if ((status = stray_report_prepare(&ro, &po, lo.json)) != CLI_NEXT)
		return status;
	struct pz_lens *lens = cli_open_lens(CMD, &lo, help, &status);
	if (!lens)
		return status;
	struct pz_diag_list dl;
	pz_diag_list_init(&dl);
	struct pz_mount *m = NULL;
	char *side = NULL;
	if (!no_mount) {
		if (!mount_path) {
			side = pz_mount_sidecar_path(lo.path);
			if (side && access(side, R_OK) == 0)
				mount_path = side;
		}
		if (mount_path) {
			int rc = pz_mount_read_file(mount_path, &m, &dl);
			if (rc != PZ_OK) {
				cli_finish_diags(&lo, &dl);
				pz_free(side);
				pz_lens_free(lens);
				return cli_exit_status(rc);
			}
		}
	}
	struct pz_pst ps;
	if (pz_pst_setup(&ps, lens, m, &po, &dl) < 0) {
		status = cli_failure_status(&dl);
		cli_finish_diags(&lo, &dl);
		pz_mount_free(m);
		pz_free(side);
		pz_lens_free(lens);
		return status;
	}
	ro.mount = m ? mount_path : NULL;
	if ((status = stray_report_run(&ro, &ps, &lo, angles, n_ang, az, n_az, &dl)) != CLI_NEXT) {
		if (status)
			cli_finish_diags(&lo, &dl);
		else
			pz_diag_list_release(&dl);
		pz_pst_release(&ps);
		pz_mount_free(m);
		pz_free(side);
		pz_lens_free(lens);
		return status;
	}
	cJSON *root = NULL, *pts = NULL;
	if (lo.json) {
		root = cJSON_CreateObject();
		cJSON_AddStringToObject(root, "lens", lo.path);
		if (mount_path)
			cJSON_AddStringToObject(root, "mount", mount_path);
		else
			cJSON_AddNullToObject(root, "mount");
		cli_json_num(root, "wave_um", ps.wave_um);
		cli_json_num(root, "detector_radius_mm", ps.det_r);
		cli_json_num(root, "detector_area_mm2", ps.det_area);
		cli_json_num(root, "source_radius_mm", ps.src_r);
		cJSON_AddBoolToObject(root, "importance", po.importance);
		cli_json_num(root, "seed", (double)po.seed);
		pts = cJSON_AddArrayToObject(root, "points");
	} else {
		printf("lens: %s\nmount: %s\n", lo.path, mount_path ? mount_path : "none");
		printf("detector: the image surface disc, r %.4g mm (%.6g mm^2); source: collimated, disc r %.4g mm"
		       " at z %.4g mm; %.4g um\n",
		       ps.det_r, ps.det_area, ps.src_r, ps.src_z, ps.wave_um);
		printf("importance sampling: %s", po.importance ? "on, targets" : "off\n");
		for (int k = 0; po.importance && k < ps.n_target; k++)
			printf("%s %s", k ? "," : "", ps.target[k].name);
		if (po.importance)
			printf("\n");
		printf("%-8s %-8s %-12s %-11s %-8s %-11s %-11s %-11s %10s %8s\n", "angle", "azimuth", "PST",
		       "s.e.", "rel.err", "direct", "ghost", "scatter", "rays", "time s");
	}
	struct pz_pst_point *res = pz_calloc((size_t)(n_ang * n_az), sizeof *res);
	int n_res = 0, rc = 0;
	for (int a = 0; a < n_ang && res && !rc; a++)
		for (int z = 0; z < n_az && !rc; z++) {
			struct pz_pst_point *p = &res[n_res];
			if (stray_report_point(&ro, &ps, n_res, angles[a], po.azimuth_ring ? 0.0 : az[z], p, &dl) < 0) {
				rc = -1;
				break;
			}
			n_res++;
			if (!lo.json) {
				char azs[32];
				if (po.azimuth_ring)
					snprintf(azs, sizeof azs, "ring");
				else
					snprintf(azs, sizeof azs, "%g", p->azimuth_deg);
				printf("%-8g %-8s %-12.4e %-11.3e %-8.4f %-11.4e %-11.4e %-11.4e %10lld %8.2f%s\n",
				       p->angle_deg, azs, p->pst, p->pst_err,
				       p->pst > 0 ? p->pst_err / p->pst : (double)NAN, p->pst_class[0], p->pst_class[1],
				       p->pst_class[2], p->tally.rays, p->seconds,
				       p->converged ? "" : " (not converged)");
				fflush(stdout);
			}
			if (po.azimuth_ring)
				break;
		}
	if (!res)
		rc = -1;
	if (!rc) {
		if (lo.json) {
			for (int i = 0; i < n_res; i++)
				cJSON_AddItemToArray(pts, point_json(&ps, &res[i], show));
			cli_print_json(root);
			root = NULL;
		} else {
			for (int i = 0; i < n_res; i++)
				print_point_tables(&ps, &res[i], show);
		}
	}
	if (!rc && stray_report_finish(&ro, &ps, &lo, &po, angles, n_ang, az, n_az, res, n_res, show,
	                               &dl) < 0)
		rc = -1;
	stray_report_release(&ro);
	if (root)
		cJSON_Delete(root);
	for (int i = 0; i < n_res; i++)
		pz_pst_point_release(&res[i]);
	pz_free(res);
	status = rc ? cli_failure_status(&dl) : EXIT_OK;
	cli_finish_diags(&lo, &dl);
	pz_pst_release(&ps);
	pz_mount_free(m);
	pz_free(side);
	pz_lens_free(lens);
	return status;
}
