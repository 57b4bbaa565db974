/* deficient_solve.c -- hlc_dense_solve_mixed and hlc_dense_solve_cached (HLC_SOLVE_MIXED, plus
 * HLC_SOLVE_BASIC when the first argument is "basic") on the systems read from stdin: per
 * system a line "n", n lines of the matrix, one line of b. Prints per system
 * "rc rc_cached x_1 .. x_n" (%.17g; the uncached solution, or the cached one if they differ
 * in a bit: then the line starts with "differ"). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hlc_rt.h"

int main(int argc, char **argv) {
  int flags = argc > 1 && strcmp(argv[1], "basic") == 0 ? HLC_SOLVE_BASIC : 0;
  int n;
  while (scanf("%d", &n) == 1) {
    if (n < 1 || n > 64) return 2;
    size_t nn = (size_t)n * (size_t)n;
    hlc_real *A = malloc(sizeof(hlc_real) * nn), *b = malloc(sizeof(hlc_real) * (size_t)n);
    hlc_real *b2 = malloc(sizeof(hlc_real) * (size_t)n);
    int32_t *pos = malloc(sizeof(int32_t) * nn);
    hlc_real *vals = malloc(sizeof(hlc_real) * nn);
    hlc_real *cache = calloc(HLC_LU_CACHE_WORK(n, nn), sizeof(hlc_real));
    if (!A || !b || !b2 || !pos || !vals || !cache) return 2;
    for (size_t q = 0; q < nn; q++) {
      if (scanf("%lf", &A[q]) != 1) return 2;
      pos[q] = (int32_t)q;
      vals[q] = A[q];
    }
    for (int i = 0; i < n; i++) {
      if (scanf("%lf", &b[i]) != 1) return 2;
      b2[i] = b[i];
    }
    int rc = hlc_dense_solve_mixed(n, A, b, flags);
    int rc2 = hlc_dense_solve_cached(n, (int32_t)nn, pos, vals, b2, HLC_SOLVE_MIXED | flags,
                                     cache);
    int same = rc != 0 || memcmp(b, b2, sizeof(hlc_real) * (size_t)n) == 0;
    printf("%s%d %d", same ? "" : "differ ", rc, rc2);
    for (int i = 0; i < n; i++) printf(" %.17g", rc == 0 ? b[i] : 0.0);
    printf("\n");
    free(A), free(b), free(b2), free(pos), free(vals), free(cache);
  }
  return 0;
}
