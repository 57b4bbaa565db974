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

static int build_quotient(hlc_mirror *mi, const int32_t *colptr, const int32_t *rowind);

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
  return build_quotient(mi, colptr, rowind) ? 1 : (hlc_mirror_free(mi), -1);
}

/* The quotient's pattern and sources (mirror.h); 0 when out of memory. */
static int build_quotient(hlc_mirror *mi, const int32_t *colptr, const int32_t *rowind) {
  int32_t n = mi->n, ns = 0;
  mi->rep = malloc(sizeof(int32_t) * (size_t)n);
  mi->slot = malloc(sizeof(int32_t) * (size_t)n);
  mi->qcolptr = malloc(sizeof(int32_t) * ((size_t)n + 1));
  int32_t *mark = malloc(sizeof(int32_t) * (size_t)n), *at = malloc(sizeof(int32_t) * (size_t)n);
  if (!mi->rep || !mi->slot || !mi->qcolptr || !mark || !at) goto fail;
  for (int32_t i = 0; i < n; i++)
    if (mi->twin[i] >= i) mi->rep[ns++] = i;
  for (int32_t k = 0; k < ns; k++) mi->slot[mi->rep[k]] = mi->slot[mi->twin[mi->rep[k]]] = k;
  /* at most the entries of both columns of every representative */
  mi->qrowind = malloc(sizeof(int32_t) * (size_t)(2 * mi->nnz + 1));
  mi->qsrc = malloc(sizeof(int32_t) * (size_t)(4 * mi->nnz + 2));
  if (!mi->qrowind || !mi->qsrc) goto fail;
  for (int32_t k = 0; k < ns; k++) mark[k] = -1;
  int32_t q = 0;
  for (int32_t kb = 0; kb < ns; kb++) {
    int32_t b = mi->rep[kb], cols[2] = {b, mi->twin[b]};
    mi->qcolptr[kb] = q;
    for (int c = 0; c < (cols[1] != b ? 2 : 1); c++)
      for (int32_t p = colptr[cols[c]]; p < colptr[cols[c] + 1]; p++) {
        int32_t a = rowind[p];
        if (mi->twin[a] < a) continue; /* the mirrored rows repeat the representatives' */
        int32_t ka = mi->slot[a];
        if (mark[ka] != kb) { /* a new row of this column */
          mark[ka] = kb;
          at[ka] = q;
          mi->qrowind[q] = ka;
          mi->qsrc[2 * q] = mi->qsrc[2 * q + 1] = -1;
          q++;
        }
        mi->qsrc[2 * at[ka] + c] = p;
      }
    /* rows increasing: insertion sort of this column (few entries) with its sources */
    for (int32_t i = mi->qcolptr[kb] + 1; i < q; i++)
      for (int32_t j = i; j > mi->qcolptr[kb] && mi->qrowind[j - 1] > mi->qrowind[j]; j--) {
        int32_t r = mi->qrowind[j], s0 = mi->qsrc[2 * j], s1 = mi->qsrc[2 * j + 1];
        mi->qrowind[j] = mi->qrowind[j - 1];
        mi->qsrc[2 * j] = mi->qsrc[2 * j - 2];
        mi->qsrc[2 * j + 1] = mi->qsrc[2 * j - 1];
        mi->qrowind[j - 1] = r;
        mi->qsrc[2 * j - 2] = s0;
        mi->qsrc[2 * j - 1] = s1;
      }
  }
  mi->qcolptr[ns] = q;
  mi->ns = ns;
  mi->qnnz = q;
  free(mark);
  free(at);
  return 1;
fail:
  free(mark);
  free(at);
  return 0;
}

void hlc_mirror_free(hlc_mirror *mi) {
  free(mi->twin_pos);
  free(mi->rep);
  free(mi->slot);
  free(mi->qcolptr);
  free(mi->qrowind);
  free(mi->qsrc);
  *mi = (hlc_mirror){0};
}

void hlc_mirror_quotient(const hlc_mirror *mi, const hlc_real *full, hlc_real *q) {
  for (int32_t k = 0; k < mi->qnnz; k++) {
    int32_t a = mi->qsrc[2 * k], b = mi->qsrc[2 * k + 1];
    q[k] = (a >= 0 ? full[a] : 0.0) + (b >= 0 ? full[b] : 0.0);
  }
}

void hlc_mirror_restrict(const hlc_mirror *mi, const hlc_real *b, hlc_real *bs) {
  for (int32_t k = 0; k < mi->ns; k++) bs[k] = b[mi->rep[k]];
}

void hlc_mirror_expand(hlc_mirror *mi, const hlc_real *xs, hlc_real *x) {
  for (int32_t i = 0; i < mi->n; i++) x[i] = xs[mi->slot[i]];
  mi->projected++;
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
