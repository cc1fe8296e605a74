/*
** sim.c -- CVODES driver for a compiled bond graph (see sim.h).
**
** Quadratures (the energy-ledger powers) are integrated along the solver's
** steps without error control and outside the Newton iteration: by the
** trapezoidal rule between the points where each step ends (where CVODE has
** just evaluated the right-hand side for its root functions, so the powers
** come from that cached evaluation), restarting from the right-hand limit
** after every event. CVODES' own quadrature feature (a BDF integration of
** the same powers on the same steps, second order like the trapezoid) is
** kept for quad_every_point, where the quadratures are interpolated at every
** output point; it cost ~8 % of a baseline solve in vector operations.
*/
#include "sim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

typedef struct simctx {
    bg_prog *p;
    const sim_opts *o;
    int nx;
    sim_stats *st;
    char last_error[240]; /* SUNDIALS' own text of its last error */
    double tb[SIM_BATCH], *xb; /* opts->out_n: the batch being filled */
    int nb;
} simctx;

/* Delivers one output point: to out, or into the batch for out_n (passed on
** when full, and at once with the quadratures so they stay the last point's). */
static int deliver(simctx *c, double t, const double *x, const double *q, sim_out_fn out,
                   void *octx)
{
    const sim_opts *o = c->o;
    if (!o->out_n) return out(octx, c->p, t, x, q);
    c->tb[c->nb] = t;
    memcpy(c->xb + (size_t)c->nb * c->nx, x, sizeof(double) * (size_t)c->nx);
    if (++c->nb < SIM_BATCH && !q) return 0;
    int n = c->nb;
    c->nb = 0;
    return o->out_n(octx, c->p, n, c->tb, c->xb, q);
}

/* Passes on a partly filled batch. */
static int deliver_flush(simctx *c, void *octx)
{
    if (!c->o->out_n || c->nb == 0) return 0;
    int n = c->nb;
    c->nb = 0;
    return c->o->out_n(octx, c->p, n, c->tb, c->xb, NULL);
}

/* SUNDIALS' messages come here instead of its default stderr printer (which
** floods the terminal of a stiff case with "t + h = t" warnings): warnings are
** counted and the first kept for a one-line summary; an error's text is kept
** for the failure message. */
static void on_sundials_msg(int code, const char *module, const char *function, char *msg,
                            void *ud)
{
    simctx *c = ud;
    char one[240];
    snprintf(one, sizeof one, "%s %s: %s", module ? module : "", function ? function : "",
             msg ? msg : "");
    for (char *q = one; *q; q++)
        if (*q == '\n' || *q == '\r' || *q == '\t') *q = ' ';
    if (code == CV_WARNING) {
        if (c->st->warnings++ == 0)
            snprintf(c->st->first_warning, sizeof c->st->first_warning, "%s", one);
    } else {
        snprintf(c->last_error, sizeof c->last_error, "%s", one);
    }
}

static int f_rhs(realtype t, N_Vector y, N_Vector yd, void *ud)
{
    simctx *c = ud;
    bg_rhs(c->p, t, N_VGetArrayPointer(y), N_VGetArrayPointer(yd));
    const double *d = N_VGetArrayPointer(yd);
    for (int i = 0; i < c->nx; i++)
        if (!isfinite(d[i])) return 1; /* recoverable: CVODE cuts the step */
    return 0;
}

static int f_roots(realtype t, N_Vector y, realtype *g, void *ud)
{
    simctx *c = ud;
    /* with quadratures the step's powers come from this point's evaluation
    ** (see the top of the file): keep it whole; without, evaluate only what
    ** the root functions read */
    if (c->o->quad) bg_roots(c->p, t, N_VGetArrayPointer(y), g);
    else bg_roots_lean(c->p, t, N_VGetArrayPointer(y), g);
    return 0;
}

static int f_quad(realtype t, N_Vector y, N_Vector qd, void *ud)
{
    simctx *c = ud;
    c->o->quad(c->o->quad_ctx, c->p, t, N_VGetArrayPointer(y), N_VGetArrayPointer(qd));
    return 0;
}

/* Names the largest-magnitude components of the weighted local error, so a
** failure message says which states are involved. */
static void worst_states(void *mem, bg_prog *p, int nx, SUNContext sctx, char *buf, size_t n)
{
    N_Vector ele = N_VNew_Serial(nx, sctx), w = N_VNew_Serial(nx, sctx);
    buf[0] = 0;
    if (!ele || !w) goto out;
    if (CVodeGetEstLocalErrors(mem, ele) != CV_SUCCESS || CVodeGetErrWeights(mem, w) != CV_SUCCESS)
        goto out;
    double *a = N_VGetArrayPointer(ele), *b = N_VGetArrayPointer(w);
    int best[2] = {-1, -1};
    for (int i = 0; i < nx; i++) {
        double v = fabs(a[i] * b[i]);
        if (best[0] < 0 || v > fabs(a[best[0]] * b[best[0]])) {
            best[1] = best[0];
            best[0] = i;
        } else if (best[1] < 0 || v > fabs(a[best[1]] * b[best[1]])) {
            best[1] = i;
        }
    }
    if (best[0] >= 0)
        snprintf(buf, n, "; states with the largest error: %s%s%s", bg_state_name(p, best[0]),
                 best[1] >= 0 ? ", " : "", best[1] >= 0 ? bg_state_name(p, best[1]) : "");
out:
    if (ele) N_VDestroy(ele);
    if (w) N_VDestroy(w);
}

/* Quadratures integrated along the steps (see the top of the file): q at
** tp, the powers P0 at tp (right-hand limit) and P1 at the step's end. */
typedef struct stepq {
    int nq;
    double tp;
    double *q, *P0, *P1, *qi;
} stepq;

/* The quadratures at tk in [tp, t1] (P linear over the step). */
static void stepq_at(const stepq *sq, double t1, double tk, double *qi)
{
    double h = tk - sq->tp, w = t1 > sq->tp ? h / (t1 - sq->tp) : 0;
    for (int i = 0; i < sq->nq; i++)
        qi[i] = sq->q[i] + h * (sq->P0[i] + 0.5 * w * (sq->P1[i] - sq->P0[i]));
}

/* Delivers the grid points k.. up to time t (all remaining ones, clamped to t,
** when flush) by interpolation; quadratures at the last point only unless
** asked for everywhere (from CVODES, or from sq over the current step).
** Returns the callback's non-zero to stop. */
static int emit(simctx *c, void *mem, N_Vector yi, N_Vector qi, const stepq *sq, double t,
                int flush, long *k, long nout, sim_out_fn out, void *octx)
{
    const sim_opts *o = c->o;
    int nq = o->quad ? o->nquad : 0;
    while (*k <= nout) {
        double tk = o->t0 + (double)*k * o->dt_out;
        if (!flush && tk > t + 1e-12 * (1 + fabs(t))) break;
        if (tk > t) tk = t;
        CVodeGetDky(mem, tk, 0, yi);
        int lastpt = nq && (*k == nout || o->quad_every_point);
        const double *q = NULL;
        if (lastpt && sq) {
            stepq_at(sq, t, tk, sq->qi);
            q = sq->qi;
        } else if (lastpt) {
            CVodeGetQuadDky(mem, tk, 0, qi);
            q = N_VGetArrayPointer(qi);
        }
        if (deliver(c, tk, N_VGetArrayPointer(yi), q, out, octx)) return -1;
        (*k)++;
    }
    return deliver_flush(c, octx) ? -1 : 0;
}

/* The CVODES objects of one run. */
typedef struct solver {
    SUNContext sctx;
    void *mem;
    N_Vector y, yi, q, qi;
    SUNMatrix A;
    SUNLinearSolver LS;
} solver;

/* Creates the BDF integrator for p from x0 with the options' tolerances,
** limits, roots and quadratures. Returns 0, or -1 (the caller still calls
** solver_close). */
static int solver_open(solver *sv, simctx *c, const double *x0, int nq)
{
    bg_prog *p = c->p;
    const sim_opts *o = c->o;
    int nx = c->nx, nr = bg_nroots(p);
    memset(sv, 0, sizeof *sv);
    if (SUNContext_Create(NULL, &sv->sctx) != 0) return -1;
    SUNContext sctx = sv->sctx;
    sv->y = N_VNew_Serial(nx, sctx);
    sv->yi = N_VNew_Serial(nx, sctx);
    if (!sv->y || !sv->yi) return -1;
    memcpy(N_VGetArrayPointer(sv->y), x0, sizeof(double) * (size_t)nx);
    void *mem = sv->mem = CVodeCreate(CV_BDF, sctx);
    if (!mem) return -1;
    CVodeSetErrHandlerFn(mem, on_sundials_msg, c); /* before the first call that may fail */
    if (CVodeInit(mem, f_rhs, o->t0, sv->y) != CV_SUCCESS) return -1;
    CVodeSetUserData(mem, c);
    if (o->atol_vec) {
        N_Vector av = N_VNew_Serial(nx, sctx);
        if (!av) return -1;
        memcpy(N_VGetArrayPointer(av), o->atol_vec, sizeof(double) * (size_t)nx);
        CVodeSVtolerances(mem, o->rtol, av);
        N_VDestroy(av);
    } else {
        CVodeSStolerances(mem, o->rtol, o->atol);
    }
    sv->A = SUNDenseMatrix(nx, nx, sctx);
    sv->LS = SUNLinSol_Dense(sv->y, sv->A, sctx);
    if (!sv->A || !sv->LS || CVodeSetLinearSolver(mem, sv->LS, sv->A) != CV_SUCCESS) return -1;
    CVodeSetMaxNumSteps(mem, o->max_steps > 0 ? o->max_steps : 500000);
    if (o->max_step > 0) CVodeSetMaxStep(mem, o->max_step);
    CVodeSetMaxErrTestFails(mem, 20);
    CVodeSetMaxConvFails(mem, 50);
    /* BDF orders above 2 are not A-stable: the lightly damped mesh and
    ** one-way-clutch modes (1-10 kHz) then force tiny steps (measured: 64k
    ** steps at order 5 against 3.9k at order 2 for the baseline). */
    CVodeSetMaxOrd(mem, o->max_order > 0 ? o->max_order : 2);
    CVodeSetNoInactiveRootWarn(mem);
    if (nr > 0 && CVodeRootInit(mem, nr, f_roots) != CV_SUCCESS) return -1;
    if (nq > 0) {
        sv->q = N_VNew_Serial(nq, sctx);
        sv->qi = N_VNew_Serial(nq, sctx);
        if (!sv->q || !sv->qi) return -1;
        N_VConst(0.0, sv->q);
        if (CVodeQuadInit(mem, f_quad, sv->q) != CV_SUCCESS) return -1;
        CVodeSetQuadErrCon(mem, SUNFALSE);
    }
    return 0;
}

/* Adds the integrator's counters since the last restart to st. */
static void add_counts(void *mem, sim_stats *st, long *steps)
{
    long s1 = 0, r1 = 0, j1 = 0;
    CVodeGetNumSteps(mem, &s1);
    CVodeGetNumRhsEvals(mem, &r1);
    CVodeGetNumJacEvals(mem, &j1);
    st->steps += s1;
    st->rhs_evals += r1;
    st->jac_evals += j1;
    if (steps) *steps += s1;
}

/* After an event or a schedule breakpoint: counts, then restarts at t. */
static void solver_restart(solver *sv, double t, int nq, sim_stats *st, long *steps_before)
{
    add_counts(sv->mem, st, steps_before);
    double tret;
    if (nq) CVodeGetQuad(sv->mem, &tret, sv->q);
    CVodeReInit(sv->mem, t, sv->y);
    if (nq) CVodeQuadReInit(sv->mem, sv->q);
    st->restarts++;
}

static void solver_close(solver *sv, sim_stats *st)
{
    if (sv->mem) {
        add_counts(sv->mem, st, NULL);
        CVodeFree(&sv->mem);
    }
    if (sv->LS) SUNLinSolFree(sv->LS);
    if (sv->A) SUNMatDestroy(sv->A);
    if (sv->y) N_VDestroy(sv->y);
    if (sv->yi) N_VDestroy(sv->yi);
    if (sv->q) N_VDestroy(sv->q);
    if (sv->qi) N_VDestroy(sv->qi);
    if (sv->sctx) SUNContext_Free(&sv->sctx);
}

/* A model without states is algebraic: there is nothing to integrate, so it
** is evaluated at each point of the output grid (law modes updated there,
** quadratures by the trapezoidal rule along the grid). CVODE cannot be set
** up with zero equations. Returns 0 or the callback's stop as -1. */
static int sim_algebraic(bg_prog *p, const sim_opts *o, sim_out_fn out, void *octx,
                         sim_stats *st)
{
    double x[1] = {0};
    int nq = o->quad ? o->nquad : 0;
    double *q = sl_calloc((size_t)(3 * nq) + 1, sizeof(double));
    double *qd = q + nq, *qd_prev = q + 2 * nq;
    long nout = (long)floor((o->t_end - o->t0) / o->dt_out + 1e-9);
    int rc = 0;
    double t_prev = o->t0;
    for (long k = 0; k <= nout && rc == 0; k++) {
        double t = o->t0 + (double)k * o->dt_out;
        if (t > o->t_end) t = o->t_end;
        bg_events(p, t, x);
        if (nq) {
            o->quad(o->quad_ctx, p, t, x, qd);
            if (k > 0)
                for (int i = 0; i < nq; i++) q[i] += 0.5 * (t - t_prev) * (qd[i] + qd_prev[i]);
            memcpy(qd_prev, qd, sizeof(double) * (size_t)nq);
        }
        int lastpt = nq && (o->quad_every_point || k == nout);
        const double *qq = lastpt ? q : NULL;
        rc = (out ? out(octx, p, t, x, qq) : o->out_n(octx, p, 1, &t, x, qq)) ? -1 : 0;
        st->rhs_evals++;
        t_prev = t;
    }
    st->t_reached = t_prev;
    free(q);
    return rc;
}

int sim_run(bg_prog *p, const sim_opts *o, const double *x0, sim_out_fn out, void *octx,
            sim_stats *st, sl_err *e)
{
    if (bg_nstates(p) == 0) {
        memset(st, 0, sizeof *st);
        double w0 = sl_wall_time();
        int arc = sim_algebraic(p, o, out, octx, st);
        st->wall_ms = 1e3 * (sl_wall_time() - w0);
        return arc;
    }
    double wall0 = sl_wall_time();
    memset(st, 0, sizeof *st);
    int nx = bg_nstates(p);
    int nq = o->quad ? o->nquad : 0;
    simctx c = {.p = p, .o = o, .nx = nx, .st = st};
    /* quadratures along the steps, or by CVODES for quad_every_point */
    stepq sqs = {0}, *sq = NULL;
    if (nq > 0 && !o->quad_every_point) {
        sqs.nq = nq;
        sqs.q = sl_calloc((size_t)(4 * nq), sizeof(double));
        sqs.P0 = sqs.q + nq;
        sqs.P1 = sqs.P0 + nq;
        sqs.qi = sqs.P1 + nq;
        sq = &sqs;
    }
    int cvq = sq ? 0 : nq; /* quadratures CVODES integrates */
    solver sv;
    int rc = -1;
    char why[300] = "";
    if (solver_open(&sv, &c, x0, cvq) != 0) {
        if (!sv.sctx) sl_seterr(e, SL_EXIT_SOLVER, "cannot create a SUNDIALS context");
        else sl_seterr(e, SL_EXIT_SOLVER, "cannot set up the CVODE solver (out of memory or bad size)");
        goto done;
    }
    void *mem = sv.mem;
    N_Vector y = sv.y, yi = sv.yi, q = sv.q, qi = sv.qi;

    bg_events(p, o->t0, N_VGetArrayPointer(y));
    if (sq) {
        o->quad(o->quad_ctx, p, o->t0, N_VGetArrayPointer(y), sq->P0);
        sq->tp = o->t0;
    }
    long nout = (long)floor((o->t_end - o->t0) / o->dt_out + 1e-9);
    long k = 0;
    if (o->out_n) c.xb = sl_malloc(sizeof(double) * (size_t)(SIM_BATCH * nx));
    if (deliver(&c, o->t0, N_VGetArrayPointer(y), sq ? sq->q : cvq ? N_VGetArrayPointer(q) : NULL,
                out, octx) != 0 ||
        deliver_flush(&c, octx) != 0)
        goto done;
    k = 1;
    int bi = 0;
    while (bi < o->nbreaks && o->breaks[bi] <= o->t0 + 1e-12) bi++;
    double t = o->t0;
    long budget = o->max_steps > 0 ? o->max_steps : 500000;
    long steps_before = 0;
    while (k <= nout) {
        /* a root may land on or just past a breakpoint: never stop behind t */
        while (bi < o->nbreaks && o->breaks[bi] <= t + 1e-12 * (1 + fabs(t))) bi++;
        double tstop = (bi < o->nbreaks && o->breaks[bi] < o->t_end) ? o->breaks[bi] : o->t_end;
        CVodeSetStopTime(mem, tstop);
        double tret;
        int flag = CVode(mem, tstop, y, &tret, CV_ONE_STEP);
        long ns = 0;
        CVodeGetNumSteps(mem, &ns);
        if (flag < 0) {
            worst_states(mem, p, nx, sv.sctx, why, sizeof why);
            sl_seterr(e, SL_EXIT_SOLVER, "solver failed at t = %.6g s: %s%s", tret,
                      CVodeGetReturnFlagName(flag), why);
            st->t_reached = tret;
            goto done;
        }
        if (steps_before + ns > budget) {
            sl_seterr(e, SL_EXIT_SOLVER,
                      "solver failed at t = %.6g s: step budget sim.max_steps = %ld exhausted "
                      "(raise sim.max_steps)",
                      tret, budget);
            st->t_reached = tret;
            goto done;
        }
        t = tret;
        /* before emit: the powers at the step's end come from the RHS the
        ** root functions were just evaluated with */
        if (sq) o->quad(o->quad_ctx, p, t, N_VGetArrayPointer(y), sq->P1);
        if (emit(&c, mem, yi, qi, sq, t, 0, &k, nout, out, octx) != 0) goto done;
        if (sq) {
            double h = t - sq->tp;
            for (int i = 0; i < nq; i++) sq->q[i] += 0.5 * h * (sq->P0[i] + sq->P1[i]);
            memcpy(sq->P0, sq->P1, sizeof(double) * (size_t)nq);
            sq->tp = t;
        }
        int restart = 0;
        if (flag == CV_ROOT_RETURN) {
            st->root_events++;
            bg_events(p, t, N_VGetArrayPointer(y));
            restart = 1;
        } else if (flag == CV_TSTOP_RETURN) {
            if (bi < o->nbreaks && fabs(t - o->breaks[bi]) < 1e-9 * (1 + fabs(t))) {
                bi++;
                while (bi < o->nbreaks && o->breaks[bi] <= t + 1e-12) bi++;
                bg_events(p, t, N_VGetArrayPointer(y));
                restart = 1;
            }
            if (t >= o->t_end) break;
        }
        if (restart) {
            solver_restart(&sv, t, cvq, st, &steps_before);
            /* the powers after the event (its right-hand limit) */
            if (sq) o->quad(o->quad_ctx, p, t, N_VGetArrayPointer(y), sq->P0);
        }
    }
    /* flush remaining output points at t_end exactly */
    if (emit(&c, mem, yi, qi, sq, t, 1, &k, nout, out, octx) != 0) goto done;
    st->t_reached = t;
    rc = 0;
done:
    free(sqs.q);
    free(c.xb);
    solver_close(&sv, st);
    st->wall_ms = 1e3 * (sl_wall_time() - wall0);
    return rc;
}
