/*
** sim.h -- integrates a compiled bond graph with SUNDIALS CVODE (BDF, dense
** direct linear solver), locating the laws' root functions and restarting the
** integrator at each event and at each schedule breakpoint, and delivering the
** state on a uniform output grid by interpolation (one-step mode + CVodeGetDky,
** so output costs no extra steps).
*/
#ifndef SL_SIM_H
#define SL_SIM_H

#include "bg.h"

typedef struct sim_opts {
    double t0, t_end;      /* s */
    double dt_out;         /* output grid step, s */
    double rtol, atol;     /* CVODE tolerances (atol used when atol_vec is NULL) */
    const double *atol_vec;/* per-state absolute tolerances, or NULL */
    double max_step;       /* 0 = no limit */
    long max_steps;        /* total step budget over the run (sim.max_steps) */
    int max_order;         /* BDF order limit (0 = 2) */
    const double *breaks;  /* schedule discontinuities (sorted), may be NULL */
    int nbreaks;
    int nquad;             /* quadratures: trapezoidal rule between the step ends (sim.c) */
    void (*quad)(void *ctx, bg_prog *p, double t, const double *x, double *qdot);
    void *quad_ctx;
    int quad_every_point;  /* interpolate them at every output point (CVODES integrates them) */
    /* optional, instead of the out callback of sim_run: the output points in
    ** batches of up to SIM_BATCH (t[r], x + r * nstates), a step's points
    ** together; q (as out's) belongs to the batch's last point */
    int (*out_n)(void *ctx, bg_prog *p, int n, const double *t, const double *x,
                 const double *q);
} sim_opts;

#define SIM_BATCH 16

typedef struct sim_stats {
    long steps, rhs_evals, jac_evals, root_events, restarts;
    double wall_ms;
    double t_reached;      /* last time reached (the failure time on failure) */
    long warnings;         /* SUNDIALS warnings (never printed by SUNDIALS itself) */
    char first_warning[240]; /* the first one, one line, or "" */
} sim_stats;

/* Output callback: called for each grid time with the interpolated state;
** q holds the quadratures at the last grid point only (NULL elsewhere and
** when there are none: interpolating them at every point costs ~10 % of a
** run), or at every point with opts->quad_every_point. Return non-zero to
** stop. */
typedef int (*sim_out_fn)(void *ctx, bg_prog *p, double t, const double *x, const double *q);

/* Runs from opts->t0 to opts->t_end starting at x0 (nstates values); out may
** be NULL when opts->out_n is set. Returns 0,
** or -1 with e->code = SL_EXIT_SOLVER and a message giving the time and cause
** (or the callback's error). Statistics are filled in either case. */
int sim_run(bg_prog *p, const sim_opts *opts, const double *x0, sim_out_fn out, void *ctx,
            sim_stats *st, sl_err *e);

#endif
