/* solver: a thin, checked wrapper around SUNDIALS CVODES for the drop models.
 *
 * A model gives its right-hand side, optionally its dense Jacobian, its quadratures (integrals
 * of power: the energies, integrated alongside but kept out of the error test) and its event
 * functions. The solver takes one step at a time (outputs are interpolated inside the step)
 * or stops at an event (CV_ROOT_RETURN), and restarts the integration where the model's right-hand
 * side jumps (CVodeReInit). The callbacks return 0, >0 for a recoverable failure, <0 for a fatal
 * one, as CVODE expects. */
#ifndef DROPTEST_SOLVER_H
#define DROPTEST_SOLVER_H

#include <stddef.h>

struct solver_problem {
    int n;     /* states */
    int nq;    /* quadratures */
    int nroot; /* event functions */
    void *user;
    int (*rhs)(double t, const double *y, double *ydot, void *user);
    /* Dense Jacobian d ydot / d y, column-major n x n; NULL: difference quotients. */
    int (*jac)(double t, const double *y, double *jac, void *user);
    int (*quad)(double t, const double *y, double *qdot, void *user);
    int (*roots)(double t, const double *y, double *g, void *user);
};

struct solver_settings {
    double rtol;
    const double *atol; /* n absolute tolerances */
    double max_step;    /* s; 0: no limit */
    long max_steps;     /* steps between two outputs */
    int max_order;      /* BDF order limit, 1-5; 0: CVODE's 5 */
    double nonlin_conv; /* Newton convergence coefficient; 0: CVODE's 0.1 */
};

struct solver_stats {
    long steps, rhs_evals, jac_evals, root_evals, restarts, error_test_fails, nonlin_fails;
};

enum { SOLVER_REACHED = 0, SOLVER_EVENT = 1, SOLVER_FAILED = -1 };

struct solver;

/* Creates a solver at t0 with states y0 and quadratures q0 (may be NULL when nq is 0).
 * Returns 0 and *out, or -1 with the reason in err; *out is then NULL. */
int solver_open(struct solver **out, const struct solver_problem *p,
                const struct solver_settings *set, double t0, const double *y0, const double *q0,
                char *err, size_t errlen);

/* Takes one internal step towards tstop (never past it). Returns SOLVER_REACHED with *t the
 * end of the step, SOLVER_EVENT with *t at an event inside it and roots[i] = +1/-1 for each
 * event function that crossed zero rising/falling (0 for the others), or SOLVER_FAILED with
 * CVODE's reason in err. y receives the state at *t, and q the quadratures at an event only
 * (between events, read them with solver_interpolate). An event function exactly zero at the
 * last event and just after it, which CVODE refuses when it resumes the search, is set aside
 * by a restart at that event (counted in restarts) until it leaves zero. */
int solver_step(struct solver *s, double tstop, double *t, double *y, double *q, int *roots,
                char *err, size_t errlen);

/* The state at t inside the last step (dense output of the BDF polynomial), into y and q (q
 * NULL: no quadratures). Returns 0, or -1 with the reason in err. */
int solver_interpolate(struct solver *s, double t, double *y, double *q, char *err, size_t errlen);

/* Restarts the integration at (t, y, q): the history is dropped, as it must be where the
 * right-hand side jumps. Returns 0, or -1 with the reason in err. */
int solver_restart(struct solver *s, double t, const double *y, const double *q, char *err,
                   size_t errlen);

/* Adds this solver's counters into *st. */
void solver_add_stats(const struct solver *s, struct solver_stats *st);

/* Frees everything; s may be NULL. */
void solver_close(struct solver *s);

#endif
