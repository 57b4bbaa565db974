/* lu_cache_check.c -- hlc_dense_solve_cached (the matrix as its values on a fixed structural
 * pattern) against hlc_dense_solve(_mixed): random small
 * sparse systems (regular, rank-deficient consistent and inconsistent, singular), several
 * right-hand sides per matrix, the matrix sometimes unchanged and sometimes changed between
 * calls. The results must be bit-identical (even the sign of a zero) and the return codes
 * equal; with HLC_SOLVE_ZERO_RHS after a solve with the same matrix, equal as values; with
 * HLC_SOLVE_CURRENT the same as the solve before it, whatever the values passed; with
 * HLC_SOLVE_REGULAR the same for a regular matrix, else HLC_SOLVE_IRREGULAR and b untouched
 * (or the same failure, e.g. for a NaN entry); hlc_solve1 as hlc_dense_solve for n = 1.
 * Prints "ok <cases>" or the first mismatches, exits 1 on any. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hlc_rt.h"

enum { NMAX = 9 };

static unsigned long rng = 12345;
static int rnd(int m) {
  rng = rng * 6364136223846793005ul + 1442695040888963407ul;
  return (int)((rng >> 33) % (unsigned long)m);
}

int main(void) {
  long cases = 0, bad = 0;
  for (int trial = 0; trial < 20000; trial++) {
    int n = 1 + rnd(NMAX), mixed = trial % 2, zero_flag = (trial / 2) % 2;
    int flags = (mixed ? HLC_SOLVE_MIXED : 0);
    hlc_real *cache = calloc(HLC_LU_CACHE_WORK(n, NMAX * NMAX), sizeof(hlc_real));
    hlc_real A[NMAX * NMAX], A2[NMAX * NMAX], b[NMAX], b2[NMAX], b3[NMAX];
    hlc_real vals[NMAX * NMAX];
    int32_t pos[NMAX * NMAX], nnz = 0;
    int pattern[NMAX * NMAX];
    if (!cache) return 2;
    for (int q = 0; q < n * n; q++) { /* the structural nonzeros of this trial's matrices */
      pattern[q] = rnd(5) != 0;
      if (pattern[q]) pos[nnz++] = q;
    }
    if (nnz == 0) pos[nnz++] = 0, pattern[0] = 1;
    for (int rep = 0; rep < 3; rep++) {
      if (rep == 0 || rnd(2)) { /* a new matrix, or the same one again */
        for (int q = 0; q < n * n; q++) A[q] = rnd(4) == 0 ? 0.0 : (hlc_real)(rnd(5) - 2);
        if (trial % 3 == 0) { /* two equal rows */
          int i = rnd(n), j = rnd(n);
          for (int k = 0; k < n; k++) A[j * n + k] = A[i * n + k];
        }
        if (trial % 5 == 0) { /* two equal columns */
          int i = rnd(n), j = rnd(n);
          for (int k = 0; k < n; k++) A[k * n + j] = A[k * n + i];
        }
        if (trial % 97 == 0) A[rnd(n * n)] = 0.5 * (hlc_real)(rnd(3) - 1) / 0.0; /* inf, nan */
        for (int q = 0; q < n * n; q++)
          if (!pattern[q]) A[q] = 0.0;
        for (int q = 0; q < nnz; q++) vals[q] = A[pos[q]];
      }
      for (int r = 0; r < 3; r++) {
        for (int i = 0; i < n; i++) b[i] = (hlc_real)(rnd(7) - 3) * (rnd(9) == 0 ? -0.0 : 1.0);
        if (rnd(2)) /* consistent: b = A (1, 2, ..) */
          for (int i = 0; i < n; i++) {
            b[i] = 0;
            for (int k = 0; k < n; k++) b[i] += A[i * n + k] * (k + 1);
          }
        int f = flags;
        if (zero_flag && rnd(2)) { /* a tangent after the rhs: the same matrix, b = 0 */
          memcpy(b3, b, sizeof b);
          hlc_dense_solve_cached(n, nnz, pos, vals, b3, flags, cache);
          for (int i = 0; i < n; i++) b[i] = 0.0;
          f |= HLC_SOLVE_ZERO_RHS;
        }
        int differ = 0;
        memcpy(A2, A, sizeof A);
        memcpy(b2, b, sizeof b);
        memcpy(b3, b, sizeof b);
        int r1 = mixed ? hlc_dense_solve_mixed(n, A2, b2, 0) : hlc_dense_solve(n, A2, b2);
        if (n == 1 && !mixed) { /* the inline scalar solve generated code uses instead */
          hlc_real x = b[0];
          int r7 = hlc_solve1(A[0], &x);
          if (r7 != r1 || (r1 == 0 && memcmp(&x, &b2[0], sizeof x))) differ = 1;
        }
        int r2 = hlc_dense_solve_cached(n, nnz, pos, vals, b3, f, cache);
        for (int i = 0; i < n && r1 == 0; i++)
          if (f & HLC_SOLVE_ZERO_RHS ? !(b2[i] == b3[i]) : memcmp(&b2[i], &b3[i], sizeof b[i]))
            differ = 1;
        /* HLC_SOLVE_CURRENT (the matrix checked earlier between the same events): the values
         * are not even read -- garbage gives the same bits */
        hlc_real junk[NMAX * NMAX], b4[NMAX];
        for (int q = 0; q < nnz; q++) junk[q] = (hlc_real)rnd(100) - 50.5;
        memcpy(b4, b, sizeof b);
        int r4 = hlc_dense_solve_cached(n, nnz, pos, junk, b4, f | HLC_SOLVE_CURRENT, cache);
        if (r4 != r2 || (r2 == 0 && memcmp(b3, b4, sizeof(hlc_real) * (size_t)n))) differ = 1;
        /* HLC_SOLVE_REGULAR (a torn mixed system): the same solution if the matrix is regular
         * (the mixed solve is the plain one), else HLC_SOLVE_IRREGULAR with b untouched */
        if (mixed) {
          hlc_real A5[NMAX * NMAX], b5[NMAX], b6[NMAX];
          size_t nb = sizeof(hlc_real) * (size_t)n;
          memcpy(A5, A, sizeof A);
          memcpy(b5, b, sizeof b);
          int regular = hlc_dense_solve(n, A5, b5) == 0 && r1 == 0 &&
                        (f & HLC_SOLVE_ZERO_RHS || memcmp(b5, b2, nb) == 0);
          memcpy(b6, b, sizeof b);
          int r6 = hlc_dense_solve_cached(n, nnz, pos, vals, b6, f | HLC_SOLVE_REGULAR, cache);
          if (regular ? r6 != 0 || (!(f & HLC_SOLVE_ZERO_RHS) && memcmp(b6, b2, nb))
                      : !(r6 == HLC_SOLVE_IRREGULAR && memcmp(b6, b, nb) == 0) &&
                        !(r6 == r1 && r1 > 0)) /* or the failure the mixed solve reports */
            differ = 1;
        }
        cases++;
        if (r1 != r2 || differ) {
          if (++bad <= 5)
            printf("mismatch: trial %d n %d mixed %d flags %d: rc %d vs %d%s\n", trial, n,
                   mixed, f, r1, r2, differ ? ", different solution" : "");
        }
      }
    }
    free(cache);
  }
  if (bad) {
    printf("%ld of %ld cases differ\n", bad, cases);
    return 1;
  }
  printf("ok %ld\n", cases);
  return 0;
}
