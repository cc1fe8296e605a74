/*
** laws_msl.c -- MSL-semantics friction (clutch, brake, bearing friction,
** one-way clutch) and quadratic speed-dependent torque; see laws_msl.h.
**
** Root functions (3 per friction law):
**   stuck:    g0 = kf*w - limit_fwd, g1 = kf*w + limit_bwd (one-way: constant)
**   slipping: g0 = g1 = w
**   free:     g0 = g1 = w
**   always:   g2 = u(t) for a sine schedule (others switch at breakpoints)
** The right-hand side is smooth between these roots; the event callback is
** the only place the mode changes.
*/
#include "laws_msl.h"

#include <math.h>
#include <string.h>

#define U_PROBE 1e-9 /* right-limit offset for schedules, s */

static double mu_at(const law_msl *M, double w)
{
    int n = M->nmu;
    if (n <= 1) return M->mu_v[0];
    int k = 0;
    while (k < n - 2 && w > M->mu_w[k + 1]) k++;
    double dw = M->mu_w[k + 1] - M->mu_w[k];
    if (!(dw > 0)) return M->mu_v[k];
    return M->mu_v[k] + (M->mu_v[k + 1] - M->mu_v[k]) * (w - M->mu_w[k]) / dw;
}

static double u_at(const law_msl *M, double t)
{
    return M->u ? sig_value(M->u, t) : 1.0;
}

/* Normal force (clamped at 0) and whether the element is free. */
static double normal_force(const law_msl *M, double u, int *free_)
{
    if (M->kind == LAW_MSL_BEARING) {
        *free_ = 0;
        return 1.0;
    }
    double fn = M->fn_max * u;
    *free_ = !(fn > 0);
    return fn > 0 ? fn : 0;
}

/* Static limits for forward and backward breakaway at normal force fn. */
static void limits(const law_msl *M, double fn, int free_, double *lf, double *lb)
{
    double mu0 = mu_at(M, 0);
    double tau0 = M->cgeo * mu0 * fn;
    if (M->kind == LAW_MSL_ONEWAY) {
        double pk = M->peak > 1 + 1e-4 ? M->peak : 1 + 1e-4;
        *lf = free_ ? 1e-4 * mu0 * M->cgeo * M->fn_max : pk * tau0;
        *lb = INFINITY;
        return;
    }
    *lf = *lb = M->peak * tau0;
}

static double friction_eval(const bg_law *L, double t, double w, const double *z, double *zd)
{
    (void)z;
    (void)zd;
    const law_msl *M = (const law_msl *)L;
    int free_;
    double fn = normal_force(M, u_at(M, t), &free_);
    double kin = M->cgeo * fn * mu_at(M, fabs(w));
    if (M->kind == LAW_MSL_ONEWAY) {
        if (L->mode == MSL_FWD) return free_ ? 0 : kin;
        double lf, lb;
        limits(M, fn, free_, &lf, &lb);
        double T = M->kf * w;
        return T > lf ? lf : T;
    }
    if (free_) return 0;
    switch (L->mode) {
    case MSL_FWD: return kin;
    case MSL_BWD: return -kin;
    case MSL_FREE:
        /* engaged since the last event without one (cannot happen with the
        ** right-limit probe, kept safe): slide in the direction of w */
        return w > 0 ? kin : (w < 0 ? -kin : 0);
    default: {
        double lf, lb;
        limits(M, fn, free_, &lf, &lb);
        double T = M->kf * w;
        return T > lf ? lf : (T < -lb ? -lb : T);
    }
    }
}

static void friction_roots(const bg_law *L, double t, double w, const double *z, double *g)
{
    (void)z;
    const law_msl *M = (const law_msl *)L;
    double u = u_at(M, t);
    if (L->mode == MSL_STUCK) {
        int free_;
        double fn = normal_force(M, u, &free_), lf, lb;
        limits(M, fn, free_, &lf, &lb);
        g[0] = M->kf * w - lf;
        g[1] = isfinite(lb) ? M->kf * w + lb : 1.0;
    } else {
        g[0] = w;
        g[1] = w;
    }
    /* Piecewise schedules (step, ramp, table, pulse) change sign at their
    ** breakpoints, where the simulator calls the event callback anyway; a
    ** root there would coincide with the stop time. Only smooth ones need it. */
    g[2] = (M->u && M->u->type == SIG_SINE) ? u : 1.0;
}

static void log_event(law_msl *M, double t, int from, int to)
{
    if (M->nev < LAW_MSL_MAXEV) {
        M->ev_t[M->nev] = t;
        M->ev_from[M->nev] = (signed char)from;
        M->ev_to[M->nev] = (signed char)to;
    }
    M->nev++;
}

static int friction_event(bg_law *L, double t, double w, const double *z)
{
    (void)z;
    law_msl *M = (law_msl *)L;
    int old = L->mode;
    double u = u_at(M, t + U_PROBE * (1 + fabs(t))); /* right limit */
    int free_;
    double fn = normal_force(M, u, &free_), lf, lb;
    limits(M, fn, free_, &lf, &lb);
    double kfw = M->kf * w;
    int m = old;
    if (M->kind == LAW_MSL_ONEWAY) {
        if (m == MSL_FWD) {
            if (!(w > 0)) m = MSL_STUCK;
        } else {
            m = kfw >= lf && w > 0 ? MSL_FWD : MSL_STUCK;
        }
    } else if (free_) {
        m = MSL_FREE;
    } else {
        switch (m) {
        case MSL_FWD: if (!(w > 0)) m = MSL_STUCK; break;
        case MSL_BWD: if (!(w < 0)) m = MSL_STUCK; break;
        case MSL_FREE: m = w > 0 ? MSL_FWD : (w < 0 ? MSL_BWD : MSL_STUCK); break;
        default: m = kfw >= lf ? MSL_FWD : (kfw <= -lb ? MSL_BWD : MSL_STUCK); break;
        }
    }
    L->mode = m;
    if (m != old) log_event(M, t, old, m);
    return m != old;
}

static const bg_law_class MSL_FRICTION = {"msl_friction", 0, 3, friction_eval, friction_roots,
                                          friction_event, NULL, NULL};

void law_msl_friction(law_msl *L, int kind, double kf, double peak, double cgeo, double fn_max,
                      double mu0, const sl_sig *u)
{
    memset(L, 0, sizeof *L);
    L->base.cls = &MSL_FRICTION;
    L->base.p[0] = kf; /* bg_state_atol reads p[0] as a stiffness scale */
    L->base.mode = MSL_STUCK;
    L->kind = kind;
    L->kf = kf;
    L->peak = peak < 1 ? 1 : peak;
    L->cgeo = cgeo;
    L->fn_max = fn_max;
    L->nmu = 1;
    L->mu_v[0] = mu0;
    L->u = kind == LAW_MSL_BEARING ? NULL : u;
}

int law_msl_mu_table(law_msl *L, const double *w, const double *mu, int n)
{
    if (n < 1 || n > LAW_MSL_MAXMU) return -1;
    for (int i = 0; i < n; i++) {
        if (!isfinite(w[i]) || !isfinite(mu[i]) || w[i] < 0) return -1;
        if (i > 0 && !(w[i] > w[i - 1])) return -1;
    }
    L->nmu = n;
    memcpy(L->mu_w, w, sizeof(double) * (size_t)n);
    memcpy(L->mu_v, mu, sizeof(double) * (size_t)n);
    return 0;
}

int law_is_msl(const bg_law *L)
{
    return L && L->cls == &MSL_FRICTION;
}

void law_msl_clear_log(law_msl *L)
{
    L->nev = 0;
}

/* ---- quadratic speed-dependent torque ----------------------------------
** p[0] tau_nominal, p[1] w_nominal, p[2] direction flag. */

static double quad_eval(const bg_law *L, double t, double w, const double *z, double *zd)
{
    (void)t;
    (void)z;
    (void)zd;
    double r = w / L->p[1];
    double tau = L->p[0] * r * r;
    if (L->p[2] == 0 && w < 0) tau = -tau;
    return -tau;
}

static const bg_law_class MSL_QUAD = {"quadratic_speed_torque", 0, 0, quad_eval, NULL, NULL, NULL,
                                      NULL};

void law_msl_quadratic(bg_law *L, double tau_nominal, double w_nominal, int direction)
{
    memset(L, 0, sizeof *L);
    L->cls = &MSL_QUAD;
    L->p[0] = tau_nominal;
    L->p[1] = w_nominal;
    L->p[2] = direction ? 1 : 0;
}
