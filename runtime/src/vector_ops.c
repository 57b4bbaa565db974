/*
 * vector_ops.c -- faster versions of the serial N_Vector operations CVODE spends its time in.
 *
 * Between the model's evaluations CVODE runs ~25 passes over the state vector per step (the
 * Nordsieck prediction and update, Newton's corrections, the norms of the error and
 * convergence tests): a quarter of the drive chain's run (bench/README.md).
 *   - the weighted RMS norm with four partial sums (SUNDIALS' is one chain of dependent adds);
 *   - linear sums and scaling in 256-bit AVX2 where the processor has it (checked at run time,
 *     so the executable and the FMU still run on any x86-64), with the same operations per
 *     element as SUNDIALS' special cases: the results are bit-identical;
 *   - deferred: on CVODE's own vectors (the clones of the state vector) linear sums, scalings
 *     and constants are queued, not run, and the queue runs when anything else looks at the
 *     data. The Nordsieck prediction (q(q+1)/2 sums over zn[0..q], recognised in the queue)
 *     then runs element by element with the array in registers: q+1 loads and q stores per
 *     element instead of 3 memory operations per sum. The rest runs in blocks of BLOCK
 *     elements (every queued operation on one block, then the next). Each element gets the
 *     same operations in the same order: the results are the same bits. Measured on the
 *     1,000-segment chain: blocks alone gained nothing (the sums are not bound by L2 there),
 *     the prediction in registers ~7 % of the run.
 *
 * What looks at the data: every other operation on those vectors (wrapped: the queue runs
 * first), an operation that involves another vector (the state vector wrapping the model's x,
 * the tolerances: run at once, after the queue), and the runtime's callbacks, which read the
 * vectors' arrays directly: they call hlc_vectors_sync() first, and so does the runtime after
 * each CVODE call, so that nothing is queued while control is outside CVODE (the queue is per
 * thread; an FMU may be stepped from another thread next time).
 */
#include "vector_ops.h"

#include <math.h>

/* ------------------------------------------------------------------------------------------ */
/* kernels on the elements i0 .. i1-1                                                          */
/* ------------------------------------------------------------------------------------------ */

typedef void (*sum_kernel)(sunrealtype a, const sunrealtype *x, sunrealtype b,
                           const sunrealtype *y, sunrealtype *z, sunindextype i0,
                           sunindextype i1);
typedef void (*scale_kernel)(sunrealtype c, const sunrealtype *x, sunrealtype *z,
                             sunindextype i0, sunindextype i1);

/* z = a x + b y; a == b and a == -b as SUNDIALS computes them (c (x + y), c (x - y)); a or b
 * of +-1 need no case of their own: products with +-1 are exact, and so is the sum with the
 * other term either way round */
static void sum_plain(sunrealtype a, const sunrealtype *x, sunrealtype b, const sunrealtype *y,
                      sunrealtype *z, sunindextype i0, sunindextype i1) {
  if (a == b && a != 1 && a != -1)
    for (sunindextype i = i0; i < i1; i++) z[i] = a * (x[i] + y[i]);
  else if (a == -b && a != 1 && a != -1)
    for (sunindextype i = i0; i < i1; i++) z[i] = a * (x[i] - y[i]);
  else if (a == 1 && b == 1)
    for (sunindextype i = i0; i < i1; i++) z[i] = x[i] + y[i];
  else if (b == 1)
    for (sunindextype i = i0; i < i1; i++) z[i] = a * x[i] + y[i];
  else
    for (sunindextype i = i0; i < i1; i++) z[i] = a * x[i] + b * y[i];
}

static void scale_plain(sunrealtype c, const sunrealtype *x, sunrealtype *z, sunindextype i0,
                        sunindextype i1) {
  for (sunindextype i = i0; i < i1; i++) z[i] = c * x[i];
}

#if defined(__x86_64__) && defined(__GNUC__) && defined(SUNDIALS_DOUBLE_PRECISION)
#include <immintrin.h>
#define HLC_AVX2 __attribute__((target("avx2")))

#define AVX2_LOOP(expr, tail)                                                                \
  do {                                                                                       \
    sunindextype i = i0;                                                                     \
    for (; i + 4 <= i1; i += 4) _mm256_storeu_pd(z + i, (expr));                             \
    for (; i < i1; i++) z[i] = (tail);                                                       \
  } while (0)
#define X4 _mm256_loadu_pd(x + i)
#define Y4 _mm256_loadu_pd(y + i)

static HLC_AVX2 void sum_avx2(sunrealtype a, const sunrealtype *x, sunrealtype b,
                              const sunrealtype *y, sunrealtype *z, sunindextype i0,
                              sunindextype i1) {
  __m256d va = _mm256_set1_pd(a), vb = _mm256_set1_pd(b);
  if (a == b && a != 1 && a != -1)
    AVX2_LOOP(_mm256_mul_pd(va, _mm256_add_pd(X4, Y4)), a * (x[i] + y[i]));
  else if (a == -b && a != 1 && a != -1)
    AVX2_LOOP(_mm256_mul_pd(va, _mm256_sub_pd(X4, Y4)), a * (x[i] - y[i]));
  else if (a == 1 && b == 1) /* the Nordsieck prediction */
    AVX2_LOOP(_mm256_add_pd(X4, Y4), x[i] + y[i]);
  else if (b == 1)
    AVX2_LOOP(_mm256_add_pd(_mm256_mul_pd(va, X4), Y4), a * x[i] + y[i]);
  else
    AVX2_LOOP(_mm256_add_pd(_mm256_mul_pd(va, X4), _mm256_mul_pd(vb, Y4)),
              a * x[i] + b * y[i]);
}

static HLC_AVX2 void scale_avx2(sunrealtype c, const sunrealtype *x, sunrealtype *z,
                                sunindextype i0, sunindextype i1) {
  __m256d vc = _mm256_set1_pd(c);
  AVX2_LOOP(_mm256_mul_pd(vc, X4), c * x[i]);
}
#undef X4
#undef Y4
#undef AVX2_LOOP
#endif

static sum_kernel sum_k = sum_plain;
static scale_kernel scale_k = scale_plain;

/* ------------------------------------------------------------------------------------------ */
/* the queue                                                                                   */
/* ------------------------------------------------------------------------------------------ */

enum { OP_SUM, OP_SCALE, OP_CONST };
typedef struct {
  int kind;
  sunrealtype a, b;
  const sunrealtype *x, *y;
  sunrealtype *z;
} pending_op;

#define QUEUE_MAX 64  /* a step queues ~25; a full queue runs */
#define BLOCK 256     /* elements: ~6 vectors x 2 KB stay in L1 */

static _Thread_local struct {
  int n;
  sunindextype length;
  pending_op op[QUEUE_MAX];
} queue;

/* ops k0 .. k1-1 of the queue, block by block */
static void run_blocked(int k0, int k1, sunindextype len) {
  for (sunindextype i0 = 0; i0 < len; i0 += BLOCK) {
    const sunindextype i1 = i0 + BLOCK < len ? i0 + BLOCK : len;
    for (int k = k0; k < k1; k++) {
      const pending_op *o = &queue.op[k];
      if (o->kind == OP_SUM) sum_k(o->a, o->x, o->b, o->y, o->z, i0, i1);
      else if (o->kind == OP_SCALE) scale_k(o->a, o->x, o->z, i0, i1);
      else for (sunindextype i = i0; i < i1; i++) o->z[i] = o->a;
    }
  }
}

/* The Nordsieck prediction, q(q+1)/2 sums over the array zn[0..q]: for k = 1..q, for j = q
 * down to k, zn[j-1] += zn[j]. If the queue holds it from op k: its q (else 0) and zn. */
#define Q_MAX 5
static int is_add(const pending_op *o) {
  return o->kind == OP_SUM && o->a == 1 && o->b == 1 && o->x == o->z;
}
static int prediction_at(int k, sunrealtype **zn) {
  int q = 0;
  if (!is_add(&queue.op[k])) return 0;
  sunrealtype *chain[Q_MAX + 1]; /* zn[q], zn[q-1], ... zn[0] */
  chain[0] = (sunrealtype *)queue.op[k].y;
  while (k + q < queue.n && q < Q_MAX && is_add(&queue.op[k + q]) &&
         queue.op[k + q].y == chain[q])
    chain[q + 1] = queue.op[k + q].z, q++;
  if (q < 2 || k + q * (q + 1) / 2 > queue.n) return 0;
  for (int j = 0; j <= q; j++) zn[j] = chain[q - j];
  for (int j = 0; j < q; j++) /* distinct arrays, or the sums' order would matter */
    for (int i = j + 1; i <= q; i++)
      if (zn[i] == zn[j]) return 0;
  int at = k;
  for (int kk = 1; kk <= q; kk++)
    for (int j = q; j >= kk; j--, at++) {
      const pending_op *o = &queue.op[at];
      if (!is_add(o) || o->z != zn[j - 1] || o->y != zn[j]) return 0;
    }
  return q;
}

/* the prediction element by element from element i0, each element's q(q+1)/2 sums in
 * registers */
static void predict_from(int q, sunrealtype **zn, sunindextype i0, sunindextype len) {
  for (sunindextype i = i0; i < len; i++) {
    sunrealtype v[Q_MAX + 1];
    for (int j = 0; j <= q; j++) v[j] = zn[j][i];
    for (int k = 1; k <= q; k++)
      for (int j = q; j >= k; j--) v[j - 1] = v[j - 1] + v[j];
    for (int j = 0; j < q; j++) zn[j][i] = v[j];
  }
}

static void predict_plain(int q, sunrealtype **zn, sunindextype len) {
  predict_from(q, zn, 0, len);
}

#ifdef HLC_AVX2
/* q a constant in each case: the loops unrolled, the array in registers */
static inline HLC_AVX2 __attribute__((always_inline)) void
predict_avx2_q(const int q, sunrealtype **zn, sunindextype len) {
  sunindextype i = 0;
  for (; i + 4 <= len; i += 4) {
    __m256d v[Q_MAX + 1];
#pragma GCC unroll 6
    for (int j = 0; j <= q; j++) v[j] = _mm256_loadu_pd(zn[j] + i);
#pragma GCC unroll 6
    for (int k = 1; k <= q; k++)
#pragma GCC unroll 6
      for (int j = q; j >= k; j--) v[j - 1] = _mm256_add_pd(v[j - 1], v[j]);
#pragma GCC unroll 6
    for (int j = 0; j < q; j++) _mm256_storeu_pd(zn[j] + i, v[j]);
  }
  predict_from(q, zn, i, len); /* the tail */
}

static HLC_AVX2 void predict_avx2(int q, sunrealtype **zn, sunindextype len) {
  switch (q) {
    case 2: predict_avx2_q(2, zn, len); return;
    case 3: predict_avx2_q(3, zn, len); return;
    case 4: predict_avx2_q(4, zn, len); return;
    default: predict_avx2_q(5, zn, len); return;
  }
}
#endif

typedef void (*predict_kernel)(int q, sunrealtype **zn, sunindextype len);
static predict_kernel predict_k = predict_plain;

void hlc_vectors_sync(void) {
  const int n = queue.n;
  if (n == 0) return;
  const sunindextype len = queue.length;
  int done = 0;
  for (int k = 0; k < n; k++) {
    sunrealtype *zn[Q_MAX + 1];
    int q = prediction_at(k, zn);
    if (q == 0) continue;
    run_blocked(done, k, len);
    predict_k(q, zn, len);
    k += q * (q + 1) / 2 - 1;
    done = k + 1;
  }
  run_blocked(done, n, len);
  queue.n = 0;
}

static void enqueue(int kind, sunrealtype a, sunrealtype b, const sunrealtype *x,
                    const sunrealtype *y, sunrealtype *z, sunindextype length) {
  if (queue.n == QUEUE_MAX || (queue.n > 0 && queue.length != length)) hlc_vectors_sync();
  queue.length = length;
  queue.op[queue.n++] = (pending_op){kind, a, b, x, y, z};
}

/* ------------------------------------------------------------------------------------------ */
/* operations                                                                                  */
/* ------------------------------------------------------------------------------------------ */

static void linear_sum_deferred(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z);

/* a clone of the state vector: CVODE's own, whose data only CVODE and the callbacks see */
static int deferred(N_Vector v) { return v->ops->nvlinearsum == linear_sum_deferred; }

static void linear_sum_now(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  hlc_vectors_sync();
  sum_k(a, NV_DATA_S(x), b, NV_DATA_S(y), NV_DATA_S(z), 0, NV_LENGTH_S(z));
}

static void linear_sum_deferred(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y,
                                N_Vector z) {
  if (!deferred(x) || !deferred(y)) {
    linear_sum_now(a, x, b, y, z);
    return;
  }
  enqueue(OP_SUM, a, b, NV_DATA_S(x), NV_DATA_S(y), NV_DATA_S(z), NV_LENGTH_S(z));
}

static void scale_now(sunrealtype c, N_Vector x, N_Vector z) {
  hlc_vectors_sync();
  scale_k(c, NV_DATA_S(x), NV_DATA_S(z), 0, NV_LENGTH_S(z));
}

static void scale_deferred(sunrealtype c, N_Vector x, N_Vector z) {
  if (!deferred(x)) {
    scale_now(c, x, z);
    return;
  }
  enqueue(OP_SCALE, c, 0, NV_DATA_S(x), NULL, NV_DATA_S(z), NV_LENGTH_S(z));
}

static void const_deferred(sunrealtype c, N_Vector z) {
  enqueue(OP_CONST, c, 0, NULL, NULL, NV_DATA_S(z), NV_LENGTH_S(z));
}

static sunrealtype wrms_norm(N_Vector x, N_Vector w) {
  hlc_vectors_sync();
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

/* Every other operation that reads or writes data: the queue first, then SUNDIALS' serial
 * version (the ones CVODE, its Newton solver and direct linear solvers call). */
#define SYNCED(name, ret, params, args)                                                      \
  static ret name##_synced params {                                                          \
    hlc_vectors_sync();                                                                      \
    return N_V##name##_Serial args;                                                          \
  }
#define SYNCED_VOID(name, params, args)                                                      \
  static void name##_synced params {                                                         \
    hlc_vectors_sync();                                                                      \
    N_V##name##_Serial args;                                                                 \
  }
SYNCED_VOID(Destroy, (N_Vector v), (v))
SYNCED(GetArrayPointer, sunrealtype *, (N_Vector v), (v))
SYNCED_VOID(SetArrayPointer, (sunrealtype *p, N_Vector v), (p, v))
SYNCED_VOID(Const, (sunrealtype c, N_Vector z), (c, z))
SYNCED_VOID(Prod, (N_Vector x, N_Vector y, N_Vector z), (x, y, z))
SYNCED_VOID(Div, (N_Vector x, N_Vector y, N_Vector z), (x, y, z))
SYNCED_VOID(Abs, (N_Vector x, N_Vector z), (x, z))
SYNCED_VOID(Inv, (N_Vector x, N_Vector z), (x, z))
SYNCED_VOID(AddConst, (N_Vector x, sunrealtype b, N_Vector z), (x, b, z))
SYNCED(DotProd, sunrealtype, (N_Vector x, N_Vector y), (x, y))
SYNCED(MaxNorm, sunrealtype, (N_Vector x), (x))
SYNCED(WrmsNormMask, sunrealtype, (N_Vector x, N_Vector w, N_Vector id), (x, w, id))
SYNCED(Min, sunrealtype, (N_Vector x), (x))
SYNCED(WL2Norm, sunrealtype, (N_Vector x, N_Vector w), (x, w))
SYNCED(L1Norm, sunrealtype, (N_Vector x), (x))
SYNCED_VOID(Compare, (sunrealtype c, N_Vector x, N_Vector z), (c, x, z))
SYNCED(InvTest, sunbooleantype, (N_Vector x, N_Vector z), (x, z))
SYNCED(ConstrMask, sunbooleantype, (N_Vector c, N_Vector x, N_Vector m), (c, x, m))
SYNCED(MinQuotient, sunrealtype, (N_Vector num, N_Vector denom), (num, denom))
#undef SYNCED
#undef SYNCED_VOID

static void install(N_Vector v, int defer);

/* clones (CVODE's vectors) defer their elementwise operations */
static N_Vector clone_deferred(N_Vector w) {
  N_Vector v = N_VClone_Serial(w);
  if (v) install(v, 1);
  return v;
}

static void install(N_Vector v, int defer) {
  N_Vector_Ops o = v->ops;
  o->nvclone = clone_deferred;
  o->nvdestroy = Destroy_synced;
  o->nvgetarraypointer = GetArrayPointer_synced;
  o->nvsetarraypointer = SetArrayPointer_synced;
  o->nvlinearsum = defer ? linear_sum_deferred : linear_sum_now;
  o->nvscale = defer ? scale_deferred : scale_now;
  o->nvconst = defer ? const_deferred : Const_synced;
  o->nvprod = Prod_synced;
  o->nvdiv = Div_synced;
  o->nvabs = Abs_synced;
  o->nvinv = Inv_synced;
  o->nvaddconst = AddConst_synced;
  o->nvdotprod = DotProd_synced;
  o->nvmaxnorm = MaxNorm_synced;
  o->nvwrmsnorm = wrms_norm;
  o->nvwrmsnormmask = WrmsNormMask_synced;
  o->nvmin = Min_synced;
  o->nvwl2norm = WL2Norm_synced;
  o->nvl1norm = L1Norm_synced;
  o->nvcompare = Compare_synced;
  o->nvinvtest = InvTest_synced;
  o->nvconstrmask = ConstrMask_synced;
  o->nvminquotient = MinQuotient_synced;
  /* fused and vector-array operations: SUNDIALS' generic forms, which call the ones above */
  o->nvlinearcombination = NULL;
  o->nvscaleaddmulti = NULL;
  o->nvdotprodmulti = NULL;
  o->nvdotprodmultilocal = NULL;
  o->nvdotprodmultiallreduce = NULL;
  o->nvlinearsumvectorarray = NULL;
  o->nvscalevectorarray = NULL;
  o->nvconstvectorarray = NULL;
  o->nvwrmsnormvectorarray = NULL;
  o->nvwrmsnormmaskvectorarray = NULL;
  o->nvscaleaddmultivectorarray = NULL;
  o->nvlinearcombinationvectorarray = NULL;
  /* the local reductions, buffer and print operations (MPI-level, XBraid, debugging) would
   * read unsynced data: not offered on these vectors (CVODE does not use them) */
  o->nvdotprodlocal = NULL;
  o->nvmaxnormlocal = NULL;
  o->nvminlocal = NULL;
  o->nvl1normlocal = NULL;
  o->nvinvtestlocal = NULL;
  o->nvconstrmasklocal = NULL;
  o->nvminquotientlocal = NULL;
  o->nvwsqrsumlocal = NULL;
  o->nvwsqrsummasklocal = NULL;
  o->nvbufsize = NULL;
  o->nvbufpack = NULL;
  o->nvbufunpack = NULL;
  o->nvprint = NULL;
  o->nvprintfile = NULL;
}

void hlc_install_vector_ops(N_Vector v) {
#if defined(__x86_64__) && defined(__GNUC__) && defined(SUNDIALS_DOUBLE_PRECISION)
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2")) sum_k = sum_avx2, scale_k = scale_avx2, predict_k = predict_avx2;
#endif
  install(v, 0);
}
