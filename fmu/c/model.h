/*
 * The tiny model interface the FMI layer is written against.
 *
 * The FMI layer (instance.c, fmi2Functions.c, fmi3Functions.c) knows nothing
 * about the vehicle: it sees NX continuous states, NU inputs, NY outputs and
 * NP parameters, the four functions below, and the tables of model_config.h
 * (sizes, value-reference layout, start values, names, ranges), which are
 * generated at export time from the model's names, units and parameter set.
 * The functions are thin wrappers around the C code that CasADi generates from
 * the symbolic model, so the equations exist only in that generated code.
 */
#ifndef HTAUV_MODEL_H
#define HTAUV_MODEL_H

#include "model_config.h"

/* Work arrays of the CasADi-generated functions (sizes from model_config.h). */
typedef struct {
    const double *arg[MODEL_SZ_ARG];
    double *res[MODEL_SZ_RES];
    long long int iw[MODEL_SZ_IW];
    double w[MODEL_SZ_W];
} ModelWork;

/* xdot = f(x, u, p); shapes (NX), (NU), (NP) -> (NX). Returns 0 on success. */
int model_derivatives(ModelWork *work, const double *x, const double *u, const double *p, double *xdot);

/* y = h(x, u, p), all NY outputs in the model's order. Returns 0 on success. */
int model_outputs(ModelWork *work, const double *x, const double *u, const double *p, double *y);

/* One Runge-Kutta (RK4) step of h seconds with u held: x_next (NX). Returns 0 on success. */
int model_rk4_step(ModelWork *work, const double *x, const double *u, const double *p, double h,
                   double *x_next);

/* Dense Jacobian d(f, h)/d(x, u), (NX + NY) x (NX + NU), column-major. Returns 0 on success. */
int model_jacobian(ModelWork *work, const double *x, const double *u, const double *p, double *jac);

#endif /* HTAUV_MODEL_H */
