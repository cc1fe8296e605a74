/*
** trans_run.c -- transmission cases: integrate, write the trajectory, the
** per-shift metrics, the steady ratios between shifts and the energy ledger
** (see trans_run.h).
*/
#include "trans_run.h"

#include "run.h"
#include "trans_build.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define LOCK_SLIP 0.5

typedef struct colmap {
    int n;
    char **name;
    /* column indices */
    int c_gear, c_shaft0, c_mem0, c_pl0, c_el0, c_tin, c_tout, c_oacc, c_vv, c_va, c_load;
    int npl;
} colmap;

static void add_col(colmap *C, char *name)
{
    C->name = sl_reallocarray(C->name, (size_t)C->n + 1, sizeof(char *));
    C->name[C->n++] = name;
}

static const char *planet_name(int type, int k)
{
    static const char *n[3][2] = {{"planet", ""}, {"inner", "outer"}, {"short", "long"}};
    return n[type][k];
}

static void make_columns(const tr_desc *t, colmap *C)
{
    memset(C, 0, sizeof *C);
    add_col(C, sl_strdup("time_s"));
    C->c_gear = C->n;
    add_col(C, sl_strdup("gear"));
    C->c_shaft0 = C->n;
    for (int i = 0; i < t->nshafts; i++) add_col(C, sl_aprintf("%s_rad_s", t->shaft[i].name));
    C->c_mem0 = C->n;
    for (int m = 0; m < t->nmembers; m++) add_col(C, sl_aprintf("%s_rad_s", t->mem_name[m]));
    C->c_pl0 = C->n;
    for (int s = 0; s < t->nsets; s++)
        for (int k = 0; k < (t->set[s].type == TR_SIMPLE ? 1 : 2); k++) {
            add_col(C, sl_aprintf("%s.%s_rad_s", t->set[s].name, planet_name(t->set[s].type, k)));
            C->npl++;
        }
    C->c_el0 = C->n;
    for (int e = 0; e < t->nelems; e++) {
        add_col(C, sl_aprintf("%s.torque_Nm", t->elem[e].name));
        add_col(C, sl_aprintf("%s.slip_rad_s", t->elem[e].name));
        add_col(C, sl_aprintf("%s.mode", t->elem[e].name));
    }
    C->c_tin = C->n;
    add_col(C, sl_strdup("input_torque_Nm"));
    C->c_tout = C->n;
    add_col(C, sl_strdup("output_torque_Nm"));
    C->c_oacc = C->n;
    add_col(C, sl_strdup("output_accel_rad_s2"));
    C->c_vv = C->c_va = C->c_load = -1;
    if (!t->veh.present) {
        C->c_load = C->n;
        add_col(C, sl_strdup("load_rad_s"));
    }
    if (t->veh.present) {
        C->c_vv = C->n;
        add_col(C, sl_strdup("vehicle_speed_m_s"));
        C->c_va = C->n;
        add_col(C, sl_strdup("vehicle_accel_m_s2"));
    }
}

static void free_columns(colmap *C)
{
    for (int i = 0; i < C->n; i++) free(C->name[i]);
    free(C->name);
}

void trun_columns(const tr_desc *t, char ***names, int *n)
{
    colmap C;
    make_columns(t, &C);
    *names = C.name;
    *n = C.n;
}

void trun_columns_free(char ***names, int *n)
{
    if (*names)
        for (int i = 0; i < *n; i++) free((*names)[i]);
    free(*names);
    *names = NULL;
    *n = 0;
}

static double gear_number(const tr_desc *t, int g)
{
    return strcmp(t->gear[g].name, "R") == 0 ? -1 : atof(t->gear[g].name);
}

/* The commanded gear at time t: the target of the last shift started. */
static int commanded(const tr_desc *t, double tm)
{
    int g = t->drive.launch;
    for (int k = 0; k < t->nshifts; k++)
        if (tm >= t->shift[k].start) g = t->shift[k].to;
    return g;
}

typedef struct rctx {
    tr_model *M;
    colmap *C;
    FILE *csv;
    double *rows;
    long n, cap;
    double *q_last;
    double E0, E1;
    int have_E0;
    void (*row_cb)(void *ctx, const double *row, int ncols);
    void *cb_ctx;
    double *xd;
} rctx;

static void sample(rctx *R, bg_prog *p, double tm, const double *x, double *row)
{
    tr_model *M = R->M;
    const tr_desc *t = M->t;
    colmap *C = R->C;
    bg_eval_all(p, tm, x);
    row[0] = tm;
    row[C->c_gear] = gear_number(t, commanded(t, tm));
    for (int i = 0; i < t->nshafts; i++) row[C->c_shaft0 + i] = bg_node_flow(p, M->j_shaft[i] >= 0 && M->n_shaft_I[i] >= 0 ? M->n_shaft_I[i] : M->j_shaft[i]);
    for (int i = 0; i < t->nshafts; i++)
        if (t->shaft[i].grounded) row[C->c_shaft0 + i] = 0;
    for (int m = 0; m < t->nmembers; m++) row[C->c_mem0 + m] = row[C->c_shaft0 + t->mem_shaft[m]];
    int pc = C->c_pl0;
    for (int s = 0; s < t->nsets; s++) {
        const tr_gearset *G = &t->set[s];
        double wc = row[C->c_shaft0 + t->mem_shaft[G->member[G->nmem - 1]]];
        for (int k = 0; k < (G->type == TR_SIMPLE ? 1 : 2); k++)
            row[pc++] = bg_node_flow(p, M->n_planet_I[s][k]) - wc;
    }
    for (int e = 0; e < t->nelems; e++) {
        int c = C->c_el0 + 3 * e;
        row[c] = bg_node_effort(p, M->n_elem[e]);
        row[c + 1] = bg_node_flow(p, M->n_elem[e]);
        int mode;
        if (t->elem[e].type == TR_OWC) {
            mode = M->law[e].mode == OWC_ENGAGED ? 2 : 0;
        } else if (t->elem[e].has_schedule) {
            double cap = sig_value(&M->cap[e], tm);
            mode = cap <= 0 ? 0 : (M->law[e].mode == CLUTCH_STUCK ? 2 : 1);
        } else {
            int zi = -1;
            for (int li = 0; li < bg_nlaws(p); li++) {
                int nd;
                const bg_law *L = bg_law_at(p, li, &nd, &zi);
                if (L == &M->claw[e].base) break;
                zi = -1;
            }
            double cap = trb_capacity(&M->claw[e], tm, row[c + 1], zi >= 0 ? x[zi] : 0);
            mode = cap <= 0 ? 0 : (M->claw[e].base.mode == CLUTCH_STUCK ? 2 : 1);
        }
        row[c + 2] = mode;
    }
    row[C->c_tin] = t->drive.speed_input || t->drive.motor_input ? -bg_node_effort(p, M->n_src)
                                                                 : trb_input_torque(M, tm);
    double Ts = bg_node_effort(p, M->n_kout) + bg_node_effort(p, M->n_rout);
    const double *xd = bg_last_xdot(p);
    double acc = M->x_load >= 0 ? xd[M->x_load] / bg_node_value(M->g, M->n_load_I) : NAN;
    if (t->veh.present) {
        row[C->c_tout] = Ts / t->veh.final_drive;
        row[C->c_oacc] = acc * t->veh.final_drive;
        row[C->c_vv] = bg_node_flow(p, M->n_load_I) * t->veh.wheel_r;
        row[C->c_va] = acc * t->veh.wheel_r;
    } else {
        row[C->c_tout] = Ts;
        row[C->c_oacc] = acc;
        row[C->c_load] = bg_node_flow(p, M->n_load_I);
    }
}

static int on_out(void *ctx, bg_prog *p, double tm, const double *x, const double *q)
{
    rctx *R = ctx;
    int nc = R->C->n;
    if (R->n == R->cap) {
        R->cap = R->cap ? 2 * R->cap : 4096;
        R->rows = sl_reallocarray(R->rows, (size_t)R->cap, sizeof(double) * (size_t)nc);
    }
    double *row = R->rows + R->n * nc;
    sample(R, p, tm, x, row);
    R->n++;
    if (R->csv) {
        char buf[40];
        for (int i = 0; i < nc; i++) {
            fwrite(buf, 1, (size_t)sl_fmt_g9(buf, row[i]), R->csv);
            fputc(i + 1 < nc ? ',' : '\n', R->csv);
        }
    }
    if (R->row_cb) R->row_cb(R->cb_ctx, row, nc);
    double E = bg_stored_energy(p, x);
    if (!R->have_E0) {
        R->E0 = E;
        R->have_E0 = 1;
    }
    R->E1 = E;
    if (q) memcpy(R->q_last, q, sizeof(double) * (size_t)(2 + R->M->t->nelems + R->M->nR));
    return 0;
}

/* Ledger powers: [0] into the engine source, [1] into the load, [2..] the
** shift elements, then the dampers. */
static void ledger(void *ctx, bg_prog *p, double tm, const double *x, double *qd)
{
    rctx *R = ctx;
    tr_model *M = R->M;
    bg_rhs(p, tm, x, R->xd);
    qd[0] = bg_node_power(p, M->n_src);
    qd[1] = bg_node_power(p, M->n_load);
    for (int e = 0; e < M->t->nelems; e++) qd[2 + e] = bg_node_power(p, M->n_elem[e]);
    for (int i = 0; i < M->nR; i++) qd[2 + M->t->nelems + i] = bg_node_power(p, M->n_R[i]);
}

/* ---- metrics ------------------------------------------------------------------ */

static double col_at(const rctx *R, long i, int c) { return R->rows[i * R->C->n + c]; }

static double mean_over(const rctx *R, int c, double t0, double t1)
{
    double s = 0;
    long n = 0;
    for (long i = 0; i < R->n; i++) {
        double tm = col_at(R, i, 0);
        if (tm >= t0 && tm <= t1) s += col_at(R, i, c), n++;
    }
    return n ? s / (double)n : NAN;
}

static void metrics(rctx *R, trun_result *res)
{
    tr_model *M = R->M;
    const tr_desc *t = M->t;
    colmap *C = R->C;
    double tend = R->n ? col_at(R, R->n - 1, 0) : 0;
    int accc = t->veh.present ? C->c_va : C->c_oacc;
    res->nshifts = t->nshifts;
    for (int k = 0; k < t->nshifts; k++) {
        const tr_shift *S = &t->shift[k];
        trun_shift *o = &res->sh[k];
        memset(o, 0, sizeof *o);
        o->from = S->from;
        o->to = S->to;
        o->start = S->start;
        o->designed = S->duration;
        double wend = k + 1 < t->nshifts ? t->shift[k + 1].start : tend;
        int son = C->c_el0 + 3 * S->on + 1, soff = C->c_el0 + 3 * S->off + 1;
        int toff = C->c_el0 + 3 * S->off;
        o->order = S->order;
        /* the offgoing element has let go below 1 % of its largest torque in the shift */
        double T_offmax = 0;
        for (long i = 0; i < R->n; i++) {
            double tm = col_at(R, i, 0);
            if (tm >= S->start && tm <= wend) T_offmax = fmax(T_offmax, fabs(col_at(R, i, toff)));
        }
        double thr = fmax(0.1, 0.01 * T_offmax);
        long last = -1, tpe = -1, sync = -1, held = -1;
        for (long i = 0; i < R->n; i++) {
            double tm = col_at(R, i, 0);
            if (tm < S->start || tm > wend) continue;
            if (fabs(col_at(R, i, son)) >= LOCK_SLIP) last = i;
            else if (sync < 0) sync = i;
            if (fabs(col_at(R, i, toff)) > thr) held = i;
            if (tpe < 0) {
                int released = t->elem[S->off].type == TR_OWC
                                   ? fabs(col_at(R, i, toff)) <= 1e-6
                                   : fabs(col_at(R, i, soff)) >= LOCK_SLIP;
                if (released) tpe = i;
            }
        }
        /* the shift is over when the oncoming element stays locked and the
        ** offgoing one has let go of its torque */
        double on_lock = last >= 0 && last + 1 < R->n ? col_at(R, last + 1, 0) : S->start;
        double off_rel = held >= 0 && held + 1 < R->n ? col_at(R, held + 1, 0) : S->start;
        o->lockup = fmax(on_lock, off_rel);
        o->duration = o->lockup - S->start;
        if (S->order == TR_INERTIA_FIRST) {
            /* the input reaches the new synchronous speed, then the handover */
            double ts = sync >= 0 ? col_at(R, sync, 0) : NAN;
            o->inertia_phase = ts - S->start;
            o->torque_phase = o->lockup - ts;
        } else {
            double tp = tpe >= 0 ? col_at(R, tpe, 0) : NAN;
            o->torque_phase = tp - S->start;
            o->inertia_phase = o->lockup - tp;
        }
        double D = S->duration;
        double pre = mean_over(R, C->c_tout, S->start - 0.3 * D, S->start);
        double post = mean_over(R, C->c_tout, o->lockup + 0.5 * D, fmin(o->lockup + D, wend));
        double tmax = -INFINITY, tmin = INFINITY, jerk = 0;
        for (long i = 1; i < R->n; i++) {
            double tm = col_at(R, i, 0);
            if (tm < S->start || tm > fmin(o->lockup + 0.5 * D, wend)) continue;
            double To = col_at(R, i, C->c_tout);
            tmax = fmax(tmax, To);
            if (tm <= o->lockup) tmin = fmin(tmin, To);
            double dt = tm - col_at(R, i - 1, 0);
            if (dt > 0) jerk = fmax(jerk, fabs(col_at(R, i, accc) - col_at(R, i - 1, accc)) / dt);
            for (int e = 0; e < t->nelems; e++) {
                int c = C->c_el0 + 3 * e;
                double p1 = col_at(R, i, c) * col_at(R, i, c + 1);
                double p0 = col_at(R, i - 1, c) * col_at(R, i - 1, c + 1);
                o->friction_J[e] += 0.5 * dt * (p0 + p1);
            }
        }
        o->overshoot_pct = 100 * (tmax - post) / fabs(post);
        o->torque_hole_pct = 100 * (pre - tmin) / fabs(pre);
        o->peak_jerk = jerk;
    }
    /* steady ratios between shifts: from 0.5 s (or the previous lock-up + 0.5
    ** of its duration) to the next shift start */
    res->nsteady = 0;
    for (int k = 0; k <= t->nshifts; k++) {
        trun_gear *G = &res->st[res->nsteady];
        G->gear = k == 0 ? t->drive.launch : t->shift[k - 1].to;
        G->t0 = k == 0 ? fmax(1.0, t->drive.launch_s * 2)
                       : res->sh[k - 1].lockup + 0.5 * t->shift[k - 1].duration;
        G->t1 = k < t->nshifts ? t->shift[k].start : tend;
        if (G->t1 <= G->t0) continue;
        double win = mean_over(R, C->c_shaft0 + t->input, G->t0, G->t1);
        double wout = mean_over(R, C->c_shaft0 + t->output, G->t0, G->t1);
        G->ratio = win / wout;
        G->table = t->gear[G->gear].ratio;
        /* worst sample ratio in the window */
        double worst = 0;
        for (long i = 0; i < R->n; i++) {
            double tm = col_at(R, i, 0);
            if (tm < G->t0 || tm > G->t1) continue;
            double r = col_at(R, i, C->c_shaft0 + t->input) / col_at(R, i, C->c_shaft0 + t->output);
            worst = fmax(worst, fabs(r / G->table - 1));
        }
        G->err_pct = 100 * worst;
        res->nsteady++;
    }
    /* ledger */
    const double *q = R->q_last;
    res->W_motor = -q[0];
    res->W_load = q[1];
    res->dE = R->E1 - R->E0;
    res->diss = 0;
    for (int i = 2; i < 2 + t->nelems + M->nR; i++) res->diss += q[i];
    res->residual = res->W_motor - (res->dE + res->diss + res->W_load);
    res->residual_pct = res->W_motor != 0 ? 100 * res->residual / fabs(res->W_motor) : NAN;
}

static void metrics_json(sl_buf *b, const sc_case *c, const tr_model *M, const trun_result *r,
                         const double *q)
{
    const tr_desc *t = M->t;
    sl_buf_puts(b, "{\n  \"case\": ");
    sl_json_str(b, c->id);
    sl_buf_puts(b, ",\n  \"model\": \"transmission\",\n  \"transmission\": ");
    sl_json_str(b, t->name);
    sl_buf_printf(b, ",\n  \"states\": %d,\n  \"gears\": [", r->nstates);
    for (int i = 0; i < r->nsteady; i++) {
        const trun_gear *G = &r->st[i];
        sl_buf_puts(b, i ? ",\n    {\"gear\": " : "\n    {\"gear\": ");
        sl_json_str(b, t->gear[G->gear].name);
        sl_buf_puts(b, ", \"from_s\": ");
        sl_json_num(b, G->t0);
        sl_buf_puts(b, ", \"to_s\": ");
        sl_json_num(b, G->t1);
        sl_buf_puts(b, ", \"ratio\": ");
        sl_json_num(b, G->ratio);
        sl_buf_puts(b, ", \"table_ratio\": ");
        sl_json_num(b, G->table);
        sl_buf_puts(b, ", \"max_deviation_pct\": ");
        sl_json_num(b, G->err_pct);
        sl_buf_puts(b, "}");
    }
    sl_buf_puts(b, "],\n  \"shifts\": [");
    for (int k = 0; k < r->nshifts; k++) {
        const trun_shift *S = &r->sh[k];
        sl_buf_puts(b, k ? ",\n    {\"from\": " : "\n    {\"from\": ");
        sl_json_str(b, t->gear[S->from].name);
        sl_buf_puts(b, ", \"to\": ");
        sl_json_str(b, t->gear[S->to].name);
        char cls[40];
        tr_shift_class(&t->shift[k], cls, sizeof cls);
        sl_buf_printf(b, ", \"class\": \"%s\", \"order\": \"%s\"", cls,
                      tr_order_name(S->order));
        struct { const char *k; double v; } f[] = {
            {"start_s", S->start}, {"lockup_s", S->lockup}, {"duration_s", S->duration},
            {"designed_duration_s", S->designed},
            {"lockup_error_pct", 100 * (S->duration - S->designed) / S->designed},
            {"torque_phase_s", S->torque_phase}, {"inertia_phase_s", S->inertia_phase},
            {"overshoot_pct", S->overshoot_pct}, {"torque_hole_pct", S->torque_hole_pct},
            {"peak_jerk", S->peak_jerk}};
        for (size_t i = 0; i < sizeof f / sizeof f[0]; i++) {
            sl_buf_printf(b, ", \"%s\": ", f[i].k);
            sl_json_num(b, f[i].v);
        }
        sl_buf_printf(b, ", \"peak_jerk_unit\": \"%s\", \"friction_energy_J\": {",
                      t->veh.present ? "m/s^3" : "rad/s^3");
        int first = 1;
        for (int e = 0; e < t->nelems; e++) {
            if (fabs(S->friction_J[e]) < 1e-9) continue;
            sl_buf_puts(b, first ? "" : ", ");
            sl_json_str(b, t->elem[e].name);
            sl_buf_puts(b, ": ");
            sl_json_num(b, S->friction_J[e]);
            first = 0;
        }
        sl_buf_puts(b, "}}");
    }
    sl_buf_puts(b, "],\n  \"energy\": {\"motor_work_J\": ");
    sl_json_num(b, r->W_motor);
    sl_buf_puts(b, ", \"load_work_J\": ");
    sl_json_num(b, r->W_load);
    sl_buf_puts(b, ", \"stored_change_J\": ");
    sl_json_num(b, r->dE);
    sl_buf_puts(b, ", \"dissipated_J\": {");
    for (int e = 0; e < t->nelems; e++) {
        sl_buf_puts(b, e ? ", " : "");
        sl_json_str(b, t->elem[e].name);
        sl_buf_puts(b, ": ");
        sl_json_num(b, q[2 + e]);
    }
    double damp = 0;
    for (int i = 0; i < M->nR; i++) damp += q[2 + t->nelems + i];
    sl_buf_puts(b, ", \"dampers_and_drag\": ");
    sl_json_num(b, damp);
    sl_buf_puts(b, "}, \"residual_J\": ");
    sl_json_num(b, r->residual);
    sl_buf_puts(b, ", \"residual_pct\": ");
    sl_json_num(b, r->residual_pct);
    sl_buf_printf(b, "},\n  \"solver\": {\"steps\": %ld, \"rhs_evals\": %ld, \"jac_evals\": %ld, "
                  "\"root_events\": %ld, \"restarts\": %ld, \"wall_ms\": ",
                  r->st_solver.steps, r->st_solver.rhs_evals, r->st_solver.jac_evals,
                  r->st_solver.root_events, r->st_solver.restarts);
    sl_json_num(b, r->st_solver.wall_ms);
    sl_buf_puts(b, "}\n}\n");
}

int trun_case(const scenario *s, const sc_case *c, const char *case_dir, trun_result *res,
              void (*row_cb)(void *ctx, const double *row, int ncols), void *ctx, sl_err *e)
{
    int own = 0;
    tr_desc *t = tr_for_case(s, c, &own, e);
    if (!t) {
        memset(res, 0, sizeof *res);
        return -1;
    }
    int rc = trun_case_desc(s, t, c, case_dir, res, row_cb, ctx, e);
    if (own) tr_free(&t);
    return rc;
}

int trun_case_desc(const scenario *s, const tr_desc *t, const sc_case *c, const char *case_dir,
                   trun_result *res, void (*row_cb)(void *ctx, const double *row, int ncols),
                   void *ctx, sl_err *e)
{
    memset(res, 0, sizeof *res);
    tr_model *M = sl_calloc(1, sizeof *M);
    if (trb_build(t, M, e) != 0) {
        free(M);
        return -1;
    }
    colmap C;
    make_columns(t, &C);
    res->ncols = C.n;
    int nx = bg_nstates(M->prog), nq = 2 + t->nelems + M->nR;
    double *x0 = sl_calloc((size_t)nx, sizeof(double));
    double *atol = sl_calloc((size_t)nx, sizeof(double));
    double *qlast = sl_calloc((size_t)nq, sizeof(double));
    double *xd = sl_calloc((size_t)nx, sizeof(double));
    bg_initial_state(M->prog, x0);
    bg_state_atol(M->prog, c->P.sim.atol_speed, c->P.sim.atol_torque, atol);
    sim_opts o = run_sim_opts(&c->P.sim, c->P.sim.end, atol);
    o.breaks = M->breaks;
    o.nbreaks = M->nbreaks;
    o.nquad = nq;
    o.quad = ledger;
    rctx R = {0};
    R.M = M;
    R.C = &C;
    R.q_last = qlast;
    R.row_cb = row_cb;
    R.cb_ctx = ctx;
    R.xd = xd;
    o.quad_ctx = &R;
    char *traj = NULL, *mp = NULL, *ip = NULL;
    sl_atomic A = {0};
    int rc = -1;
    if (case_dir) {
        traj = sl_path_join(case_dir, "trajectory.csv");
        mp = sl_path_join(case_dir, "metrics.json");
        ip = sl_path_join(case_dir, "scenario.ini");
        if (!traj || !mp || !ip) {
            sl_seterr(e, SL_EXIT_INPUT, "%s: bad case directory", case_dir);
            goto done;
        }
        if (sl_atomic_open(&A, traj, e) != 0) goto done;
        setvbuf(A.fp, NULL, _IOFBF, 1 << 16);
        R.csv = A.fp;
        for (int i = 0; i < C.n; i++) {
            fputs(C.name[i], A.fp);
            fputc(i + 1 < C.n ? ',' : '\n', A.fp);
        }
    }
    if (sim_run(M->prog, &o, x0, on_out, &R, &res->st_solver, e) != 0) {
        if (case_dir) {
            sl_atomic_abort(&A);
            unlink(traj);
        }
        goto done;
    }
    res->nstates = nx;
    metrics(&R, res);
    if (case_dir) {
        if (sl_atomic_commit(&A, e) != 0) goto done;
        sl_buf b = {0};
        metrics_json(&b, c, M, res, qlast);
        int w = sl_write_file_atomic(mp, b.data, b.len, e);
        sl_buf_free(&b);
        if (w != 0) goto done;
        sc_resolved_ini(s, &b);
        w = sl_write_file_atomic(ip, b.data, b.len, e);
        sl_buf_free(&b);
        if (w != 0) goto done;
    }
    rc = 0;
done:
    free(traj);
    free(mp);
    free(ip);
    free(R.rows);
    free(x0);
    free(atol);
    free(qlast);
    free(xd);
    free_columns(&C);
    trb_free(M);
    free(M);
    return rc;
}
