#include "solver.h"

#include "sunfast.h"

#include <cvodes/cvodes.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

struct solver {
    struct solver_problem p;
    SUNContext ctx;
    N_Vector y, q, atol;
    SUNMatrix A;
    SUNLinearSolver LS;
    void *mem;
    struct solver_stats done;           /* counters of the integrations before the last restart */
    double tstop;                       /* the stop time set, NAN before the first step */
    int at_event;                       /* the last step returned an event, at event_t */
    double event_t, *event_y, *event_q; /* the state and quadratures there */
    char msg[256];                      /* the last message of CVODE's error handler */
};

static int cv_rhs(realtype t, N_Vector y, N_Vector ydot, void *ud)
{
    struct solver *s = ud;
    return s->p.rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), s->p.user);
}

static int cv_jac(realtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1,
                  N_Vector t2, N_Vector t3)
{
    (void)fy, (void)t1, (void)t2, (void)t3;
    struct solver *s = ud;
    /* A dense SUNMatrix stores its columns one after the other: column-major. */
    return s->p.jac(t, N_VGetArrayPointer(y), SUNDenseMatrix_Data(J), s->p.user);
}

static int cv_quad(realtype t, N_Vector y, N_Vector qdot, void *ud)
{
    struct solver *s = ud;
    return s->p.quad(t, N_VGetArrayPointer(y), N_VGetArrayPointer(qdot), s->p.user);
}

static int cv_roots(realtype t, N_Vector y, realtype *g, void *ud)
{
    struct solver *s = ud;
    return s->p.roots(t, N_VGetArrayPointer(y), g, s->p.user);
}

/* CVODE reports through this instead of printing: the message is kept for the caller. */
static void cv_error(int code, const char *module, const char *function, char *msg, void *ud)
{
    (void)code;
    struct solver *s = ud;
    snprintf(s->msg, sizeof s->msg, "%s/%s: %s", module, function, msg);
}

static int fail(struct solver *s, const char *call, int flag, char *err, size_t errlen)
{
    char *name = CVodeGetReturnFlagName(flag);
    snprintf(err, errlen, "%s failed (%s)%s%s", call, name ? name : "?", s->msg[0] ? ": " : "",
             s->msg);
    free(name);
    return -1;
}

#define CHECK(call)                                                                                \
    do {                                                                                           \
        int flag_ = (call);                                                                        \
        if (flag_ < 0) {                                                                           \
            fail(s, #call, flag_, err, errlen);                                                    \
            goto fail;                                                                             \
        }                                                                                          \
    } while (0)

int solver_open(struct solver **out, const struct solver_problem *p,
                const struct solver_settings *set, double t0, const double *y0, const double *q0,
                char *err, size_t errlen)
{
    *out = NULL;
    struct solver *s = calloc(1, sizeof *s);
    if (!s) {
        snprintf(err, errlen, "out of memory for the solver");
        return -1;
    }
    s->p = *p;
    s->tstop = NAN;
    s->event_y = calloc((size_t)p->n + (size_t)p->nq, sizeof *s->event_y);
    if (!s->event_y) {
        snprintf(err, errlen, "out of memory for %d states", p->n);
        goto fail;
    }
    s->event_q = s->event_y + p->n;
    /* Setup order of cvRoberts_dns.c: context, vectors, CVodeCreate, CVodeInit, tolerances,
     * CVodeRootInit, matrix, linear solver; then this program's extras. */
    if (SUNContext_Create(NULL, &s->ctx) < 0) {
        snprintf(err, errlen, "SUNContext_Create failed");
        goto fail;
    }
    s->y = N_VNew_Serial(p->n, s->ctx);
    s->atol = N_VNew_Serial(p->n, s->ctx);
    if (!s->y || !s->atol) {
        snprintf(err, errlen, "out of memory for %d states", p->n);
        goto fail;
    }
    /* CVODE clones its work vectors from y: they inherit these kernels. */
    sunfast_vector(s->y);
    sunfast_vector(s->atol);
    memcpy(N_VGetArrayPointer(s->y), y0, (size_t)p->n * sizeof *y0);
    memcpy(N_VGetArrayPointer(s->atol), set->atol, (size_t)p->n * sizeof *set->atol);
    s->mem = CVodeCreate(CV_BDF, s->ctx);
    if (!s->mem) {
        snprintf(err, errlen, "CVodeCreate failed");
        goto fail;
    }
    CHECK(CVodeSetErrHandlerFn(s->mem, cv_error, s));
    CHECK(CVodeSetUserData(s->mem, s));
    CHECK(CVodeInit(s->mem, cv_rhs, t0, s->y));
    CHECK(CVodeSVtolerances(s->mem, set->rtol, s->atol));
    if (p->nroot > 0) {
        CHECK(CVodeRootInit(s->mem, p->nroot, cv_roots));
        CHECK(CVodeSetNoInactiveRootWarn(s->mem));
    }
    s->A = SUNDenseMatrix(p->n, p->n, s->ctx);
    if (!s->A) {
        snprintf(err, errlen, "SUNDenseMatrix failed");
        goto fail;
    }
    s->LS = SUNLinSol_Dense(s->y, s->A, s->ctx);
    if (!s->LS) {
        snprintf(err, errlen, "SUNLinSol_Dense failed");
        goto fail;
    }
    sunfast_dense(s->A, s->LS);
    CHECK(CVodeSetLinearSolver(s->mem, s->LS, s->A));
    if (p->jac) CHECK(CVodeSetJacFn(s->mem, cv_jac));
    if (set->max_step > 0.0) CHECK(CVodeSetMaxStep(s->mem, set->max_step));
    if (set->max_steps > 0) CHECK(CVodeSetMaxNumSteps(s->mem, set->max_steps));
    if (set->max_order > 0) CHECK(CVodeSetMaxOrd(s->mem, set->max_order));
    if (set->nonlin_conv > 0.0) CHECK(CVodeSetNonlinConvCoef(s->mem, set->nonlin_conv));
    if (p->nq > 0) {
        s->q = N_VNew_Serial(p->nq, s->ctx);
        if (!s->q) {
            snprintf(err, errlen, "out of memory for %d quadratures", p->nq);
            goto fail;
        }
        sunfast_vector(s->q);
        memcpy(N_VGetArrayPointer(s->q), q0, (size_t)p->nq * sizeof *q0);
        CHECK(CVodeQuadInit(s->mem, cv_quad, s->q));
        CHECK(CVodeSetQuadErrCon(s->mem, SUNFALSE));
    }
    *out = s;
    return 0;
fail:
    solver_close(s);
    return -1;
}

/* The state at the solver's current time into y, and the quadratures into q when asked. */
static int copy_out(struct solver *s, double *y, double *q, char *err, size_t errlen)
{
    memcpy(y, N_VGetArrayPointer(s->y), (size_t)s->p.n * sizeof *y);
    if (q && s->p.nq > 0) {
        realtype tq;
        int f = CVodeGetQuad(s->mem, &tq, s->q);
        if (f < 0) return fail(s, "CVodeGetQuad", f, err, errlen);
        memcpy(q, N_VGetArrayPointer(s->q), (size_t)s->p.nq * sizeof *q);
    }
    return 0;
}

int solver_step(struct solver *s, double tstop, double *t, double *y, double *q, int *roots,
                char *err, size_t errlen)
{
    realtype tret = 0.0;
    s->msg[0] = '\0';
    if (s->tstop != tstop) {
        int f = CVodeSetStopTime(s->mem, tstop);
        if (f < 0) {
            fail(s, "CVodeSetStopTime", f, err, errlen);
            return SOLVER_FAILED;
        }
        s->tstop = tstop;
    }
    int flag = CVode(s->mem, tstop, s->y, &tret, CV_ONE_STEP);
    if (flag == CV_ILL_INPUT && s->at_event) {
        /* Resuming the search after an event, CVODE refuses an event function that is exactly
         * zero at the event and still zero just after it ("root found at and very near t"):
         * a function flat at zero there, or a difference of two states that cancels. At a
         * restart CVODE sets such a function aside until it leaves zero instead: restart at
         * the event (nothing after it has been handed out) and take the step again. */
        if (solver_restart(s, s->event_t, s->event_y, s->event_q, err, errlen))
            return SOLVER_FAILED;
        s->msg[0] = '\0';
        int f = CVodeSetStopTime(s->mem, tstop);
        if (f < 0) {
            fail(s, "CVodeSetStopTime", f, err, errlen);
            return SOLVER_FAILED;
        }
        s->tstop = tstop;
        flag = CVode(s->mem, tstop, s->y, &tret, CV_ONE_STEP);
    }
    s->at_event = 0;
    if (flag < 0) {
        fail(s, "CVode", flag, err, errlen);
        return SOLVER_FAILED;
    }
    *t = tret;
    /* The quadratures are read only at events: between them the caller interpolates. */
    if (copy_out(s, y, flag == CV_ROOT_RETURN ? q : NULL, err, errlen)) return SOLVER_FAILED;
    if (flag == CV_ROOT_RETURN) {
        int f = CVodeGetRootInfo(s->mem, roots);
        if (f < 0) {
            fail(s, "CVodeGetRootInfo", f, err, errlen);
            return SOLVER_FAILED;
        }
        /* kept for a restart at the event, should CVODE refuse to resume the search there */
        s->at_event = 1;
        s->event_t = tret;
        memcpy(s->event_y, y, (size_t)s->p.n * sizeof *y);
        if (s->p.nq > 0 && q) memcpy(s->event_q, q, (size_t)s->p.nq * sizeof *q);
        return SOLVER_EVENT;
    }
    return SOLVER_REACHED;
}

int solver_interpolate(struct solver *s, double t, double *y, double *q, char *err, size_t errlen)
{
    int f = CVodeGetDky(s->mem, t, 0, s->y);
    if (f < 0) return fail(s, "CVodeGetDky", f, err, errlen);
    memcpy(y, N_VGetArrayPointer(s->y), (size_t)s->p.n * sizeof *y);
    if (s->p.nq > 0 && q) {
        f = CVodeGetQuadDky(s->mem, t, 0, s->q);
        if (f < 0) return fail(s, "CVodeGetQuadDky", f, err, errlen);
        memcpy(q, N_VGetArrayPointer(s->q), (size_t)s->p.nq * sizeof *q);
    }
    return 0;
}

/* Adds CVODE's counters since the last (re)initialisation into *st. */
static void add_counters(const struct solver *s, struct solver_stats *st)
{
    long v = 0;
    if (CVodeGetNumSteps(s->mem, &v) == CV_SUCCESS) st->steps += v;
    if (CVodeGetNumRhsEvals(s->mem, &v) == CV_SUCCESS) st->rhs_evals += v;
    if (CVodeGetNumJacEvals(s->mem, &v) == CV_SUCCESS) st->jac_evals += v;
    if (CVodeGetNumGEvals(s->mem, &v) == CV_SUCCESS) st->root_evals += v;
    if (CVodeGetNumErrTestFails(s->mem, &v) == CV_SUCCESS) st->error_test_fails += v;
    if (CVodeGetNumNonlinSolvConvFails(s->mem, &v) == CV_SUCCESS) st->nonlin_fails += v;
}

int solver_restart(struct solver *s, double t, const double *y, const double *q, char *err,
                   size_t errlen)
{
    /* CVodeReInit zeroes CVODE's counters: keep them first. */
    add_counters(s, &s->done);
    memcpy(N_VGetArrayPointer(s->y), y, (size_t)s->p.n * sizeof *y);
    int flag = CVodeReInit(s->mem, t, s->y);
    if (flag < 0) return fail(s, "CVodeReInit", flag, err, errlen);
    if (s->p.nq > 0) {
        memcpy(N_VGetArrayPointer(s->q), q, (size_t)s->p.nq * sizeof *q);
        flag = CVodeQuadReInit(s->mem, s->q);
        if (flag < 0) return fail(s, "CVodeQuadReInit", flag, err, errlen);
    }
    s->done.restarts++;
    s->tstop = NAN;  /* set it again: CVODE may have dropped it */
    s->at_event = 0; /* a restart starts the search afresh */
    return 0;
}

void solver_add_stats(const struct solver *s, struct solver_stats *st)
{
    add_counters(s, st);
    st->steps += s->done.steps;
    st->rhs_evals += s->done.rhs_evals;
    st->jac_evals += s->done.jac_evals;
    st->root_evals += s->done.root_evals;
    st->error_test_fails += s->done.error_test_fails;
    st->nonlin_fails += s->done.nonlin_fails;
    st->restarts += s->done.restarts;
}

void solver_close(struct solver *s)
{
    if (!s) return;
    /* Teardown in reverse order of setup. */
    if (s->mem) CVodeFree(&s->mem);
    if (s->LS) SUNLinSolFree(s->LS);
    if (s->A) SUNMatDestroy(s->A);
    if (s->q) N_VDestroy(s->q);
    if (s->atol) N_VDestroy(s->atol);
    if (s->y) N_VDestroy(s->y);
    if (s->ctx) SUNContext_Free(&s->ctx);
    free(s->event_y);
    free(s);
}
