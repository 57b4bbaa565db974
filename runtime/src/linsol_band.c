/*
 * linsol_band.c -- a banded direct linear solver on a symmetric permutation of the states.
 *
 * A transmission is a chain or a tree of inertias and compliances, so its Jacobian becomes
 * narrowly banded once the states are ordered along it: reverse Cuthill-McKee (George & Liu,
 * "Computer Solution of Large Sparse Positive Definite Systems", 1981) on the symmetrized
 * pattern finds such an order. A band LU (Golub & Van Loan, "Matrix Computations", 4.3) then
 * factors the permuted iteration matrix in O(n ml (ml + mu)) with no symbolic analysis, and the
 * solve permutes b and x. It first factors with the diagonal pivots, from both ends at once
 * (a twisted factorization: two independent chains of operations instead of one, which the
 * latency-bound substitution runs nearly twice as fast), and keeps that while the factors'
 * growth is bounded (PIVOT_GROWTH): CVODE's I - gamma J of a transmission passes even where
 * partial pivoting would exchange rows (a stiff spring's gamma k / J below the diagonal's 1;
 * the Schur complement 1 + gamma d / J + gamma^2 k / J adds up positive terms), and without
 * row exchanges the factors keep the band and the substitution has no data-dependent swaps.
 * Otherwise it factors again with partial pivoting (bench/README.md: drive chain). The states themselves keep the model's
 * order: only the linear solver sees the permutation. CVODE keeps the matrix as a
 * SUNBandMatrix (it scales and copies it); the factors are hlc's own row-major band with the
 * reciprocal pivots (no division in the substitution): faster than SUNDIALS' band solve and KLU
 * on the drive chain (bench/README.md).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "linsol_band.h"

/* --------------------------------------------------------------------------------------------- */
/* reverse Cuthill-McKee                                                                          */
/* --------------------------------------------------------------------------------------------- */

typedef struct graph {
  int32_t n, *start, *adj, *degree;
} graph;

/* The symmetrized adjacency of the pattern without the diagonal (duplicates allowed). */
static int graph_build(int32_t n, const int32_t *colptr, const int32_t *rowind, graph *g) {
  int32_t nnz = colptr[n];
  g->n = n;
  g->start = calloc((size_t)n + 1, sizeof(int32_t));
  g->adj = malloc(sizeof(int32_t) * (2 * (size_t)nnz + 1));
  g->degree = calloc((size_t)n + 1, sizeof(int32_t));
  if (!g->start || !g->adj || !g->degree) return -1;
  for (int32_t j = 0; j < n; j++)
    for (int32_t q = colptr[j]; q < colptr[j + 1]; q++)
      if (rowind[q] != j) {
        g->degree[j]++;
        g->degree[rowind[q]]++;
      }
  for (int32_t i = 0; i < n; i++) g->start[i + 1] = g->start[i] + g->degree[i];
  int32_t *fill = calloc((size_t)n + 1, sizeof(int32_t));
  if (!fill) return -1;
  for (int32_t j = 0; j < n; j++)
    for (int32_t q = colptr[j]; q < colptr[j + 1]; q++) {
      int32_t i = rowind[q];
      if (i == j) continue;
      g->adj[g->start[j] + fill[j]++] = i;
      g->adj[g->start[i] + fill[i]++] = j;
    }
  free(fill);
  return 0;
}

static void graph_free(graph *g) {
  free(g->start);
  free(g->adj);
  free(g->degree);
}

/* Breadth-first search from root over the nodes not yet ordered (!done[v]) and not seen in
 * this search (seen[v] != stamp), neighbours by increasing degree (then index): appends them to
 * order from *len. Returns the position in order where the last level starts; *depth receives
 * the number of levels. */
static int32_t bfs(const graph *g, int32_t root, const char *done, int32_t *seen, int32_t stamp,
                   int32_t *order, int32_t *len, int32_t *depth) {
  int32_t head = *len, level_start = *len, level_end;
  order[(*len)++] = root;
  seen[root] = stamp;
  level_end = *len;
  *depth = 1;
  while (head < *len) {
    if (head == level_end) { /* the next level begins */
      level_start = head;
      level_end = *len;
      ++*depth;
    }
    int32_t v = order[head++], first = *len;
    for (int32_t p = g->start[v]; p < g->start[v + 1]; p++) {
      int32_t u = g->adj[p];
      if (done[u] || seen[u] == stamp) continue;
      seen[u] = stamp;
      order[(*len)++] = u;
    }
    for (int32_t a = first + 1; a < *len; a++) { /* insertion sort of the new neighbours */
      int32_t u = order[a], b = a;
      while (b > first && (g->degree[order[b - 1]] > g->degree[u] ||
                           (g->degree[order[b - 1]] == g->degree[u] && order[b - 1] > u))) {
        order[b] = order[b - 1];
        b--;
      }
      order[b] = u;
    }
  }
  return level_start;
}

/* The lower and upper bandwidth of the pattern with state i at position pinv[i] (NULL: i). */
static void bandwidths(int32_t n, const int32_t *colptr, const int32_t *rowind,
                       const int32_t *pinv, int32_t *ml, int32_t *mu) {
  *ml = *mu = 0;
  for (int32_t j = 0; j < n; j++)
    for (int32_t q = colptr[j]; q < colptr[j + 1]; q++) {
      int32_t d = pinv ? pinv[rowind[q]] - pinv[j] : rowind[q] - j;
      if (d > *ml) *ml = d;
      if (-d > *mu) *mu = -d;
    }
}

int hlc_rcm_order(int32_t n, const int32_t *colptr, const int32_t *rowind, int32_t *perm,
                  int32_t *pinv, int32_t *ml, int32_t *mu) {
  graph g = {0, NULL, NULL, NULL};
  int32_t *seen = calloc((size_t)n + 1, sizeof(int32_t));
  int32_t *scratch = malloc(sizeof(int32_t) * ((size_t)n + 1));
  char *done = calloc((size_t)n + 1, 1);
  if (graph_build(n, colptr, rowind, &g) != 0 || !seen || !scratch || !done) {
    graph_free(&g);
    free(seen);
    free(scratch);
    free(done);
    return -1;
  }
  int32_t len = 0, stamp = 0;
  while (len < n) {
    int32_t root = -1; /* the unordered node of least degree */
    for (int32_t v = 0; v < n; v++)
      if (!done[v] && (root < 0 || g.degree[v] < g.degree[root])) root = v;
    /* a pseudo-peripheral root: restart from a least-degree node of the last level while that
     * makes the level structure deeper */
    int32_t slen = 0, depth, last = bfs(&g, root, done, seen, ++stamp, scratch, &slen, &depth);
    for (int round = 0; round < 8; round++) {
      int32_t cand = scratch[last];
      for (int32_t k = last; k < slen; k++)
        if (g.degree[scratch[k]] < g.degree[cand]) cand = scratch[k];
      int32_t clen = 0, cdepth, clast = bfs(&g, cand, done, seen, ++stamp, scratch, &clen, &cdepth);
      if (cdepth <= depth) break;
      root = cand, depth = cdepth, last = clast, slen = clen;
    }
    int32_t from = len;
    bfs(&g, root, done, seen, ++stamp, perm, &len, &depth);
    for (int32_t k = from; k < len; k++) done[perm[k]] = 1;
  }
  for (int32_t a = 0, b = n - 1; a < b; a++, b--) { /* reverse */
    int32_t t = perm[a];
    perm[a] = perm[b];
    perm[b] = t;
  }
  for (int32_t k = 0; k < n; k++) pinv[perm[k]] = k;
  bandwidths(n, colptr, rowind, pinv, ml, mu);
  int32_t nl, nu; /* the model's own order, if it is no wider: no permutation to apply */
  bandwidths(n, colptr, rowind, NULL, &nl, &nu);
  if (nl + nu <= *ml + *mu) {
    for (int32_t k = 0; k < n; k++) perm[k] = pinv[k] = k;
    *ml = nl, *mu = nu;
  }
  graph_free(&g);
  free(seen);
  free(scratch);
  free(done);
  return 0;
}

/* Band elimination spreads exponentially decaying values along a chain into the parts still at
 * rest, down to subnormal numbers, which cost x86 cores ~100 cycles per operation: SUNDIALS'
 * band LU on bench/chain at N = 1000 ran 5x slower than KLU (which keeps those parts exactly 0).
 * Factor and solve therefore run with subnormals flushed to zero (SSE FTZ + DAZ, the caller's
 * mode restored after), and the solution's entries far below any tolerance are 0. */
#if defined(__SSE2__)
#include <xmmintrin.h>
#define FLUSH_BEGIN unsigned csr_ = _mm_getcsr(); _mm_setcsr(csr_ | 0x8040u);
#define FLUSH_END _mm_setcsr(csr_);
#else
#define FLUSH_BEGIN
#define FLUSH_END
#endif
static const hlc_real TINY = 1e-250;

/* --------------------------------------------------------------------------------------------- */
/* band LU: twisted with the diagonal pivots where the growth is bounded, else partial pivoting  */
/* --------------------------------------------------------------------------------------------- */

/* The factorization without row exchanges is kept if every product of a multiplier and an
 * entry of its pivot row stays within PIVOT_GROWTH times A's largest entry: the factors' |L| |U|
 * then bound the backward error as partial pivoting's would (Higham, "Accuracy and Stability
 * of Numerical Algorithms", 9.3: |dA| <= gamma_n |L| |U|). */
static const hlc_real PIVOT_GROWTH = 1e3;

/* Row-major band storage of the factors: row i holds columns i - ml .. i + ml + mu (U gains up
 * to ml extra superdiagonals from the row swaps), R(i, j) at lu[i * w + j - i + ml]. */
typedef struct band_lu {
  sunindextype n, ml, mu, w;
  hlc_real *lu, *rdiag;    /* the factors; 1 / U(k, k) */
  sunindextype *piv;       /* the row swapped with k at step k (if exchanged) */
  int exchanged;           /* partial pivoting's factors, else the twisted ones */
  sunindextype m, m2;      /* twisted: the middle block's rows m .. m2-1 (m = 0: not used) */
  hlc_real *s;             /* twisted: the middle block's dense LU (row-major) */
  sunindextype *spiv;      /* and its row exchanges */
  long factorizations, exchanges; /* counts: all, and those with row exchanges */
} band_lu;

/* Row i of the factors, indexed by column: row(f, i)[j] = R(i, j) for i - ml <= j <= i + ml + mu
 * (the pointer itself is lu + i * (w - 1) + ml, inside the array). */
static inline hlc_real *row(const band_lu *f, sunindextype i) {
  return f->lu + (i * (f->w - 1) + f->ml);
}
#define R(f, i, j) (row((f), (i))[(j)])

static sunindextype smin(sunindextype a, sunindextype b) { return a < b ? a : b; }
static sunindextype smax(sunindextype a, sunindextype b) { return a > b ? a : b; }

/* A's band into the factors' rows (row i: columns i - ml .. i + mu); returns max|A| */
static inline __attribute__((always_inline)) hlc_real copy_band(band_lu *f, SUNMatrix A,
                                                                 sunindextype ml,
                                                                 sunindextype mu) {
  const sunindextype n = f->n;
  hlc_real amax = 0;
  for (sunindextype j = 0; j < n; j++) {
    const sunrealtype *col = SM_COLUMN_B(A, j);
    for (sunindextype i = smax(0, j - mu); i <= smin(n - 1, j + ml); i++) {
      R(f, i, j) = col[i - j];
      amax = fabs(col[i - j]) > amax ? fabs(col[i - j]) : amax; /* not fmax: a libm call */
    }
  }
  return amax;
}

/* One elimination step with the diagonal pivot k, towards dir (+1: the rows below and columns
 * right of it, -1: the rows above and columns left): the `rows` rows k + dir .. k + dir*rows
 * get their multipliers (in column k) and lose them times the pivot row's `cols` entries.
 * Returns 0, or -1 if the pivot is 0 or NaN or the step lets the factors grow beyond bound. */
static inline __attribute__((always_inline)) int eliminate(band_lu *f, sunindextype k,
                                                           sunindextype dir, sunindextype rows,
                                                           sunindextype cols, hlc_real bound) {
  hlc_real *rk = row(f, k), umax = fabs(rk[k]), lmax = 1.0;
  if (!(umax > 0)) return -1; /* also NaN */
  const hlc_real rd = 1.0 / rk[k];
  f->rdiag[k] = rd;
#pragma GCC unroll 8
  for (sunindextype c = 1; c <= cols; c++)
    umax = fabs(rk[k + dir * c]) > umax ? fabs(rk[k + dir * c]) : umax;
#pragma GCC unroll 8
  for (sunindextype r = 1; r <= rows; r++) {
    hlc_real *ri = row(f, k + dir * r), l = ri[k] * rd;
    ri[k] = l;
    if (l != 0) {
      lmax = fabs(l) > lmax ? fabs(l) : lmax;
#pragma GCC unroll 8
      for (sunindextype c = 1; c <= cols; c++) ri[k + dir * c] -= l * rk[k + dir * c];
    }
  }
  return lmax * umax <= bound ? 0 : -1; /* also for infinities and NaN */
}

/* Twisted factorization with the diagonal pivots ("burn at both ends"): the columns 0 .. m-1
 * are eliminated downwards (A_TT = L U), the columns n-1 .. m2 upwards (A_BB = U' L', the
 * multipliers above the diagonal), and the middle block m .. m2-1 (g = m2 - m = max(ml, mu), so
 * that neither end touches the other's pivots) is left as the Schur complement S, factored
 * densely with partial pivoting. Both ends run interleaved: two independent chains of
 * dependent operations, in the factorization and in each substitution, where a plain LU has one
 * (the substitution is latency bound: bench/README.md). Without row exchanges the fill stays
 * inside the band, row i keeping columns i - ml .. i + mu. Returns 0, or -1 when a step lets
 * the factors grow beyond PIVOT_GROWTH max|A| or a pivot is 0 or not finite. */
static inline __attribute__((always_inline)) int factor_twisted_w(band_lu *f, SUNMatrix A,
                                                                  sunindextype ml,
                                                                  sunindextype mu) {
  const sunindextype n = f->n, m = f->m, m2 = f->m2, g = m2 - m;
  hlc_real *const s = f->s;
  /* every cell the steps read is copied from A (all of them inside the band) */
  const hlc_real bound = PIVOT_GROWTH * copy_band(f, A, ml, mu);
  for (sunindextype t = 0; t < n - m2; t++) {
    if (t < m && eliminate(f, t, 1, ml, mu, bound) != 0) return -1;
    if (eliminate(f, n - 1 - t, -1, mu, ml, bound) != 0) return -1;
  }
#define RL(i) row(f, (i))
  /* the middle block S (row-major g x g, its band part), LU with partial pivoting */
  for (sunindextype a = 0; a < g; a++)
    for (sunindextype c = 0; c < g; c++)
      s[a * g + c] = c - a <= mu && a - c <= ml ? RL(m + a)[m + c] : 0.0;
  for (sunindextype k = 0; k < g; k++) {
    sunindextype p = k;
    for (sunindextype a = k + 1; a < g; a++)
      if (fabs(s[a * g + k]) > fabs(s[p * g + k])) p = a;
    f->spiv[k] = p;
    if (!(fabs(s[p * g + k]) > 0) || !isfinite(s[p * g + k])) return -1;
    if (p != k) /* the rows' remaining columns only: the multipliers stay where they were */
      for (sunindextype c = k; c < g; c++) {
        hlc_real x = s[k * g + c];
        s[k * g + c] = s[p * g + c];
        s[p * g + c] = x;
      }
    for (sunindextype a = k + 1; a < g; a++) {
      hlc_real l = s[a * g + k] / s[k * g + k];
      s[a * g + k] = l;
      for (sunindextype c = k + 1; c < g; c++) s[a * g + c] -= l * s[k * g + c];
    }
  }
#undef RL
  return 0;
}

/* The fallback: factor the SUNBandMatrix A with partial pivoting (P A = L U; U gains up to ml
 * superdiagonals). Returns 0, or k + 1 if column k has no pivot. The factors' fields are read
 * into locals once: a store to piv[] could alias them otherwise. */
static sunindextype factor_pivoting(band_lu *f, SUNMatrix A) {
  const sunindextype n = f->n, w = f->w, ml = f->ml, mu = f->mu;
  sunindextype *piv = f->piv;
  hlc_real *lu = f->lu, *rdiag = f->rdiag;
#define RL(i) (lu + ((i) * (w - 1) + ml))
  memset(lu, 0, sizeof(hlc_real) * (size_t)n * (size_t)w); /* the row swaps widen U */
  copy_band(f, A, ml, mu);
  for (sunindextype k = 0; k < n; k++) {
    sunindextype last = smin(n - 1, k + ml), jend = smin(n - 1, k + ml + mu), p = k;
    hlc_real best = fabs(RL(k)[k]);
    for (sunindextype i = k + 1; i <= last; i++)
      if (fabs(RL(i)[k]) > best) best = fabs(RL(i)[k]), p = i;
    piv[k] = p;
    if (!(best > 0) || !isfinite(best)) return k + 1;
    hlc_real *rk = RL(k);
    if (p != k) {
      hlc_real *rp = RL(p);
      for (sunindextype j = k; j <= jend; j++) {
        hlc_real t = rk[j];
        rk[j] = rp[j];
        rp[j] = t;
      }
    }
    hlc_real rd = 1.0 / rk[k];
    rdiag[k] = rd;
    for (sunindextype i = k + 1; i <= last; i++) {
      hlc_real *ri = RL(i), l = ri[k] * rd;
      ri[k] = l;
      if (l != 0)
        for (sunindextype j = k + 1; j <= jend; j++) ri[j] -= l * rk[j];
    }
  }
#undef RL
  return 0;
}

/* b := A^-1 b with partial pivoting's factors; U by columns: x[k], then its column out of the
 * rows above (the chain from one row to the next is one multiply-subtract) */
static void substitute_pivoting(const band_lu *f, hlc_real *b) {
  const sunindextype n = f->n, ml = f->ml, wu = f->ml + f->mu;
  for (sunindextype k = 0; k < n; k++) {
    sunindextype p = f->piv[k];
    hlc_real bk = b[p];
    b[p] = b[k];
    b[k] = bk;
    for (sunindextype i = k + 1, end = smin(n - 1, k + ml); i <= end; i++) b[i] -= R(f, i, k) * bk;
  }
  for (sunindextype k = n - 1; k >= 0; k--) {
    hlc_real xk = b[k] * f->rdiag[k];
    b[k] = xk;
    for (sunindextype i = k - 1, end = smax(0, k - wu); i >= end; i--) b[i] -= R(f, i, k) * xk;
  }
}

/* b := A^-1 b with the twisted factors: both ends' multipliers (down from the top, up from the
 * bottom, interleaved), the middle block, then both ends' triangular solves outwards from it
 * (again interleaved; by columns, so that each chain is one multiply-subtract per row). Each
 * chain carries the rows it is updating (its step's row and the next ml or mu) in registers
 * while no other step touches them, so that a step does not wait for the previous one's stores
 * (the rows next to the middle block and to the ends are done in memory); the operations and
 * their order per row are the same either way. */
#define WINDOW_MAX 8
/* one step of a chain: x = the window's first row (times the pivot's reciprocal in the
 * triangular solves), the next `width` rows (at k + dir*j) less their coefficient times x,
 * shifted down, and the row after them loaded */
#define CHAIN_STEP(win, k, dir, width, scale)                                        \
  do {                                                                               \
    const hlc_real x_ = (win)[0] * (scale);                                          \
    b[k] = x_;                                                                       \
    _Pragma("GCC unroll 8") for (sunindextype j_ = 1; j_ <= (width); j_++)           \
      (win)[j_ - 1] = (win)[j_] - R(f, (k) + (dir) * j_, k) * x_;                   \
    (win)[width] = b[(k) + (dir) * ((width) + 1)];                                   \
  } while (0)

static inline __attribute__((always_inline)) void twisted_w(const band_lu *f, hlc_real *b,
                                                            sunindextype ml, sunindextype mu) {
  const sunindextype n = f->n, m = f->m, m2 = f->m2, g = m2 - m;
  const hlc_real *s = f->s, *rdiag = f->rdiag;
  const int windows = ml <= WINDOW_MAX && mu <= WINDOW_MAX;
  hlc_real wt[WINDOW_MAX + 1] = {0}, wb[WINDOW_MAX + 1] = {0};
  /* forward: windows for the top's steps k < m - ml and the bottom's k > m2 + mu - 1 */
  sunindextype nt = windows && m > ml ? m - ml : 0, nb = windows && n - m2 > mu ? n - m2 - mu : 0;
  for (sunindextype j = 0; nt > 0 && j <= ml; j++) wt[j] = b[j];
  for (sunindextype j = 0; nb > 0 && j <= mu; j++) wb[j] = b[n - 1 - j];
  sunindextype t = 0;
  for (; t < nt && t < nb; t++) {
    CHAIN_STEP(wt, t, 1, ml, 1.0);
    CHAIN_STEP(wb, n - 1 - t, -1, mu, 1.0);
  }
  for (sunindextype u = t; u < nt; u++) CHAIN_STEP(wt, u, 1, ml, 1.0);
  for (sunindextype u = t; u < nb; u++) CHAIN_STEP(wb, n - 1 - u, -1, mu, 1.0);
  for (sunindextype j = 0; nt > 0 && j < ml; j++) b[nt + j] = wt[j];
  for (sunindextype j = 0; nb > 0 && j < mu; j++) b[n - 1 - nb - j] = wb[j];
  for (sunindextype k = nt; k < m; k++) { /* the top's last steps, into the middle rows */
    const hlc_real bk = b[k];
#pragma GCC unroll 8
    for (sunindextype i = k + 1; i <= k + ml; i++) b[i] -= R(f, i, k) * bk;
  }
  for (sunindextype k = n - 1 - nb; k >= m2; k--) { /* and the bottom's */
    const hlc_real bk = b[k];
#pragma GCC unroll 8
    for (sunindextype i = k - mu; i < k; i++) b[i] -= R(f, i, k) * bk;
  }
  hlc_real *bm = b + m; /* S x = P b on the middle rows */
  for (sunindextype k = 0; k < g; k++) {
    sunindextype p = f->spiv[k];
    hlc_real bk = bm[p];
    bm[p] = bm[k];
    bm[k] = bk;
    for (sunindextype a = k + 1; a < g; a++) bm[a] -= s[a * g + k] * bk;
  }
  for (sunindextype k = g - 1; k >= 0; k--) {
    hlc_real x = bm[k];
    for (sunindextype c = k + 1; c < g; c++) x -= s[k * g + c] * bm[c];
    bm[k] = x / s[k * g + k];
  }
  for (sunindextype c = m; c < m2; c++) { /* the middle's columns out of both ends' rows */
    const hlc_real xc = b[c];
    for (sunindextype i = smax(0, c - mu); i < m; i++) b[i] -= R(f, i, c) * xc;
    for (sunindextype i = m2, end = smin(n - 1, c + ml); i <= end; i++) b[i] -= R(f, i, c) * xc;
  }
  /* backward: windows for the top's columns k > mu and the bottom's q < n - 1 - ml */
  nt = windows && m - 1 > mu ? m - 1 - mu : 0;
  nb = windows && n - 1 - ml > m2 ? n - 1 - ml - m2 : 0;
  for (sunindextype j = 0; nt > 0 && j <= mu; j++) wt[j] = b[m - 1 - j];
  for (sunindextype j = 0; nb > 0 && j <= ml; j++) wb[j] = b[m2 + j];
  for (t = 0; t < nt && t < nb; t++) {
    CHAIN_STEP(wt, m - 1 - t, -1, mu, rdiag[m - 1 - t]);
    CHAIN_STEP(wb, m2 + t, 1, ml, rdiag[m2 + t]);
  }
  for (sunindextype u = t; u < nt; u++) CHAIN_STEP(wt, m - 1 - u, -1, mu, rdiag[m - 1 - u]);
  for (sunindextype u = t; u < nb; u++) CHAIN_STEP(wb, m2 + u, 1, ml, rdiag[m2 + u]);
  for (sunindextype j = 0; nt > 0 && j < mu; j++) b[m - 1 - nt - j] = wt[j];
  for (sunindextype j = 0; nb > 0 && j < ml; j++) b[m2 + nb + j] = wb[j];
  for (sunindextype k = m - 1 - nt; k >= 0; k--) { /* the rest of the top, with bounds */
    const hlc_real xk = b[k] * rdiag[k];
    b[k] = xk;
    for (sunindextype i = k - 1, end = smax(0, k - mu); i >= end; i--) b[i] -= R(f, i, k) * xk;
  }
  for (sunindextype q = m2 + nb; q < n; q++) { /* and of the bottom */
    const hlc_real xq = b[q] * rdiag[q];
    b[q] = xq;
    for (sunindextype i = q + 1, end = smin(n - 1, q + ml); i <= end; i++) b[i] -= R(f, i, q) * xq;
  }
}
#undef CHAIN_STEP

/* The twisted factorization and substitution with the widths as constants up to 3 each (the
 * drive chain's are 3 + 2): their loops unrolled, the windows in registers. (Up to 4 each, the
 * runtime's compile took 2.6 s more for this file.) */
#define WIDTHS_3(X, L) X(L, 0) X(L, 1) X(L, 2) X(L, 3)
#define PAIRS_3(X) WIDTHS_3(X, 0) WIDTHS_3(X, 1) WIDTHS_3(X, 2) WIDTHS_3(X, 3)
static int factor_twisted(band_lu *f, SUNMatrix A) {
  if (f->ml <= 3 && f->mu <= 3) switch (f->ml * 4 + f->mu) {
#define TWISTED_CASE(L, U) case L * 4 + U: return factor_twisted_w(f, A, L, U);
      PAIRS_3(TWISTED_CASE)
    }
  return factor_twisted_w(f, A, f->ml, f->mu);
}

static sunindextype band_factor(band_lu *f, SUNMatrix A) {
  f->factorizations++;
  f->exchanged = 0;
  if (f->m > 0 && factor_twisted(f, A) == 0) return 0;
  f->exchanged = 1;
  f->exchanges++;
  return factor_pivoting(f, A);
}

static void band_substitute(const band_lu *f, hlc_real *b) {
  if (f->exchanged) {
    substitute_pivoting(f, b);
    return;
  }
  if (f->ml <= 3 && f->mu <= 3) switch (f->ml * 4 + f->mu) {
#define TWISTED_SOLVE_CASE(L, U) case L * 4 + U: twisted_w(f, b, L, U); return;
      PAIRS_3(TWISTED_SOLVE_CASE)
    }
  twisted_w(f, b, f->ml, f->mu);
}

/* --------------------------------------------------------------------------------------------- */
/* the permuted band solver                                                                       */
/* --------------------------------------------------------------------------------------------- */

typedef struct band_content {
  band_lu f;
  const int32_t *perm;
  int identity;          /* perm is the identity */
  hlc_real *b;           /* P b, then P x */
  sunindextype last_flag;
} band_content;

#define BAND(S) ((band_content *)(S)->content)

static SUNLinearSolver_Type band_gettype(SUNLinearSolver S) {
  (void)S;
  return SUNLINEARSOLVER_DIRECT;
}

static SUNLinearSolver_ID band_getid(SUNLinearSolver S) {
  (void)S;
  return SUNLINEARSOLVER_BAND;
}

static int band_initialize(SUNLinearSolver S) {
  BAND(S)->last_flag = 0;
  return 0;
}

static int band_setup(SUNLinearSolver S, SUNMatrix A) {
  FLUSH_BEGIN
  sunindextype k = band_factor(&BAND(S)->f, A);
  FLUSH_END
  BAND(S)->last_flag = k;
  return k == 0 ? 0 : SUNLS_LUFACT_FAIL; /* recoverable: CVODE retries */
}

static int band_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype tol) {
  (void)A;
  (void)tol;
  band_content *c = BAND(S);
  sunindextype n = c->f.n;
  const hlc_real *bv = N_VGetArrayPointer(b);
  hlc_real *xv = N_VGetArrayPointer(x), *w = c->b;
  if (c->identity) {
    memcpy(w, bv, sizeof(hlc_real) * (size_t)n);
  } else {
    for (sunindextype k = 0; k < n; k++) w[k] = bv[c->perm[k]];
  }
  FLUSH_BEGIN
  band_substitute(&c->f, w);
  FLUSH_END
  if (c->identity) {
    for (sunindextype k = 0; k < n; k++) xv[k] = fabs(w[k]) < TINY ? 0.0 : w[k];
  } else {
    for (sunindextype k = 0; k < n; k++) xv[c->perm[k]] = fabs(w[k]) < TINY ? 0.0 : w[k];
  }
  c->last_flag = 0;
  return 0;
}

static sunindextype band_lastflag(SUNLinearSolver S) { return BAND(S)->last_flag; }

void hlc_band_counts(SUNLinearSolver S, long *factorizations, long *exchanges) {
  *factorizations = BAND(S)->f.factorizations;
  *exchanges = BAND(S)->f.exchanges;
}

static int band_free(SUNLinearSolver S) {
  if (!S) return 0;
  band_content *c = BAND(S);
  if (c) {
    free(c->f.lu);
    free(c->f.rdiag);
    free(c->f.piv);
    free(c->f.s);
    free(c->f.spiv);
    free(c->b);
    free(c);
    S->content = NULL;
  }
  SUNLinSolFreeEmpty(S);
  return 0;
}

SUNLinearSolver hlc_band_solver(sunindextype n, sunindextype ml, sunindextype mu,
                                const int32_t *perm, SUNContext ctx) {
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) return NULL;
  band_content *c = calloc(1, sizeof *c);
  S->content = c;
  S->ops->gettype = band_gettype;
  S->ops->getid = band_getid;
  S->ops->initialize = band_initialize;
  S->ops->setup = band_setup;
  S->ops->solve = band_solve;
  S->ops->lastflag = band_lastflag;
  S->ops->free = band_free;
  if (!c) {
    band_free(S);
    return NULL;
  }
  c->perm = perm;
  c->identity = 1;
  for (sunindextype k = 0; k < n; k++)
    if (perm[k] != k) c->identity = 0;
  c->f.n = n, c->f.ml = ml, c->f.mu = mu, c->f.w = 2 * ml + mu + 1;
  c->f.lu = malloc(sizeof(hlc_real) * (size_t)n * (size_t)c->f.w);
  c->f.rdiag = malloc(sizeof(hlc_real) * (size_t)n);
  c->f.piv = malloc(sizeof(sunindextype) * (size_t)n);
  /* the twisted factorization's split: a middle block of g = max(ml, mu) rows, two ends of
   * at least one row each (else partial pivoting only) */
  sunindextype g = ml > mu ? ml : mu;
  c->f.m = n >= g + 2 ? (n - g) / 2 : 0;
  c->f.m2 = c->f.m + g;
  c->f.s = malloc(sizeof(hlc_real) * (size_t)(g * g + 1));
  c->f.spiv = malloc(sizeof(sunindextype) * (size_t)(g + 1));
  c->b = malloc(sizeof(hlc_real) * (size_t)n);
  if (!c->f.lu || !c->f.rdiag || !c->f.piv || !c->f.s || !c->f.spiv || !c->b) {
    band_free(S);
    return NULL;
  }
  return S;
}
