/*
 * vector_ops.c -- faster versions of the serial N_Vector operations CVODE spends its time in.
 *
 * Between the model's evaluations CVODE runs ~25 passes over the state vector per step (the
 * Nordsieck prediction and update, Newton's corrections, the norms of the error and
 * convergence tests): a quarter of the drive chain's run (bench/README.md). Installed on the
 * state vector, whose clones (all of CVODE's vectors) inherit the operations:
 *   - the weighted RMS norm with four partial sums (SUNDIALS' is one chain of dependent adds);
 *   - linear sums and scaling in 256-bit AVX2 where the processor has it (checked at run time,
 *     so the executable and the FMU still run on any x86-64), with the same operations per
 *     element as SUNDIALS' special cases: the results are bit-identical.
 */
#include "vector_ops.h"

#include <math.h>

static sunrealtype wrms_norm(N_Vector x, N_Vector w) {
  sunindextype n = NV_LENGTH_S(x), i = 0;
  const sunrealtype *xd = NV_DATA_S(x), *wd = NV_DATA_S(w);
  sunrealtype s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  for (; i + 4 <= n; i += 4) {
    sunrealtype p0 = xd[i] * wd[i], p1 = xd[i + 1] * wd[i + 1];
    sunrealtype p2 = xd[i + 2] * wd[i + 2], p3 = xd[i + 3] * wd[i + 3];
    s0 += p0 * p0, s1 += p1 * p1, s2 += p2 * p2, s3 += p3 * p3;
  }
  for (; i < n; i++) s0 += (xd[i] * wd[i]) * (xd[i] * wd[i]);
  return sqrt(((s0 + s1) + (s2 + s3)) / (sunrealtype)n);
}

#if defined(__x86_64__) && defined(__GNUC__) && defined(SUNDIALS_DOUBLE_PRECISION)
#include <immintrin.h>
#define HLC_AVX2 __attribute__((target("avx2")))

/* z = a x + b y, four elements at a time; a == b and a == -b as SUNDIALS computes them
 * (c (x + y), c (x - y)); a or b of +-1 need no case of their own: products with +-1 are
 * exact, and so is the sum with the other term either way round */
static HLC_AVX2 void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  sunindextype n = NV_LENGTH_S(x), i = 0;
  const sunrealtype *xd = NV_DATA_S(x), *yd = NV_DATA_S(y);
  sunrealtype *zd = NV_DATA_S(z);
  __m256d va = _mm256_set1_pd(a), vb = _mm256_set1_pd(b);
  if (a == b && a != 1 && a != -1) {
    for (; i + 4 <= n; i += 4)
      _mm256_storeu_pd(zd + i, _mm256_mul_pd(va, _mm256_add_pd(_mm256_loadu_pd(xd + i),
                                                                _mm256_loadu_pd(yd + i))));
    for (; i < n; i++) zd[i] = a * (xd[i] + yd[i]);
  } else if (a == -b && a != 1 && a != -1) {
    for (; i + 4 <= n; i += 4)
      _mm256_storeu_pd(zd + i, _mm256_mul_pd(va, _mm256_sub_pd(_mm256_loadu_pd(xd + i),
                                                                _mm256_loadu_pd(yd + i))));
    for (; i < n; i++) zd[i] = a * (xd[i] - yd[i]);
  } else if (a == 1 && b == 1) { /* the Nordsieck prediction */
    for (; i + 4 <= n; i += 4)
      _mm256_storeu_pd(zd + i, _mm256_add_pd(_mm256_loadu_pd(xd + i), _mm256_loadu_pd(yd + i)));
    for (; i < n; i++) zd[i] = xd[i] + yd[i];
  } else if (b == 1) {
    for (; i + 4 <= n; i += 4)
      _mm256_storeu_pd(zd + i, _mm256_add_pd(_mm256_mul_pd(va, _mm256_loadu_pd(xd + i)),
                                             _mm256_loadu_pd(yd + i)));
    for (; i < n; i++) zd[i] = a * xd[i] + yd[i];
  } else {
    for (; i + 4 <= n; i += 4)
      _mm256_storeu_pd(zd + i, _mm256_add_pd(_mm256_mul_pd(va, _mm256_loadu_pd(xd + i)),
                                             _mm256_mul_pd(vb, _mm256_loadu_pd(yd + i))));
    for (; i < n; i++) zd[i] = a * xd[i] + b * yd[i];
  }
}

static HLC_AVX2 void scale(sunrealtype c, N_Vector x, N_Vector z) {
  sunindextype n = NV_LENGTH_S(x), i = 0;
  const sunrealtype *xd = NV_DATA_S(x);
  sunrealtype *zd = NV_DATA_S(z);
  __m256d vc = _mm256_set1_pd(c);
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(zd + i, _mm256_mul_pd(vc, _mm256_loadu_pd(xd + i)));
  for (; i < n; i++) zd[i] = c * xd[i];
}
#endif

void hlc_install_vector_ops(N_Vector v) {
  v->ops->nvwrmsnorm = wrms_norm;
#ifdef HLC_AVX2
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2")) {
    v->ops->nvlinearsum = linear_sum;
    v->ops->nvscale = scale;
  }
#endif
}
