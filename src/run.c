/*
** run.c -- case execution, metrics, energy ledger and the run directory
** contract (design.md section 3). See run.h.
*/
#include "run.h"
#include "gz.h"
#include "matfile.h"

#include "gb_desc.h"
#include "netrun.h"
#include "trans_run.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

const char *const RUN_MEMBERS[6] = {"sun", "planet1", "planet2", "carrier", "ring", "output"};
static const int MEMBER_COL[6] = {GB_SUN, GB_P1, GB_P2, GB_CAR, GB_RING, GB_OUT};

/* Slip below this (rad/s) counts as locked. */
#define LOCK_SLIP 0.5

/*
** Streaming metrics. Every metric is folded into an accumulator as the solver
** delivers rows, so a case keeps no per-row storage: a run of any length
** holds only
**   - the rows of the last 0.5 s (a ring: steady_high is their mean once the
**     run ends and the last row is known), and
**   - the suffix-maximum and suffix-minimum "staircases" of the output speed
**     after the shift start: the rows greater (smaller) than every later row.
**     The last row outside the final +-1 % band (settling) is always on one of
**     them, so it is found exactly once the final speed is known. On a settling
**     signal they hold a few entries; a monotone drift adds one per row.
** The results are bit-identical to computing them from stored rows: the same
** sums in the same order, the same comparisons.
*/
typedef struct win_row {
    double t, v[6];
} win_row;

typedef struct stair {
    double *v, *t_next;     /* value of the row, time of the row after it (NAN: none yet) */
    long n, cap;
} stair;

/* Per-case working state while the solver delivers rows. */
typedef struct acc {
    gb_model *M;
    const sc_case *c;
    FILE *csv;
    void (*row_cb)(void *ctx, const double *row);
    void *cb_ctx;
    double q_last[32];
    double E0, E1;
    int have_E0;
    sl_err *e;
    /* streaming metrics */
    long n;                 /* rows seen */
    double ts;              /* shift start */
    double low_sum[6];
    long low_n;
    win_row *ring;          /* the last 0.5 s of rows */
    long r0, rn, rcap;
    double ring_from;       /* rows before this cannot be in the final 0.5 s */
    double t_last, prev_t, prev_acc;
    double peak, pacc, pjerk;
    int slip_pending;       /* the last row after ts slipped: lockup is the next row */
    int slip_seen;
    double lockup_t;
    double owc_release_t;
    stair hi, lo;
    char *wbuf;             /* CSV rows not yet written */
    size_t wlen;
    int scale[GB_NCOLS];    /* each column's decimal exponent (sl_fmt_g9_col) */
} acc;

static void ring_push(acc *a, double t, const double *row)
{
    /* drop rows that cannot be in [t_end - 0.5, t_end] since t_end >= t */
    while (a->rn > 0 && a->ring[a->r0].t < t - 0.5 - 1e-12) {
        if (++a->r0 == a->rcap) a->r0 = 0; /* no division per row */
        a->rn--;
    }
    if (a->rn == a->rcap) {
        long nc = a->rcap ? 2 * a->rcap : 1024;
        win_row *nr = sl_reallocarray(NULL, (size_t)nc, sizeof *nr);
        for (long i = 0; i < a->rn; i++) nr[i] = a->ring[(a->r0 + i) % a->rcap];
        free(a->ring);
        a->ring = nr;
        a->r0 = 0;
        a->rcap = nc;
    }
    long at = a->r0 + a->rn;
    win_row *w = &a->ring[at < a->rcap ? at : at - a->rcap];
    w->t = t;
    for (int k = 0; k < 6; k++) w->v[k] = row[MEMBER_COL[k]];
    a->rn++;
}

/* Adds row (value v, time t) to a staircase; sign +1 keeps suffix maxima,
** -1 suffix minima. */
static void stair_push(stair *s, double v, double t, int sign)
{
    if (s->n > 0) s->t_next[s->n - 1] = t;
    while (s->n > 0 && (sign > 0 ? s->v[s->n - 1] <= v : s->v[s->n - 1] >= v)) s->n--;
    if (s->n == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 256;
        s->v = sl_reallocarray(s->v, (size_t)s->cap, sizeof(double));
        s->t_next = sl_reallocarray(s->t_next, (size_t)s->cap, sizeof(double));
    }
    s->v[s->n] = v;
    s->t_next[s->n] = NAN;
    s->n++;
}

/* Room for n rows at once: a staircase grows by a row per output row on a
** monotone signal; growing it by doubling copies it (and faults in fresh
** pages) every time. The pages of the room are used only as it fills. */
static void stair_reserve(stair *s, long n)
{
    s->cap = n;
    s->v = sl_reallocarray(s->v, (size_t)n, sizeof(double));
    s->t_next = sl_reallocarray(s->t_next, (size_t)n, sizeof(double));
}

/* The latest staircase row with |v - fin| > band: its index in s, or -1. */
static long stair_last_out(const stair *s, double fin, double band)
{
    for (long i = s->n - 1; i >= 0; i--)
        if (fabs(s->v[i] - fin) > band) return i;
    return -1;
}

static void acc_row(acc *a, const double *row)
{
    double t = row[GB_T];
    if (t >= a->ts - 0.5 - 1e-12 && t <= a->ts + 1e-12) {
        for (int k = 0; k < 6; k++) a->low_sum[k] += row[MEMBER_COL[k]];
        a->low_n++;
    }
    if (t >= a->ring_from) ring_push(a, t, row);
    if (t >= a->ts) {
        double out = row[GB_OUT], ac = row[GB_OUT_ACC];
        if (out > a->peak) a->peak = out;
        if (fabs(ac) > a->pacc) a->pacc = fabs(ac);
        if (a->n > 0) {
            double dt = t - a->prev_t;
            if (dt > 0 && fabs(ac - a->prev_acc) / dt > a->pjerk) a->pjerk = fabs(ac - a->prev_acc) / dt;
        }
        if (a->slip_pending) {
            a->lockup_t = t;
            a->slip_pending = 0;
        }
        if (fabs(row[GB_SLIP]) >= LOCK_SLIP) {
            a->slip_seen = 1;
            a->slip_pending = 1;
            a->lockup_t = NAN;
        }
        if (isnan(a->owc_release_t) && row[GB_T_OWC] <= 1e-6 && t > a->ts) a->owc_release_t = t;
        stair_push(&a->hi, out, t, +1);
        stair_push(&a->lo, out, t, -1);
    }
    a->prev_t = t;
    a->prev_acc = row[GB_OUT_ACC];
    a->t_last = t;
    a->n++;
}

static void acc_free(acc *a)
{
    free(a->wbuf);
    free(a->ring);
    free(a->hi.v);
    free(a->hi.t_next);
    free(a->lo.v);
    free(a->lo.t_next);
}

/* Output rows are formatted into one 64 KiB buffer per case and written in
** whole chunks (one fwrite per chunk instead of one per row). Values keep the
** CSV contract's 9 significant digits (sl_fmt_g9's output), formatted as
** fixed-point numbers with each column's current precision (sl_fmt_g9_col);
** the two mode columns are small integers and take a direct path. A writer
** thread was not added: on the two shared cores formatting in parallel saves
** wall time but no CPU, and the CPU is what the benchmarks compare. */
#define WBUF_SIZE (1 << 16)

static void wbuf_flush(acc *a)
{
    if (a->wlen) fwrite(a->wbuf, 1, a->wlen, a->csv);
    a->wlen = 0;
}

static void fmt_row(acc *a, const double *row)
{
    if (a->wlen + 40 * GB_NCOLS > WBUF_SIZE) wbuf_flush(a);
    char *buf = a->wbuf + a->wlen;
    int w = 0;
    for (int i = 0; i < GB_NCOLS; i++) {
        double v = row[i];
        if ((i == GB_CL_MODE || i == GB_OWC_MODE) && v >= 0 && v <= 9 && v == (int)v)
            buf[w++] = (char)('0' + (int)v);
        else
            w += sl_fmt_g9_col(buf + w, v, &a->scale[i]);
        buf[w++] = ',';
    }
    buf[w - 1] = '\n';
    a->wlen += (size_t)w;
}

/* A batch of output points (sim.h out_n): the rows sampled together, then
** taken in order. */
static int on_output(void *ctx, bg_prog *p, int n, const double *t, const double *x,
                     const double *q)
{
    acc *a = ctx;
    double rows[SIM_BATCH * GB_NCOLS];
    const int nx = bg_nstates(p);
    gb_model_sample(a->M, n, t, x, rows);
    for (int r = 0; r < n; r++) {
        const double *row = rows + r * GB_NCOLS, *qr = r == n - 1 ? q : NULL;
        if (a->csv) fmt_row(a, row);
        if (a->row_cb) a->row_cb(a->cb_ctx, row);
        acc_row(a, row);
        /* the ledger needs the stored energy at the first and the last row
        ** only: the rows where the quadratures come (sim.h) */
        if (qr || !a->have_E0) {
            double E = bg_stored_energy(p, x + (size_t)r * nx);
            if (!a->have_E0) {
                a->E0 = E;
                a->have_E0 = 1;
            }
            a->E1 = E;
        }
        if (qr) memcpy(a->q_last, qr, sizeof(double) * (size_t)(4 + a->M->nR));
    }
    return 0;
}

/* Ledger powers: [0] into source (negative = delivered), [1] into load,
** [2] clutch, [3] one-way clutch, [4..] dampers. */
static void ledger_q(void *ctx, bg_prog *p, double t, const double *x, double *qd)
{
    gb_model *M = ctx;
    double xd[64];
    bg_rhs(p, t, x, xd);
    qd[0] = bg_node_power(p, M->n_src);
    qd[1] = bg_node_power(p, M->n_load);
    qd[2] = bg_node_power(p, M->n_clutch);
    qd[3] = bg_node_power(p, M->n_owc);
    for (int i = 0; i < M->nR; i++) qd[4 + i] = bg_node_power(p, M->n_Rs[i]);
}

static void compute_metrics(acc *a, run_metrics *m)
{
    double ts = a->ts, tend = a->n ? a->t_last : 0;
    for (int k = 0; k < 6; k++) {
        m->steady_low[k] = a->low_n ? a->low_sum[k] / (double)a->low_n : NAN;
        double s = 0;
        long n = 0;
        for (long i = 0; i < a->rn; i++) {
            const win_row *w = &a->ring[(a->r0 + i) % a->rcap];
            if (w->t >= tend - 0.5 - 1e-12 && w->t <= tend + 1e-12) {
                s += w->v[k];
                n++;
            }
        }
        m->steady_high[k] = n ? s / (double)n : NAN;
    }
    double fin = m->steady_high[5];
    m->peak_output = a->peak;
    m->overshoot_pct = 100 * (a->peak - fin) / fin;
    m->shift_start = ts;
    m->lockup_time = a->slip_seen ? a->lockup_t : NAN;
    m->shift_duration = m->lockup_time - ts;
    /* settling: the row after the last one outside the final band */
    double band = 0.01 * fabs(fin);
    long ih = stair_last_out(&a->hi, fin, band), il = stair_last_out(&a->lo, fin, band);
    if (ih < 0 && il < 0) {
        m->settling_time = 0;
    } else {
        /* the later of the two rows is the one whose successor came later, or has none */
        double th = ih >= 0 ? a->hi.t_next[ih] : -INFINITY, tl = il >= 0 ? a->lo.t_next[il] : -INFINITY;
        double tn = (isnan(th) || isnan(tl)) ? NAN : (th > tl ? th : tl);
        m->settling_time = tn - ts;
    }
    m->peak_accel = a->pacc;
    m->peak_jerk = a->pjerk;
    m->torque_phase_end = a->owc_release_t;
    m->torque_phase_s = m->torque_phase_end - ts;
    m->inertia_phase_s = m->lockup_time - m->torque_phase_end;
    /* ledger */
    gb_model *M = a->M;
    const double *q = a->q_last;
    m->W_motor = -q[0];
    m->W_load = q[1];
    m->clutch_energy = q[2];
    m->dE_stored = a->E1 - a->E0;
    m->ndiss = 0;
    double sum = 0;
    snprintf(m->diss_name[m->ndiss], 24, "clutch");
    m->diss[m->ndiss++] = q[2];
    snprintf(m->diss_name[m->ndiss], 24, "one_way_clutch");
    m->diss[m->ndiss++] = q[3];
    for (int i = 0; i < M->nR && m->ndiss < 24; i++) {
        snprintf(m->diss_name[m->ndiss], 24, "%s", bg_node_name(M->g, M->n_Rs[i]));
        m->diss[m->ndiss++] = q[4 + i];
    }
    for (int i = 0; i < m->ndiss; i++) sum += m->diss[i];
    m->residual = m->W_motor - (m->dE_stored + sum + m->W_load);
    m->residual_pct = m->W_motor != 0 ? 100 * m->residual / fabs(m->W_motor) : NAN;
    m->nstates = bg_nstates(M->prog);
}

/* A case's model, initial state and solver options (with its breakpoints). */
typedef struct case_setup {
    gb_model *M;
    int nx;
    double *x0, *atol;
    sim_opts o;
} case_setup;

static int case_open(const sc_case *c, case_setup *S, sl_err *e)
{
    memset(S, 0, sizeof *S);
    /* the model's tables are sized for the largest transmission: fresh pages */
    S->M = sl_calloc_pages(sizeof *S->M);
    if (gb_model_build(&c->P.gb, S->M, e) != 0) {
        sl_free_pages(S->M, sizeof *S->M);
        return -1;
    }
    S->nx = bg_nstates(S->M->prog);
    S->x0 = sl_calloc((size_t)S->nx, sizeof(double));
    S->atol = sl_calloc((size_t)S->nx, sizeof(double));
    bg_initial_state(S->M->prog, S->x0);
    bg_state_atol(S->M->prog, c->P.sim.atol_speed, c->P.sim.atol_torque, S->atol);
    S->o = run_sim_opts(&c->P.sim, c->P.sim.end, S->atol);
    S->o.breaks = S->M->breaks;
    S->o.nbreaks = S->M->nbreaks;
    return 0;
}

static void case_close(case_setup *S)
{
    free(S->x0);
    free(S->atol);
    gb_model_free(S->M);
    sl_free_pages(S->M, sizeof *S->M);
}

/* Runs one case; csv may be NULL. */
static int run_one(const sc_case *c, FILE *csv, run_metrics *m,
                   void (*row_cb)(void *ctx, const double *row), void *ctx, sl_err *e)
{
    memset(m, 0, sizeof *m);
    case_setup S;
    if (case_open(c, &S, e) != 0) return -1;
    gb_model *M = S.M;
    int rc = -1, nx = S.nx;
    double *x0 = S.x0;
    sim_opts o = S.o;
    o.nquad = 4 + M->nR;
    o.quad = ledger_q;
    o.quad_ctx = M;
    acc a = {0};
    a.ts = c->P.gb.t_shift;
    /* a completed run's last row is the last grid point, within one output
    ** step of the end: the final window starts after end - dt - 0.5 */
    a.ring_from = c->P.sim.end - 2 * c->P.sim.output_dt - 0.5 - 1e-6 * (1 + fabs(c->P.sim.end));
    /* the staircases hold at most the rows after the shift start */
    double rows_after = (c->P.sim.end - a.ts) / c->P.sim.output_dt + 4;
    if (rows_after > 256 && rows_after < (double)(1L << 24)) {
        stair_reserve(&a.hi, (long)rows_after);
        stair_reserve(&a.lo, (long)rows_after);
    }
    a.peak = -INFINITY;
    a.lockup_t = NAN;
    a.owc_release_t = NAN;
    a.M = M;
    a.c = c;
    a.csv = csv;
    a.row_cb = row_cb;
    a.cb_ctx = ctx;
    a.e = e;
    if (csv) {
        a.wbuf = sl_calloc(1, WBUF_SIZE);
        for (int i = 0; i < GB_NCOLS; i++) {
            fputs(GB_COLUMNS[i], csv);
            fputc(i + 1 < GB_NCOLS ? ',' : '\n', csv);
        }
    }
    o.out_n = on_output;
    rc = sim_run(M->prog, &o, x0, NULL, &a, &m->st, e);
    if (csv) wbuf_flush(&a);
    if (rc == 0) compute_metrics(&a, m);
    m->nstates = nx;
    acc_free(&a);
    case_close(&S);
    return rc;
}

int run_case_mem(const sc_case *c, run_metrics *m, void (*row_cb)(void *ctx, const double *row),
                 void *ctx, sl_err *e)
{
    return run_one(c, NULL, m, row_cb, ctx, e);
}

typedef struct rows_ctx {
    gb_model *M;
    void (*row_cb)(void *ctx, const double *row);
    void *cb_ctx;
} rows_ctx;

static int on_row_only(void *ctx, bg_prog *p, int n, const double *t, const double *x,
                       const double *q)
{
    (void)p;
    (void)q;
    rows_ctx *r = ctx;
    double rows[SIM_BATCH * GB_NCOLS];
    gb_model_sample(r->M, n, t, x, rows);
    if (r->row_cb)
        for (int i = 0; i < n; i++) r->row_cb(r->cb_ctx, rows + i * GB_NCOLS);
    return 0;
}

int run_case_rows(const sc_case *c, void (*row_cb)(void *ctx, const double *row), void *ctx,
                  sim_stats *st, sl_err *e)
{
    memset(st, 0, sizeof *st);
    case_setup S;
    if (case_open(c, &S, e) != 0) return -1;
    rows_ctx r = {S.M, row_cb, ctx};
    S.o.out_n = on_row_only;
    int rc = sim_run(S.M->prog, &S.o, S.x0, NULL, &r, st, e);
    case_close(&S);
    return rc;
}

/* ---- JSON writers -------------------------------------------------------- */

/* "key": number, preceded by ", " unless first. */
static void json_field(sl_buf *b, const char *key, double v, int first)
{
    sl_buf_printf(b, "%s\"%s\": ", first ? "" : ", ", key);
    sl_json_num(b, v);
}

static void json_members(sl_buf *b, const double *v)
{
    sl_buf_puts(b, "{");
    for (int k = 0; k < 6; k++) json_field(b, RUN_MEMBERS[k], v[k], k == 0);
    sl_buf_puts(b, "}");
}

void run_metrics_json(sl_buf *b, const sc_case *c, const run_metrics *m)
{
    sl_buf_puts(b, "{\n  \"case\": ");
    sl_json_str(b, c->id);
    sl_buf_puts(b, ",\n  \"steady_low\": ");
    json_members(b, m->steady_low);
    sl_buf_puts(b, ",\n  \"steady_high\": ");
    json_members(b, m->steady_high);
    struct { const char *k; double v; } f[] = {
        {"overshoot_pct", m->overshoot_pct}, {"peak_output_rad_s", m->peak_output},
        {"shift_start_s", m->shift_start}, {"lockup_time_s", m->lockup_time},
        {"shift_duration_s", m->shift_duration}, {"settling_time_s", m->settling_time},
        {"peak_output_accel_rad_s2", m->peak_accel}, {"peak_jerk_rad_s3", m->peak_jerk},
        {"clutch_energy_J", m->clutch_energy}, {"designed_shift_duration_s", c->P.gb.d_shift},
    };
    for (size_t i = 0; i < sizeof f / sizeof f[0]; i++) {
        sl_buf_printf(b, ",\n  \"%s\": ", f[i].k);
        sl_json_num(b, f[i].v);
    }
    sl_buf_puts(b, ",\n  \"phases\": {");
    json_field(b, "torque_phase_end_s", m->torque_phase_end, 1);
    json_field(b, "torque_phase_s", m->torque_phase_s, 0);
    json_field(b, "inertia_phase_s", m->inertia_phase_s, 0);
    json_field(b, "lockup_s", m->lockup_time, 0);
    sl_buf_puts(b, "},\n  \"energy\": {");
    json_field(b, "motor_work_J", m->W_motor, 1);
    json_field(b, "load_work_J", m->W_load, 0);
    json_field(b, "stored_change_J", m->dE_stored, 0);
    sl_buf_puts(b, ", \"dissipated_J\": {");
    for (int i = 0; i < m->ndiss; i++) json_field(b, m->diss_name[i], m->diss[i], i == 0);
    sl_buf_puts(b, "}");
    json_field(b, "residual_J", m->residual, 0);
    json_field(b, "residual_pct", m->residual_pct, 0);
    sl_buf_printf(b, "},\n  \"states\": %d,\n  \"solver\": {\"steps\": %ld, \"rhs_evals\": %ld, "
                  "\"jac_evals\": %ld, \"root_events\": %ld, \"restarts\": %ld, \"wall_ms\": ",
                  m->nstates, m->st.steps, m->st.rhs_evals, m->st.jac_evals, m->st.root_events,
                  m->st.restarts);
    sl_json_num(b, m->st.wall_ms);
    sl_buf_printf(b, ", \"warnings\": %ld, \"first_warning\": ", m->st.warnings);
    sl_json_str(b, m->st.first_warning);
    sl_buf_puts(b, "}\n}\n");
}

/* ---- scenario runner ----------------------------------------------------- */

typedef struct job {
    const scenario *s;
    const run_opts *o;
    run_case_result *res;
    pthread_mutex_t mu;
    int next, done;
    /* compact runs: same_as[i] is the earlier case with case i's resolved
    ** parameters (or -1), order[] runs those first, finished[] and cv let
    ** a repeated case wait for its original */
    int *same_as, *order, *finished;
    pthread_cond_t cv;
} job;

/* Every file a case directory can hold (gearbox and netlist cases). */
static const char *const CASE_FILES[] = {"trajectory.csv", "metrics.json", "scenario.ini",
                                         "events.csv", "trajectory.mat", "trajectory.csv.gz",
                                         NULL};

/* The finished case's trajectory.csv as trajectory.csv.gz (compact), or the
** stale .gz of an earlier report removed (plain run): only one of the two
** may stay, readers take the .csv first. */
static int finish_trajectory(const run_opts *o, const char *dir, sl_err *e)
{
    char *cp = sl_aprintf("%s/trajectory.csv", dir), *gp = sl_aprintf("%s/trajectory.csv.gz", dir);
    int rc = 0;
    if (o->compact) {
        size_t n = 0;
        char *text = sl_read_file(cp, SL_TABLE_MAX_FILE, &n, e);
        rc = text ? sl_gz_write(gp, text, n, SL_GZ_LEVEL, e) : -1;
        free(text);
        if (rc == 0) rc = sl_remove_output(cp, e);
    } else {
        rc = sl_remove_output(gp, e);
    }
    free(cp);
    free(gp);
    return rc;
}

/* A case with the resolved parameters of an earlier one (compact runs):
** waits for that case; when it succeeded, this one shares its metrics and
** trajectory (metrics.json and scenario.ini are its own, no trajectory
** file). Returns 1 when done so, 0 when the case must run by itself. */
static int repeat_case(job *J, int i, const char *dir, sl_err *e)
{
    int src = J->same_as[i];
    pthread_mutex_lock(&J->mu);
    while (!J->finished[src]) pthread_cond_wait(&J->cv, &J->mu);
    int ok = J->res[src].ok;
    pthread_mutex_unlock(&J->mu);
    if (!ok) return 0;
    const sc_case *c = &J->s->cases[i];
    run_case_result *r = &J->res[i];
    r->m = J->res[src].m;
    r->dup_of = src + 1;
    int rc = 0;
    for (int k = 0; rc == 0 && CASE_FILES[k]; k++) {
        if (!strcmp(CASE_FILES[k], "metrics.json") || !strcmp(CASE_FILES[k], "scenario.ini"))
            continue;
        char *p = sl_aprintf("%s/%s", dir, CASE_FILES[k]);
        rc = sl_remove_output(p, e);
        free(p);
    }
    sl_buf b = {0};
    if (rc == 0) {
        run_metrics_json(&b, c, &r->m);
        char *p = sl_aprintf("%s/metrics.json", dir);
        rc = sl_write_file_atomic(p, b.data, b.len, e);
        free(p);
        sl_buf_free(&b);
    }
    if (rc == 0) {
        sc_case_ini(c, &b);
        char *p = sl_aprintf("%s/scenario.ini", dir);
        rc = sl_write_file_atomic(p, b.data, b.len, e);
        free(p);
        sl_buf_free(&b);
    }
    if (rc != 0) {
        r->dup_of = 0;
        return -1;
    }
    r->ok = 1;
    return 1;
}

/* sim.formats = csv, mat: DIR/cases/CASE/trajectory.mat from the finished
** trajectory.csv (so gearbox and netlist cases get the same columns). */
static int write_mat(const scenario *s, const char *dir, sl_err *e)
{
    char *mp = sl_aprintf("%s/trajectory.mat", dir);
    if (!(sc_formats(s) & SC_FMT_MAT)) {
        unlink(mp); /* a stale one from an earlier run would not match the CSV */
        free(mp);
        return 0;
    }
    char *cp = sl_aprintf("%s/trajectory.csv", dir);
    sl_table t = {0};
    int rc = sl_table_read(cp, &t, e);
    if (rc == 0) rc = mat_write_table(mp, &t, NULL, NULL, e);
    sl_table_free(&t);
    free(cp);
    free(mp);
    return rc;
}

static void exec_case(job *J, int i)
{
    const sc_case *c = &J->s->cases[i];
    run_case_result *r = &J->res[i];
    sl_err e = {0};
    char *dir = sl_aprintf("%s/cases/%s", J->o->outdir, c->id);
    char *path = NULL;
    sl_atomic at;
    r->ok = 0;
    char *rel = sl_aprintf("cases/%s", c->id);
    int mrc = sl_mkdirs_in(J->o->outdir, rel, &e);
    free(rel);
    if (mrc != 0) goto fail;
    if (J->same_as && J->same_as[i] >= 0) {
        int rrc = repeat_case(J, i, dir, &e);
        if (rrc < 0) goto fail;
        if (rrc == 1) {
            free(dir);
            return;
        }
    }
    char *nlp = netrun_netlist_path(J->s);
    if (nlp) {
        /* a netlist model: its own columns and metrics */
        int nrc = netrun_case_st(J->s, c, nlp, dir, &r->m.st, &e);
        free(nlp);
        if (nrc != 0) goto fail;
        if (write_mat(J->s, dir, &e) != 0) goto fail;
        if (finish_trajectory(J->o, dir, &e) != 0) goto fail;
        r->ok = 1;
        r->netlist = 1;
        free(dir);
        return;
    }
    if (J->s->trans) {
        /* a transmission description: src/trans_run.c writes its own files */
        trun_result *tr = sl_calloc(1, sizeof *tr);
        int trc = trun_case(J->s, c, dir, tr, NULL, NULL, &e);
        r->m.st = tr->st_solver;
        free(tr);
        if (trc != 0) goto fail;
        if (finish_trajectory(J->o, dir, &e) != 0) goto fail;
        r->ok = 1;
        r->netlist = 1;
        free(dir);
        return;
    }
    path = sl_aprintf("%s/trajectory.csv", dir);
    if (sl_atomic_open(&at, path, &e) != 0) goto fail;
    setvbuf(at.fp, NULL, _IOFBF, 1 << 16);
    if (run_one(c, at.fp, &r->m, NULL, NULL, &e) != 0) {
        sl_atomic_abort(&at);
        unlink(path); /* a stale trajectory from an earlier run must not stay beside an error */
        goto fail;
    }
    if (sl_atomic_commit(&at, &e) != 0) goto fail;
    free(path);
    sl_buf b = {0};
    run_metrics_json(&b, c, &r->m);
    path = sl_aprintf("%s/metrics.json", dir);
    int wrc = sl_write_file_atomic(path, b.data, b.len, &e);
    sl_buf_free(&b);
    if (wrc != 0) goto fail;
    free(path);
    sc_case_ini(c, &b);
    path = sl_aprintf("%s/scenario.ini", dir);
    wrc = sl_write_file_atomic(path, b.data, b.len, &e);
    sl_buf_free(&b);
    if (wrc != 0) goto fail;
    if (write_mat(J->s, dir, &e) != 0) goto fail;
    if (finish_trajectory(J->o, dir, &e) != 0) goto fail;
    r->ok = 1;
    free(path);
    free(dir);
    return;
fail:
    r->ok = 0;
    r->code = e.code ? e.code : SL_EXIT_SOLVER;
    snprintf(r->error, sizeof r->error, "case %s: %s", c->id, e.msg);
    /* nothing of an earlier run may stay beside the error; only inside a case
    ** directory we created ourselves (never through a refused symlink) */
    for (int k = 0; mrc == 0 && CASE_FILES[k]; k++) {
        char *mp = sl_aprintf("%s/%s", dir, CASE_FILES[k]);
        sl_err ue = {0};
        sl_remove_output(mp, &ue); /* a refused special file stays; the case failed anyway */
        free(mp);
    }
    free(path);
    free(dir);
}

static void *worker(void *arg)
{
    job *J = arg;
    for (;;) {
        pthread_mutex_lock(&J->mu);
        int i = J->next < J->s->ncases ? J->next++ : -1;
        if (i >= 0 && J->order) i = J->order[i];
        pthread_mutex_unlock(&J->mu);
        if (i < 0) break;
        exec_case(J, i);
        pthread_mutex_lock(&J->mu);
        J->done++;
        if (J->finished) {
            J->finished[i] = 1;
            pthread_cond_broadcast(&J->cv);
        }
        if (!J->o->quiet) {
            const run_case_result *r = &J->res[i];
            if (isatty(2) && r->ok) {
                /* a bar on a terminal, plain lines otherwise */
                int n = J->s->ncases, w = 30, f = n ? J->done * w / n : w;
                fprintf(stderr, "\r[%.*s%*s] %d/%d %-24.24s", f,
                        "##############################", w - f, "", J->done, n,
                        J->s->cases[i].id);
                if (J->done == n) fputc('\n', stderr);
            } else if (r->ok && r->dup_of) {
                fprintf(stderr, "[%d/%d] case %s: the parameters of case %s, not run again\n",
                        J->done, J->s->ncases, J->s->cases[i].id,
                        J->s->cases[r->dup_of - 1].id);
            } else if (r->ok) {
                fprintf(stderr, "[%d/%d] case %s: %ld steps, %.1f ms\n", J->done, J->s->ncases,
                        J->s->cases[i].id, r->m.st.steps, r->m.st.wall_ms);
            } else {
                fprintf(stderr, "%s[%d/%d] %s\n", isatty(2) ? "\n" : "", J->done, J->s->ncases,
                        r->error);
            }
            if (r->m.st.warnings > 0) /* SUNDIALS' own messages, summarised */
                fprintf(stderr, "%sshiftlab: case %s: %ld solver warning%s, first: %s\n",
                        isatty(2) && r->ok && J->done < J->s->ncases ? "\n" : "",
                        J->s->cases[i].id, r->m.st.warnings, r->m.st.warnings == 1 ? "" : "s",
                        r->m.st.first_warning);
        }
        pthread_mutex_unlock(&J->mu);
    }
    return NULL;
}

static void manifest_json(sl_buf *b, const scenario *s, const run_opts *o,
                          const run_case_result *res)
{
    sl_buf_puts(b, "{\n  \"tool\": \"shiftlab\",\n  \"version\": \"" SL_VERSION "\",\n  \"scenario\": ");
    sl_json_str(b, s->path);
    sl_buf_puts(b, ",\n  \"scenario_name\": ");
    sl_json_str(b, s->name);
    sl_buf_printf(b, ",\n  \"scenario_hash\": \"%s\",\n  \"command\": ", s->hash);
    sl_json_str(b, o->cmdline ? o->cmdline : "");
    sl_buf_puts(b, ",\n  \"columns\": [");
    if (s->trans) {
        /* a transmission: its own trajectory columns */
        char **cn;
        int ncn;
        trun_columns(s->trans, &cn, &ncn);
        for (int i = 0; i < ncn; i++) {
            if (i) sl_buf_puts(b, ", ");
            sl_json_str(b, cn[i]);
        }
        trun_columns_free(&cn, &ncn);
    } else {
        for (int i = 0; i < GB_NCOLS; i++) {
            if (i) sl_buf_puts(b, ", ");
            sl_json_str(b, GB_COLUMNS[i]);
        }
    }
    sl_buf_puts(b, "],\n  \"cases\": [\n");
    for (int i = 0; i < s->ncases; i++) {
        const sc_case *c = &s->cases[i];
        sl_buf_puts(b, "    {\"id\": ");
        sl_json_str(b, c->id);
        sl_buf_puts(b, ", \"group\": ");
        sl_json_str(b, c->group);
        sl_buf_printf(b, ", \"status\": \"%s\"", res[i].ok ? "ok" : "failed");
        if (!res[i].ok) {
            sl_buf_puts(b, ", \"error\": ");
            sl_json_str(b, res[i].error);
            sl_buf_printf(b, ", \"exit_code\": %d", res[i].code);
        }
        sl_buf_puts(b, ", \"overrides\": {");
        for (int k = 0; k < c->nover; k++) {
            if (k) sl_buf_puts(b, ", ");
            sl_json_str(b, c->over_key[k]);
            sl_buf_puts(b, ": ");
            sl_json_str(b, c->over_val[k]);
        }
        sl_buf_puts(b, "}");
        /* compact: the trajectory file, maybe another case's */
        const char *tid = res[i].dup_of ? s->cases[res[i].dup_of - 1].id : c->id;
        const char *tname = o->compact ? "trajectory.csv.gz" : "trajectory.csv";
        if (res[i].ok && o->compact)
            sl_buf_printf(b, ", \"trajectory\": \"cases/%s/%s\"", tid, tname);
        sl_buf_puts(b, ", \"files\": ");
        if (res[i].ok && res[i].netlist)
            sl_buf_printf(b, "[\"cases/%s/%s\", \"cases/%s/metrics.json\", "
                          "\"cases/%s/events.csv\"]", tid, tname, c->id, c->id);
        else if (res[i].ok)
            sl_buf_printf(b, "[\"cases/%s/%s\", \"cases/%s/metrics.json\", "
                          "\"cases/%s/scenario.ini\"%s%s%s]", tid, tname, c->id, c->id,
                          sc_formats(s) & SC_FMT_MAT ? ", \"cases/" : "",
                          sc_formats(s) & SC_FMT_MAT ? c->id : "",
                          sc_formats(s) & SC_FMT_MAT ? "/trajectory.mat\"" : "");
        else
            sl_buf_puts(b, "[]");
        sl_buf_printf(b, "}%s\n", i + 1 < s->ncases ? "," : "");
    }
    sl_buf_puts(b, "  ]\n}\n");
}

/* Compact runs of the built-in gearbox (not a netlist, a transmission or
** MAT output): cases whose resolved parameters (the case's scenario.ini
** after its title line) equal an earlier case's share its run. Fills
** J->same_as, J->order (first every case that runs, then the repeats) and
** J->finished. */
static void repeats(job *J)
{
    const scenario *s = J->s;
    char *nlp = netrun_netlist_path(s);
    int netlist = nlp != NULL;
    free(nlp);
    if (netlist || s->trans || (sc_formats(s) & SC_FMT_MAT) || s->ncases < 2) return;
    int n = s->ncases;
    sl_buf *ini = sl_calloc((size_t)n, sizeof *ini);
    J->same_as = sl_calloc((size_t)n, sizeof *J->same_as);
    J->order = sl_calloc((size_t)n, sizeof *J->order);
    J->finished = sl_calloc((size_t)n, sizeof *J->finished);
    int k = 0;
    for (int i = 0; i < n; i++) {
        sc_case_ini(&s->cases[i], &ini[i]);
        J->same_as[i] = -1;
        const char *a = ini[i].data ? strchr(ini[i].data, '\n') : NULL;
        for (int j = 0; a && j < i && J->same_as[i] < 0; j++) {
            const char *b = J->same_as[j] < 0 && ini[j].data ? strchr(ini[j].data, '\n') : NULL;
            if (b && strcmp(a, b) == 0) J->same_as[i] = j;
        }
        if (J->same_as[i] < 0) J->order[k++] = i;
    }
    for (int i = 0; i < n; i++)
        if (J->same_as[i] >= 0) J->order[k++] = i;
    for (int i = 0; i < n; i++) sl_buf_free(&ini[i]);
    free(ini);
}

int run_scenario(const scenario *s, const run_opts *o, run_case_result *res, sl_err *e)
{
    if (sl_mkdirs_in(o->outdir, "cases", e) != 0) return sl_exit_code(e);
    sl_sweep_stale_tmp(o->outdir, 3); /* leftovers of a killed earlier run */
    /* the directory is incomplete from the first case on: an earlier run's
    ** manifest (old hash, every case "ok") must not survive a killed rerun */
    {
        char *mp = sl_aprintf("%s/manifest.json", o->outdir);
        int urc = sl_remove_output(mp, e);
        free(mp);
        if (urc != 0) return sl_exit_code(e);
    }
    job J = {s, o, res, PTHREAD_MUTEX_INITIALIZER, 0, 0, NULL, NULL, NULL,
             PTHREAD_COND_INITIALIZER};
    if (o->compact) repeats(&J);
    int nt = o->jobs < 1 ? 1 : o->jobs;
    if (nt > s->ncases) nt = s->ncases;
    if (nt <= 1) {
        worker(&J);
    } else {
        pthread_t th[64];
        if (nt > 64) nt = 64;
        int started = 0;
        for (int i = 0; i < nt; i++)
            if (pthread_create(&th[i], NULL, worker, &J) == 0) started++;
        if (started == 0) worker(&J);
        for (int i = 0; i < started; i++) pthread_join(th[i], NULL);
    }
    sl_buf b = {0};
    sc_resolved_ini(s, &b);
    char *sp = sl_aprintf("%s/scenario.ini", o->outdir);
    int src = sl_write_file_atomic(sp, b.data, b.len, e);
    free(sp);
    sl_buf_free(&b);
    if (src != 0) return sl_exit_code(e);
    manifest_json(&b, s, o, res);
    char *mp = sl_aprintf("%s/manifest.json", o->outdir);
    int rc = sl_write_file_atomic(mp, b.data, b.len, e);
    free(mp);
    sl_buf_free(&b);
    free(J.same_as);
    free(J.order);
    free(J.finished);
    if (rc != 0) return sl_exit_code(e);
    int worst = 0, first = -1;
    for (int i = 0; i < s->ncases; i++)
        if (!res[i].ok) {
            int c = res[i].code > 0 ? res[i].code : SL_EXIT_SOLVER;
            if (first < 0) first = i;
            if (c > worst) worst = c;
        }
    if (first >= 0) sl_seterr(e, worst, "%s", res[first].error);
    return worst;
}

sim_opts run_sim_opts(const sc_sim *S, double t_end, const double *atol)
{
    sim_opts o = {0};
    o.t0 = 0;
    o.t_end = t_end;
    o.dt_out = S->output_dt;
    o.rtol = S->rtol;
    o.atol_vec = atol;
    o.max_step = S->max_step;
    o.max_steps = S->max_steps;
    return o;
}
