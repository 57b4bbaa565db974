/*
 * main_exe.c -- the standalone simulation executable: a thin command line over hlc_simulate().
 * The only file of the runtime with a main(). Exit codes: see HLC_OK / HLC_ERR_* in hlc_rt.h.
 */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hlc_rt.h"

static void usage(FILE *f, const hlc_model *m, const char *prog) {
  fprintf(f,
          "usage: %s [options]\n"
          "Simulate %s (compiled by %s; SUNDIALS %s).\n\n"
          "options:\n"
          "  -o FILE               result file, .csv or .mat (default: %s_res.csv); repeat the\n"
          "                        option to write several files of one run\n"
          "  --signals A,B,...     write only these variables (after time); default: all\n"
          "  --start-time T        default %g\n"
          "  --stop-time T         default %g\n"
          "  --interval DT         output interval, default %g\n"
          "  --tolerance TOL       relative tolerance, default %g\n"
          "  -p NAME=VALUE         set a parameter (repeatable; VALUE: number, true, false)\n"
          "  --params FILE.json    set parameters from a flat JSON object {\"name\": value, ...}\n"
          "                        (-p and --params apply in command-line order)\n"
          "  --linear-solver KIND  auto (default: %s), dense, klu or band\n"
          "  --max-steps N         solver steps allowed per output interval (default 100000)\n"
          "  --list                list parameters (with default values) and variables, then exit\n"
          "  --dry-run             check options and parameters, initialize, then exit\n"
          "  -v, --verbose         more messages (repeat for solver debug output)\n"
          "  -q, --quiet           no summary line\n"
          "  --version             print versions\n"
          "  -h, --help            this help\n\n"
          "exit status: 0 ok, 1 simulation failed (partial results are kept), 2 bad options or\n"
          "parameters, 3 initialization failed, 4 result file error, 5 invalid model\n",
          prog, m->name, m->generator ? m->generator : "hlc", hlc_sundials_version(), m->name,
          m->experiment.start_time, m->experiment.stop_time, m->experiment.interval,
          m->experiment.tolerance, m->linear_solver == HLC_LS_SPARSE ? "band if the Jacobian is narrow, else klu" : "dense");
}

static int usage_error(const char *prog, const char *fmt, const char *a, const char *b) {
  fprintf(stderr, "hlc: error: ");
  fprintf(stderr, fmt, a, b);
  fprintf(stderr, "\n(run '%s --help' for the options)\n", prog);
  return HLC_ERR_USAGE;
}

/* Several result files of one run: every call goes to each sink in turn. */
enum { MAX_OUTPUTS = 8 };
typedef struct tee {
  hlc_result_sink sinks[MAX_OUTPUTS];
  int n;
} tee;

static int tee_begin(void *vc, const hlc_data *d, const hlc_experiment *run) {
  tee *t = vc;
  for (int k = 0; k < t->n; k++) {
    int rc = t->sinks[k].begin(t->sinks[k].ctx, d, run);
    if (rc != HLC_OK) return rc;
  }
  return HLC_OK;
}

static int tee_row(void *vc, const hlc_data *d) {
  tee *t = vc;
  for (int k = 0; k < t->n; k++) {
    int rc = t->sinks[k].row(t->sinks[k].ctx, d);
    if (rc != HLC_OK) return rc;
  }
  return HLC_OK;
}

static int tee_end(void *vc, const hlc_data *d, int status) {
  tee *t = vc;
  int rc = HLC_OK;
  for (int k = 0; k < t->n; k++) {
    int r = t->sinks[k].end(t->sinks[k].ctx, d, status);
    if (rc == HLC_OK) rc = r;
  }
  return rc;
}

static int parse_real(const char *s, double *out) {
  if (!s || !*s) return -1;
  for (const char *c = s; *c; c++)
    if (!strchr("0123456789+-.eE", *c)) return -1;
  char *end = NULL;
  errno = 0;
  double v = strtod(s, &end);
  if (*end || errno == ERANGE || !isfinite(v)) return -1;
  *out = v;
  return 0;
}

static void list_model(const hlc_model *m, const hlc_data *d) {
  static const char *types[] = {"Real", "Integer", "Boolean"};
  printf("model %s\n", m->name);
  printf("parameters (%d):\n", (int)m->n_params);
  for (int32_t i = 0; i < m->n_params; i++) {
    const char *unit = m->params[i].unit;
    if (m->params[i].flags & HLC_PARAM_DEPENDENT) /* its value exists only after initialize */
      printf("  %-8s %s (computed from other parameters)%s%s%s\n", types[m->params[i].type],
             m->params[i].name, unit ? " [" : "", unit ? unit : "", unit ? "]" : "");
    else
      printf("  %-8s %s = %.17g%s%s%s\n", types[m->params[i].type], m->params[i].name, d->p[i],
             unit ? " [" : "", unit ? unit : "", unit ? "]" : "");
  }
  int n = hlc_output_refs(m, NULL);
  hlc_output_ref *refs = malloc(sizeof *refs * (size_t)(n > 0 ? n : 1));
  if (!refs) return;
  hlc_output_refs(m, refs);
  printf("variables (%d):\n", n);
  for (int k = 0; k < n; k++) printf("  %s\n", refs[k].info->name);
  free(refs);
}

/* Option value: "--opt VALUE" or "--opt=VALUE". Returns NULL and *bad=1 when missing. */
static const char *optval(int argc, char **argv, int *i, const char *name, int *bad) {
  const char *a = argv[*i];
  size_t n = strlen(name);
  if (strncmp(a, name, n) == 0 && a[n] == '=') return a + n + 1;
  if (strcmp(a, name) != 0) return NULL;
  if (*i + 1 >= argc) {
    *bad = 1;
    return NULL;
  }
  return argv[++*i];
}

int main(int argc, char **argv) {
  const hlc_model *m = hlc_model_entry();
  const char *prog = argc > 0 && argv[0] ? argv[0] : "model";
  char err[2048];
  if (hlc_model_validate(m, err, sizeof err) != HLC_OK) {
    fprintf(stderr, "hlc: error: invalid model descriptor: %s\n", err);
    return HLC_ERR_MODEL;
  }
  hlc_data *d = hlc_data_new(m);
  if (!d) {
    fprintf(stderr, "hlc: error: out of memory\n");
    return HLC_ERR_SIMULATION;
  }
  hlc_sim_options opt;
  hlc_sim_options_default(m, &opt);
  const char *outs[MAX_OUTPUTS];
  int n_outs = 0;
  const char *signals = NULL;
  int verbose = 0, quiet = 0, list = 0, dry = 0, rc = HLC_OK;

  for (int i = 1; i < argc; i++) {
    const char *a = argv[i], *v;
    int bad = 0;
    double x;
    if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
      usage(stdout, m, prog);
      hlc_data_free(d);
      return HLC_OK;
    } else if (strcmp(a, "--version") == 0) {
      printf("%s\nruntime ABI %d, SUNDIALS %s\n", m->generator ? m->generator : "hlc",
             HLC_RT_ABI, hlc_sundials_version());
      hlc_data_free(d);
      return HLC_OK;
    } else if (strcmp(a, "-o") == 0 || strncmp(a, "--output", 8) == 0) {
      v = strcmp(a, "-o") == 0 ? (i + 1 < argc ? argv[++i] : (bad = 1, NULL))
                               : optval(argc, argv, &i, "--output", &bad);
      if (!v) { rc = usage_error(prog, "option %s needs a file name%s", a, ""); break; }
      if (!*v) { rc = usage_error(prog, "option %s: empty file name%s", a, ""); break; }
      if (n_outs == MAX_OUTPUTS) { rc = usage_error(prog, "at most 8 result files (option %s)%s", a, ""); break; }
      outs[n_outs++] = v;
    } else if ((v = optval(argc, argv, &i, "--signals", &bad)) || bad) {
      if (bad || !*v) { rc = usage_error(prog, "option --signals needs a comma-separated list of variables%s%s", "", ""); break; }
      if (hlc_output_check_signals(m, v, err, sizeof err) != HLC_OK) {
        fprintf(stderr, "hlc: error: %s\n", err);
        rc = HLC_ERR_USAGE;
        break;
      }
      signals = v;
    } else if ((v = optval(argc, argv, &i, "--start-time", &bad)) || bad) {
      if (bad || parse_real(v, &x)) { rc = usage_error(prog, "--start-time expects a number, got '%s'%s", v ? v : "", ""); break; }
      opt.run.start_time = x;
    } else if ((v = optval(argc, argv, &i, "--stop-time", &bad)) || bad) {
      if (bad || parse_real(v, &x)) { rc = usage_error(prog, "--stop-time expects a number, got '%s'%s", v ? v : "", ""); break; }
      opt.run.stop_time = x;
    } else if ((v = optval(argc, argv, &i, "--interval", &bad)) || bad) {
      if (bad || parse_real(v, &x) || !(x > 0)) { rc = usage_error(prog, "--interval expects a positive number, got '%s'%s", v ? v : "", ""); break; }
      opt.run.interval = x;
    } else if ((v = optval(argc, argv, &i, "--tolerance", &bad)) || bad) {
      if (bad || parse_real(v, &x) || !(x > 0) || x >= 1) { rc = usage_error(prog, "--tolerance expects a number in (0, 1), got '%s'%s", v ? v : "", ""); break; }
      opt.run.tolerance = x;
    } else if ((v = optval(argc, argv, &i, "--max-steps", &bad)) || bad) {
      if (bad || parse_real(v, &x) || x < 1 || x != floor(x) || x > 1e12) { rc = usage_error(prog, "--max-steps expects a positive integer, got '%s'%s", v ? v : "", ""); break; }
      opt.max_steps = (long)x;
    } else if ((v = optval(argc, argv, &i, "--linear-solver", &bad)) || bad) {
      if (v && strcmp(v, "auto") == 0) opt.linear_solver = HLC_LINSOL_AUTO;
      else if (v && strcmp(v, "dense") == 0) opt.linear_solver = HLC_LINSOL_DENSE;
      else if (v && (strcmp(v, "klu") == 0 || strcmp(v, "sparse") == 0)) opt.linear_solver = HLC_LINSOL_SPARSE;
      else if (v && strcmp(v, "band") == 0) opt.linear_solver = HLC_LINSOL_BAND;
      else { rc = usage_error(prog, "--linear-solver expects auto, dense, klu or band, got '%s'%s", v ? v : "", ""); break; }
    } else if (strncmp(a, "-p", 2) == 0 && strcmp(a, "--params") != 0 &&
               strncmp(a, "--params=", 9) != 0) {
      if (strcmp(a, "-p") == 0) {
        if (i + 1 >= argc) { rc = usage_error(prog, "option -p needs NAME=VALUE%s%s", "", ""); break; }
        v = argv[++i];
      } else if (a[1] == 'p' && a[2] != '-') {
        v = a + 2; /* -pNAME=VALUE */
      } else {
        rc = usage_error(prog, "unknown option '%s'%s", a, "");
        break;
      }
      if (hlc_params_assign(d, v, err, sizeof err) != HLC_OK) {
        fprintf(stderr, "hlc: error: %s\n", err);
        rc = HLC_ERR_USAGE;
        break;
      }
    } else if ((v = optval(argc, argv, &i, "--params", &bad)) || bad) {
      if (bad || !*v) { rc = usage_error(prog, "option --params needs a JSON file%s%s", "", ""); break; }
      if (hlc_params_load_json(d, v, err, sizeof err) != HLC_OK) {
        fprintf(stderr, "hlc: error: %s\n", err);
        rc = HLC_ERR_USAGE;
        break;
      }
    } else if (strcmp(a, "--list") == 0) {
      list = 1;
    } else if (strcmp(a, "--dry-run") == 0) {
      dry = 1;
    } else if (strcmp(a, "-v") == 0 || strcmp(a, "--verbose") == 0) {
      verbose++;
    } else if (strcmp(a, "-vv") == 0) {
      verbose += 2;
    } else if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
      quiet = 1;
    } else if (a[0] == '-') {
      rc = usage_error(prog, "unknown option '%s'%s", a, "");
      break;
    } else {
      rc = usage_error(prog, "unexpected argument '%s' (parameters are set with -p NAME=VALUE)%s",
                       a, "");
      break;
    }
  }
  if (rc != HLC_OK) {
    hlc_data_free(d);
    return rc;
  }
  hlc_log_set_level(verbose >= 2 ? HLC_LOG_DEBUG : verbose == 1 ? HLC_LOG_INFO : HLC_LOG_WARNING);
  if (!(opt.run.stop_time > opt.run.start_time)) {
    fprintf(stderr, "hlc: error: stop time %g must be greater than start time %g\n",
            opt.run.stop_time, opt.run.start_time);
    hlc_data_free(d);
    return HLC_ERR_USAGE;
  }
  if (list) {
    list_model(m, d);
    hlc_data_free(d);
    return HLC_OK;
  }
  if (dry) {
    d->t = opt.run.start_time;
    d->message[0] = '\0';
    if (m->initialize(d) != 0) {
      fprintf(stderr, "hlc: error: initialization failed: %s\n", d->message);
      hlc_data_free(d);
      return HLC_ERR_INIT;
    }
    if (!quiet) printf("hlc: %s: options and parameters ok\n", m->name);
    hlc_data_free(d);
    return HLC_OK;
  }

  char defname[1024];
  if (!n_outs) {
    const char *base = strrchr(m->name, '.');
    snprintf(defname, sizeof defname, "%s_res.csv", base ? base + 1 : m->name);
    outs[n_outs++] = defname;
  }
  const char *out = outs[0];
  tee files = {.n = 0};
  for (int k = 0; k < n_outs; k++) {
    rc = hlc_output_open(&files.sinks[k], outs[k], signals, err, sizeof err);
    if (rc != HLC_OK) {
      fprintf(stderr, "hlc: error: %s\n", err);
      for (int j = 0; j < files.n; j++) files.sinks[j].end(files.sinks[j].ctx, d, rc);
      hlc_data_free(d);
      return rc;
    }
    files.n++;
  }
  hlc_result_sink sink = {.ctx = &files, .begin = tee_begin, .row = tee_row, .end = tee_end};
  hlc_sim_stats st;
  rc = hlc_simulate(d, &opt, &sink, &st);
  if (rc != HLC_OK) {
    fprintf(stderr, "hlc: error: %s\n", st.message);
    if (st.output_rows > 0)
      fprintf(stderr, "hlc: note: results up to t = %.10g (%ld rows) are in %s\n", st.t_end,
              st.output_rows, out);
  }
  if (rc == HLC_OK && st.terminated && !quiet) printf("hlc: %s\n", st.message);
  if (!quiet)
    printf("hlc: %s: %s at t = %.10g: steps %ld, rhs evals %ld, jacobian evals %ld, events %ld "
           "(%ld state, %ld time), rows %ld, linear solver %s, wall %.3f s -> %s\n",
           m->name, rc == HLC_OK ? "done" : "FAILED", st.t_end, st.steps, st.rhs_evals,
           st.jac_evals, st.events, st.state_events, st.time_events, st.output_rows,
           st.linear_solver, st.wall_seconds, out);
  if (verbose && !quiet)
    printf("hlc: %s: solver: %ld Newton iterations, %ld linear-solver setups, %ld error-test "
           "failures, %ld convergence failures, %ld root-function evaluations; %ld "
           "event-iteration passes, %ld silent events\n",
           m->name, st.newton_iters, st.lin_setups, st.error_test_fails, st.nonlin_conv_fails,
           st.root_evals, st.event_passes, st.silent_events);
  hlc_data_free(d);
  return rc;
}
