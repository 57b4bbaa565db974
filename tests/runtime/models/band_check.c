/* band_check.c -- the band LU of linsol_band.c (hlc_band_solver) on random band matrices of
 * every width pair 0..10 x 0..10 (the unrolled widths and the general loop), sizes 1 to 60:
 * general ones, ones with zero diagonal entries (which need row exchanges), ones with a random
 * permutation of the states, and products L0 U0 of band factors with multipliers up to 8 (like
 * a stiff transmission's iteration matrix: partial pivoting would exchange rows, while the
 * diagonal pivots give back L0 and U0, whose growth is bounded: the twisted factorization
 * must keep them wherever the matrix has room for it). The
 * residual |M x - b| must be at the rounding level of a backward-stable LU. Prints
 * "ok <cases> <factorizations with row exchanges>" or the first failures, exits 1 on any. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "linsol_band.h"

enum { NMAX = 60, WMAX = 10 };

static unsigned long rng = 7;
static double uniform(void) { /* in [-1, 1) */
  rng = rng * 6364136223846793005ul + 1442695040888963407ul;
  return (double)(rng >> 11) / 4503599627370496.0 - 1.0;
}

int main(void) {
  SUNContext ctx;
  if (HLC_SUN_CONTEXT_CREATE(&ctx) != 0) return 2;
  static double a[NMAX][NMAX]; /* the permuted matrix A = P M P^T, dense */
  static int32_t perm[NMAX];
  long cases = 0, bad = 0, exchanged = 0, zero_diagonal_exchanged = 0;
  const int sizes[] = {1, 2, 5, 13, 60};
  for (size_t si = 0; si < sizeof sizes / sizeof *sizes; si++)
    for (int ml = 0; ml <= WMAX; ml++)
      for (int mu = 0; mu <= WMAX; mu++)
        for (int variant = 0; variant < 4; variant++) {
          int n = sizes[si];
          sunindextype l = ml < n ? ml : n - 1, u = mu < n ? mu : n - 1;
          for (int k = 0; k < n; k++) perm[k] = k;
          if (variant == 2) /* a random permutation (Fisher-Yates) */
            for (int k = n - 1; k > 0; k--) {
              int j = (int)((uniform() + 1.0) / 2.0 * (k + 1)), t = perm[k];
              if (j > k) j = k;
              perm[k] = perm[j], perm[j] = t;
            }
          SUNMatrix A = SUNBandMatrix(n, u, l, ctx);
          SUNLinearSolver S = hlc_band_solver(n, l, u, perm, ctx);
          N_Vector x = N_VNew_Serial(n, ctx), b = N_VNew_Serial(n, ctx);
          if (!A || !S || !x || !b) return 2;
          for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++) {
              int in = j - i <= u && i - j <= l;
              /* variant 1: zero diagonal entries where a row below can be swapped in */
              int zero = i == j && variant == 1 && l > 0 && u > 0 && i + 1 < n && uniform() < 0.4;
              a[i][j] = in && !zero ? uniform() + (i == j ? 2.0 * (l == 0) : 0.0) : 0.0;
            }
          if (variant == 3) { /* A = L0 U0: multipliers up to 8, U0's diagonal in [1, 2] */
            static double l0[NMAX][NMAX], u0[NMAX][NMAX];
            for (int i = 0; i < n; i++)
              for (int j = 0; j < n; j++) {
                l0[i][j] = i == j ? 1.0 : i > j && i - j <= l ? 8.0 * uniform() : 0.0;
                u0[i][j] = i == j ? 1.5 + 0.5 * uniform() : j > i && j - i <= u ? 0.1 * uniform() : 0.0;
              }
            for (int i = 0; i < n; i++)
              for (int j = 0; j < n; j++) {
                a[i][j] = 0.0;
                for (int k = 0; k <= (i < j ? i : j); k++) a[i][j] += l0[i][k] * u0[k][j];
              }
          }
          for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++)
              if (j - i <= u && i - j <= l) SM_ELEMENT_B(A, i, j) = a[i][j];
          for (int i = 0; i < n; i++) NV_Ith_S(b, i) = uniform();
          cases++;
          if (SUNLinSolSetup(S, A) != 0 || SUNLinSolSolve(S, A, x, b, 0.0) != 0) {
            if (bad++ < 5) printf("n %d ml %d mu %d variant %d: setup or solve failed\n", n, ml, mu, variant);
          } else {
            long all, ex;
            hlc_band_counts(S, &all, &ex);
            exchanged += ex;
            if (variant == 1) zero_diagonal_exchanged += ex;
            /* the twisted factorization needs a middle block of max(ml, mu) rows and two ends */
            if (variant == 3 && n >= (l > u ? l : u) + 2 && ex != 0 && bad++ < 5)
              printf("n %d ml %d mu %d variant 3: row exchanges despite bounded growth\n", n, ml, mu);
            /* M x = b in the permuted numbering: sum_j A(k, j) x[perm[j]] = b[perm[k]] */
            double res = 0, anorm = 0, xnorm = 0;
            for (int k = 0; k < n; k++) {
              double r = -NV_Ith_S(b, perm[k]), row = 0;
              for (int j = 0; j < n; j++) r += a[k][j] * NV_Ith_S(x, perm[j]), row += fabs(a[k][j]);
              res = fmax(res, fabs(r)), anorm = fmax(anorm, row);
              xnorm = fmax(xnorm, fabs(NV_Ith_S(x, k)));
            }
            if (!(res <= 1e-12 * (anorm * xnorm + 1.0)) && bad++ < 5)
              printf("n %d ml %d mu %d variant %d: residual %g (exchanges %ld)\n", n, ml, mu, variant, res, ex);
          }
          N_VDestroy(x), N_VDestroy(b);
          SUNLinSolFree(S), SUNMatDestroy(A);
        }
  SUNContext_Free(&ctx);
  if (zero_diagonal_exchanged == 0 && bad++ < 5)
    printf("no matrix with zero diagonal entries needed row exchanges\n");
  if (bad) {
    printf("%ld of %ld cases failed\n", bad, cases);
    return 1;
  }
  printf("ok %ld %ld\n", cases, exchanged);
  return 0;
}
