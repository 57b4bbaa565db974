/* vector_ops_check.c -- hlc_install_vector_ops (vector_ops.c) against SUNDIALS' own serial
 * operations: linear sums (every special case of the coefficients, in place and not) and
 * scaling bit-identical, the weighted RMS norm within rounding, for lengths 0..13 and 203
 * (the vector loops' tails); then the deferred operations of the state vector's clones: CVODE's
 * sequences (the Nordsieck prediction for q = 1..5, corrections, the update, rescaling,
 * constants, sums with the state vector itself, norms in between) bit-identical for lengths
 * 1, 7, 203 and 1003 (more than one block), and nothing run before the data is read. Prints
 * "ok <cases> <avx2|portable>" or the first failures, exits 1 on any. */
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
  hlc_vectors_sync(); /* and written */
  for (sunindextype i = 0; i < NV_LENGTH_S(a); i++) NV_Ith_S(a, i) = NV_Ith_S(b, i) = uniform();
}

static int same(N_Vector a, N_Vector b) {
  hlc_vectors_sync(); /* the clones' data is read directly here */
  return NV_LENGTH_S(a) == 0 || memcmp(NV_DATA_S(a), NV_DATA_S(b), sizeof(sunrealtype) * (size_t)NV_LENGTH_S(a)) == 0;
}

/* CVODE's use of its vectors, on the state vector's clones (f: deferred) and on SUNDIALS'
 * serial vectors (s), compared after each step */
enum { NZ = 6 };
static void sequences(SUNContext ctx, sunindextype len, long *cases, long *bad) {
  N_Vector fy = N_VNew_Serial(len, ctx), sy = N_VNew_Serial(len, ctx); /* the state vector */
  hlc_install_vector_ops(fy);
  N_Vector fz[NZ + 2], sz[NZ + 2]; /* zn[0..5], acor, a temporary */
  for (int j = 0; j < NZ + 2; j++) fz[j] = N_VClone(fy), sz[j] = N_VNew_Serial(len, ctx);
  for (int j = 0; j < NZ + 2; j++) fill(fz[j], sz[j]);
  fill(fy, sy);
  /* nothing runs before the data is read */
  sunrealtype before = NV_Ith_S(fz[0], 0);
  N_VLinearSum(1.0, fz[0], 1.0, fz[1], fz[0]);
  int deferred = NV_Ith_S(fz[0], 0) == before;
  N_VLinearSum(1.0, sz[0], 1.0, sz[1], sz[0]);
  (*cases)++;
  if ((!deferred || !same(fz[0], sz[0])) && (*bad)++ < 5)
    printf("sequence n %ld: a sum on a clone %s\n", (long)len,
           deferred ? "differs once read" : "ran before its data was read");
  N_Vector *acor[2] = {&fz[NZ], &sz[NZ]}, *tmp[2] = {&fz[NZ + 1], &sz[NZ + 1]};
  for (int step = 0; step < 12; step++) {
    int q = 1 + step % 5;
    for (int side = 0; side < 2; side++) {
      N_Vector *zn = side ? sz : fz, y = side ? sy : fy, ac = *acor[side], t = *tmp[side];
      for (int k = 1; k <= q; k++) /* the prediction */
        for (int j = q; j >= k; j--) N_VLinearSum(1.0, zn[j - 1], 1.0, zn[j], zn[j - 1]);
      N_VConst(0.0, ac);
      for (int it = 0; it < 2; it++) { /* Newton: y = zn0 + acor, residual, correction */
        N_VLinearSum(1.0, zn[0], 1.0, ac, t);
        N_VLinearSum(0.3, zn[1], 1.0, ac, t);
        N_VLinearSum(-0.25, t, 1.0, ac, ac);
        (void)N_VWrmsNorm(ac, zn[2]);
      }
      N_VLinearSum(1.0, y, 0.5, ac, t); /* with the state vector: at once */
      N_VScale(1.0, t, y);
      for (int j = 0; j <= q; j++) /* the update, then a rescaling */
        N_VLinearSum(1.0 / (j + 1), ac, 1.0, zn[j], zn[j]);
      for (int j = 1; j <= q; j++) N_VScale(step % 2 ? 0.5 : 1.5, zn[j], zn[j]);
      N_VLinearSum(2.0, zn[q], -2.0, zn[0], t);
      N_VLinearSum(0.75, zn[q], 0.75, t, t);
    }
    for (int j = 0; j < NZ + 2; j++) {
      (*cases)++;
      if (!same(fz[j], sz[j]) && (*bad)++ < 5)
        printf("sequence n %ld step %d: vector %d differs\n", (long)len, step, j);
    }
    (*cases)++;
    if (!same(fy, sy) && (*bad)++ < 5)
      printf("sequence n %ld step %d: the state vector differs\n", (long)len, step);
  }
  for (int j = 0; j < NZ + 2; j++) N_VDestroy(fz[j]), N_VDestroy(sz[j]);
  N_VDestroy(fy), N_VDestroy(sy);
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
    hlc_install_vector_ops(fast);
#if defined(__x86_64__) && defined(__GNUC__)
    avx2 = __builtin_cpu_supports("avx2");
#endif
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
  for (int n = 0; n < 4; n++) {
    const sunindextype lengths[] = {1, 7, 203, 1003};
    sequences(ctx, lengths[n], &cases, &bad);
  }
  SUNContext_Free(&ctx);
  if (bad) {
    printf("%ld of %ld cases failed\n", bad, cases);
    return 1;
  }
  printf("ok %ld %s\n", cases, avx2 ? "avx2" : "portable");
  return 0;
}
