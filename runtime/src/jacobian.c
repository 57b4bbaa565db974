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

/* Models with up to MASK_WORDS * 64 tangent segments track which segments' cells hold values
 * in a bit mask, so that a group visits only the segments it runs or must zero (the LRX-350
 * aircraft: 134 groups x 413 segments, ~25 segment runs per Jacobian); larger ones test every
 * segment. The cells are the same either way: zeroed before any later segment reads them. */
enum { MASK_WORDS = 64 };

int hlc_jacobian_forward(hlc_eval *e, const hlc_model *m, const hlc_jac_groups *groups,
                         hlc_real *seed, const hlc_real *dxdot, hlc_real *ran, hlc_real *jac,
                         int sparse) {
  const int32_t n = m->n_states, ns = groups->n_segments;
  const size_t words = ((size_t)ns + 63) / 64;
  hlc_real *const w = (hlc_real *)e->d->work;
  const int masks = ns > 0 && words <= MASK_WORDS;
  uint64_t held[MASK_WORDS]; /* bit s: ran[s] != 0 */
  if (masks) {
    memset(held, 0, sizeof(uint64_t) * words);
    for (int32_t s = 0; s < ns; s++)
      if (ran[s] != 0.0) held[s / 64] |= (uint64_t)1 << (s % 64);
  }
  memset(seed, 0, sizeof(hlc_real) * (size_t)n);
  for (int32_t g = 0; g < groups->n_groups; g++) {
    const int32_t a = groups->start[g], b = groups->start[g + 1];
    const uint64_t *active = ns > 0 ? groups->active + (size_t)g * words : NULL;
    for (int32_t k = a; k < b; k++) seed[groups->cols[k]] = 1.0;
    int rc = 0;
    if (masks) {
      for (size_t q = 0; q < words; q++) /* the cells of the segments this group skips */
        for (uint64_t stale = held[q] & ~active[q]; stale != 0; stale &= stale - 1) {
          const int32_t s = (int32_t)(q * 64) + __builtin_ctzll(stale);
          for (int32_t c = groups->cell_start[s]; c < groups->cell_start[s + 1]; c++)
            w[groups->cells[c]] = 0.0;
          ran[s] = 0.0;
        }
      for (size_t q = 0; q < words && rc == 0; q++) {
        held[q] = active[q];
        for (uint64_t run = active[q]; run != 0 && rc == 0; run &= run - 1) {
          const int32_t s = (int32_t)(q * 64) + __builtin_ctzll(run);
          ran[s] = 1.0; /* before the call: a failing segment may have written some cells */
          rc = groups->segments[s](e);
        }
      }
    } else {
      for (int32_t s = 0; s < ns && rc == 0; s++) {
        if ((active[s / 64] >> (s % 64)) & 1u) {
          ran[s] = 1.0;
          rc = groups->segments[s](e);
        } else if (ran[s] != 0.0) {
          for (int32_t c = groups->cell_start[s]; c < groups->cell_start[s + 1]; c++)
            w[groups->cells[c]] = 0.0;
          ran[s] = 0.0;
        }
      }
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
