/*
 * events.c -- the event iteration of hybrid models (DESIGN.md §4, Modelica's synchronous
 * semantics): at an event, evaluate the model with pre() frozen until the relation indicators
 * and discrete variables stop changing, apply the pending reinits, advance pre() := d, and
 * repeat until nothing changes -- bounded, with a report naming what kept switching.
 */
#include <stdlib.h>
#include <string.h>

#include "hlc_rt.h"

static int differ(const hlc_real *a, const hlc_real *b, int32_t n) {
  for (int32_t i = 0; i < n; i++)
    if (a[i] != b[i]) return 1;
  return 0;
}

/* -vv: one line per pass with what changed (the event iteration's trace). */
static void trace(const hlc_data *d, const hlc_real *d_prev, const hlc_real *rel_prev, int pass) {
  if (hlc_log_level() < HLC_LOG_DEBUG) return;
  const hlc_model *m = d->model;
  char buf[1600];
  size_t used = (size_t)snprintf(buf, sizeof buf, "event t = %.12g pass %d:", (double)d->t, pass);
  for (int32_t i = 0; i < m->n_discrete && used < sizeof buf; i++)
    if (d->d[i] != d_prev[i])
      used += (size_t)snprintf(buf + used, sizeof buf - used, " %s %g->%g", m->discrete[i].name,
                               (double)d_prev[i], (double)d->d[i]);
  for (int32_t i = 0; i < m->n_relations && used < sizeof buf; i++)
    if (d->rel[i] != rel_prev[i])
      used += (size_t)snprintf(buf + used, sizeof buf - used, " [%s] %g->%g",
                               m->relations[i].label, (double)rel_prev[i], (double)d->rel[i]);
  hlc_log(d, HLC_LOG_DEBUG, "%s", buf);
}

/* What kept changing in the second half of the passes: discrete variables and relations. */
static void chattering(const hlc_data *d, const char *flip_d, const char *flip_rel, hlc_real t,
                       int passes, char *msg, size_t len) {
  const hlc_model *m = d->model;
  size_t used = (size_t)snprintf(msg, len, "event iteration at t = %.10g did not converge in %d "
                                 "passes (chattering); still switching:", (double)t, passes);
  int shown = 0;
  for (int32_t i = 0; i < m->n_discrete && used < len && shown < 12; i++) {
    if (!flip_d[i]) continue;
    const hlc_var_info *v = &m->discrete[i];
    int hidden = (v->flags & HLC_VAR_NO_OUTPUT) != 0;
    used += (size_t)snprintf(msg + used, len - used, "%s %s%s%s", shown ? "," : "",
                             hidden ? "the condition `" : v->name,
                             hidden && v->description ? v->description : "", hidden ? "`" : "");
    shown++;
  }
  for (int32_t i = 0; i < m->n_relations && used < len && shown < 16; i++) {
    if (!flip_rel[i]) continue;
    used += (size_t)snprintf(msg + used, len - used, "%s relation `%s` at %s", shown ? "," : "",
                             m->relations[i].label, m->relations[i].where);
    shown++;
  }
  if (used < len)
    snprintf(msg + used, len - used, "\n  hint: a discrete variable that depends on its own "
             "new value (not pre()) or conditions that contradict each other");
}

/* msg for an event_update that returned an error */
static void model_failed(const hlc_data *d, hlc_real t, char *msg, size_t len) {
  snprintf(msg, len, "event iteration at t = %.10g failed: %s", (double)t,
           d->message[0] ? d->message : "(no message from the model)");
}

/* flip[0 .. n) := 0 */
static void clear_flips(char *flip, int32_t n) {
  for (int32_t i = 0; i < n; i++) flip[i] = 0;
}

static void note_changes(const hlc_real *now, const hlc_real *before, int32_t n, char *flip) {
  for (int32_t i = 0; i < n; i++)
    if (now[i] != before[i]) flip[i] = 1;
}

/* A step of the iteration (pre() fixed) that has not settled after CYCLE_PASSES passes may be
 * cycling rather than converging: Booleans of one mixed system that each pass computes from the
 * solution of the others' old values (a LossyGear leaving Stuck: tau_etaPos and startBackward
 * swap between two inconsistent combinations while a third is consistent). The combinations
 * are tried with the fewest changes first, up to CYCLE_MAX_FLIPS variables and CYCLE_MAX_PASSES
 * passes per search: independent cycles at once (a symmetric aircraft's two wings, mirror.h)
 * need the union of their solutions, twice the changes of one. */
enum { CYCLE_PASSES = 8, CYCLE_MAX_FLIPS = 16, CYCLE_MAX_PASSES = 4096 };

/* The mask after m among the masks of k bits, in order of weight and within one weight in
 * increasing order (Gosper's next combination); 0 after the last (all k bits set). */
static unsigned next_mask(unsigned m, int k) {
  unsigned all = (1u << k) - 1;
  if (m == all) return 0;
  if (m == 0) return 1;
  unsigned c = m & -m, r = m + c, n = (((r ^ m) >> 2) / c) | r;
  return n <= all ? n : (1u << (__builtin_popcount(m) + 1)) - 1;
}

/* Try the combinations of the relations that flipped during the step (flip_step), fewest
 * changes from the current indicators first, and keep the first one a pass reproduces (it
 * changes no relation): its d, reals and rel stay. Returns 1 if one was found, 0 if not (rel
 * is restored: the iteration goes on and reports the chattering), < 0 if the model failed. */
static int resolve_cycle(hlc_data *d, hlc_real t, const char *flip_step, long *passes) {
  const hlc_model *m = d->model;
  int32_t nr = m->n_relations, idx[CYCLE_MAX_FLIPS];
  int k = 0;
  for (int32_t i = 0; i < nr; i++)
    if (flip_step[i]) {
      if (k == CYCLE_MAX_FLIPS) return 0;
      idx[k++] = i;
    }
  if (k == 0) return 0;
  hlc_real base[CYCLE_MAX_FLIPS];
  for (int j = 0; j < k; j++) base[j] = d->rel[idx[j]];
  long start = *passes;
  for (unsigned mask = 1; mask != 0 && *passes - start < CYCLE_MAX_PASSES;
       mask = next_mask(mask, k)) {
    for (int j = 0; j < k; j++)
      d->rel[idx[j]] = (mask >> j & 1u) ? (base[j] != 0 ? 0.0 : 1.0) : base[j];
    d->rel_changes = 0;
    int erc = m->event_update(d, t, d->x);
    ++*passes;
    if (erc != 0) return -1;
    if (d->rel_changes == 0) {
      hlc_log(d, HLC_LOG_DEBUG, "event t = %.12g: cycle resolved by a consistent combination of "
              "%d relations (%d changed)", (double)t, k, __builtin_popcount(mask));
      return 1;
    }
  }
  for (int j = 0; j < k; j++) d->rel[idx[j]] = base[j];
  return 0;
}

/* Passes with pre() fixed until relations and discrete values settle (at most CYCLE_PASSES).
 * Returns 1 if they settled with d == pre_d (a fixed point of the whole iteration), 0 if not,
 * < 0 if the model failed. */
static int settles_at_pre(hlc_data *d, hlc_real t, hlc_real *d_prev, long *passes) {
  const hlc_model *m = d->model;
  int32_t nd = m->n_discrete;
  d->guessing = 1;
  for (int k = 0; k < CYCLE_PASSES; k++) {
    memcpy(d_prev, d->d, sizeof(hlc_real) * (size_t)nd);
    d->rel_changes = 0;
    int erc = m->event_update(d, t, d->x);
    ++*passes;
    if (erc != 0) return -1;
    int guessed = d->guessing;
    d->guessing = 0;
    if (guessed || d->rel_changes > 0 || differ(d->d, d_prev, nd)) continue;
    return !differ(d->d, d->pre_d, nd);
  }
  return 0;
}

/* The advances of pre() went round in a cycle (pre_d came back to an earlier value): friction
 * elements that start at each step and stop again. Try as pre() the combinations of the values
 * the cycle's discrete variables took (those that differ between its two states) and keep the
 * first that the iteration reproduces. Returns 1 if one was found, 0 if not (d, pre_d restored),
 * < 0 if the model failed. */
static int resolve_pre_cycle(hlc_data *d, hlc_real t, const hlc_real *a, const hlc_real *b,
                             hlc_real *d_prev, hlc_real *save, long *passes) {
  const hlc_model *m = d->model;
  int32_t nd = m->n_discrete, idx[CYCLE_MAX_FLIPS];
  int k = 0;
  for (int32_t i = 0; i < nd; i++)
    if (a[i] != b[i]) {
      if (k == CYCLE_MAX_FLIPS) return 0;
      idx[k++] = i;
    }
  if (k == 0) return 0;
  memcpy(save, d->pre_d, sizeof(hlc_real) * (size_t)nd);
  memcpy(save + nd, d->d, sizeof(hlc_real) * (size_t)nd);
  long start = *passes;
  unsigned mask = 0;
  do {
    memcpy(d->pre_d, a, sizeof(hlc_real) * (size_t)nd);
    for (int j = 0; j < k; j++)
      if (mask >> j & 1u) d->pre_d[idx[j]] = save[idx[j]]; /* b's value (b may be pre_d) */
    memcpy(d->d, d->pre_d, sizeof(hlc_real) * (size_t)nd);
    int r = settles_at_pre(d, t, d_prev, passes);
    if (r != 0) {
      if (r > 0)
        hlc_log(d, HLC_LOG_DEBUG, "event t = %.12g: a cycle of pre() resolved by a consistent "
                "combination of %d discrete values (%d of the newer)", (double)t, k,
                __builtin_popcount(mask));
      return r;
    }
  } while ((mask = next_mask(mask, k)) != 0 && *passes - start < CYCLE_MAX_PASSES);
  memcpy(d->pre_d, save, sizeof(hlc_real) * (size_t)nd);
  memcpy(d->d, save + nd, sizeof(hlc_real) * (size_t)nd);
  return 0;
}

int hlc_event_iteration(hlc_data *d, hlc_real t, int max_passes, char *msg, size_t len,
                        long *passes) {
  const hlc_model *m = d->model;
  int32_t nd = m->n_discrete, nr = m->n_relations;
  int32_t nx = m->n_states;
  /* d_prev, rel_prev; then the entry state (d, pre_d, rel, x) for a restart with the basic split */
  hlc_real *d_prev = malloc(sizeof(hlc_real) * (size_t)(7 * nd + 2 * nr + nx + 1));
  char *flip_d = calloc((size_t)(nd + 2 * nr + 1), 1);
  if (!d_prev || !flip_d) {
    free(d_prev);
    free(flip_d);
    snprintf(msg, len, "out of memory in the event iteration");
    return HLC_ERR_SIMULATION;
  }
  hlc_real *rel_prev = d_prev + nd;
  hlc_real *d0 = rel_prev + nr, *pre0 = d0 + nd, *rel0 = pre0 + nd, *x0 = rel0 + nr;
  hlc_real *pre_old = x0 + nx, *pre_scratch = pre_old + nd, *pre_save = pre_scratch + nd;
  int advances = 0, pre_cycle_tried = 0; /* pre_old: pre_d before the last advance */
  char *flip_rel = flip_d + nd, *flip_step = flip_rel + nr; /* flips in the current step */
  int rc = HLC_OK, step_passes = 0, initial0 = d->initial, sampling0 = d->sampling;
  memcpy(d0, d->d, sizeof(hlc_real) * (size_t)nd);
  memcpy(pre0, d->pre_d, sizeof(hlc_real) * (size_t)nd);
  memcpy(rel0, d->rel, sizeof(hlc_real) * (size_t)nr);
  memcpy(x0, d->x, sizeof(hlc_real) * (size_t)nx);
  d->t = t;
  d->guessing = 1;
  d->singular_basic = 0; /* the minimum-norm split, unless this iteration finds it inconsistent */
  for (int pass = 1;; pass++) {
    if (pass > max_passes) {
      chattering(d, flip_d, flip_rel, t, max_passes, msg, len);
      rc = HLC_ERR_SIMULATION;
      break;
    }
    memcpy(d_prev, d->d, sizeof(hlc_real) * (size_t)nd);
    memcpy(rel_prev, d->rel, sizeof(hlc_real) * (size_t)nr);
    d->rel_changes = 0;
    d->message[0] = '\0';
    int erc = m->event_update(d, t, d->x);
    ++*passes;
    int guessed = d->guessing;
    d->guessing = 0;
    if (erc != 0) {
      model_failed(d, t, msg, len);
      rc = HLC_ERR_SIMULATION;
      break;
    }
    trace(d, d_prev, rel_prev, pass);
    if (2 * pass > max_passes) { /* remember what keeps changing */
      note_changes(d->d, d_prev, nd, flip_d);
      note_changes(d->rel, rel_prev, nr, flip_rel);
    }
    if (guessed || d->rel_changes > 0 || differ(d->d, d_prev, nd)) { /* not settled */
      if (step_passes == CYCLE_PASSES / 2) clear_flips(flip_step, nr); /* the cycling ones */
      note_changes(d->rel, rel_prev, nr, flip_step);
      if (++step_passes == CYCLE_PASSES) {
        int found = resolve_cycle(d, t, flip_step, passes);
        if (found < 0) {
          model_failed(d, t, msg, len);
          rc = HLC_ERR_SIMULATION;
          break;
        }
        if (found == 0 && !d->singular_basic) {
          /* The minimum-norm split of a singular locked system spreads round-off-sized torques
           * over stuck elements that carry nothing (a loop of them), and relations on their
           * sign may then have no consistent combination: the iteration starts again with the
           * basic split (exact zeros), which then holds until the next event. */
          d->singular_basic = 1;
          step_passes = 0;
          clear_flips(flip_step, nr);
          memcpy(d->d, d0, sizeof(hlc_real) * (size_t)nd);
          memcpy(d->pre_d, pre0, sizeof(hlc_real) * (size_t)nd);
          memcpy(d->rel, rel0, sizeof(hlc_real) * (size_t)nr);
          memcpy(d->x, x0, sizeof(hlc_real) * (size_t)nx);
          d->initial = initial0;
          d->sampling = sampling0;
          d->guessing = 1;
          advances = pre_cycle_tried = 0;
          for (int32_t k = 0; k < m->n_reinits; k++) d->reinit_flag[k] = 0;
          hlc_log(d, HLC_LOG_DEBUG, "event t = %.12g: no consistent combination; the iteration "
                  "starts again with the basic split of singular locked systems", (double)t);
        }
      }
      continue;
    }
    step_passes = 0;
    clear_flips(flip_step, nr);
    int reinit = 0;
    for (int32_t k = 0; k < m->n_reinits; k++) {
      if (!d->reinit_flag[k]) continue;
      d->x[d->reinit_state[k]] = d->reinit_value[k];
      d->reinit_flag[k] = 0;
      reinit = 1;
    }
    if (!reinit && advances >= 1 && !pre_cycle_tried && !differ(d->d, pre_old, nd)) {
      pre_cycle_tried = 1; /* d == pre() before the last advance: a 2-cycle of the advances */
      int r = resolve_pre_cycle(d, t, pre_old, d->pre_d, pre_scratch, pre_save, passes);
      if (r < 0) {
        model_failed(d, t, msg, len);
        rc = HLC_ERR_SIMULATION;
        break;
      }
      if (r > 0) continue; /* settled with d == pre_d: the next pass confirms it */
    }
    if (reinit || differ(d->d, d->pre_d, nd)) {
      if (2 * pass > max_passes) note_changes(d->d, d->pre_d, nd, flip_d);
      memcpy(pre_old, d->pre_d, sizeof(hlc_real) * (size_t)nd);
      advances++;
      memcpy(d->pre_d, d->d, sizeof(hlc_real) * (size_t)nd);
      d->initial = 0; /* initial() holds until the first advance of pre() */
      d->guessing = 1;
      continue;
    }
    /* settled: leave initialization and the sample instant, which may switch more */
    if (d->initial) {
      d->initial = 0;
      continue;
    }
    if (d->sampling) {
      d->sampling = 0;
      continue;
    }
    break;
  }
  free(d_prev);
  free(flip_d);
  return rc;
}
