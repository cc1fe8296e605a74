/*
** study.c -- the [study], [vary] and [limits] sections of a study scenario
** and the samplers that turn a case index into the case's inputs (see
** study.h). Every sampler is a pure function of (seed, case index): nothing
** is drawn sequentially, so threads, shards and nodes agree on every case.
*/
#include "study_impl.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "netrun.h"
#include "trans.h"
#include "trans_run.h"
#include "sobol.h"

int study_present(const scenario *s)
{
    for (int i = 0; i < s->nkv; i++)
        if (strcmp(s->kv[i].section, "study") == 0 || strcmp(s->kv[i].section, "vary") == 0)
            return 1;
    return 0;
}

/* ---- hashing ------------------------------------------------------------------ */

/* splitmix64's finaliser: a bijective 64-bit mixer. */
uint64_t st_mix(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

/* A uniform number in (0, 1) keyed by (seed, a, b); 53 random bits. */
double st_u01(uint64_t seed, uint64_t a, uint64_t b)
{
    uint64_t h = st_mix(st_mix(st_mix(seed) ^ a) ^ (b * 0xD1B54A32D192ED03ull));
    return ((double)(h >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

/* A keyed bijection of [0, n): a 4-round Feistel network on the smallest
** even number of bits covering n, walked until it lands inside [0, n). */
static uint64_t permute(uint64_t i, uint64_t n, uint64_t key)
{
    int bits = 2;
    while (bits < 62 && (1ull << bits) < n) bits += 2;
    int half = bits / 2;
    uint64_t mask = (1ull << half) - 1, x = i;
    do {
        uint64_t L = x >> half, R = x & mask;
        for (uint64_t r = 0; r < 4; r++) {
            uint64_t F = st_mix(R ^ key ^ (r << 56)) & mask;
            uint64_t nl = R;
            R = L ^ F;
            L = nl;
        }
        x = (L << half) | R;
    } while (x >= n);
    return x;
}

/* ---- distributions ---------------------------------------------------------------- */

/* Inverse of the standard normal CDF: Acklam's rational approximation
** (relative error 1.15e-9) refined by one Halley step on erfc, which brings
** it to full double precision. */
static double norm_inv(double p)
{
    static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                               -2.759285104469687e+02, 1.383577518672690e+02,
                               -3.066479806614716e+01, 2.506628277459239e+00};
    static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                               -1.556989798598866e+02, 6.680131188771972e+01,
                               -1.328068155288572e+01};
    static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                               -2.400758277161838e+00, -2.549732539343734e+00,
                               4.374664141464968e+00, 2.938163982698783e+00};
    static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                               2.445134137142996e+00, 3.754408661907416e+00};
    double q, r, x;
    if (p <= 0) return -INFINITY;
    if (p >= 1) return INFINITY;
    if (p < 0.02425) {
        q = sqrt(-2 * log(p));
        x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
            ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    } else if (p > 1 - 0.02425) {
        q = sqrt(-2 * log(1 - p));
        x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
            ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    } else {
        q = p - 0.5;
        r = q * q;
        x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
            (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
    }
    double e = 0.5 * erfc(-x / sqrt(2)) - p;
    double u = e * sqrt(2 * M_PI) * exp(x * x / 2);
    return x - u / (1 + x * u / 2);
}

static double inv_cdf(const st_dist *d, double u)
{
    switch (d->kind) {
    case SD_UNIFORM: return d->p[0] + u * (d->p[1] - d->p[0]);
    case SD_NORMAL: return d->p[0] + d->p[1] * norm_inv(u);
    case SD_LOGNORMAL: return exp(d->p[0] + d->p[1] * norm_inv(u));
    case SD_TRIANGULAR: {
        double a = d->p[0], c = d->p[1], b = d->p[2], f = (c - a) / (b - a);
        return u < f ? a + sqrt(u * (b - a) * (c - a)) : b - sqrt((1 - u) * (b - a) * (b - c));
    }
    default: {
        int k = (int)(u * d->nv);
        if (k >= d->nv) k = d->nv - 1;
        return d->v[k];
    }
    }
}

/* A value every distribution takes (its median), for load-time checks. */
static double typical(const st_dist *d)
{
    return d->kind == SD_DISCRETE ? d->v[0] : inv_cdf(d, 0.5);
}

static const char *const DIST_NAMES[] = {"uniform", "normal", "lognormal", "triangular",
                                         "discrete", NULL};

static char *trim(char *s)
{
    while (isspace((unsigned char)*s)) s++;
    size_t n = strlen(s);
    while (n && isspace((unsigned char)s[n - 1])) s[--n] = 0;
    return s;
}

static int parse_num(const char *s, double *v)
{
    char *end;
    *v = strtod(s, &end);
    return end != s && *trim(end) == 0 && isfinite(*v) ? 0 : -1;
}

/* "name(a, b, ...)" into d; msg names what is wrong. */
static int parse_dist(const char *text, st_dist *d, char *msg, size_t n)
{
    char buf[2048];
    snprintf(buf, sizeof buf, "%s", text);
    char *t = trim(buf), *open = strchr(t, '('), *close = strrchr(t, ')');
    if (!open || !close || close < open || *trim(close + 1)) {
        snprintf(msg, n, "expected a distribution such as uniform(lo, hi), normal(mean, sd), "
                 "lognormal(mu, sigma), triangular(lo, mode, hi) or discrete(v1, v2, ...), got "
                 "'%s'", t);
        return -1;
    }
    *open = 0;
    *close = 0;
    char *name = trim(t);
    int kind = -1;
    for (int i = 0; DIST_NAMES[i]; i++)
        if (strcmp(name, DIST_NAMES[i]) == 0) kind = i;
    if (kind < 0) {
        int best = 99, bi = 0;
        for (int i = 0; DIST_NAMES[i]; i++) {
            int e = sl_edit_distance(name, DIST_NAMES[i]);
            if (e < best) best = e, bi = i;
        }
        snprintf(msg, n, "unknown distribution '%s'%s%s%s (uniform, normal, lognormal, "
                 "triangular, discrete)", name, best <= 3 ? " (did you mean " : "",
                 best <= 3 ? DIST_NAMES[bi] : "", best <= 3 ? "?)" : "");
        return -1;
    }
    double v[ST_MAX_LEVELS];
    int nv = 0;
    char *p = open + 1;
    if (*trim(p)) {
        for (;;) {
            char *c = strchr(p, ',');
            if (c) *c = 0;
            if (nv >= ST_MAX_LEVELS) {
                snprintf(msg, n, "%s: more than %d values", name, ST_MAX_LEVELS);
                return -1;
            }
            if (parse_num(trim(p), &v[nv]) != 0) {
                snprintf(msg, n, "%s: expected a finite number, got '%s'", name, trim(p));
                return -1;
            }
            nv++;
            if (!c) break;
            p = c + 1;
        }
    }
    static const int NPAR[] = {2, 2, 2, 3, -1};
    if (NPAR[kind] > 0 && nv != NPAR[kind]) {
        static const char *const FORM[] = {"uniform(lo, hi)", "normal(mean, sd)",
                                           "lognormal(mu, sigma)", "triangular(lo, mode, hi)"};
        snprintf(msg, n, "%s takes %d parameters, %s; got %d", name, NPAR[kind], FORM[kind], nv);
        return -1;
    }
    if (kind == SD_DISCRETE && nv < 1) {
        snprintf(msg, n, "discrete needs at least one value");
        return -1;
    }
    memset(d, 0, sizeof *d);
    d->kind = kind;
    if (kind == SD_UNIFORM && !(v[0] < v[1])) {
        snprintf(msg, n, "uniform(lo, hi) needs lo < hi, got lo = %g, hi = %g", v[0], v[1]);
        return -1;
    }
    if ((kind == SD_NORMAL || kind == SD_LOGNORMAL) && !(v[1] > 0)) {
        snprintf(msg, n, "%s needs %s > 0, got %g", name, kind == SD_NORMAL ? "sd" : "sigma", v[1]);
        return -1;
    }
    if (kind == SD_TRIANGULAR && !(v[0] < v[2] && v[0] <= v[1] && v[1] <= v[2])) {
        snprintf(msg, n, "triangular(lo, mode, hi) needs lo <= mode <= hi and lo < hi, got %g, "
                 "%g, %g", v[0], v[1], v[2]);
        return -1;
    }
    if (kind == SD_DISCRETE) {
        d->v = sl_calloc((size_t)nv, sizeof(double));
        memcpy(d->v, v, sizeof(double) * (size_t)nv);
        d->nv = nv;
    } else {
        memcpy(d->p, v, sizeof(double) * (size_t)nv);
    }
    return 0;
}

/* ---- gearbox metrics ------------------------------------------------------------------ */

static const char *const GB_METRICS[] = {
    "overshoot_pct", "peak_output_rad_s", "shift_start_s", "lockup_time_s", "shift_duration_s",
    "settling_time_s", "peak_output_accel_rad_s2", "peak_jerk_rad_s3", "clutch_energy_J",
    "designed_shift_duration_s", "shift_duration_error_pct", "energy_residual_pct",
    "phases.torque_phase_end_s", "phases.torque_phase_s", "phases.inertia_phase_s",
    "phases.lockup_s", "energy.motor_work_J", "energy.load_work_J", "energy.stored_change_J",
    "energy.residual_J", "energy.residual_pct", "solver.steps", "solver.rhs_evals",
    "solver.jac_evals", "solver.root_events",
    /* then steady_low.MEMBER and steady_high.MEMBER, 12 entries */
};
#define N_GB_FLAT ((int)(sizeof GB_METRICS / sizeof GB_METRICS[0]))

int st_gb_metric_count(void) { return N_GB_FLAT + 12; }

const char *st_gb_metric_name(int k)
{
    static char names[12][40];
    static int init;
    if (k < N_GB_FLAT) return GB_METRICS[k];
    if (!init) { /* filled once, before any thread runs (study_load) */
        for (int i = 0; i < 6; i++) {
            snprintf(names[i], sizeof names[i], "steady_low.%s", RUN_MEMBERS[i]);
            snprintf(names[6 + i], sizeof names[6 + i], "steady_high.%s", RUN_MEMBERS[i]);
        }
        init = 1;
    }
    return names[k - N_GB_FLAT];
}

double st_gb_metric(int k, const run_metrics *m, const sc_case *c)
{
    switch (k) {
    case 0: return m->overshoot_pct;
    case 1: return m->peak_output;
    case 2: return m->shift_start;
    case 3: return m->lockup_time;
    case 4: return m->shift_duration;
    case 5: return m->settling_time;
    case 6: return m->peak_accel;
    case 7: return m->peak_jerk;
    case 8: return m->clutch_energy;
    case 9: return c->P.gb.d_shift;
    case 10: return 100 * fabs(m->shift_duration - c->P.gb.d_shift) / c->P.gb.d_shift;
    case 11: return fabs(m->residual_pct);
    case 12: return m->torque_phase_end;
    case 13: return m->torque_phase_s;
    case 14: return m->inertia_phase_s;
    case 15: return m->lockup_time;
    case 16: return m->W_motor;
    case 17: return m->W_load;
    case 18: return m->dE_stored;
    case 19: return m->residual;
    case 20: return m->residual_pct;
    case 21: return (double)m->st.steps;
    case 22: return (double)m->st.rhs_evals;
    case 23: return (double)m->st.jac_evals;
    case 24: return (double)m->st.root_events;
    default:
        k -= N_GB_FLAT;
        return k < 6 ? m->steady_low[k] : m->steady_high[k - 6];
    }
}

/* ---- transmission metrics ------------------------------------------------------------
** Per shift N (1-based, in drive.shifts order): shift.N.FIELD; of the run:
** energy.residual_pct, energy.motor_work_J, gears.max_deviation_pct (the worst
** steady-ratio deviation between the shifts). In study.metrics, shift.*.FIELD
** stands for every shift. */

static const char *const TR_SHIFT_METRICS[] = {
    "lockup_s", "duration_s", "lockup_error_pct", "torque_phase_s", "inertia_phase_s",
    "overshoot_pct", "torque_hole_pct", "peak_jerk", "friction_energy_J", NULL};
static const char *const TR_RUN_METRICS[] = {"energy.residual_pct", "energy.motor_work_J",
                                             "gears.max_deviation_pct", NULL};

double st_tr_metric(const st_metric *mt, const trun_result *r)
{
    if (mt->col < 0) {
        double w = 0;
        switch (mt->gb) {
        case 0: return fabs(r->residual_pct);
        case 1: return r->W_motor;
        default:
            for (int i = 0; i < r->nsteady; i++) w = fmax(w, r->st[i].err_pct);
            return w;
        }
    }
    if (mt->col >= r->nshifts) return NAN;
    const trun_shift *S = &r->sh[mt->col];
    double E = 0;
    switch (mt->gb) {
    case 0: return S->lockup;
    case 1: return S->duration;
    case 2: return 100 * (S->duration - S->designed) / S->designed;
    case 3: return S->torque_phase;
    case 4: return S->inertia_phase;
    case 5: return S->overshoot_pct;
    case 6: return S->torque_hole_pct;
    case 7: return S->peak_jerk;
    default:
        for (int e = 0; e < TR_MAX_ELEMS; e++) E += S->friction_J[e];
        return E;
    }
}

/* Parses a transmission metric name; 0 or -1. */
static int tr_metric(const study *st, const char *name, st_metric *mt)
{
    for (int k = 0; TR_RUN_METRICS[k]; k++)
        if (strcmp(name, TR_RUN_METRICS[k]) == 0) {
            mt->kind = MK_TR;
            mt->gb = k;
            mt->col = -1;
            return 0;
        }
    if (strncmp(name, "shift.", 6) != 0) return -1;
    char *end;
    long n = strtol(name + 6, &end, 10);
    if (end == name + 6 || *end != '.' || n < 1 || n > st->s->trans->nshifts) return -1;
    for (int k = 0; TR_SHIFT_METRICS[k]; k++)
        if (strcmp(end + 1, TR_SHIFT_METRICS[k]) == 0) {
            mt->kind = MK_TR;
            mt->gb = k;
            mt->col = (int)n - 1;
            return 0;
        }
    return -1;
}

/* ---- parsing ------------------------------------------------------------------------ */

static const char *const STUDY_KEYS[] = {"method", "samples", "seed", "metrics", "bands",
                                         "trajectories", "levels", "band_points", "bootstrap",
                                         NULL};

static int col_index(const study *st, const char *name)
{
    for (int i = 0; i < st->ncols; i++)
        if (strcmp(st->cols[i], name) == 0) return i;
    return -1;
}

/* Best "did you mean" among the metric forms. */
static void metric_hint(const study *st, const char *name, char *h, size_t n)
{
    int best = 5;
    char cand[160], bestc[160] = "";
    if (!st->netlist && !st->trans)
        for (int k = 0; k < st_gb_metric_count(); k++) {
            int e = sl_edit_distance(name, st_gb_metric_name(k));
            if (e < best) best = e, snprintf(bestc, sizeof bestc, "%s", st_gb_metric_name(k));
        }
    if (st->trans) {
        for (int k = 0; TR_RUN_METRICS[k]; k++) {
            int e = sl_edit_distance(name, TR_RUN_METRICS[k]);
            if (e < best) best = e, snprintf(bestc, sizeof bestc, "%s", TR_RUN_METRICS[k]);
        }
        for (int n1 = 0; n1 <= st->s->trans->nshifts; n1++)
            for (int k = 0; TR_SHIFT_METRICS[k]; k++) {
                if (n1) snprintf(cand, sizeof cand, "shift.%d.%s", n1, TR_SHIFT_METRICS[k]);
                else snprintf(cand, sizeof cand, "shift.*.%s", TR_SHIFT_METRICS[k]);
                int e = sl_edit_distance(name, cand);
                if (e < best) best = e, snprintf(bestc, sizeof bestc, "%s", cand);
            }
    }
    static const char *const OPS[] = {"max", "min", "final", "mean"};
    for (int o = 0; o < 4; o++)
        for (int c = 1; c < st->ncols; c++) {
            snprintf(cand, sizeof cand, "%s(%s)", OPS[o], st->cols[c]);
            int e = sl_edit_distance(name, cand);
            if (e < best) best = e, snprintf(bestc, sizeof bestc, "%s", cand);
        }
    if (bestc[0]) snprintf(h, n, " (did you mean %s?)", bestc);
    else h[0] = 0;
}

/* Parses one metric name into mt; msg on failure. */
static int parse_metric(const study *st, const char *raw, st_metric *mt, char *msg, size_t n)
{
    char name[96];
    snprintf(name, sizeof name, "%s", raw);
    memset(mt, 0, sizeof *mt);
    snprintf(mt->name, sizeof mt->name, "%s", name);
    static const char *const OPS[] = {"max", "min", "final", "mean"};
    char *open = strchr(name, '(');
    size_t len = strlen(name);
    if (open && len > 0 && name[len - 1] == ')') {
        name[len - 1] = 0;
        *open = 0;
        char col[96];
        snprintf(col, sizeof col, "%s", open + 1);
        for (int o = 0; o < 4; o++)
            if (strcmp(name, OPS[o]) == 0) {
                int c = col_index(st, trim(col));
                if (c <= 0) {
                    char h[200];
                    metric_hint(st, raw, h, sizeof h);
                    snprintf(msg, n, "%s: no trajectory column '%s'%s", raw, trim(col), h);
                    return -1;
                }
                mt->kind = MK_MAX + o;
                mt->col = c;
                snprintf(mt->name, sizeof mt->name, "%s(%s)", OPS[o], st->cols[c]);
                return 0;
            }
        snprintf(msg, n, "%s: unknown operation '%s' (max, min, final, mean)", raw, name);
        return -1;
    }
    if (st->trans) {
        if (tr_metric(st, name, mt) == 0) return 0;
        char h[200];
        metric_hint(st, raw, h, sizeof h);
        snprintf(msg, n, "unknown metric '%s'%s; a transmission has shift.N.FIELD (FIELD: "
                 "lockup_s, duration_s, lockup_error_pct, torque_phase_s, inertia_phase_s, "
                 "overshoot_pct, torque_hole_pct, peak_jerk, friction_energy_J; shift.*.FIELD "
                 "for every shift), energy.residual_pct, energy.motor_work_J, "
                 "gears.max_deviation_pct and OP(COLUMN)", raw, h);
        return -1;
    }
    if (!st->netlist)
        for (int k = 0; k < st_gb_metric_count(); k++)
            if (strcmp(name, st_gb_metric_name(k)) == 0) {
                mt->kind = MK_GB;
                mt->gb = k;
                return 0;
            }
    char h[200];
    metric_hint(st, raw, h, sizeof h);
    snprintf(msg, n, "unknown metric '%s'%s%s", raw, h,
             st->netlist ? "; a netlist model has max(COL), min(COL), final(COL), mean(COL)" : "");
    return -1;
}

static int add_metric(study *st, const char *name, const sc_kv *kv, sl_err *e)
{
    st_metric mt;
    char msg[600];
    if (parse_metric(st, name, &mt, msg, sizeof msg) != 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: %s", kv->file, kv->line, kv->section,
                         kv->key, msg);
    for (int i = 0; i < st->m; i++)
        if (strcmp(st->met[i].name, mt.name) == 0) return i;
    if (st->m >= ST_MAX_METRICS)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: more than %d metrics", kv->file,
                         kv->line, kv->section, kv->key, ST_MAX_METRICS);
    st->met[st->m] = mt;
    return st->m++;
}

/* Splits a comma list in place into at most max items; -1 when longer. */
static int split(char *v, char **items, int max)
{
    int n = 0;
    char *p = v;
    for (;;) {
        char *c = strchr(p, ',');
        if (c) *c = 0;
        if (n >= max) return -1;
        if (*trim(p)) items[n++] = trim(p);
        if (!c) break;
        p = c + 1;
    }
    return n;
}

/* Records the parameter names a netlist asks for (to check param.NAME). */
typedef struct asked {
    const scenario *s;
    char names[256][64];
    int n;
} asked;

static const char *ask_param(void *ctx, const char *name)
{
    asked *a = ctx;
    int seen = 0;
    for (int i = 0; i < a->n; i++)
        if (strcmp(a->names[i], name) == 0) seen = 1;
    if (!seen && a->n < 256) snprintf(a->names[a->n++], sizeof a->names[0], "%s", name);
    return sc_get(a->s, "param", name, NULL);
}

static int setup_columns(study *st, asked *ask, sl_err *e)
{
    const scenario *s = st->s;
    if (s->trans) {
        st->trans = 1;
        trun_columns(s->trans, &st->cols, &st->ncols);
        return 0;
    }
    st->netlist_path = netrun_netlist_path(s);
    if (!st->netlist_path) {
        st->ncols = GB_NCOLS;
        st->cols = sl_calloc(GB_NCOLS, sizeof(char *));
        for (int i = 0; i < GB_NCOLS; i++) st->cols[i] = sl_strdup(GB_COLUMNS[i]);
        return 0;
    }
    st->netlist = 1;
    ask->s = s;
    nl_model *m = nl_load(st->netlist_path, ask_param, ask, e);
    if (!m) return -1;
    st->ncols = nl_nout(m) + 1;
    st->cols = sl_calloc((size_t)st->ncols, sizeof(char *));
    st->cols[0] = sl_strdup("time_s");
    for (int i = 1; i < st->ncols; i++) st->cols[i] = sl_strdup(nl_out_name(m, i - 1));
    nl_free(&m);
    return 0;
}

static int parse_vary(study *st, const asked *ask, sl_err *e)
{
    const scenario *s = st->s;
    for (int i = 0; i < s->nkv; i++) {
        const sc_kv *kv = &s->kv[i];
        if (strcmp(kv->section, "vary") != 0) continue;
        if (st->d >= ST_MAX_INPUTS)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: more than %d varied keys",
                             kv->file, kv->line, kv->key, ST_MAX_INPUTS);
        st_input *in = &st->in[st->d];
        memset(in, 0, sizeof *in);
        snprintf(in->name, sizeof in->name, "%s", kv->key);
        in->file = kv->file;
        in->line = kv->line;
        char msg[600];
        if (parse_dist(kv->value, &in->d, msg, sizeof msg) != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: %s", kv->file, kv->line, kv->key,
                             msg);
        st->d++;
        if (strncmp(kv->key, "param.", 6) == 0) {
            in->is_param = 1;
            if (!st->netlist)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: param.NAME varies a netlist "
                                 "parameter, but the scenario has no [model] netlist", kv->file,
                                 kv->line, kv->key);
            int found = 0, best = 99, bi = -1;
            for (int k = 0; k < ask->n; k++) {
                if (strcmp(ask->names[k], kv->key + 6) == 0) found = 1;
                int dd = sl_edit_distance(kv->key + 6, ask->names[k]);
                if (dd < best) best = dd, bi = k;
            }
            if (!found)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: the netlist has no parameter "
                                 "'%s'%s%s%s", kv->file, kv->line, kv->key, kv->key + 6,
                                 bi >= 0 && best <= 4 ? " (did you mean param." : "",
                                 bi >= 0 && best <= 4 ? ask->names[bi] : "",
                                 bi >= 0 && best <= 4 ? "?)" : "");
            continue;
        }
        char h[300];
        if (st->trans && strncmp(kv->key, "sim.", 4) != 0) {
            /* a transmission: its own keys (and sim.*); the study gearbox's do nothing */
            int r = tr_key_check(s->trans, kv->key, h, sizeof h);
            if (r != 1)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: %s%s", kv->file, kv->line,
                                 kv->key, r < 0 ? "cannot be varied" : "unknown transmission key",
                                 h);
            in->is_tr = 1;
            char v[64];
            snprintf(v, sizeof v, "%.17g", typical(&in->d));
            const char *keys[1] = {kv->key}, *vals[1] = {v}, *files[1] = {kv->file};
            int lines[1] = {kv->line};
            sl_err ae = {0};
            tr_desc *t = tr_parse_over(s, 1, keys, vals, files, lines, &ae);
            if (!t)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: the distribution's median %s "
                                 "is refused: %s", kv->file, kv->line, kv->key, v, ae.msg);
            tr_free(&t);
            for (int k = 0; k < st->d - 1; k++)
                if (strcmp(st->in[k].name, in->name) == 0)
                    return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: varied twice", kv->file,
                                     kv->line, kv->key);
            continue;
        }
        if (!sc_key_check(kv->key, h, sizeof h))
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: unknown key%s", kv->file,
                             kv->line, kv->key, h);
        /* the distribution's median must be a value the key accepts */
        sc_params P = s->cases[0].P;
        char v[64];
        snprintf(v, sizeof v, "%.17g", typical(&in->d));
        sl_err ae = {0};
        if (sc_apply(&P, kv->key, v, &ae) != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: the distribution's median %s is "
                             "refused: %s", kv->file, kv->line, kv->key, v, ae.msg);
        for (int k = 0; k < st->d - 1; k++)
            if (strcmp(st->in[k].name, in->name) == 0)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: varied twice", kv->file,
                                 kv->line, kv->key);
    }
    return 0;
}

static int parse_study_keys(study *st, sl_err *e)
{
    const scenario *s = st->s;
    const sc_kv *kv;
    char where[300];
    for (int i = 0; i < s->nkv; i++) {
        kv = &s->kv[i];
        if (strcmp(kv->section, "study") != 0) continue;
        int ok = 0, best = 99, bi = 0;
        for (int k = 0; STUDY_KEYS[k]; k++) {
            if (strcmp(kv->key, STUDY_KEYS[k]) == 0) ok = 1;
            int dd = sl_edit_distance(kv->key, STUDY_KEYS[k]);
            if (dd < best) best = dd, bi = k;
        }
        if (!ok)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: study.%s: unknown key%s%s%s", kv->file,
                             kv->line, kv->key, best <= 4 ? " (did you mean study." : "",
                             best <= 4 ? STUDY_KEYS[bi] : "", best <= 4 ? "?)" : "");
    }
    const char *v = sc_get(s, "study", "method", &kv);
    st->method = SM_GRID;
    if (v) {
        static const char *const M[] = {"grid", "random", "lhs", "sobol", NULL};
        int k = -1;
        for (int j = 0; M[j]; j++)
            if (strcmp(v, M[j]) == 0) k = j;
        if (k < 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: study.method: expected grid, random, lhs "
                             "or sobol, got '%s'", kv->file, kv->line, v);
        st->method = k;
    } else {
        for (int i = 0; i < s->nkv; i++)
            if (strcmp(s->kv[i].section, "vary") == 0) st->method = SM_RANDOM;
    }
    struct { const char *key; long *lv; int *iv; long dflt, lo, hi; } ints[] = {
        {"samples", &st->samples, NULL, 0, 1, 2147483647L},
        {"levels", NULL, &st->levels, 3, 2, ST_MAX_LEVELS},
        {"band_points", NULL, &st->T, 201, 2, 100001},
        {"bootstrap", NULL, &st->bootstrap, 200, 0, 10000},
    };
    for (size_t j = 0; j < sizeof ints / sizeof ints[0]; j++) {
        v = sc_get(s, "study", ints[j].key, &kv);
        double x = (double)ints[j].dflt;
        if (v && (parse_num(v, &x) != 0 || x != floor(x) || x < (double)ints[j].lo ||
                  x > (double)ints[j].hi))
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: study.%s: expected an integer in [%ld, "
                             "%ld], got '%s'", kv->file, kv->line, ints[j].key, ints[j].lo,
                             ints[j].hi, v);
        if (ints[j].lv) *ints[j].lv = (long)x;
        else *ints[j].iv = (int)x;
    }
    v = sc_get(s, "study", "seed", &kv);
    st->seed = 1;
    if (v) {
        char *end;
        unsigned long long x = strtoull(v, &end, 10);
        if (end == v || *end || v[0] == '-')
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: study.seed: expected a non-negative "
                             "integer, got '%s'", kv->file, kv->line, v);
        st->seed = (uint64_t)x;
    }
    sc_where(s, "study", "samples", where, sizeof where);
    if (!where[0]) snprintf(where, sizeof where, "%s:0: ", s->path);
    static const long MINS[] = {0, 2, 2, 8};
    static const char *const WHY[] = {"", "random sampling needs 2 cases for a spread",
                                      "LHS needs 2 strata", "sobol needs N >= 8 base samples "
                                      "for the Saltelli estimators and their bootstrap"};
    if (st->method != SM_GRID && !sc_get(s, "study", "samples", NULL))
        return sl_seterr(e, SL_EXIT_INPUT, "%sstudy.samples: method %s needs samples = N", where,
                         study_method(st));
    if (st->method != SM_GRID && st->samples < MINS[st->method])
        return sl_seterr(e, SL_EXIT_INPUT, "%sstudy.samples: %ld is below the minimum %ld (%s)",
                         where, st->samples, MINS[st->method], WHY[st->method]);
    return 0;
}

static int parse_metrics_bands(study *st, sl_err *e)
{
    const scenario *s = st->s;
    const sc_kv *kv;
    const char *v = sc_get(s, "study", "metrics", &kv);
    static sc_kv dflt = {"study", "metrics", "", "(default)", 0};
    if (v) {
        char *buf = sl_strdup(v), *items[ST_MAX_METRICS + 1];
        int n = split(buf, items, ST_MAX_METRICS);
        if (n < 0) {
            free(buf);
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: study.metrics: more than %d metrics",
                             kv->file, kv->line, ST_MAX_METRICS);
        }
        for (int i = 0; i < n; i++) {
            if (st->trans && strncmp(items[i], "shift.*.", 8) == 0) {
                /* every shift of the drive */
                for (int k = 1; k <= s->trans->nshifts; k++) {
                    char nm[96];
                    snprintf(nm, sizeof nm, "shift.%d.%s", k, items[i] + 8);
                    if (add_metric(st, nm, kv, e) < 0) {
                        free(buf);
                        return -1;
                    }
                }
                continue;
            }
            if (add_metric(st, items[i], kv, e) < 0) {
                free(buf);
                return -1;
            }
        }
        free(buf);
    } else if (st->trans) {
        static const char *const D[] = {"duration_s", "torque_hole_pct", "peak_jerk", NULL};
        for (int i = 0; D[i]; i++)
            for (int k = 1; k <= s->trans->nshifts && st->m < ST_MAX_METRICS - 1; k++) {
                char nm[96];
                snprintf(nm, sizeof nm, "shift.%d.%s", k, D[i]);
                add_metric(st, nm, &dflt, e);
            }
        add_metric(st, "energy.residual_pct", &dflt, e);
    } else if (!st->netlist) {
        static const char *const D[] = {"overshoot_pct", "peak_output_rad_s", "lockup_time_s",
                                        "settling_time_s", "peak_output_accel_rad_s2",
                                        "clutch_energy_J", NULL};
        for (int i = 0; D[i]; i++) add_metric(st, D[i], &dflt, e);
    } else {
        for (int c = 1; c < st->ncols && st->m < 8; c++) {
            char nm[128];
            snprintf(nm, sizeof nm, "final(%s)", st->cols[c]);
            if (add_metric(st, nm, &dflt, e) < 0) return -1;
        }
    }
    v = sc_get(s, "study", "bands", &kv);
    char *buf = sl_strdup(v ? v : (st->netlist ? (st->ncols > 1 ? st->cols[1] : "") : "output_rad_s"));
    char *items[ST_MAX_BANDS + 1];
    int n = split(buf, items, ST_MAX_BANDS);
    if (n < 0) {
        free(buf);
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: study.bands: more than %d signals", kv->file,
                         kv->line, ST_MAX_BANDS);
    }
    for (int i = 0; i < n; i++) {
        int c = col_index(st, items[i]);
        if (c <= 0) {
            int best = 99, bi = 1;
            for (int k = 1; k < st->ncols; k++) {
                int dd = sl_edit_distance(items[i], st->cols[k]);
                if (dd < best) best = dd, bi = k;
            }
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: study.bands: no trajectory column '%s'%s%s%s",
                      kv ? kv->file : s->path, kv ? kv->line : 0, items[i],
                      best <= 4 ? " (did you mean " : "", best <= 4 ? st->cols[bi] : "",
                      best <= 4 ? "?)" : "");
            free(buf);
            return -1;
        }
        st->band_col[st->nb] = c;
        snprintf(st->band[st->nb], sizeof st->band[0], "%s", st->cols[c]);
        st->nb++;
    }
    free(buf);
    return 0;
}

static int parse_limits(study *st, sl_err *e)
{
    const scenario *s = st->s;
    st->p_exceed_max = 0.01;
    for (int i = 0; i < s->nkv; i++) {
        const sc_kv *kv = &s->kv[i];
        if (strcmp(kv->section, "limits") != 0) continue;
        double x;
        if (parse_num(kv->value, &x) != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: limits.%s: expected a number, got '%s'",
                             kv->file, kv->line, kv->key, kv->value);
        if (strcmp(kv->key, "p_exceed_max") == 0) {
            if (!(x > 0 && x < 1))
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: limits.p_exceed_max: a probability in "
                                 "(0, 1), got %g", kv->file, kv->line, x);
            st->p_exceed_max = x;
            continue;
        }
        if (st->nlim >= ST_MAX_LIMITS)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: limits.%s: more than %d limits", kv->file,
                             kv->line, kv->key, ST_MAX_LIMITS);
        int k = add_metric(st, kv->key, kv, e);
        if (k < 0) return -1;
        st->lim_metric[st->nlim] = k;
        st->lim_value[st->nlim] = x;
        st->nlim++;
    }
    return 0;
}

static int parse_trajectories(study *st, sl_err *e)
{
    const sc_kv *kv;
    const char *v = sc_get(st->s, "study", "trajectories", &kv);
    if (!v) {
        st->traj_keep = st->ncases <= 64 ? (int)st->ncases : 0;
        return 0;
    }
    long k;
    char *end;
    if (strcmp(v, "all") == 0) k = st->ncases;
    else if (strcmp(v, "none") == 0) k = 0;
    else if (strncmp(v, "first", 5) == 0 && (k = strtol(v + 5, &end, 10)) >= 0 && end != v + 5 &&
             *trim(end) == 0)
        ;
    else
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: study.trajectories: expected all, none or "
                         "first K, got '%s'", kv->file, kv->line, v);
    if (k > st->ncases) k = st->ncases;
    if (k > 100000)
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: study.trajectories: %ld trajectories would be "
                         "written (about 3.5 MB each); at most 100000 (use first K)", kv->file,
                         kv->line, k);
    st->traj_keep = (int)k;
    return 0;
}

/* Number of cases of the design, and the case cap. */
static int size_design(study *st, sl_err *e)
{
    const scenario *s = st->s;
    char where[300];
    sc_where(s, "study", "samples", where, sizeof where);
    if (!where[0]) sc_where(s, "study", "method", where, sizeof where);
    if (!where[0]) snprintf(where, sizeof where, "%s:0: ", s->path);
    double n = 0;
    if (st->method == SM_GRID) {
        if (st->d == 0) {
            n = s->ncases;
        } else {
            n = 1;
            for (int i = 0; i < st->d; i++) {
                const st_input *in = &st->in[i];
                if (in->d.kind == SD_DISCRETE) n *= in->d.nv;
                else if (in->d.kind == SD_UNIFORM) n *= st->levels;
                else
                    return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: vary.%s: method grid takes "
                                     "discrete(...) values or uniform(lo, hi) with study.levels "
                                     "points", in->file, in->line, in->name);
            }
        }
    } else {
        if (st->d == 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%sstudy.method: %s needs a [vary] section with "
                             "at least one distribution", where, study_method(st));
        n = st->method == SM_SOBOL ? (double)st->samples * (st->d + 2) : (double)st->samples;
        if (st->method == SM_SOBOL && 2 * st->d > SOBOL_MAX_DIMS)
            return sl_seterr(e, SL_EXIT_INPUT, "%sstudy.method: sobol supports at most %d varied "
                             "keys (the Saltelli design uses 2 Sobol dimensions per key and the "
                             "built-in Joe-Kuo table has %d), got %d", where, SOBOL_MAX_DIMS / 2,
                             SOBOL_MAX_DIMS, st->d);
    }
    if (st->method != SM_GRID || st->d > 0) {
        if (s->ncases != 1) {
            char w2[300];
            snprintf(w2, sizeof w2, "%s", where);
            return sl_seterr(e, SL_EXIT_INPUT, "%sstudy: a %s study varies one base case, but the "
                             "scenario expands to %d cases ([case.*] sections or comma lists); "
                             "remove them or use method = grid without [vary]", w2,
                             study_method(st), s->ncases);
        }
    }
    int cap = s->cases[0].P.sim.max_cases;
    if (n > cap) {
        if (st->method == SM_SOBOL)
            return sl_seterr(e, SL_EXIT_INPUT, "%sstudy.samples: the sobol design has N*(d+2) = "
                             "%ld*%d = %.0f cases, above sim.max_cases = %d (raise sim.max_cases)",
                             where, st->samples, st->d + 2, n, cap);
        return sl_seterr(e, SL_EXIT_INPUT, "%sstudy.samples: the %s study has %.0f cases, above "
                         "sim.max_cases = %d (raise sim.max_cases)", where, study_method(st), n,
                         cap);
    }
    st->ncases = (long)n;
    return 0;
}

study *study_load(const scenario *s, sl_err *e)
{
    study *st = sl_calloc(1, sizeof *st);
    st->s = s;
    (void)st_gb_metric_name(N_GB_FLAT); /* fill the name table before threads start */
    asked *ask = sl_calloc(1, sizeof *ask);
    int rc = -1;
    if (s->ncases < 1) {
        sl_seterr(e, SL_EXIT_INPUT, "%s: the scenario has no case", s->path);
        goto out;
    }
    if (parse_study_keys(st, e) != 0) goto out;
    if (setup_columns(st, ask, e) != 0) goto out;
    if (parse_vary(st, ask, e) != 0) goto out;
    if (parse_metrics_bands(st, e) != 0) goto out;
    if (parse_limits(st, e) != 0) goto out;
    if (size_design(st, e) != 0) goto out;
    if (parse_trajectories(st, e) != 0) goto out;
    for (int k = 0; k < 2 * ST_MAX_INPUTS; k++)
        st->sobol_shift[k] = (uint32_t)(st_mix(st->seed ^ (0x50B01ull << 20) ^ (uint64_t)k) >> 32);
    rc = 0;
out:
    free(ask);
    if (rc != 0) {
        study_free(&st);
        if (e && strncmp(e->msg, "--set:0: ", 9) == 0) { /* "--set key: message" */
            memmove(e->msg + 6, e->msg + 9, strlen(e->msg + 9) + 1);
            e->msg[5] = ' ';
        }
    }
    return st;
}

void study_free(study **sp)
{
    if (!sp || !*sp) return;
    study *st = *sp;
    for (int i = 0; i < st->d; i++) free(st->in[i].d.v);
    for (int i = 0; i < st->ncols; i++) free(st->cols[i]);
    free(st->cols);
    free(st->netlist_path);
    free(st);
    *sp = NULL;
}

long study_ncases(const study *st) { return st->ncases; }
int study_ninputs(const study *st) { return st->d; }
const char *study_input_name(const study *st, int i) { return st->in[i].name; }
int study_nmetrics(const study *st) { return st->m; }
const char *study_metric_name(const study *st, int i) { return st->met[i].name; }

const char *study_method(const study *st)
{
    static const char *const M[] = {"grid", "random", "lhs", "sobol"};
    return M[st->method];
}

/* ---- sampling ---------------------------------------------------------------------- */

void study_case_inputs(const study *st, long idx, double *x)
{
    int d = st->d;
    switch (st->method) {
    case SM_GRID: {
        long r = idx;
        for (int k = 0; k < d; k++) {
            const st_dist *D = &st->in[k].d;
            int nl = D->kind == SD_DISCRETE ? D->nv : st->levels;
            int l = (int)(r % nl);
            r /= nl;
            x[k] = D->kind == SD_DISCRETE ? D->v[l] : D->p[0] + (D->p[1] - D->p[0]) * l / (nl - 1);
        }
        break;
    }
    case SM_RANDOM:
        for (int k = 0; k < d; k++)
            x[k] = inv_cdf(&st->in[k].d, st_u01(st->seed, (uint64_t)idx, (uint64_t)k));
        break;
    case SM_LHS:
        for (int k = 0; k < d; k++) {
            uint64_t key = st_mix(st->seed * 0x9E3779B97F4A7C15ull + (uint64_t)k + 1);
            uint64_t stratum = permute((uint64_t)idx, (uint64_t)st->samples, key);
            double u = ((double)stratum + st_u01(st->seed ^ 0x4C4853ull, (uint64_t)idx,
                                                 (uint64_t)k)) / (double)st->samples;
            x[k] = inv_cdf(&st->in[k].d, u);
        }
        break;
    default: {
        /* Saltelli: per base sample j the rows A, B, AB_1..AB_d; A takes Sobol
        ** dimensions 0..d-1 and B d..2d-1 of point j+1 (the origin is skipped) */
        long j = idx / (d + 2);
        int r = (int)(idx % (d + 2));
        uint32_t pt = (uint32_t)(j + 1);
        for (int k = 0; k < d; k++) {
            int dim = (r == 1 || r == 2 + k) ? d + k : k;
            double u = sobol_coord(pt, dim, st->sobol_shift[dim]);
            /* keep u inside (0, 1): the 32-bit grid's cell centre */
            u += 0.5 / 4294967296.0;
            x[k] = inv_cdf(&st->in[k].d, u);
        }
        break;
    }
    }
}
