/*
 * hlc_sun_compat.h -- the few SUNDIALS 6.x / 7.x differences, in one place.
 *
 * Runtime code uses only the names that exist in both (sunrealtype, sunindextype,
 * sunbooleantype, SUN_RCONST, SUN_UNIT_ROUNDOFF, CVode*, SUNDenseMatrix, SUNBandMatrix, SUNSparseMatrix,
 * SUNLinSol_Dense/Band/KLU) plus the macros below. Only the runtime includes this header; generated
 * model code sees hlc_rt.h alone.
 *
 *   HLC_SUN_CONTEXT_CREATE(pctx)   SUNContext_Create with the right "no communicator" argument
 *   HLC_SUN_ERRH_DECL(name)        defines an error handler `name` that forwards messages to
 *                                  hlc_sun_error_message(user, text) (defined by the runtime)
 *   HLC_SUN_ERRH_INSTALL(ctx, mem, name, user)   installs it (CVODE memory `mem` on 6.x)
 *
 * Build flags: -DHLC_USE_CVODES=1 when only CVODES is available (sundials4py wheel: same calls
 * through cvodes/cvodes.h); -DHLC_HAVE_KLU=1 when sunlinsol_klu is available (needs
 * -I/usr/include/suitesparse because sunlinsol_klu.h includes <klu.h>).
 */
#ifndef HLC_SUN_COMPAT_H
#define HLC_SUN_COMPAT_H

#include <sundials/sundials_config.h>
#include <sundials/sundials_types.h>
#include <sundials/sundials_context.h>

#ifdef HLC_USE_CVODES
#include <cvodes/cvodes.h>
#else
#include <cvode/cvode.h>
#endif
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#ifdef HLC_HAVE_KLU
#include <sunlinsol/sunlinsol_klu.h>
#endif

#if !defined(SUNDIALS_VERSION_MAJOR) || SUNDIALS_VERSION_MAJOR < 6
#error "hlc needs SUNDIALS 6.0 or newer"
#endif

#if defined(SUNDIALS_SINGLE_PRECISION) || defined(SUNDIALS_EXTENDED_PRECISION)
#error "hlc needs SUNDIALS built in double precision"
#endif

/* Receives every SUNDIALS error/warning text; `user` is what HLC_SUN_ERRH_INSTALL got. */
void hlc_sun_error_message(void *user, const char *text);

#if SUNDIALS_VERSION_MAJOR >= 7
#define HLC_SUN_CONTEXT_CREATE(pctx) SUNContext_Create(SUN_COMM_NULL, (pctx))
#define HLC_SUN_ERRH_DECL(name)                                                              \
  static void name(int line, const char *func, const char *file, const char *msg,            \
                   SUNErrCode code, void *user, SUNContext ctx) {                            \
    (void)line; (void)file; (void)ctx; (void)code;                                           \
    char buf_[1024];                                                                         \
    snprintf(buf_, sizeof buf_, "%s: %s", func ? func : "SUNDIALS", msg ? msg : "");         \
    hlc_sun_error_message(user, buf_);                                                       \
  }
#define HLC_SUN_ERRH_INSTALL(ctx, mem, name, user)                                           \
  do { (void)(mem); SUNContext_ClearErrHandlers(ctx);                                        \
       SUNContext_PushErrHandler((ctx), name, (user)); } while (0)
#else
#define HLC_SUN_CONTEXT_CREATE(pctx) SUNContext_Create(NULL, (pctx))
#define HLC_SUN_ERRH_DECL(name)                                                              \
  static void name(int code, const char *module, const char *func, char *msg, void *user) {  \
    (void)code;                                                                              \
    char buf_[1024];                                                                         \
    snprintf(buf_, sizeof buf_, "%s %s: %s", module ? module : "SUNDIALS", func ? func : "", \
             msg ? msg : "");                                                                \
    hlc_sun_error_message(user, buf_);                                                       \
  }
#define HLC_SUN_ERRH_INSTALL(ctx, mem, name, user)                                           \
  do { (void)(ctx); CVodeSetErrHandlerFn((mem), name, (user)); } while (0)
#endif

#endif /* HLC_SUN_COMPAT_H */
