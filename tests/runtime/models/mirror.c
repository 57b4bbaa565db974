/*
 * Mirror symmetry (runtime/src/mirror.c): a line of M = 2 * HALF masses between two walls,
 *   m v_i' = k (s_{i-1} - 2 s_i + s_{i+1}) + c (v_{i-1} - 2 v_i + v_{i+1}) + (i == 0) F,
 * with the wall springs kL (left) and kR (right) instead of k at the ends (s_{-1} = s_M = 0).
 * With kL == kR and F == 0 it is symmetric under reversing the line (mass i <-> mass M-1-i):
 * the descriptor proposes that mirror with -DMIRROR (else state_mirror = NULL). kL != kR
 * breaks the Jacobian's symmetry, F != 0 only the right-hand side's. Start: the two middle
 * masses displaced by 1 (a symmetric state). State order s_1, v_1, s_2, ...; sparse CSC
 * Jacobian with the full diagonal. -DBAD_MIRROR: a state_mirror that is not an involution (the
 * descriptor must be rejected).
 */
#include "hlc_rt.h"
#include <stdio.h>

#define HALF 20
#define M (2 * HALF)
#define NS (2 * M)

enum { P_K, P_C, P_KL, P_KR, P_F, P_MASS, NP };

static hlc_var_info states[NS];
static char names[NS][32];
static const hlc_var_info params[] = {
  {"k", "spring constant between masses", "N/m", HLC_TYPE_REAL, 0},
  {"c", "damping constant", "N.s/m", HLC_TYPE_REAL, 0},
  {"kL", "left wall spring", "N/m", HLC_TYPE_REAL, 0},
  {"kR", "right wall spring", "N/m", HLC_TYPE_REAL, 0},
  {"F", "constant force on the first mass", "N", HLC_TYPE_REAL, 0},
  {"m", "mass", "kg", HLC_TYPE_REAL, 0},
};
static const hlc_real param_defaults[] = {1e3, 1, 1e3, 1e3, 0, 1};
static int32_t colptr[NS + 1];
static int32_t rowind[NS * 4];
static int32_t mirror[NS];

static int initialize(hlc_data *d) {
  for (int i = 0; i < NS; i++) d->x[i] = 0;
  d->x[2 * (HALF - 1)] = d->x[2 * HALF] = 1.0;
  return 0;
}

/* spring constant between mass i-1 and mass i (i = 0: left wall, i = M: right wall) */
static hlc_real spring(const hlc_data *d, int i) {
  return i == 0 ? d->p[P_KL] : i == M ? d->p[P_KR] : d->p[P_K];
}

#define S(i) ((i) >= 0 && (i) < M ? x[2 * (i)] : 0.0)
#define V(i) ((i) >= 0 && (i) < M ? x[2 * (i) + 1] : 0.0)

static int rhs(hlc_data *d, hlc_real t, const hlc_real *x, hlc_real *xdot) {
  (void)t;
  hlc_real c = d->p[P_C], m = d->p[P_MASS];
  for (int i = 0; i < M; i++) {
    hlc_real left = spring(d, i) * (S(i - 1) - S(i)) + c * (V(i - 1) - V(i));
    hlc_real right = spring(d, i + 1) * (S(i + 1) - S(i)) + c * (V(i + 1) - V(i));
    xdot[2 * i] = V(i);
    xdot[2 * i + 1] = (left + right + (i == 0 ? d->p[P_F] : 0.0)) / m;
  }
  return 0;
}

/* pattern order per column j: v_{j-1}, s_j, v_j, v_{j+1} (the rows that exist) */
static int jacobian(hlc_data *d, hlc_real t, const hlc_real *x, const hlc_real *xdot,
                    hlc_real *jac) {
  (void)t; (void)x; (void)xdot;
  hlc_real c = d->p[P_C], m = d->p[P_MASS];
  int q = 0;
  for (int j = 0; j < M; j++) {
    hlc_real kl = spring(d, j), kr = spring(d, j + 1);
    /* column s_j */
    if (j > 0) jac[q++] = kl / m;
    jac[q++] = 0.0;
    jac[q++] = -(kl + kr) / m;
    if (j + 1 < M) jac[q++] = kr / m;
    /* column v_j */
    if (j > 0) jac[q++] = c / m;
    jac[q++] = 1.0;
    jac[q++] = -2 * c / m;
    if (j + 1 < M) jac[q++] = c / m;
  }
  return 0;
}

static hlc_model model = {
  .abi = HLC_RT_ABI,
  .name = "Tests.Mirror",
  .n_states = NS, .n_params = NP,
  .states = states, .params = params, .param_defaults = param_defaults,
  .experiment = {0.0, 1.0, 0.01, 1e-8},
  .linear_solver = HLC_LS_SPARSE,
  .jac_colptr = colptr, .jac_rowind = rowind,
#ifdef MIRROR
  .state_mirror = mirror,
#endif
  .initialize = initialize, .rhs = rhs, .jacobian = jacobian,
};

const hlc_model *hlc_model_entry(void) {
  if (model.jac_nnz) return &model;
  int q = 0;
  for (int j = 0; j < M; j++) {
    snprintf(names[2 * j], sizeof names[0], "mass[%d].s", j + 1);
    snprintf(names[2 * j + 1], sizeof names[0], "mass[%d].v", j + 1);
    states[2 * j] = (hlc_var_info){names[2 * j], NULL, "m", HLC_TYPE_REAL, 0};
    states[2 * j + 1] = (hlc_var_info){names[2 * j + 1], NULL, "m/s", HLC_TYPE_REAL, 0};
    mirror[2 * j] = 2 * (M - 1 - j);
    mirror[2 * j + 1] = 2 * (M - 1 - j) + 1;
#ifdef BAD_MIRROR
    if (j == 1) mirror[2 * j] = 0; /* s_2 -> s_1, but s_1 -> s_40: not an involution */
#endif
    for (int col = 2 * j; col <= 2 * j + 1; col++) {
      colptr[col] = q;
      if (j > 0) rowind[q++] = 2 * (j - 1) + 1;
      rowind[q++] = 2 * j;
      rowind[q++] = 2 * j + 1;
      if (j + 1 < M) rowind[q++] = 2 * (j + 1) + 1;
    }
  }
  colptr[NS] = q;
  model.jac_nnz = q;
  return &model;
}
