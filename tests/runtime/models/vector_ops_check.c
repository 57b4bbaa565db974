/* vector_ops_check.c -- hlc_install_vector_ops (vector_ops.c) against SUNDIALS' own serial
 * operations: linear sums (every special case of the coefficients, in place and not) and
 * scaling bit-identical, the weighted RMS norm within rounding, for lengths 0..13 and 203
 * (the vector loops' tails). Prints "ok <cases> <avx2|portable>" or the first failures, exits
 * 1 on any. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "vector_ops.h"

static unsigned long rng = 11;
static double uniform(void) { /* in [-1, 1) */
  rng = rng * 6364136223846793005ul + 1442695040888963407ul;
  return (double)(rng >> 11) / 4503599627370496.0 - 1.0;
}

static void fill(N_Vector a, N_Vector b) {
  for (sunindextype i = 0; i < NV_LENGTH_S(a); i++) NV_Ith_S(a, i) = NV_Ith_S(b, i) = uniform();
}

static int same(N_Vector a, N_Vector b) {
  return memcmp(NV_DATA_S(a), NV_DATA_S(b), sizeof(sunrealtype) * (size_t)NV_LENGTH_S(a)) == 0;
}

int main(void) {
  SUNContext ctx;
  if (HLC_SUN_CONTEXT_CREATE(&ctx) != 0) return 2;
  const double coef[] = {1, -1, 2, -2, 0.5, -0.5, 0, 3};
  const int ncoef = sizeof coef / sizeof *coef;
  long cases = 0, bad = 0;
  int avx2 = 0;
  for (int n = 0; n <= 14; n++) {
    sunindextype len = n == 14 ? 203 : n;
    N_Vector fast = N_VNew_Serial(len, ctx);
    if (!fast) return 2;
    void (*portable)(sunrealtype, N_Vector, sunrealtype, N_Vector, N_Vector) =
        fast->ops->nvlinearsum;
    hlc_install_vector_ops(fast);
    avx2 = fast->ops->nvlinearsum != portable;
    N_Vector fx = N_VClone(fast), fy = N_VClone(fast), fz = N_VClone(fast); /* inherit the ops */
    N_Vector sx = N_VNew_Serial(len, ctx), sy = N_VNew_Serial(len, ctx), sz = N_VNew_Serial(len, ctx);
    if (!fx || !fy || !fz || !sx || !sy || !sz) return 2;
    for (int i = 0; i < ncoef; i++)
      for (int j = 0; j < ncoef; j++)
        for (int where = 0; where < 3; where++) { /* z separate, z = x, z = y */
          double a = coef[i], b = coef[j] * (j == 4 ? 1.25 : 1.0);
          fill(fx, sx), fill(fy, sy), fill(fz, sz);
          N_Vector f_out = where == 0 ? fz : where == 1 ? fx : fy;
          N_Vector s_out = where == 0 ? sz : where == 1 ? sx : sy;
          N_VLinearSum(a, fx, b, fy, f_out);
          N_VLinearSum(a, sx, b, sy, s_out);
          cases++;
          if (!same(f_out, s_out) && bad++ < 5)
            printf("linear sum n %ld a %g b %g z %d: differs\n", (long)len, a, b, where);
        }
    for (int i = 0; i < ncoef; i++) {
      fill(fx, sx);
      N_VScale(coef[i], fx, fz);
      N_VScale(coef[i], sx, sz);
      cases++;
      if (!same(fz, sz) && bad++ < 5) printf("scale n %ld c %g: differs\n", (long)len, coef[i]);
    }
    if (len > 0) {
      fill(fx, sx), fill(fy, sy);
      double nf = N_VWrmsNorm(fx, fy), ns = N_VWrmsNorm(sx, sy);
      cases++;
      if (!(fabs(nf - ns) <= 1e-14 * ns) && bad++ < 5)
        printf("wrms norm n %ld: %.17g vs %.17g\n", (long)len, nf, ns);
    }
    N_VDestroy(fast), N_VDestroy(fx), N_VDestroy(fy), N_VDestroy(fz);
    N_VDestroy(sx), N_VDestroy(sy), N_VDestroy(sz);
  }
  SUNContext_Free(&ctx);
  if (bad) {
    printf("%ld of %ld cases failed\n", bad, cases);
    return 1;
  }
  printf("ok %ld %s\n", cases, avx2 ? "avx2" : "portable");
  return 0;
}
