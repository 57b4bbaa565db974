/*
 * model_api.c -- descriptor validation, instance allocation, name lookup, parameters by name.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hlc_rt.h"

/* ------------------------------------------------------------------------------------------ */
/* validation                                                                                  */
/* ------------------------------------------------------------------------------------------ */

static int cmp_strp(const void *a, const void *b) {
  return strcmp(*(const char *const *)a, *(const char *const *)b);
}

static int check_table(const hlc_var_info *t, int32_t n, const char *what, const char **names,
                       size_t *k, char *err, size_t errlen) {
  if (n < 0) {
    snprintf(err, errlen, "negative count of %s (%d)", what, (int)n);
    return HLC_ERR_MODEL;
  }
  if (n > 0 && !t) {
    snprintf(err, errlen, "%d %s but no name table", (int)n, what);
    return HLC_ERR_MODEL;
  }
  for (int32_t i = 0; i < n; i++) {
    if (!t[i].name || !t[i].name[0]) {
      snprintf(err, errlen, "%s[%d] has no name", what, (int)i);
      return HLC_ERR_MODEL;
    }
    if (t[i].type < HLC_TYPE_REAL || t[i].type > HLC_TYPE_BOOLEAN) {
      snprintf(err, errlen, "%s '%s' has an unknown type %d", what, t[i].name, (int)t[i].type);
      return HLC_ERR_MODEL;
    }
    if (names) names[(*k)++] = t[i].name;
  }
  return HLC_OK;
}

static int32_t kind_size(const hlc_model *m, int32_t kind) {
  switch (kind) {
  case HLC_KIND_TIME: return 1;
  case HLC_KIND_STATE: return m->n_states;
  case HLC_KIND_DER: return m->n_states;
  case HLC_KIND_REAL: return m->n_reals;
  case HLC_KIND_DISCRETE: return m->n_discrete;
  case HLC_KIND_PARAM: return m->n_params;
  default: return -1;
  }
}

int hlc_model_validate(const hlc_model *m, char *err, size_t errlen) {
  int rc;
  if (!m) {
    snprintf(err, errlen, "no model descriptor");
    return HLC_ERR_MODEL;
  }
  if (m->abi != HLC_RT_ABI) {
    snprintf(err, errlen, "model was generated for runtime ABI %d, this runtime has ABI %d: "
             "regenerate the model with this hlc", (int)m->abi, HLC_RT_ABI);
    return HLC_ERR_MODEL;
  }
  if (!m->name || !m->name[0]) {
    snprintf(err, errlen, "model has no name");
    return HLC_ERR_MODEL;
  }
  if (m->n_zero_crossings < 0) {
    snprintf(err, errlen, "negative zero-crossing count");
    return HLC_ERR_MODEL;
  }
  if (m->n_states > 0 && !m->rhs) {
    snprintf(err, errlen, "model has %d states but no rhs function", (int)m->n_states);
    return HLC_ERR_MODEL;
  }
  if (!m->initialize) {
    snprintf(err, errlen, "model has no initialize function");
    return HLC_ERR_MODEL;
  }
  if (m->n_params > 0 && !m->param_defaults) {
    snprintf(err, errlen, "model has parameters but no default values");
    return HLC_ERR_MODEL;
  }
  if (m->n_relations < m->n_zero_crossings || m->n_reinits < 0 || m->n_assertions < 0 ||
      (m->n_relations > 0 && !m->relations)) {
    snprintf(err, errlen, "bad relation/reinit/assertion counts");
    return HLC_ERR_MODEL;
  }
  if ((m->n_zero_crossings > 0 && !m->zero_crossings) ||
      (m->event_update && (!m->next_time_event || !m->check)) ||
      (!m->event_update && (m->n_relations > 0 || m->n_reinits > 0))) {
    snprintf(err, errlen, "model is hybrid but lacks event functions");
    return HLC_ERR_MODEL;
  }
  if (m->n_aliases < 0 || (m->n_aliases > 0 && !m->aliases)) {
    snprintf(err, errlen, "bad alias table");
    return HLC_ERR_MODEL;
  }
  const hlc_experiment *e = &m->experiment;
  if (!(e->stop_time > e->start_time) || !(e->interval > 0) || !(e->tolerance > 0)) {
    snprintf(err, errlen, "bad default experiment (start %g, stop %g, interval %g, tolerance %g)",
             e->start_time, e->stop_time, e->interval, e->tolerance);
    return HLC_ERR_MODEL;
  }

  /* names: present, and unique over every table (time included) */
  size_t total = 1 + (size_t)(m->n_states > 0 ? m->n_states : 0) * 2 +
                 (size_t)(m->n_reals > 0 ? m->n_reals : 0) +
                 (size_t)(m->n_params > 0 ? m->n_params : 0) +
                 (size_t)(m->n_discrete > 0 ? m->n_discrete : 0) +
                 (size_t)(m->n_aliases > 0 ? m->n_aliases : 0);
  const char **names = malloc(total * sizeof *names);
  if (!names) {
    snprintf(err, errlen, "out of memory");
    return HLC_ERR_MODEL;
  }
  size_t k = 0;
  names[k++] = "time";
  if ((rc = check_table(m->states, m->n_states, "states", names, &k, err, errlen)) ||
      (m->derivatives &&
       (rc = check_table(m->derivatives, m->n_states, "derivatives", names, &k, err, errlen))) ||
      (rc = check_table(m->reals, m->n_reals, "reals", names, &k, err, errlen)) ||
      (rc = check_table(m->params, m->n_params, "params", names, &k, err, errlen)) ||
      (rc = check_table(m->discrete, m->n_discrete, "discrete", names, &k, err, errlen))) {
    free(names);
    return rc;
  }
  for (int32_t i = 0; i < m->n_aliases; i++) {
    const hlc_alias *a = &m->aliases[i];
    if ((rc = check_table(&a->info, 1, "aliases", names, &k, err, errlen))) {
      free(names);
      return rc;
    }
    int32_t size = kind_size(m, a->kind);
    if (size < 0 || (a->kind != HLC_KIND_TIME && (a->index < 0 || a->index >= size)) ||
        (a->kind == HLC_KIND_DER && !m->derivatives)) {
      snprintf(err, errlen, "alias '%s' refers to a bad variable (kind %d, index %d)",
               a->info.name, (int)a->kind, (int)a->index);
      free(names);
      return HLC_ERR_MODEL;
    }
  }
  qsort(names, k, sizeof *names, cmp_strp);
  for (size_t i = 1; i < k; i++) {
    if (strcmp(names[i - 1], names[i]) == 0) {
      snprintf(err, errlen, "name '%s' is used twice (\"time\" is reserved)", names[i]);
      free(names);
      return HLC_ERR_MODEL;
    }
  }
  free(names);

  /* linear solver and sparsity pattern */
  if (m->linear_solver != HLC_LS_DENSE && m->linear_solver != HLC_LS_SPARSE) {
    snprintf(err, errlen, "unknown linear_solver %d", (int)m->linear_solver);
    return HLC_ERR_MODEL;
  }
  if (m->linear_solver == HLC_LS_SPARSE && m->n_states > 0) {
    int32_t n = m->n_states;
    if (!m->jac_colptr || (m->jac_nnz > 0 && !m->jac_rowind) || m->jac_nnz < n) {
      snprintf(err, errlen, "sparse model needs a CSC pattern with at least the %d diagonal "
               "entries (nnz = %d)", (int)n, (int)m->jac_nnz);
      return HLC_ERR_MODEL;
    }
    if (m->jac_colptr[0] != 0 || m->jac_colptr[n] != m->jac_nnz) {
      snprintf(err, errlen, "bad CSC pattern: colptr[0] = %d, colptr[n] = %d, nnz = %d",
               (int)m->jac_colptr[0], (int)m->jac_colptr[n], (int)m->jac_nnz);
      return HLC_ERR_MODEL;
    }
    for (int32_t j = 0; j < n; j++) {
      int32_t a = m->jac_colptr[j], b = m->jac_colptr[j + 1];
      int diag = 0;
      if (b < a || b > m->jac_nnz) {
        snprintf(err, errlen, "bad CSC pattern: colptr not monotone at column %d", (int)j);
        return HLC_ERR_MODEL;
      }
      for (int32_t q = a; q < b; q++) {
        int32_t r = m->jac_rowind[q];
        if (r < 0 || r >= n || (q > a && r <= m->jac_rowind[q - 1])) {
          snprintf(err, errlen, "bad CSC pattern: row index %d in column %d out of range or "
                   "not strictly increasing", (int)r, (int)j);
          return HLC_ERR_MODEL;
        }
        if (r == j) diag = 1;
      }
      if (!diag) {
        snprintf(err, errlen, "CSC pattern lacks the diagonal entry (%d, %d): every diagonal "
                 "entry must be in the pattern, even when it is zero", (int)j, (int)j);
        return HLC_ERR_MODEL;
      }
    }
  }
  /* the mirror: an involution of the states (whether it fits the pattern, the solver checks) */
  for (int32_t i = 0; m->state_mirror && i < m->n_states; i++) {
    int32_t k = m->state_mirror[i];
    if (k < 0 || k >= m->n_states || m->state_mirror[k] != i) {
      snprintf(err, errlen, "state_mirror is not an involution of the states at %d", (int)i);
      return HLC_ERR_MODEL;
    }
  }
  return HLC_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* instances                                                                                   */
/* ------------------------------------------------------------------------------------------ */

/* Sort parameter indices by name (merge sort with the model as context: no globals, so
 * instances may be created from several threads). */
static void sort_params(const hlc_model *m, int32_t *a, int32_t *tmp, int32_t n) {
  for (int32_t width = 1; width < n; width *= 2) {
    for (int32_t lo = 0; lo < n; lo += 2 * width) {
      int32_t mid = lo + width < n ? lo + width : n;
      int32_t hi = lo + 2 * width < n ? lo + 2 * width : n;
      int32_t i = lo, j = mid, k = lo;
      while (i < mid && j < hi)
        tmp[k++] = strcmp(m->params[a[i]].name, m->params[a[j]].name) <= 0 ? a[i++] : a[j++];
      while (i < mid) tmp[k++] = a[i++];
      while (j < hi) tmp[k++] = a[j++];
    }
    memcpy(a, tmp, (size_t)n * sizeof *a);
  }
}

static void *zalloc(size_t n, size_t size) { return calloc(n ? n : 1, size); }

hlc_data *hlc_data_new(const hlc_model *m) {
  hlc_data *d = calloc(1, sizeof *d);
  if (!d) return NULL;
  d->model = m;
  d->t = m->experiment.start_time;
  d->x = zalloc((size_t)m->n_states, sizeof(hlc_real));
  d->xdot = zalloc((size_t)m->n_states, sizeof(hlc_real));
  d->v = zalloc((size_t)m->n_reals, sizeof(hlc_real));
  d->p = zalloc((size_t)m->n_params, sizeof(hlc_real));
  d->g = zalloc((size_t)m->n_zero_crossings, sizeof(hlc_real));
  d->d = zalloc((size_t)m->n_discrete, sizeof(hlc_real));
  d->pre_d = zalloc((size_t)m->n_discrete, sizeof(hlc_real));
  d->rel = zalloc((size_t)m->n_relations, sizeof(hlc_real));
  d->reinit_flag = zalloc((size_t)m->n_reinits, sizeof(int32_t));
  d->reinit_state = zalloc((size_t)m->n_reinits, sizeof(int32_t));
  d->reinit_value = zalloc((size_t)m->n_reinits, sizeof(hlc_real));
  d->assert_warned = zalloc((size_t)m->n_assertions, sizeof(int32_t));
  d->work = zalloc(m->work_bytes, 1);
  d->param_order = zalloc((size_t)m->n_params, sizeof(int32_t));
  if (!d->x || !d->xdot || !d->v || !d->p || !d->g || !d->d || !d->pre_d || !d->rel ||
      !d->reinit_flag || !d->reinit_state || !d->reinit_value || !d->assert_warned ||
      !d->work || !d->param_order) {
    hlc_data_free(d);
    return NULL;
  }
  for (int32_t i = 0; i < m->n_params; i++) {
    d->p[i] = m->param_defaults[i];
    d->param_order[i] = i;
  }
  if (m->n_params > 1) {
    int32_t *tmp = malloc((size_t)m->n_params * sizeof *tmp);
    if (!tmp) {
      hlc_data_free(d);
      return NULL;
    }
    sort_params(m, d->param_order, tmp, m->n_params);
    free(tmp);
  }
  return d;
}

void hlc_data_free(hlc_data *d) {
  if (!d) return;
  free(d->x);
  free(d->xdot);
  free(d->v);
  free(d->p);
  free(d->g);
  free(d->d);
  free(d->pre_d);
  free(d->rel);
  free(d->reinit_flag);
  free(d->reinit_state);
  free(d->reinit_value);
  free(d->assert_warned);
  free(d->work);
  free(d->param_order);
  free(d);
}

/* ------------------------------------------------------------------------------------------ */
/* names                                                                                       */
/* ------------------------------------------------------------------------------------------ */

int hlc_find_param(const hlc_data *d, const char *name) {
  const hlc_model *m = d->model;
  int32_t lo = 0, hi = m->n_params - 1;
  while (lo <= hi) {
    int32_t mid = lo + (hi - lo) / 2;
    int32_t idx = d->param_order[mid];
    int c = strcmp(name, m->params[idx].name);
    if (c == 0) return idx;
    if (c < 0) hi = mid - 1;
    else lo = mid + 1;
  }
  return -1;
}

/* Levenshtein distance, or a large number when the strings are too long or too different. */
static int edit_distance(const char *a, const char *b, int limit) {
  size_t la = strlen(a), lb = strlen(b);
  if (la > 200 || lb > 200) return 1000;
  if ((la > lb ? la - lb : lb - la) > (size_t)limit) return 1000;
  int row[201];
  for (size_t j = 0; j <= lb; j++) row[j] = (int)j;
  for (size_t i = 1; i <= la; i++) {
    int prev = row[0];
    row[0] = (int)i;
    for (size_t j = 1; j <= lb; j++) {
      int cur = row[j];
      int best = prev + (a[i - 1] != b[j - 1]);
      if (row[j] + 1 < best) best = row[j] + 1;
      if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
      row[j] = best;
      prev = cur;
    }
  }
  return row[lb];
}

static const char *find_in_table(const hlc_var_info *t, int32_t n, const char *name) {
  for (int32_t i = 0; t && i < n; i++)
    if (strcmp(t[i].name, name) == 0) return t[i].name;
  return NULL;
}

static void unknown_param_message(const hlc_data *d, const char *name, char *err, size_t errlen) {
  const hlc_model *m = d->model;
  const char *kind = NULL;
  if (find_in_table(m->states, m->n_states, name)) kind = "a state";
  else if (m->derivatives && find_in_table(m->derivatives, m->n_states, name)) kind = "a derivative";
  else if (find_in_table(m->reals, m->n_reals, name)) kind = "a computed variable";
  else if (find_in_table(m->discrete, m->n_discrete, name)) kind = "a discrete variable";
  if (kind) {
    snprintf(err, errlen, "'%s' is %s of model %s, not a parameter", name, kind, m->name);
    return;
  }
  int limit = (int)strlen(name) / 3;
  if (limit < 2) limit = 2;
  int best = limit + 1;
  const char *sugg = NULL;
  for (int32_t i = 0; i < m->n_params; i++) {
    int dist = edit_distance(name, m->params[i].name, limit);
    if (dist < best) {
      best = dist;
      sugg = m->params[i].name;
    }
  }
  if (sugg)
    snprintf(err, errlen, "model %s has no parameter '%s' (did you mean '%s'?)", m->name, name,
             sugg);
  else
    snprintf(err, errlen, "model %s has no parameter '%s' (it has %d parameters; see --help)",
             m->name, name, (int)m->n_params);
}

int hlc_set_param(hlc_data *d, const char *name, hlc_real value, char *err, size_t errlen) {
  int i = hlc_find_param(d, name);
  if (i < 0) {
    unknown_param_message(d, name, err, errlen);
    return HLC_ERR_USAGE;
  }
  const hlc_var_info *info = &d->model->params[i];
  if (info->flags & HLC_PARAM_DEPENDENT) {
    snprintf(err, errlen, "parameter '%s' is computed from other parameters and cannot be set",
             name);
    return HLC_ERR_USAGE;
  }
  if (!isfinite(value)) {
    snprintf(err, errlen, "parameter '%s': value must be finite", name);
    return HLC_ERR_USAGE;
  }
  if (info->type == HLC_TYPE_INTEGER && (value != floor(value) || fabs(value) > 2147483647.0)) {
    snprintf(err, errlen, "parameter '%s' is an Integer: %.17g is not an integer", name, value);
    return HLC_ERR_USAGE;
  }
  if (info->type == HLC_TYPE_BOOLEAN && value != 0.0 && value != 1.0) {
    snprintf(err, errlen, "parameter '%s' is a Boolean: use true/false or 1/0, not %.17g", name,
             value);
    return HLC_ERR_USAGE;
  }
  d->p[i] = value;
  return HLC_OK;
}

/* ------------------------------------------------------------------------------------------ */
/* outputs                                                                                     */
/* ------------------------------------------------------------------------------------------ */

static int add_refs(const hlc_var_info *t, int32_t n, int32_t kind, hlc_output_ref *out, int k) {
  for (int32_t i = 0; t && i < n; i++) {
    if (t[i].flags & HLC_VAR_NO_OUTPUT) continue;
    if (out) {
      out[k].info = &t[i];
      out[k].kind = kind;
      out[k].index = i;
      out[k].negate = 0;
      out[k].alias = 0;
    }
    k++;
  }
  return k;
}

int hlc_output_refs(const hlc_model *m, hlc_output_ref *out) {
  int k = 0;
  k = add_refs(m->states, m->n_states, HLC_KIND_STATE, out, k);
  if (m->derivatives) k = add_refs(m->derivatives, m->n_states, HLC_KIND_DER, out, k);
  k = add_refs(m->reals, m->n_reals, HLC_KIND_REAL, out, k);
  k = add_refs(m->discrete, m->n_discrete, HLC_KIND_DISCRETE, out, k);
  for (int32_t i = 0; i < m->n_aliases; i++) {
    const hlc_alias *a = &m->aliases[i];
    if (a->info.flags & HLC_VAR_NO_OUTPUT) continue;
    if (out) {
      out[k].info = &a->info;
      out[k].kind = a->kind;
      out[k].index = a->index;
      out[k].negate = a->negate ? 1 : 0;
      out[k].alias = 1;
    }
    k++;
  }
  return k;
}

hlc_real hlc_ref_value(const hlc_data *d, int32_t kind, int32_t index) {
  switch (kind) {
  case HLC_KIND_TIME: return d->t;
  case HLC_KIND_STATE: return d->x[index];
  case HLC_KIND_DER: return d->xdot[index];
  case HLC_KIND_REAL: return d->v[index];
  case HLC_KIND_DISCRETE: return d->d[index];
  case HLC_KIND_PARAM: return d->p[index];
  default: return 0.0;
  }
}
