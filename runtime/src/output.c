/*
 * output.c -- result files: CSV and MAT v4 (Dymola / OpenModelica trajectory layout).
 *
 * CSV: header "time,<name>,..." with the names exactly as in the descriptor (quoted only when a
 * name contains ',', '"' or a line break), one row per output point, values printed with %.16g
 * (Integer/Boolean values therefore print as 1, 0, 3, ...). Events give two rows with the same
 * time (before and after).
 *
 * MAT v4 (little-endian; readable by scipy.io.loadmat, DyMat, OMPlot, Dymola), six matrices:
 *   Aclass       char 4 x 11, rows "Atrajectory", "1.1", "", "binTrans" (column-major, NUL-padded)
 *   name         char maxlen x nsig: name of signal j in column j (NUL-padded); signal 0 = time
 *   description  char maxlen x nsig: description, plus " [unit]" when there is a unit
 *   dataInfo     int32 4 x nsig: column j = {matrix, index, interpolation, extrapolation}
 *                matrix 0 = time (index 1), 1 = data_1, 2 = data_2; index is the 1-based row in
 *                that matrix, negative for a negated alias; interpolation 0 (linear);
 *                extrapolation -1 for time, 0 (hold) otherwise
 *   data_1       double n1 x 2: row 1 = (start time, stop time), then one row per parameter with
 *                its value in both columns
 *   data_2       double n2 x nrows: column k = (t_k, signal values at t_k); the header's column
 *                count is rewritten after every row, so the file is valid after each flush,
 *                including when the simulation fails midway.
 * Aliases of written signals are stored as dataInfo references to the same row (sign for
 * negation), aliases of unwritten variables as rows of their own.
 * A signal list (the executable's --signals) restricts both formats to the named variables
 * (time always comes first; MAT files keep every parameter).
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "hlc_rt.h"

enum { FMT_CSV = 1, FMT_MAT = 2 };

typedef struct col {
  int32_t kind, index, negate;
} col;

typedef struct sink_ctx {
  int format;
  FILE *f;
  char *path;
  long rows;
  hlc_real last_t;
  /* columns written per row (after time) */
  col *cols;
  int ncols;
  /* MAT bookkeeping */
  long data1_pos;   /* file offset of data_1's data */
  long data2_hdr;   /* file offset of data_2's header */
  int32_t n1, n2;   /* rows of data_1 and data_2 */
  double *rowbuf;
  char *signals; /* comma-separated names to write (NULL: every variable) */
} sink_ctx;

/* Is `name` one of the comma-separated `list`? */
static int listed(const char *list, const char *name) {
  size_t n = strlen(name);
  for (const char *p = list; *p;) {
    const char *e = strchr(p, ',');
    size_t len = e ? (size_t)(e - p) : strlen(p);
    if (len == n && strncmp(p, name, n) == 0) return 1;
    if (!e) break;
    p = e + 1;
  }
  return 0;
}

/* The output references of m, restricted to `signals` when given; *n gets their number. */
static hlc_output_ref *selected_refs(const hlc_model *m, const char *signals, int *n) {
  int all = hlc_output_refs(m, NULL);
  hlc_output_ref *refs = malloc((size_t)(all > 0 ? all : 1) * sizeof *refs);
  if (!refs) return NULL;
  hlc_output_refs(m, refs);
  int k = 0;
  for (int j = 0; j < all; j++)
    if (!signals || listed(signals, refs[j].info->name)) refs[k++] = refs[j];
  *n = k;
  return refs;
}

int hlc_output_check_signals(const hlc_model *m, const char *signals, char *err, size_t errlen) {
  int all = hlc_output_refs(m, NULL);
  hlc_output_ref *refs = malloc((size_t)(all > 0 ? all : 1) * sizeof *refs);
  if (!refs) {
    snprintf(err, errlen, "out of memory");
    return HLC_ERR_IO;
  }
  hlc_output_refs(m, refs);
  int rc = HLC_OK;
  for (const char *p = signals; *p && rc == HLC_OK;) {
    const char *e = strchr(p, ',');
    size_t len = e ? (size_t)(e - p) : strlen(p);
    int found = len == 4 && strncmp(p, "time", 4) == 0;
    for (int j = 0; j < all && !found; j++)
      found = strlen(refs[j].info->name) == len && strncmp(refs[j].info->name, p, len) == 0;
    if (!found) {
      snprintf(err, errlen, "--signals: '%.*s' is not a variable of the model (see --list)",
               (int)(len < 200 ? len : 200), p);
      rc = HLC_ERR_USAGE;
    }
    if (!e) break;
    p = e + 1;
  }
  free(refs);
  return rc;
}

static int io_error(sink_ctx *c, const char *what) {
  hlc_log(NULL, HLC_LOG_ERROR, "cannot write result file '%s' (%s): %s", c->path, what,
          strerror(errno));
  return HLC_ERR_IO;
}

/* ------------------------------------------------------------------------------------------ */
/* CSV                                                                                         */
/* ------------------------------------------------------------------------------------------ */

static void csv_name(FILE *f, const char *s) {
  if (!strpbrk(s, ",\"\r\n")) {
    fputs(s, f);
    return;
  }
  fputc('"', f);
  for (; *s; s++) {
    if (*s == '"') fputc('"', f);
    fputc(*s, f);
  }
  fputc('"', f);
}

static int csv_begin(void *vc, const hlc_data *d, const hlc_experiment *run) {
  sink_ctx *c = vc;
  (void)run;
  int n = 0;
  hlc_output_ref *refs = selected_refs(d->model, c->signals, &n);
  c->cols = malloc((size_t)(n > 0 ? n : 1) * sizeof *c->cols);
  if (!refs || !c->cols) {
    free(refs);
    return io_error(c, "out of memory");
  }
  fputs("time", c->f);
  for (int k = 0; k < n; k++) {
    fputc(',', c->f);
    csv_name(c->f, refs[k].info->name);
    c->cols[k].kind = refs[k].kind;
    c->cols[k].index = refs[k].index;
    c->cols[k].negate = refs[k].negate;
  }
  c->ncols = n;
  free(refs);
  fputc('\n', c->f);
  if (fflush(c->f) != 0 || ferror(c->f)) return io_error(c, "header");
  return HLC_OK;
}

static int csv_row(void *vc, const hlc_data *d) {
  sink_ctx *c = vc;
  fprintf(c->f, "%.16g", d->t);
  for (int k = 0; k < c->ncols; k++) {
    hlc_real v = hlc_ref_value(d, c->cols[k].kind, c->cols[k].index);
    if (c->cols[k].negate) v = -v;
    fprintf(c->f, ",%.16g", v);
  }
  fputc('\n', c->f);
  c->rows++;
  c->last_t = d->t;
  if (fflush(c->f) != 0 || ferror(c->f)) return io_error(c, "row");
  return HLC_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* MAT v4                                                                                      */
/* ------------------------------------------------------------------------------------------ */

enum { MAT_DOUBLE = 0, MAT_INT32 = 20, MAT_CHAR = 51 };

static int mat_header(FILE *f, const char *name, int32_t type, int32_t mrows, int32_t ncols) {
  int32_t h[5] = {type, mrows, ncols, 0, (int32_t)strlen(name) + 1};
  if (fwrite(h, sizeof h, 1, f) != 1) return -1;
  if (fwrite(name, strlen(name) + 1, 1, f) != 1) return -1;
  return 0;
}

/* Character matrix maxlen x n: column j holds strs[j], NUL-padded. */
static int mat_strings(FILE *f, const char *name, char **strs, int32_t n) {
  size_t maxlen = 1;
  for (int32_t j = 0; j < n; j++) {
    size_t l = strlen(strs[j]) + 1;
    if (l > maxlen) maxlen = l;
  }
  if (mat_header(f, name, MAT_CHAR, (int32_t)maxlen, n) != 0) return -1;
  char *colbuf = calloc(maxlen, 1);
  if (!colbuf) return -1;
  for (int32_t j = 0; j < n; j++) {
    memset(colbuf, 0, maxlen);
    memcpy(colbuf, strs[j], strlen(strs[j]));
    if (fwrite(colbuf, maxlen, 1, f) != 1) {
      free(colbuf);
      return -1;
    }
  }
  free(colbuf);
  return 0;
}

static char *describe(const hlc_var_info *info) {
  const char *desc = info->description ? info->description : "";
  const char *unit = info->unit ? info->unit : "";
  size_t n = strlen(desc) + strlen(unit) + 4;
  char *s = malloc(n);
  if (!s) return NULL;
  if (unit[0]) snprintf(s, n, "%s%s[%s]", desc, desc[0] ? " " : "", unit);
  else snprintf(s, n, "%s", desc);
  return s;
}

static int mat_begin(void *vc, const hlc_data *d, const hlc_experiment *run) {
  sink_ctx *c = vc;
  const hlc_model *m = d->model;
  FILE *f = c->f;
  int rc = HLC_ERR_IO;
  int n = 0;
  hlc_output_ref *refs = selected_refs(m, c->signals, &n);
  int32_t nsig = 1 + n + m->n_params;
  char **names = calloc((size_t)nsig, sizeof *names);
  char **descs = calloc((size_t)nsig, sizeof *descs);
  int32_t *info = calloc((size_t)nsig * 4, sizeof *info);
  /* data_2 row (1-based) of each plain signal, by kind, to resolve alias references */
  int32_t *row_state = calloc((size_t)m->n_states + 1, sizeof(int32_t));
  int32_t *row_der = calloc((size_t)m->n_states + 1, sizeof(int32_t));
  int32_t *row_real = calloc((size_t)m->n_reals + 1, sizeof(int32_t));
  int32_t *row_disc = calloc((size_t)m->n_discrete + 1, sizeof(int32_t));
  c->cols = malloc((size_t)(n > 0 ? n : 1) * sizeof *c->cols);
  if (!refs || !names || !descs || !info || !row_state || !row_der || !row_real || !row_disc ||
      !c->cols)
    goto out;

  int32_t s = 0, n2 = 1;
  names[s] = strdup("time");
  descs[s] = strdup("Simulation time [s]");
  info[0] = 0; info[1] = 1; info[2] = 0; info[3] = -1;
  s++;
  c->ncols = 0;
  /* plain signals: one data_2 row each */
  for (int k = 0; k < n; k++) {
    const hlc_output_ref *r = &refs[k];
    if (r->alias) continue;
    int32_t *slot = r->kind == HLC_KIND_STATE ? &row_state[r->index]
                  : r->kind == HLC_KIND_DER ? &row_der[r->index]
                  : r->kind == HLC_KIND_REAL ? &row_real[r->index]
                  : &row_disc[r->index];
    names[s] = strdup(r->info->name);
    descs[s] = describe(r->info);
    c->cols[c->ncols++] = (col){r->kind, r->index, 0};
    *slot = ++n2;
    int32_t *di = &info[4 * s++];
    di[0] = 2; di[1] = n2; di[2] = 0; di[3] = 0;
  }
  /* parameters: data_1 rows 2.. */
  for (int32_t i = 0; i < m->n_params; i++) {
    names[s] = strdup(m->params[i].name);
    descs[s] = describe(&m->params[i]);
    int32_t *di = &info[4 * s++];
    di[0] = 1; di[1] = 2 + i; di[2] = 0; di[3] = 0;
  }
  /* aliases: references (negative index = negated); a row of their own if the target is not
   * written itself */
  for (int k = 0; k < n; k++) {
    const hlc_output_ref *r = &refs[k];
    if (!r->alias) continue;
    names[s] = strdup(r->info->name);
    descs[s] = describe(r->info);
    int32_t *di = &info[4 * s++];
    int32_t matrix = 2, target = 0;
    di[2] = 0; di[3] = 0;
    switch (r->kind) {
    case HLC_KIND_TIME: target = 1; di[3] = -1; break;
    case HLC_KIND_STATE: target = row_state[r->index]; break;
    case HLC_KIND_DER: target = row_der[r->index]; break;
    case HLC_KIND_REAL: target = row_real[r->index]; break;
    case HLC_KIND_DISCRETE: target = row_disc[r->index]; break;
    case HLC_KIND_PARAM: matrix = 1; target = 2 + r->index; break;
    default: break;
    }
    if (target == 0) {
      c->cols[c->ncols++] = (col){r->kind, r->index, r->negate};
      target = ++n2;
      di[0] = 2; di[1] = target;
    } else {
      di[0] = matrix; di[1] = r->negate ? -target : target;
    }
  }
  for (int32_t j = 0; j < nsig; j++)
    if (!names[j] || !descs[j]) goto out;

  static const char aclass[4][12] = {"Atrajectory", "1.1", "", "binTrans"};
  char acl[44];
  for (int col = 0; col < 11; col++)
    for (int row = 0; row < 4; row++) acl[col * 4 + row] = aclass[row][col];
  if (mat_header(f, "Aclass", MAT_CHAR, 4, 11) != 0 || fwrite(acl, 44, 1, f) != 1) goto out;
  if (mat_strings(f, "name", names, nsig) != 0) goto out;
  if (mat_strings(f, "description", descs, nsig) != 0) goto out;
  if (mat_header(f, "dataInfo", MAT_INT32, 4, nsig) != 0 ||
      fwrite(info, sizeof(int32_t) * 4, (size_t)nsig, f) != (size_t)nsig)
    goto out;

  /* data_1: (start, stop) and parameter values (after initialization: dependent ones too) */
  c->n1 = 1 + m->n_params;
  if (mat_header(f, "data_1", MAT_DOUBLE, c->n1, 2) != 0) goto out;
  c->data1_pos = ftell(f);
  for (int colno = 0; colno < 2; colno++) {
    double t = colno == 0 ? run->start_time : run->stop_time;
    if (fwrite(&t, sizeof t, 1, f) != 1) goto out;
    for (int32_t i = 0; i < m->n_params; i++) {
      double v = d->p[i];
      if (fwrite(&v, sizeof v, 1, f) != 1) goto out;
    }
  }
  c->n2 = n2;
  c->data2_hdr = ftell(f);
  if (mat_header(f, "data_2", MAT_DOUBLE, c->n2, 0) != 0) goto out;
  c->rowbuf = malloc(sizeof(double) * (size_t)c->n2);
  if (!c->rowbuf) goto out;
  if (fflush(f) != 0) goto out;
  rc = HLC_OK;
out:
  if (rc != HLC_OK) io_error(c, "header");
  if (names)
    for (int32_t j = 0; j < nsig; j++) free(names[j]);
  if (descs)
    for (int32_t j = 0; j < nsig; j++) free(descs[j]);
  free(names);
  free(descs);
  free(info);
  free(refs);
  free(row_state);
  free(row_der);
  free(row_real);
  free(row_disc);
  return rc;
}

static int mat_patch_ncols(sink_ctx *c) {
  int32_t ncols = (int32_t)c->rows;
  if (fseek(c->f, c->data2_hdr + 8, SEEK_SET) != 0) return -1;
  if (fwrite(&ncols, sizeof ncols, 1, c->f) != 1) return -1;
  if (fseek(c->f, 0, SEEK_END) != 0) return -1;
  return 0;
}

static int mat_row(void *vc, const hlc_data *d) {
  sink_ctx *c = vc;
  c->rowbuf[0] = d->t;
  for (int k = 0; k < c->ncols; k++) {
    hlc_real v = hlc_ref_value(d, c->cols[k].kind, c->cols[k].index);
    c->rowbuf[1 + k] = c->cols[k].negate ? -v : v;
  }
  if (fwrite(c->rowbuf, sizeof(double), (size_t)c->n2, c->f) != (size_t)c->n2)
    return io_error(c, "row");
  c->rows++;
  c->last_t = d->t;
  if (mat_patch_ncols(c) != 0 || fflush(c->f) != 0) return io_error(c, "row");
  return HLC_OK;
}

/* ------------------------------------------------------------------------------------------ */

static int sink_end(void *vc, const hlc_data *d, int status) {
  sink_ctx *c = vc;
  (void)d;
  (void)status;
  int rc = HLC_OK;
  if (c->f && c->format == FMT_MAT && c->data2_hdr > 0 && c->rows > 0) {
    /* data_1 stop time = last time written (differs from the requested stop on failure) */
    double t = c->last_t;
    long at = c->data1_pos + (long)(sizeof(double) * (size_t)c->n1);
    if (fseek(c->f, at, SEEK_SET) != 0 || fwrite(&t, sizeof t, 1, c->f) != 1 ||
        mat_patch_ncols(c) != 0)
      rc = io_error(c, "trailer");
  }
  if (c->f && fclose(c->f) != 0 && rc == HLC_OK) rc = io_error(c, "close");
  c->f = NULL;
  free(c->cols);
  free(c->rowbuf);
  free(c->path);
  free(c->signals);
  free(c);
  return rc;
}

int hlc_output_open(hlc_result_sink *sink, const char *path, const char *signals, char *err,
                    size_t errlen) {
  const char *dot = strrchr(path, '.');
  int format = 0;
  if (dot && strcasecmp(dot, ".csv") == 0) format = FMT_CSV;
  else if (dot && strcasecmp(dot, ".mat") == 0) format = FMT_MAT;
  if (!format) {
    snprintf(err, errlen, "result file '%s': unknown format '%s' (use .csv or .mat)", path,
             dot ? dot : "");
    return HLC_ERR_USAGE;
  }
  sink_ctx *c = calloc(1, sizeof *c);
  if (!c) {
    snprintf(err, errlen, "out of memory");
    return HLC_ERR_IO;
  }
  c->format = format;
  c->path = strdup(path);
  c->signals = signals ? strdup(signals) : NULL;
  c->f = fopen(path, format == FMT_MAT ? "wb+" : "w");
  if (!c->f || !c->path || (signals && !c->signals)) {
    snprintf(err, errlen, "cannot open result file '%s': %s", path, strerror(errno));
    if (c->f) fclose(c->f);
    free(c->path);
    free(c->signals);
    free(c);
    return HLC_ERR_IO;
  }
  sink->ctx = c;
  sink->begin = format == FMT_MAT ? mat_begin : csv_begin;
  sink->row = format == FMT_MAT ? mat_row : csv_row;
  sink->end = sink_end;
  return HLC_OK;
}
