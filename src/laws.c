/*
** laws.c -- signals and nonlinear laws (see laws.h). Every law is a pure
** function of (t, input, law states, mode); modes change only in the event
** callbacks, which the simulator calls at located roots and breakpoints, so
** the right-hand side CVODE sees is smooth between events.
*/
#include "laws.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

/* ---- signals ----------------------------------------------------------- */

void sig_reset(sl_sig *s, int type)
{
    memset(s, 0, offsetof(sl_sig, p));
    s->type = type;
}

void sig_const(sl_sig *s, double v)
{
    sig_reset(s, SIG_CONST);
    s->offset = v;
}

void sig_copy(sl_sig *dst, const sl_sig *src)
{
    size_t n = src->n > 0 ? (size_t)(src->n < SIG_MAXPTS ? src->n : SIG_MAXPTS) : 0;
    memcpy(dst, src, offsetof(sl_sig, p) + n * sizeof src->p[0]);
}

int sig_table_add(sl_sig *s, double t, double v)
{
    if (s->type != SIG_TABLE) sig_reset(s, SIG_TABLE);
    if (s->n >= SIG_MAXPTS || (s->n > 0 && !(t >= s->p[s->n - 1].t))) return -1;
    s->p[s->n].t = t;
    s->p[s->n].v = v;
    s->n++;
    s->first = s->p[0];
    s->last = s->p[s->n - 1];
    return 0;
}

void sig_table_scale(sl_sig *s, double k)
{
    for (int i = 0; i < s->n; i++) s->p[i].v = k * s->p[i].v;
    if (s->n > 0) {
        s->first = s->p[0];
        s->last = s->p[s->n - 1];
    }
}

double sig_value(const sl_sig *s, double t)
{
    switch (s->type) {
    case SIG_CONST: return s->offset;
    case SIG_TABLE: {
        if (s->n == 0) return 0;
        if (t <= s->p[0].t) return s->p[0].v;
        if (t >= s->p[s->n - 1].t) return s->p[s->n - 1].v;
        int lo = 0, hi = s->n - 1;
        while (hi - lo > 1) {
            int mid = (lo + hi) / 2;
            if (s->p[mid].t <= t) lo = mid; else hi = mid;
        }
        double dt = s->p[hi].t - s->p[lo].t;
        if (dt <= 0) return s->p[hi].v;
        return s->p[lo].v + (s->p[hi].v - s->p[lo].v) * (t - s->p[lo].t) / dt;
    }
    case SIG_SINE:
        if (t < s->start) return s->offset;
        return s->offset + s->amplitude * sin(2 * M_PI * s->freq_hz * (t - s->start) + s->phase);
    case SIG_STEP: return s->offset + (t >= s->start ? s->height : 0);
    case SIG_RAMP: {
        double u = s->duration > 0 ? (t - s->start) / s->duration : (t >= s->start);
        u = u < 0 ? 0 : (u > 1 ? 1 : u);
        return s->offset + s->height * u;
    }
    case SIG_PULSE: {
        if (t < s->start || s->period <= 0) return s->offset;
        double ph = fmod(t - s->start, s->period);
        return s->offset + (ph < s->width / 100.0 * s->period ? s->amplitude : 0);
    }
    default: return 0;
    }
}

/* The interval lo with t[lo] <= t < t[lo + 1] is unique in a table of
** non-decreasing times, so a hint that satisfies it is the interval the
** bisection of sig_value finds, and the value is the same expression of it. */
double sig_at(sl_sig *s, double t)
{
    if (s->type != SIG_TABLE) return sig_value(s, t);
    int n = s->n;
    if (n == 0) return 0;
    if (t <= s->first.t) return s->first.v;
    if (t >= s->last.t) return s->last.v;
    int lo = s->hint;
    if (!(lo >= 0 && lo < n - 1 && s->p[lo].t <= t && t < s->p[lo + 1].t)) {
        int hi = n - 1;
        lo = 0;
        while (hi - lo > 1) {
            int mid = (lo + hi) / 2;
            if (s->p[mid].t <= t) lo = mid; else hi = mid;
        }
        s->hint = lo;
    }
    int hi = lo + 1;
    double dt = s->p[hi].t - s->p[lo].t;
    if (dt <= 0) return s->p[hi].v;
    return s->p[lo].v + (s->p[hi].v - s->p[lo].v) * (t - s->p[lo].t) / dt;
}

double sig_fn(void *ctx, double t, const double *x)
{
    (void)x;
    return sig_at(ctx, t);
}

bg_signal sig_bind(sl_sig *s)
{
    bg_signal b = {sig_fn, s};
    return b;
}

static int add_break(double *out, int *n, int max, double t, double t0, double t1)
{
    if (t > t0 && t <= t1 && *n < max) {
        out[(*n)++] = t;
        return 1;
    }
    return 0;
}

int sig_breaks(const sl_sig *s, double t0, double t1, double *out, int max)
{
    int n = 0;
    switch (s->type) {
    case SIG_TABLE:
        for (int i = 0; i < s->n; i++) add_break(out, &n, max, s->p[i].t, t0, t1);
        break;
    case SIG_SINE:
    case SIG_STEP: add_break(out, &n, max, s->start, t0, t1); break;
    case SIG_RAMP:
        add_break(out, &n, max, s->start, t0, t1);
        add_break(out, &n, max, s->start + s->duration, t0, t1);
        break;
    case SIG_PULSE:
        if (s->period > 0)
            for (double t = s->start; t <= t1 && n < max - 1; t += s->period) {
                add_break(out, &n, max, t, t0, t1);
                add_break(out, &n, max, t + s->width / 100.0 * s->period, t0, t1);
            }
        break;
    default: break;
    }
    return n;
}

static double sig_or(const bg_signal *b, double t, double dflt)
{
    return b->fn ? b->fn(b->ctx, t, NULL) : dflt;
}

/* ---- friction clutch ---------------------------------------------------
** p[0] kf, p[1] peak, p[2] tau. */

static double clutch_target(const bg_law *L, double t, double w)
{
    double cap = sig_or(&L->sig, t, 0);
    if (!(cap > 0)) return 0;
    double kf = L->p[0], smax = L->p[1] * cap;
    switch (L->mode) {
    case CLUTCH_FWD: return cap;
    case CLUTCH_BWD: return -cap;
    default: {
        double T = kf * w;
        return T > smax ? smax : (T < -smax ? -smax : T);
    }
    }
}

static double clutch_eval(const bg_law *L, double t, double w, const double *z, double *zd)
{
    double T = clutch_target(L, t, w);
    if (L->p[2] > 0) {
        zd[0] = (T - z[0]) / L->p[2];
        return z[0];
    }
    return T;
}

static void clutch_roots(const bg_law *L, double t, double w, const double *z, double *g)
{
    (void)z;
    if (L->mode == CLUTCH_FWD || L->mode == CLUTCH_BWD) {
        g[0] = w;
        g[1] = w;
    } else {
        double cap = sig_or(&L->sig, t, 0);
        double smax = L->p[1] * (cap > 0 ? cap : 0);
        g[0] = L->p[0] * w - smax;
        g[1] = L->p[0] * w + smax;
    }
}

static int clutch_event(bg_law *L, double t, double w, const double *z)
{
    (void)z;
    int old = L->mode;
    double cap = sig_or(&L->sig, t, 0);
    double smax = L->p[1] * (cap > 0 ? cap : 0);
    double kfw = L->p[0] * w;
    if (L->mode == CLUTCH_FWD && w <= 0) L->mode = CLUTCH_STUCK;
    if (L->mode == CLUTCH_BWD && w >= 0) L->mode = CLUTCH_STUCK;
    if (L->mode == CLUTCH_STUCK || L->mode == CLUTCH_FREE) {
        L->mode = CLUTCH_STUCK;
        double tol = 1e-9 * smax + 1e-12;
        if (kfw > smax + tol) L->mode = CLUTCH_FWD;
        else if (kfw < -smax - tol) L->mode = CLUTCH_BWD;
    }
    return L->mode != old;
}

static void clutch_init(const bg_law *L, double *z0)
{
    if (L->p[2] > 0) z0[0] = 0;
}

static const bg_law_class CLUTCH = {"clutch", 0, 2, clutch_eval, clutch_roots, clutch_event,
                                    clutch_init, NULL};
static const bg_law_class CLUTCH_LAG = {"clutch_lag", 1, 2, clutch_eval, clutch_roots,
                                        clutch_event, clutch_init, NULL};

void law_clutch(bg_law *L, double kf, double peak, double tau, sl_sig *capacity)
{
    memset(L, 0, sizeof *L);
    L->cls = tau > 0 ? &CLUTCH_LAG : &CLUTCH;
    L->p[0] = kf;
    L->p[1] = peak < 1 ? 1 : peak;
    L->p[2] = tau;
    L->mode = CLUTCH_STUCK;
    if (capacity) L->sig = sig_bind(capacity);
    L->state_names[0] = "torque";
    L->zscale[0] = 1;
}

/* ---- one-way clutch -----------------------------------------------------
** p[0] ko, p[1] co; z[0] ratchet angle. */

static double owc_eval(const bg_law *L, double t, double w, const double *z, double *zd)
{
    (void)t;
    if (L->mode == OWC_ENGAGED) {
        zd[0] = w;
        double T = L->p[0] * z[0] + L->p[1] * w;
        return T < 0 ? T : 0;
    }
    zd[0] = 0;
    return 0;
}

static void owc_roots(const bg_law *L, double t, double w, const double *z, double *g)
{
    (void)t;
    if (L->mode == OWC_ENGAGED) {
        g[0] = z[0];
        g[1] = L->p[0] * z[0] + L->p[1] * w;
    } else {
        g[0] = w;
        g[1] = w;
    }
}

static int owc_event(bg_law *L, double t, double w, const double *z)
{
    (void)t;
    int old = L->mode;
    if (L->mode == OWC_ENGAGED && z[0] >= 0 && w > 0) L->mode = OWC_FREE;
    else if (L->mode == OWC_FREE && w < 0) L->mode = OWC_ENGAGED;
    return L->mode != old;
}

static double owc_stored(const bg_law *L, double w, const double *z)
{
    (void)w;
    return (L->mode == OWC_ENGAGED && z[0] < 0) ? 0.5 * L->p[0] * z[0] * z[0] : 0;
}

static const bg_law_class OWC = {"one_way_clutch", 1, 2, owc_eval, owc_roots, owc_event, NULL,
                                 owc_stored};

void law_owc(bg_law *L, double ko, double co)
{
    memset(L, 0, sizeof *L);
    L->cls = &OWC;
    L->p[0] = ko;
    L->p[1] = co;
    L->mode = OWC_ENGAGED;
    L->state_names[0] = "ratchet_angle";
    L->zscale[0] = 1.0 / ko;
}

/* ---- load torque ------------------------------------------------------- */

static double load_eval(const bg_law *L, double t, double w, const double *z, double *zd)
{
    (void)z;
    (void)zd;
    double r = sig_or(&L->sig, t, 1);
    return L->p[0] * r + L->p[1] * w + L->p[2] * w * fabs(w);
}

static const bg_law_class LOAD = {"load_torque", 0, 0, load_eval, NULL, NULL, NULL, NULL};

void law_load(bg_law *L, double t0, double c1, double c2, sl_sig *ramp)
{
    memset(L, 0, sizeof *L);
    L->cls = &LOAD;
    L->p[0] = t0;
    L->p[1] = c1;
    L->p[2] = c2;
    if (ramp) L->sig = sig_bind(ramp);
}

/* ---- speed-governed motor ----------------------------------------------
** p[0] kp, p[1] ki, p[2] tmax; z[0] integral of the speed error. */

static double motor_eval(const bg_law *L, double t, double w, const double *z, double *zd)
{
    double wref = sig_or(&L->sig2, t, 0);
    double err = wref - w;
    zd[0] = err;
    double T = sig_or(&L->sig, t, 0) + L->p[0] * err + L->p[1] * z[0];
    if (L->p[2] > 0) T = T > L->p[2] ? L->p[2] : (T < -L->p[2] ? -L->p[2] : T);
    return -T;
}

static const bg_law_class MOTOR = {"motor_pi", 1, 0, motor_eval, NULL, NULL, NULL, NULL};

void law_motor(bg_law *L, double kp, double ki, double tmax, sl_sig *tff, sl_sig *wref)
{
    memset(L, 0, sizeof *L);
    L->cls = &MOTOR;
    L->p[0] = kp;
    L->p[1] = ki;
    L->p[2] = tmax;
    if (tff) L->sig = sig_bind(tff);
    if (wref) L->sig2 = sig_bind(wref);
    L->state_names[0] = "speed_error_integral";
    L->zscale[0] = 1e-3;
}

/* ---- quadratic speed-dependent torque ---------------------------------- */

static double quad_eval(const bg_law *L, double t, double w, const double *z, double *zd)
{
    (void)t;
    (void)z;
    (void)zd;
    double u = w / L->p[1];
    return -L->p[0] * u * u;
}

static const bg_law_class QUAD = {"quadratic_torque", 0, 0, quad_eval, NULL, NULL, NULL, NULL};

void law_quadratic(bg_law *L, double tau_nominal, double w_nominal)
{
    memset(L, 0, sizeof *L);
    L->cls = &QUAD;
    L->p[0] = tau_nominal;
    L->p[1] = w_nominal;
}
