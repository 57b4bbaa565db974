/*
 * jacobian.c -- d xdot / d x from generated forward-mode (tangent) code.
 *
 * The generated tangent code computes dxdot = J * seed exactly (derivative rules applied
 * symbolically at compile time). With the columns colored so that no two columns of one group
 * share a row (Curtis-Powell-Reid), one tangent evaluation per group yields all of the group's
 * columns: entry (i, j) of a column j in the group is dxdot[i]. A group seeds a few columns
 * only, so the evaluation runs just the segments of the tangent code that read their seeds
 * (hlc_jac_groups); the others would compute zeros.
 */
#include <string.h>

#include "hlc_rt.h"

/* The segments whose cells may hold values, as a bit mask kept in `ran` (n_segments doubles,
 * zero-initialised: at least (n_segments + 63) / 64 words; memcpy, not a cast, for the
 * aliasing rules): a group visits only the segments it runs or must zero (the LRX-350
 * aircraft: 134 groups x 413 segments, ~25 segment runs per Jacobian). */
static uint64_t held_word(const hlc_real *ran, size_t q) {
  uint64_t v;
  memcpy(&v, (const char *)ran + q * sizeof v, sizeof v);
  return v;
}

static void set_held_word(hlc_real *ran, size_t q, uint64_t v) {
  memcpy((char *)ran + q * sizeof v, &v, sizeof v);
}

int hlc_jacobian_forward(hlc_eval *e, const hlc_model *m, const hlc_jac_groups *groups,
                         hlc_real *seed, const hlc_real *dxdot, hlc_real *ran, hlc_real *jac,
                         int sparse) {
  const int32_t n = m->n_states, ns = groups->n_segments;
  const size_t words = ((size_t)ns + 63) / 64;
  hlc_real *const w = (hlc_real *)e->d->work;
  memset(seed, 0, sizeof(hlc_real) * (size_t)n);
  for (int32_t g = 0; g < groups->n_groups; g++) {
    const int32_t a = groups->start[g], b = groups->start[g + 1];
    const uint64_t *active = words ? groups->active + (size_t)g * words : NULL;
    for (int32_t k = a; k < b; k++) seed[groups->cols[k]] = 1.0;
    int rc = 0;
    for (size_t q = 0; q < words; q++) /* zero the cells of the segments this group skips */
      for (uint64_t stale = held_word(ran, q) & ~active[q]; stale != 0; stale &= stale - 1) {
        const int32_t s = (int32_t)(q * 64) + __builtin_ctzll(stale);
        for (int32_t c = groups->cell_start[s]; c < groups->cell_start[s + 1]; c++)
          w[groups->cells[c]] = 0.0;
      }
    for (size_t q = 0; q < words && rc == 0; q++) {
      /* held before the calls: a failing segment may have written some cells */
      set_held_word(ran, q, active[q]);
      for (uint64_t run = active[q]; run != 0 && rc == 0; run &= run - 1)
        rc = groups->segments[(int32_t)(q * 64) + __builtin_ctzll(run)](e);
    }
    for (int32_t k = a; k < b; k++) seed[groups->cols[k]] = 0.0;
    if (rc != 0) return rc;
    for (int32_t k = a; k < b; k++) {
      const int32_t j = groups->cols[k];
      for (int32_t q = m->jac_colptr[j]; q < m->jac_colptr[j + 1]; q++) {
        const int32_t i = m->jac_rowind[q];
        if (sparse) jac[q] = dxdot[i];
        else jac[(size_t)i + (size_t)j * (size_t)n] = dxdot[i];
      }
    }
  }
  return 0;
}
