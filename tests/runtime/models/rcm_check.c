/* rcm_check.c -- hlc_rcm_order (linsol_band.c) on patterns with shuffled state numbers: a path
 * (the order must recover bandwidth 1), the chain of (position, speed) pairs a transmission
 * gives (at most 3), several disconnected paths (1), and random trees and sparse unsymmetric
 * patterns (a valid permutation and the bandwidths it reports recomputed). Prints "ok <cases>"
 * or the first failures, exits 1 on any. */
#include <stdio.h>
#include <stdlib.h>

#include "hlc_rt.h"

int hlc_rcm_order(int32_t n, const int32_t *colptr, const int32_t *rowind, int32_t *perm,
                  int32_t *pinv, int32_t *ml, int32_t *mu);

enum { NMAX = 400 };

static unsigned long rng = 99;
static int rnd(int m) {
  rng = rng * 6364136223846793005ul + 1442695040888963407ul;
  return (int)((rng >> 33) % (unsigned long)m);
}

static char dense[NMAX][NMAX]; /* dense[i][j]: entry (row i, column j) */

/* Build CSC from dense[][] (diagonal always present) with the states renumbered by label[]. */
static int32_t to_csc(int n, const int *label, int32_t *colptr, int32_t *rowind) {
  static char relabeled[NMAX][NMAX];
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) relabeled[label[i]][label[j]] = dense[i][j] || i == j;
  int32_t nnz = 0;
  for (int j = 0; j < n; j++) {
    colptr[j] = nnz;
    for (int i = 0; i < n; i++)
      if (relabeled[i][j]) rowind[nnz++] = i;
  }
  colptr[n] = nnz;
  return nnz;
}

static int check(const char *what, int n, const int32_t *colptr, const int32_t *rowind,
                 int32_t max_band) {
  static int32_t perm[NMAX], pinv[NMAX];
  static char seen[NMAX];
  int32_t ml, mu;
  if (hlc_rcm_order(n, colptr, rowind, perm, pinv, &ml, &mu) != 0) {
    printf("%s: out of memory\n", what);
    return 1;
  }
  for (int i = 0; i < n; i++) seen[i] = 0;
  for (int k = 0; k < n; k++) {
    if (perm[k] < 0 || perm[k] >= n || seen[perm[k]] || pinv[perm[k]] != k) {
      printf("%s (n %d): not a permutation at %d\n", what, n, k);
      return 1;
    }
    seen[perm[k]] = 1;
  }
  int32_t l = 0, u = 0;
  for (int j = 0; j < n; j++)
    for (int32_t q = colptr[j]; q < colptr[j + 1]; q++) {
      int32_t d = pinv[rowind[q]] - pinv[j];
      if (d > l) l = d;
      if (-d > u) u = -d;
    }
  if (l != ml || u != mu) {
    printf("%s (n %d): reported bandwidths %d/%d, actual %d/%d\n", what, n, ml, mu, l, u);
    return 1;
  }
  if (max_band >= 0 && (ml > max_band || mu > max_band)) {
    printf("%s (n %d): bandwidths %d/%d, expected at most %d\n", what, n, ml, mu, max_band);
    return 1;
  }
  return 0;
}

int main(void) {
  static int32_t colptr[NMAX + 1], rowind[NMAX * NMAX];
  static int label[NMAX];
  long cases = 0, bad = 0;
  for (int trial = 0; trial < 400; trial++) {
    int kind = trial % 5, n = 2 + rnd(NMAX - 2);
    if (kind == 1) n -= n % 2;
    for (int i = 0; i < n; i++)
      for (int j = 0; j < n; j++) dense[i][j] = 0;
    int32_t band = -1;
    const char *what = "";
    if (kind == 0) { /* a path */
      for (int i = 0; i + 1 < n; i++) dense[i][i + 1] = dense[i + 1][i] = 1;
      band = 1, what = "path";
    } else if (kind == 1) { /* chain of (phi, w) pairs: phi' = w, w' from both neighbours */
      for (int b = 0; b < n / 2; b++) {
        dense[2 * b][2 * b + 1] = 1;
        for (int c = b - 1; c <= b + 1; c++)
          if (c >= 0 && c < n / 2) dense[2 * b + 1][2 * c] = dense[2 * b + 1][2 * c + 1] = 1;
      }
      band = 3, what = "chain";
    } else if (kind == 2) { /* disconnected paths */
      int cut = 1 + rnd(8);
      for (int i = 0; i + 1 < n; i++)
        if ((i + 1) % (n / cut + 1) != 0) dense[i][i + 1] = dense[i + 1][i] = 1;
      band = 1, what = "paths";
    } else if (kind == 3) { /* a random tree */
      for (int i = 1; i < n; i++) {
        int p = rnd(i);
        dense[i][p] = dense[p][i] = 1;
      }
      what = "tree";
    } else { /* sparse, unsymmetric */
      for (int e = 0; e < 2 * n; e++) dense[rnd(n)][rnd(n)] = 1;
      what = "random";
    }
    for (int i = 0; i < n; i++) label[i] = i;
    for (int i = n - 1; i > 0; i--) { /* shuffle the state numbers */
      int j = rnd(i + 1), t = label[i];
      label[i] = label[j];
      label[j] = t;
    }
    to_csc(n, label, colptr, rowind);
    cases++;
    if (check(what, n, colptr, rowind, band) && ++bad > 5) break;
  }
  if (bad) {
    printf("%ld of %ld cases failed\n", bad, cases);
    return 1;
  }
  printf("ok %ld\n", cases);
  return 0;
}
