/*
 * nls.c -- equation systems of generated code: a dense LU solve with partial pivoting (linear
 * blocks, Newton steps) and a damped Newton iteration for nonlinear (torn) blocks.
 *
 * Both are small and dense by construction: the compiler tears large algebraic loops down to a
 * few iteration variables, and large linear systems in generated code are rare. They work in
 * caller-provided storage (d->work), so they allocate nothing and keep no state between calls.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hlc_rt.h"

/* Swap rows k and p of A (row-major n x n) and of b. */
static void swap_rows(int32_t n, hlc_real *A, hlc_real *b, int32_t k, int32_t p) {
  hlc_real *rk = A + (size_t)k * (size_t)n, *rp = A + (size_t)p * (size_t)n;
  for (int32_t j = 0; j < n; j++) {
    hlc_real t = rk[j];
    rk[j] = rp[j];
    rp[j] = t;
  }
  hlc_real tb = b[k];
  b[k] = b[p];
  b[p] = tb;
}

/* Eliminate column k below the pivot A[k][k]. */
static void eliminate(int32_t n, hlc_real *A, hlc_real *b, int32_t k) {
  const hlc_real *rk = A + (size_t)k * (size_t)n;
  hlc_real inv = 1.0 / rk[k];
  for (int32_t i = k + 1; i < n; i++) {
    hlc_real *ri = A + (size_t)i * (size_t)n;
    hlc_real f = ri[k] * inv;
    if (f == 0) continue;
    ri[k] = 0;
    for (int32_t j = k + 1; j < n; j++) ri[j] -= f * rk[j];
    b[i] -= f * b[k];
  }
}

/* Swap columns p and q of the row-major n x n matrix A. */
static void swap_columns(int32_t n, hlc_real *A, int32_t p, int32_t q) {
  for (int32_t i = 0; i < n; i++) {
    hlc_real *r = A + (size_t)i * (size_t)n;
    hlc_real t = r[p];
    r[p] = r[q];
    r[q] = t;
  }
}

/* Complete pivoting: the largest |A[i][j]| of the trailing block i, j >= k (first one on ties),
 * its position in *pi, *pj (k, k when the block is all zero). */
static hlc_real largest_entry(int32_t n, const hlc_real *A, int32_t k, int32_t *pi, int32_t *pj) {
  hlc_real best = 0;
  *pi = *pj = k;
  for (int32_t i = k; i < n; i++)
    for (int32_t j = k; j < n; j++) {
      hlc_real a = fabs(A[(size_t)i * (size_t)n + (size_t)j]);
      if (a > best) {
        best = a;
        *pi = i;
        *pj = j;
      }
    }
  return best;
}

/* An orthonormal basis of the null space of the eliminated, column-permuted matrix U (row-major
 * n x n, upper triangular in its first `rank` rows): for each free column f the vector with
 * U11 w = -U[:, f] above and e_f below, orthonormalized (modified Gram-Schmidt). Q receives the
 * n - rank vectors of n doubles. */
static void null_basis(int32_t n, int32_t rank, const hlc_real *U, hlc_real *Q) {
  for (int32_t f = rank; f < n; f++) {
    hlc_real *q = Q + (size_t)(f - rank) * (size_t)n;
    for (int32_t j = rank; j < n; j++) q[j] = j == f ? 1.0 : 0.0;
    for (int32_t k = rank - 1; k >= 0; k--) {
      const hlc_real *rk = U + (size_t)k * (size_t)n;
      hlc_real s = -rk[f];
      for (int32_t j = k + 1; j < rank; j++) s -= rk[j] * q[j];
      q[k] = s / rk[k];
    }
    for (int32_t g = rank; g <= f; g++) {
      const hlc_real *p = Q + (size_t)(g - rank) * (size_t)n;
      hlc_real d = 0;
      if (g < f) {
        for (int32_t j = 0; j < n; j++) d += p[j] * q[j];
        for (int32_t j = 0; j < n; j++) q[j] -= d * p[j];
      } else {
        for (int32_t j = 0; j < n; j++) d += q[j] * q[j];
        d = 1.0 / sqrt(d);
        for (int32_t j = 0; j < n; j++) q[j] *= d;
      }
    }
  }
}

/* z minus its projection on the span of the m orthonormal vectors Q: the solution of least norm
 * among all z + null-space vectors. */
static void project_out(int32_t n, int32_t m, const hlc_real *Q, hlc_real *z) {
  for (int32_t g = 0; g < m; g++) {
    const hlc_real *q = Q + (size_t)g * (size_t)n;
    hlc_real d = 0;
    for (int32_t j = 0; j < n; j++) d += q[j] * z[j];
    for (int32_t j = 0; j < n; j++) z[j] -= d * q[j];
  }
}

/* Continue the elimination of A z = b from step k0 with complete pivoting. A rank-deficient
 * but consistent system -- two stuck friction elements holding the same motion, whose locked
 * torques only have a determined sum (msl-rotational.md §7) -- gets the minimum-norm solution
 * (the basic solution, undetermined unknowns 0, minus its null-space component): the elements
 * share the load instead of one taking all of it, whatever the order of the unknowns, as a
 * least-squares solver would give (this reproduces Dymola's choice in LossyGearDemo2); with
 * `basic`, the basic solution itself (the last locked torque 0: the other element takes it). An
 * inconsistent system fails. */
static int solve_deficient(int32_t n, hlc_real *A, hlc_real *b, int32_t k0, hlc_real tol,
                           hlc_real btol, int basic) {
  int32_t *perm = malloc(sizeof(int32_t) * (size_t)n);
  hlc_real *z = malloc(sizeof(hlc_real) * (size_t)n * (size_t)(n + 1)); /* z, then the basis */
  if (!perm || !z) {
    free(perm);
    free(z);
    return k0 + 1;
  }
  for (int32_t j = 0; j < n; j++) perm[j] = j;
  int32_t rank = n;
  for (int32_t k = k0; k < n; k++) {
    int32_t pi, pj;
    hlc_real best = largest_entry(n, A, k, &pi, &pj);
    if (!(best > tol) || !isfinite(best)) {
      rank = k;
      break;
    }
    if (pj != k) {
      swap_columns(n, A, k, pj);
      int32_t t = perm[k];
      perm[k] = perm[pj];
      perm[pj] = t;
    }
    if (pi != k) swap_rows(n, A, b, k, pi);
    eliminate(n, A, b, k);
  }
  int rc = 0;
  for (int32_t i = rank; i < n; i++)
    if (!(fabs(b[i]) <= btol)) rc = rank + 1; /* inconsistent: really singular */
  if (rc == 0) {
    for (int32_t k = n - 1; k >= 0; k--) {
      if (k >= rank) {
        z[k] = 0.0; /* undetermined */
        continue;
      }
      const hlc_real *rk = A + (size_t)k * (size_t)n;
      hlc_real s = b[k];
      for (int32_t j = k + 1; j < n; j++) s -= rk[j] * z[j];
      z[k] = s * (1.0 / rk[k]);
      if (!isfinite(z[k])) rc = k + 1;
    }
    if (!basic) {
      null_basis(n, rank, A, z + n);
      project_out(n, n - rank, z + n, z);
    }
    for (int32_t j = 0; j < n; j++) b[perm[j]] = z[j];
  }
  free(perm);
  free(z);
  return rc;
}

/* deficient_ok: 0 fail on a singular matrix; 1 minimum-norm solution of a consistent one; 2 its
 * basic solution */
static int dense_solve(int32_t n, hlc_real *A, hlc_real *b, int deficient_ok) {
  if (n == 1 && A[0] != 0 && isfinite(A[0])) { /* the general code's result, without its loops */
    b[0] = b[0] / A[0];
    return isfinite(b[0]) ? 0 : 1;
  }
  hlc_real amax = 0, bmax = 0;
  for (size_t q = 0; q < (size_t)n * (size_t)n; q++)
    if (fabs(A[q]) > amax) amax = fabs(A[q]);
  for (int32_t i = 0; i < n; i++)
    if (fabs(b[i]) > bmax) bmax = fabs(b[i]);
  if (!isfinite(amax)) return 1;
  hlc_real tol = 1e-13 * amax, btol = 1e-9 * (bmax + amax);
  for (int32_t k = 0; k < n; k++) {
    /* pivot: the largest magnitude in column k at or below the diagonal */
    int32_t piv = k;
    hlc_real best = fabs(A[(size_t)k * (size_t)n + (size_t)k]);
    for (int32_t i = k + 1; i < n; i++) {
      hlc_real a = fabs(A[(size_t)i * (size_t)n + (size_t)k]);
      if (a > best) {
        best = a;
        piv = i;
      }
    }
    if (!(best > tol))
      return deficient_ok ? solve_deficient(n, A, b, k, tol, btol, deficient_ok == 2) : k + 1;
    if (piv != k) swap_rows(n, A, b, k, piv);
    eliminate(n, A, b, k);
  }
  for (int32_t k = n - 1; k >= 0; k--) {
    const hlc_real *rk = A + (size_t)k * (size_t)n;
    hlc_real s = b[k];
    for (int32_t j = k + 1; j < n; j++) s -= rk[j] * b[j];
    b[k] = s * (1.0 / rk[k]); /* as the cached substitution: see lu_factor */
    if (!isfinite(b[k])) return k + 1;
  }
  return 0;
}

int hlc_dense_solve(int32_t n, hlc_real *A, hlc_real *b) { return dense_solve(n, A, b, 0); }

int hlc_dense_solve_mixed(int32_t n, hlc_real *A, hlc_real *b, int flags) {
  return dense_solve(n, A, b, (flags & HLC_SOLVE_BASIC) ? 2 : 1);
}

/* ------------------------------------------------------------------------------------------ */
/* factor once, substitute many times (systems whose matrix changes only at events)           */
/* ------------------------------------------------------------------------------------------ */

/* Cache layout (HLC_LU_CACHE_WORK(n, nnz) doubles of d->work, zero-initialised = empty):
 *   [0] 1 once filled   [1] status   [2] rank   [3] amax   [4] 1 if LU is finite
 *   [5] the epoch it was last checked in (hlc_lu_stamp)
 *   doubles: A (the dense matrix it was factored from; after a deficient factorization the
 *   orthonormal null-space basis), LU (the eliminated matrix with the multipliers below the
 *   diagonal and the reciprocals of U's diagonal on it), piv[n] (the row swapped with k at
 *   step k), perm[n] (the column order), z[n] (scratch), lval[n*n], uval[n*n];
 *   then int32: lptr[n+1], lidx[n*n], uptr[n+1], uidx[n*n]: the nonzero multipliers of each
 *   column of L and the nonzero entries right of the diagonal of each row of U;
 *   at HLC_LU_CACHE_WORK(n, 0): the nnz values A was scattered from (compared at each call).
 * status: 0 regular, -1 deficient (minimum-norm solution), > 0 the failure code of dense_solve, which
 * depends on A only. The substitution repeats dense_solve's operations on b in the same order,
 * skipping only products with a zero factor (dense_solve skips zero multipliers itself; a row of
 * U whose sum comes out zero is redone in full, so even the sign of a zero is the same): the
 * result is bit-identical to a fresh hlc_dense_solve(_mixed) of the same A and b (with
 * HLC_SOLVE_ZERO_RHS a zero b is returned as it is: only the sign of a zero may differ). */
enum { LU_HEAD = 6 };

typedef struct lu_view {
  hlc_real *A, *LU, *piv, *perm, *z, *lval, *uval;
  int32_t *lptr, *lidx, *uptr, *uidx;
} lu_view;

static inline lu_view lu_layout(int32_t n, hlc_real *c) {
  size_t nn = (size_t)n * (size_t)n;
  lu_view v;
  v.A = c + LU_HEAD;
  v.LU = v.A + nn;
  v.piv = v.LU + nn;
  v.perm = v.piv + n;
  v.z = v.perm + n;
  v.lval = v.z + n;
  v.uval = v.lval + nn;
  v.lptr = (int32_t *)(void *)(v.uval + nn);
  v.lidx = v.lptr + n + 1;
  v.uptr = v.lidx + nn;
  v.uidx = v.uptr + n + 1;
  return v;
}

/* Factor the matrix the caller has put into the cache's A. */
static void lu_factor(int32_t n, hlc_real *c, int deficient_ok) {
  size_t nn = (size_t)n * (size_t)n;
  lu_view v = lu_layout(n, c);
  hlc_real *LU = v.LU, *piv = v.piv, *perm = v.perm;
  memcpy(LU, v.A, sizeof(hlc_real) * nn);
  c[0] = 1.0;
  c[2] = n;
  c[4] = 0;
  for (int32_t j = 0; j < n; j++) {
    piv[j] = j;
    perm[j] = j;
  }
  hlc_real amax = 0;
  for (size_t q = 0; q < nn; q++)
    if (fabs(LU[q]) > amax) amax = fabs(LU[q]);
  c[3] = amax;
  if (!isfinite(amax)) {
    c[1] = 1;
    return;
  }
  hlc_real tol = 1e-13 * amax;
  int full = 0; /* complete pivoting from here on (the deficient path) */
  int32_t rank = n;
  for (int32_t k = 0; k < n; k++) {
    int32_t pi = k, pj = k;
    hlc_real best = fabs(LU[(size_t)k * (size_t)n + (size_t)k]);
    if (!full) {
      for (int32_t i = k + 1; i < n; i++) {
        hlc_real a = fabs(LU[(size_t)i * (size_t)n + (size_t)k]);
        if (a > best) {
          best = a;
          pi = i;
        }
      }
      if (!(best > tol)) {
        if (!deficient_ok) {
          c[1] = k + 1;
          return;
        }
        full = 1;
      }
    }
    if (full) {
      best = largest_entry(n, LU, k, &pi, &pj);
      if (!(best > tol) || !isfinite(best)) {
        rank = k;
        break;
      }
      if (pj != k) {
        swap_columns(n, LU, k, pj);
        hlc_real t = perm[k];
        perm[k] = perm[pj];
        perm[pj] = t;
      }
    }
    piv[k] = pi;
    hlc_real *rk = LU + (size_t)k * (size_t)n;
    if (pi != k) {
      hlc_real *rp = LU + (size_t)pi * (size_t)n; /* the multipliers (j < k) stay in place */
      for (int32_t j = k; j < n; j++) {
        hlc_real t = rk[j];
        rk[j] = rp[j];
        rp[j] = t;
      }
    }
    hlc_real inv = 1.0 / rk[k];
    for (int32_t i = k + 1; i < n; i++) { /* eliminate(), keeping the multipliers */
      hlc_real *ri = LU + (size_t)i * (size_t)n;
      hlc_real f = ri[k] * inv;
      ri[k] = f;
      if (f == 0) continue;
      for (int32_t j = k + 1; j < n; j++) ri[j] -= f * rk[j];
    }
  }
  c[1] = full ? -1 : 0;
  c[2] = rank;
  int finite = 1;
  for (size_t q = 0; q < nn; q++)
    if (!isfinite(LU[q])) finite = 0;
  c[4] = finite;
  /* the nonzeros of L (by column, k < rank) and of U right of the diagonal (by row) */
  int32_t nl = 0, nu = 0;
  for (int32_t k = 0; k < n; k++) {
    v.lptr[k] = nl;
    v.uptr[k] = nu;
    if (k >= rank) continue;
    for (int32_t i = k + 1; i < n; i++) {
      hlc_real f = LU[(size_t)i * (size_t)n + (size_t)k];
      if (f == 0) continue;
      v.lidx[nl] = i;
      v.lval[nl++] = f;
    }
    for (int32_t j = k + 1; j < n; j++) {
      hlc_real u = LU[(size_t)k * (size_t)n + (size_t)j];
      if (u == 0) continue;
      v.uidx[nu] = j;
      v.uval[nu++] = u;
    }
  }
  v.lptr[n] = nl;
  v.uptr[n] = nu;
  if (full) null_basis(n, rank, LU, v.A); /* A is not needed any more: it holds the basis */
  /* the diagonal of U as reciprocals: the substitutions multiply (a division's latency, on
   * their critical path, was a fifth of their time); dense_solve does the same */
  for (int32_t k = 0; k < rank; k++) {
    hlc_real *u = LU + (size_t)k * (size_t)n + (size_t)k;
    *u = 1.0 / *u;
  }
}

/* y[k] - sum_{j>k} U[k][j] y[j] with every term, as dense_solve computes it */
static hlc_real u_row_dense(const hlc_real *LU, int32_t n, int32_t k, const hlc_real *y,
                            hlc_real yk) {
  const hlc_real *rk = LU + (size_t)k * (size_t)n;
  hlc_real s = yk;
  for (int32_t j = k + 1; j < n; j++) s -= rk[j] * y[j];
  return s;
}

/* The same over the nonzeros of the row, for finite y. The skipped terms are zeros, which can
 * change only the sign of a zero sum: a sum that reaches 0 after a nonzero term is +0 and stays
 * +0 whatever zeros follow (x - x = +0, +0 - (+-0) = +0), and so does one that starts at +0;
 * only one starting at -0 is redone in full (-0 - (+0) = -0, but -0 - (-0) = +0). Redoing every
 * zero sum (before) cost most of the tangents' substitutions, whose solutions are mostly 0. */
static inline hlc_real u_row(const lu_view *v, int32_t n, int32_t k, const hlc_real *y,
                             hlc_real yk) {
  hlc_real s = yk;
  for (int32_t q = v->uptr[k]; q < v->uptr[k + 1]; q++) s -= v->uval[q] * y[v->uidx[q]];
  return s == 0 && signbit(yk) ? u_row_dense(v->LU, n, k, y, yk) : s;
}

/* b = 0 with HLC_SOLVE_ZERO_RHS and a cached regular (or consistent, unless HLC_SOLVE_REGULAR)
 * matrix: z = 0 at once. A Jacobian tangent, whose matrix the rhs evaluation before it has
 * solved with, need not even compare it. */
static int zero_rhs_shortcut(int32_t n, const hlc_real *b, int flags, const hlc_real *c) {
  int usable = (flags & HLC_SOLVE_REGULAR) ? c[1] == 0 : c[1] <= 0;
  if (!((flags & HLC_SOLVE_ZERO_RHS) && c[0] == 1.0 && usable && c[4] == 1.0)) return 0;
  int32_t i = 0;
  while (i < n && b[i] == 0) i++;
  return i == n;
}

static int lu_substitute(int32_t n, hlc_real *b, hlc_real *c, int basic);

int hlc_dense_solve_cached(int32_t n, int32_t nnz, const int32_t *pos, const hlc_real *vals,
                           hlc_real *b, int flags, hlc_real *c) {
  hlc_real *kept = c + HLC_LU_CACHE_WORK(n, 0); /* the values it was factored from */
  if (zero_rhs_shortcut(n, b, flags, c)) return 0;
  if (!(flags & HLC_SOLVE_CURRENT) &&
      (c[0] != 1.0 || memcmp(kept, vals, sizeof(hlc_real) * (size_t)nnz) != 0)) {
    hlc_real *A = c + LU_HEAD;
    memset(A, 0, sizeof(hlc_real) * (size_t)n * (size_t)n);
    for (int32_t q = 0; q < nnz; q++) A[pos[q]] = vals[q];
    memcpy(kept, vals, sizeof(hlc_real) * (size_t)nnz);
    lu_factor(n, c, (flags & HLC_SOLVE_MIXED) != 0);
  }
  if ((flags & HLC_SOLVE_REGULAR) && c[1] != 0) return HLC_SOLVE_IRREGULAR;
  return lu_substitute(n, b, c, (flags & HLC_SOLVE_BASIC) != 0);
}

/* The substitution with the cached factors (see the cache layout above). */
static int lu_substitute(int32_t n, hlc_real *b, hlc_real *c, int basic) {
  int status = (int)c[1];
  if (status > 0) return status;
  lu_view v = lu_layout(n, c);
  int32_t rank = (int32_t)c[2];
  hlc_real bmax = 0;
  if (status < 0)
    for (int32_t i = 0; i < n; i++)
      if (fabs(b[i]) > bmax) bmax = fabs(b[i]);
  /* forward: the row swaps and eliminations of dense_solve, in its order */
  for (int32_t k = 0; k < rank; k++) {
    int32_t p = (int32_t)v.piv[k];
    if (p != k) {
      hlc_real t = b[k];
      b[k] = b[p];
      b[p] = t;
    }
    hlc_real bk = b[k];
    for (int32_t q = v.lptr[k]; q < v.lptr[k + 1]; q++) b[v.lidx[q]] -= v.lval[q] * bk;
  }
  if (status == 0) {
    for (int32_t k = n - 1; k >= 0; k--) {
      b[k] = u_row(&v, n, k, b, b[k]) * v.LU[(size_t)k * (size_t)n + (size_t)k];
      if (!isfinite(b[k])) return k + 1;
    }
    return 0;
  }
  /* deficient: consistent -> the minimum-norm solution (solve_deficient) */
  hlc_real btol = 1e-9 * (bmax + c[3]);
  for (int32_t i = rank; i < n; i++)
    if (!(fabs(b[i]) <= btol)) return rank + 1;
  hlc_real *z = v.z;
  int rc = 0;
  for (int32_t k = n - 1; k >= 0; k--) {
    if (k >= rank) {
      z[k] = 0.0;
      continue;
    }
    /* after a non-finite z, skipped zeros times it are NaN in dense_solve: full rows */
    hlc_real sum = rc ? u_row_dense(v.LU, n, k, z, b[k]) : u_row(&v, n, k, z, b[k]);
    z[k] = sum * v.LU[(size_t)k * (size_t)n + (size_t)k];
    if (!isfinite(z[k])) rc = k + 1;
  }
  if (!basic) project_out(n, n - rank, v.A, z);
  for (int32_t j = 0; j < n; j++) b[(int32_t)v.perm[j]] = z[j];
  return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* damped Newton                                                                              */
/* ------------------------------------------------------------------------------------------ */

enum { NEWTON_MAX_ITER = 50, NEWTON_MAX_HALVINGS = 30 };
static const hlc_real NEWTON_FTOL = 1e-13; /* |F|_inf at which the residual counts as zero */
static const hlc_real NEWTON_XTOL = 1e-11; /* relative step size that counts as converged */

static hlc_real norm2(int32_t n, const hlc_real *v) {
  hlc_real s = 0;
  for (int32_t i = 0; i < n; i++) s += v[i] * v[i];
  return sqrt(s);
}

static hlc_real norm_inf(int32_t n, const hlc_real *v) {
  hlc_real s = 0;
  for (int32_t i = 0; i < n; i++) {
    hlc_real a = fabs(v[i]);
    if (!(a <= s)) s = a; /* NaN propagates */
  }
  return s;
}

static int all_finite(int32_t n, const hlc_real *v) {
  for (int32_t i = 0; i < n; i++)
    if (!isfinite(v[i])) return 0;
  return 1;
}

static int fail(hlc_eval *e, const char *label, const char *why, int32_t it, hlc_real fnorm) {
  return hlc_set_error(e->d, 1, "nonlinear system %s: %s (iteration %d, max |residual| %g, "
                       "t = %.17g)", label, why, (int)it, fnorm, (double)e->t);
}

/* Forward-difference Jacobian J[i*n + k] = (F(z + h e_k) - F(z))_i / h; r = F(z). */
static int fd_jacobian(hlc_eval *e, int32_t n, const hlc_real *z, const hlc_real *r,
                       hlc_system_fn res, hlc_real *J, hlc_real *zt, hlc_real *rt) {
  const hlc_real srur = sqrt(2.220446049250313e-16);
  memcpy(zt, z, sizeof(hlc_real) * (size_t)n);
  for (int32_t k = 0; k < n; k++) {
    hlc_real h = srur * fmax(fabs(z[k]), 1.0);
    if (z[k] < 0) h = -h;
    zt[k] = z[k] + h;
    h = zt[k] - z[k]; /* the step actually taken */
    int rc = res(e, zt, rt);
    zt[k] = z[k];
    if (rc != 0) return rc;
    for (int32_t i = 0; i < n; i++) J[(size_t)i * (size_t)n + (size_t)k] = (rt[i] - r[i]) / h;
  }
  return 0;
}

int hlc_newton_solve(hlc_eval *e, const char *label, int32_t n, hlc_real *z, hlc_system_fn res,
                     hlc_system_fn jac, hlc_real *work) {
  hlc_real *J = work, *r = J + (size_t)n * (size_t)n, *dz = r + n, *zt = dz + n, *rt = zt + n;
  int rc = res(e, z, r);
  if (rc != 0) return rc;
  if (!all_finite(n, r))
    return fail(e, label, "the residual is not finite at the start value", 0, norm_inf(n, r));
  hlc_real fn = norm2(n, r);
  int at_z = 1; /* the last call of res was at z */
  for (int32_t it = 1; it <= NEWTON_MAX_ITER; it++) {
    if (norm_inf(n, r) <= NEWTON_FTOL) break;
    rc = jac ? jac(e, z, J) : fd_jacobian(e, n, z, r, res, J, zt, rt);
    at_z = 0;
    if (rc != 0) return rc;
    for (int32_t i = 0; i < n; i++) dz[i] = -r[i];
    if (hlc_dense_solve(n, J, dz) != 0)
      return fail(e, label, "the Jacobian is singular", it, norm_inf(n, r));
    hlc_real full_step = 0;
    for (int32_t i = 0; i < n; i++) full_step = fmax(full_step, fabs(dz[i]) / (1.0 + fabs(z[i])));
    /* backtracking: halve the step until |F| decreases enough (Armijo) */
    hlc_real lambda = 1.0, fnt = 0;
    int accepted = 0;
    for (int h = 0; h <= NEWTON_MAX_HALVINGS; h++, lambda *= 0.5) {
      for (int32_t i = 0; i < n; i++) zt[i] = z[i] + lambda * dz[i];
      rc = res(e, zt, rt);
      if (rc < 0) return rc;
      if (rc > 0 || !all_finite(n, rt)) continue; /* domain error: step back */
      fnt = norm2(n, rt);
      if (fnt <= (1.0 - 1e-4 * lambda) * fn || fnt <= NEWTON_FTOL) {
        accepted = 1;
        break;
      }
    }
    if (!accepted) {
      /* no decrease along the Newton direction: at round-off level that is convergence */
      if (full_step <= NEWTON_XTOL) break;
      return fail(e, label, "the damped Newton step does not reduce the residual", it,
                  norm_inf(n, r));
    }
    for (int32_t i = 0; i < n; i++) {
      z[i] = zt[i];
      r[i] = rt[i];
    }
    fn = fnt;
    at_z = 1;
    if (full_step <= NEWTON_XTOL) break; /* the undamped Newton step is negligible */
    if (it == NEWTON_MAX_ITER && norm_inf(n, r) > NEWTON_FTOL)
      return fail(e, label, "no convergence within the iteration limit", it, norm_inf(n, r));
  }
  if (!at_z) {
    rc = res(e, z, r);
    if (rc != 0) return rc;
  }
  e->d->message[0] = '\0';
  return 0;
}
