/*
 * mirror.h -- exact mirror symmetry of a simulation (mirror.c), for solver_cvode.c.
 *
 * A model's descriptor may propose a mirror of its states (hlc_model.state_mirror: an aircraft's
 * left and right wings). With mirror-symmetric parameters and start values the exact trajectory
 * is symmetric, and so are the model's right-hand side and Jacobian, bit for bit; a sparse LU is
 * not, so without help the two halves drift apart in the last bits, and every switching element
 * then crosses zero twice, a few ulp apart: twice the events. The solver therefore averages each
 * linear solution with its mirror image, but only when that is exact arithmetic on the problem:
 * the iteration matrix M = I - gamma J is equivariant (J's values checked at every Jacobian
 * evaluation) and the right-hand side b is symmetric; then M^-1 b is symmetric, and the average
 * of the computed solution and its mirror is at least as close to it in any symmetric norm.
 * "Equivariant" allows rounding: the Jacobian's tangent code sums some terms of mirrored entries
 * in another order (1 ulp apart in the aircraft), while its right-hand side is exact. With
 * entries that close, the average is the solve with (M^-1 + (P M P)^-1) / 2, an iteration
 * matrix as good as M for Newton's method (which works with stale Jacobians all the time); a
 * b that is not exactly symmetric is never touched, so a model whose flow does not keep the
 * symmetric states symmetric (asymmetric parameters, a fault on one wing) is solved as usual.
 * While the Jacobian is symmetric, the solver factors only the quotient (below): M on the
 * symmetric vectors, one unknown per pair, about half the work; a solve with a symmetric b
 * needs nothing else, an asymmetric one gets the full factors (and the setups after it factor
 * the full matrix until a symmetric b comes back).
 */
#ifndef HLC_MIRROR_H
#define HLC_MIRROR_H

#include "hlc_rt.h"

/* Mirrored Jacobian entries closer than this (relative) count as equal: rounding, not physics */
#define HLC_MIRROR_JAC_RTOL 1e-12

typedef struct hlc_mirror {
  int32_t n, nnz;
  const int32_t *twin;  /* the model's state_mirror */
  int32_t *twin_pos;    /* twin_pos[q]: the position of entry q's mirror in the CSC pattern */
  int jac_symmetric;    /* the last Jacobian's values are equivariant */
  long projected;       /* solves averaged with their mirror, or solved on the quotient */
  /* The quotient: M restricted to symmetric vectors, one unknown per representative (the
   * states i with twin[i] >= i): Ms[a][b] = M[a][b] + M[a][twin b] (twin b != b). For a
   * symmetric b, M x = b has the symmetric solution x[i] = xs[slot[i]] with Ms xs = b[rep]. */
  int32_t ns, qnnz;
  int32_t *rep;         /* [ns] the representatives, increasing */
  int32_t *slot;        /* [n] the index in rep of each state or its twin */
  int32_t *qcolptr, *qrowind; /* the quotient's CSC pattern (rows increasing, full diagonal) */
  int32_t *qsrc;        /* [2 qnnz]: the full pattern's entries summed into each (-1: none) */
} hlc_mirror;

/* Set up the mirror on the CSC pattern in use. Returns 1 when usable, 0 when there is none or
 * it does not map the pattern onto itself, -1 when out of memory. */
int hlc_mirror_init(hlc_mirror *mi, const int32_t *twin, int32_t n, const int32_t *colptr,
                    const int32_t *rowind, int32_t nnz);
void hlc_mirror_free(hlc_mirror *mi);
/* After every Jacobian evaluation: are its values (CSC, on the pattern) equivariant? */
void hlc_mirror_check_jacobian(hlc_mirror *mi, const hlc_real *val);
/* Is b[twin[i]] == b[i] for every state? */
int hlc_mirror_symmetric(const hlc_mirror *mi, const hlc_real *b);
/* x[i], x[twin[i]] = their mean (the caller checked that this is exact arithmetic). */
void hlc_mirror_project(hlc_mirror *mi, hlc_real *x);
/* The quotient's values from the full matrix's (both CSC on their patterns). */
void hlc_mirror_quotient(const hlc_mirror *mi, const hlc_real *full, hlc_real *q);
/* bs = b at the representatives; x = the symmetric vector of xs. */
void hlc_mirror_restrict(const hlc_mirror *mi, const hlc_real *b, hlc_real *bs);
void hlc_mirror_expand(hlc_mirror *mi, const hlc_real *xs, hlc_real *x);

#endif /* HLC_MIRROR_H */
