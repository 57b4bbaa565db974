/*
 * vector_ops.h -- faster serial N_Vector operations for CVODE (vector_ops.c).
 */
#ifndef HLC_VECTOR_OPS_H
#define HLC_VECTOR_OPS_H

#include "hlc_sun_compat.h"

/* Replace some operations of the serial vector `v` (before CVODE clones it). */
void hlc_install_vector_ops(N_Vector v);

#endif /* HLC_VECTOR_OPS_H */
