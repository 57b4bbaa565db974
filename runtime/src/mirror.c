/* mirror.c -- exact mirror symmetry of a simulation: see mirror.h. */
#include "mirror.h"

#include <math.h>
#include <stdlib.h>

/* The position of entry (i, j) in the CSC pattern (row indices increasing), or -1. */
static int32_t find_entry(const int32_t *colptr, const int32_t *rowind, int32_t i, int32_t j) {
  int32_t lo = colptr[j], hi = colptr[j + 1];
  while (lo < hi) {
    int32_t mid = lo + (hi - lo) / 2;
    if (rowind[mid] < i) lo = mid + 1;
    else hi = mid;
  }
  return lo < colptr[j + 1] && rowind[lo] == i ? lo : -1;
}

int hlc_mirror_init(hlc_mirror *mi, const int32_t *twin, int32_t n, const int32_t *colptr,
                    const int32_t *rowind, int32_t nnz) {
  *mi = (hlc_mirror){0};
  int moved = 0;
  for (int32_t i = 0; twin && i < n; i++) moved |= twin[i] != i;
  if (!moved) return 0;
  mi->twin_pos = malloc(sizeof(int32_t) * (size_t)(nnz > 0 ? nnz : 1));
  if (!mi->twin_pos) return -1;
  for (int32_t j = 0; j < n; j++)
    for (int32_t q = colptr[j]; q < colptr[j + 1]; q++) {
      mi->twin_pos[q] = find_entry(colptr, rowind, twin[rowind[q]], twin[j]);
      if (mi->twin_pos[q] < 0) { /* not an automorphism of the pattern: no mirror */
        hlc_mirror_free(mi);
        return 0;
      }
    }
  mi->n = n;
  mi->nnz = nnz;
  mi->twin = twin;
  return 1;
}

void hlc_mirror_free(hlc_mirror *mi) {
  free(mi->twin_pos);
  *mi = (hlc_mirror){0};
}

void hlc_mirror_check_jacobian(hlc_mirror *mi, const hlc_real *val) {
  int32_t q = 0;
  for (; q < mi->nnz; q++) {
    hlc_real a = val[q], b = val[mi->twin_pos[q]];
    if (!(fabs(a - b) <= HLC_MIRROR_JAC_RTOL * fmax(fabs(a), fabs(b)))) break;
  }
  mi->jac_symmetric = mi->twin && q == mi->nnz;
}

int hlc_mirror_symmetric(const hlc_mirror *mi, const hlc_real *b) {
  for (int32_t i = 0; i < mi->n; i++)
    if (b[mi->twin[i]] != b[i]) return 0;
  return mi->twin != NULL;
}

void hlc_mirror_project(hlc_mirror *mi, hlc_real *x) {
  for (int32_t i = 0; i < mi->n; i++) {
    int32_t k = mi->twin[i];
    if (k > i) x[i] = x[k] = 0.5 * (x[i] + x[k]);
  }
  mi->projected++;
}
