/*
 * vector_ops.h -- faster serial N_Vector operations for CVODE (vector_ops.c).
 */
#ifndef HLC_VECTOR_OPS_H
#define HLC_VECTOR_OPS_H

#include "hlc_sun_compat.h"

/* Replace the operations of the serial vector `v` (before CVODE clones it): its clones defer
 * their elementwise operations (vector_ops.c). */
void hlc_install_vector_ops(N_Vector v);

/* Run the deferred operations: before reading CVODE's vectors' data directly (every callback
 * does first) and after every CVODE call, so that nothing stays queued outside CVODE. */
void hlc_vectors_sync(void);

#endif /* HLC_VECTOR_OPS_H */
