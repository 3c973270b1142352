/* The model interface of model.h on top of the CasADi-generated code (model_casadi.c). */
#include "model.h"
#include "model_casadi.h"

static int call(int (*fn)(const double **, double **, long long int *, double *, int), ModelWork *work)
{
    return fn(work->arg, work->res, work->iw, work->w, 0);
}

int model_derivatives(ModelWork *work, const double *x, const double *u, const double *p, double *xdot)
{
    work->arg[0] = x;
    work->arg[1] = u;
    work->arg[2] = p;
    work->res[0] = xdot;
    return call(casadi_model_f, work);
}

int model_outputs(ModelWork *work, const double *x, const double *u, const double *p, double *y)
{
    work->arg[0] = x;
    work->arg[1] = u;
    work->arg[2] = p;
    work->res[0] = y;
    return call(casadi_model_h, work);
}

int model_rk4_step(ModelWork *work, const double *x, const double *u, const double *p, double h,
                   double *x_next)
{
    work->arg[0] = x;
    work->arg[1] = u;
    work->arg[2] = p;
    work->arg[3] = &h;
    work->res[0] = x_next;
    return call(casadi_model_step, work);
}

int model_jacobian(ModelWork *work, const double *x, const double *u, const double *p, double *jac)
{
    work->arg[0] = x;
    work->arg[1] = u;
    work->arg[2] = p;
    work->res[0] = jac;
    return call(casadi_model_jac, work);
}
