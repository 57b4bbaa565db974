/*
 * linsol_band.h -- the banded direct linear solver on a bandwidth-reducing permutation of the
 * states (linsol_band.c), for solver_cvode.c.
 */
#ifndef HLC_LINSOL_BAND_H
#define HLC_LINSOL_BAND_H

#include "hlc_rt.h"
#include "hlc_sun_compat.h"

/* Reverse Cuthill-McKee order of the symmetrized CSC pattern (n x n), or the identity if the
 * model's own order is no wider: perm[k] = the state at position k, pinv[i] = the position of
 * state i; *ml and *mu receive the lower and upper bandwidth of the permuted pattern. Returns
 * 0, or -1 when out of memory. */
int hlc_rcm_order(int32_t n, const int32_t *colptr, const int32_t *rowind, int32_t *perm,
                  int32_t *pinv, int32_t *ml, int32_t *mu);

/* A direct linear solver for CVODE working on the n x n band matrix A = P M P^T (a
 * SUNBandMatrix with the bandwidths ml, mu of hlc_rcm_order, filled by the caller's Jacobian
 * function through pinv): it factors A (a twisted band LU with the diagonal pivots while the
 * factors' growth is bounded, else partial pivoting) and solves M x = b as A (P x) = P b.
 * `perm` must outlive it. NULL when out of memory. */
SUNLinearSolver hlc_band_solver(sunindextype n, sunindextype ml, sunindextype mu,
                                const int32_t *perm, SUNContext ctx);

/* The factorizations of a band solver so far, and how many of them needed row exchanges
 * (partial pivoting: the diagonal pivots would have let the factors grow). */
void hlc_band_counts(SUNLinearSolver S, long *factorizations, long *exchanges);

#endif /* HLC_LINSOL_BAND_H */
