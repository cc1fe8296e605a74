/*
** report.c -- assembles the design-review report (see report.h). All text
** from inputs goes through the template engine's escaping; only fragments the
** tool generated itself (modal table, baseline diff) are inserted raw.
*/
#include "report.h"

#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <openssl/evp.h>

#include "figures.h"
#include "forkguard.h"
#include "modal.h"
#include "model.h"
#include "gb_desc.h"
#include "netrun.h"
#include "compare_junit.h"
#include "junit.h"
#include "limitcheck.h"
#include "refresult.h"
#include "study.h"
#include "tmpl.h"

static int model_views(const report_in *in, tmpl_val *root, sl_err *e);

static const char *fmtn(char *buf, size_t n, double v, const char *f)
{
    if (!isfinite(v)) snprintf(buf, n, "n/a");
    else snprintf(buf, n, f, v);
    return buf;
}

static int find_case(const scenario *s, const run_case_result *res, const char *id)
{
    for (int i = 0; i < s->ncases; i++)
        if (strcmp(s->cases[i].id, id) == 0) return res[i].ok ? i : -1;
    return -1;
}

/* ---- limits (src/limitcheck.c) --------------------------------------------- */

int report_limits(const scenario *s, const run_case_result *res, int *n_fail, sl_err *e)
{
    int n = 0;
    *n_fail = 0;
    int f = lim_eval(s, res, NULL, &n, e);
    if (f < 0) return -1;
    *n_fail = f;
    return n;
}

/* ---- helpers for template data -------------------------------------------- */

static void row3(tmpl_val *list, const char *name, const char *value, const char *unit)
{
    tmpl_val *m = tmpl_map();
    tmpl_set_str(m, "name", name);
    tmpl_set_str(m, "value", value);
    tmpl_set_str(m, "unit", unit);
    tmpl_add(list, m);
}

static void rownum(tmpl_val *list, const char *name, double v, const char *f, const char *unit)
{
    char b[64];
    row3(list, name, fmtn(b, sizeof b, v, f), unit);
}

/* snprintf into buf, returning buf (for one-line template values). */
__attribute__((format(printf, 3, 4))) static const char *tmpl_strf_buf(char *buf, size_t n,
                                                                       const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, n, fmt, ap);
    va_end(ap);
    return buf;
}

/* An image reference: the relative path, or a data URI in single-file mode. */
static int img_src(const report_in *in, const char *rel, char **out, sl_err *e)
{
    if (!in->single_file) {
        *out = sl_strdup(rel);
        return 0;
    }
    char *path = sl_path_join(in->outdir, rel);
    if (!path) return sl_seterr(e, SL_EXIT_INPUT, "%s: unsafe path", rel);
    size_t n;
    char *data = sl_read_file(path, 256u << 20, &n, e);
    free(path);
    if (!data) return -1;
    const char *mime = strstr(rel, ".webp")  ? "image/webp"
                       : strstr(rel, ".svg") ? "image/svg+xml"
                       : strstr(rel, ".mp4") ? "video/mp4"
                       : strstr(rel, ".gif") ? "image/gif"
                                             : "image/png";
    size_t enc = 4 * ((n + 2) / 3) + 1;
    char *b64 = sl_malloc(enc);
    EVP_EncodeBlock((unsigned char *)b64, (const unsigned char *)data, (int)n);
    free(data);
    *out = sl_aprintf("data:%s;base64,%s", mime, b64);
    free(b64);
    return 0;
}

/* One row of the study comparison. tol is the allowed |ours - ref| in the
** row's unit (the verdict of the row, also in the JUnit report); NAN marks a
** row that is only informational (the study contradicts itself there). */
static void study_row(tmpl_val *list, const char *q, const char *paper, double ours,
                      double ref, const char *f, double tol, const char *note)
{
    tmpl_val *m = tmpl_map();
    char b[64], d[64], t[64];
    int info = !isfinite(tol), pass = !info && isfinite(ours) && fabs(ours - ref) <= tol;
    if (info) snprintf(t, sizeof t, "informational");
    else snprintf(t, sizeof t, "± %.3g", tol);
    tmpl_set_str(m, "tol", t);
    tmpl_set_bool(m, "pass", pass);
    tmpl_set_bool(m, "info", info);
    tmpl_set_str(m, "verdict", info ? "info" : pass ? "pass" : "FAIL");
    tmpl_set_str(m, "quantity", q);
    tmpl_set_str(m, "study", paper);
    tmpl_set_str(m, "ours", fmtn(b, sizeof b, ours, f));
    if (isfinite(ref) && isfinite(ours) && ref != 0)
        snprintf(d, sizeof d, "%+.1f %%", 100 * (ours - ref) / fabs(ref));
    else if (isfinite(ref) && isfinite(ours))
        snprintf(d, sizeof d, "%+.3g", ours - ref);
    else
        snprintf(d, sizeof d, "-");
    tmpl_set_str(m, "diff", d);
    tmpl_set_str(m, "note", note);
    tmpl_add(list, m);
}

static void study_table(const report_in *in, tmpl_val *root)
{
    const scenario *s = in->s;
    const run_case_result *r = in->res;
    tmpl_val *L = tmpl_list();
    int b = find_case(s, r, "baseline");
    if (b < 0) b = find_case(s, r, "duration_2");
    const char *na = "case not in this scenario";
    if (b >= 0 && r[b].netlist) b = -1;
    if (b >= 0) {
        const run_metrics *m = &r[b].m;
        study_row(L, "low gear: sun speed (rad/s)", "628", m->steady_low[0], 628, "%.1f", 6.28, "");
        study_row(L, "low gear: P1 spin (rad/s)", "1615", fabs(m->steady_low[1]), 1615, "%.1f", 16.15,
                  "magnitude; P1 turns against the sun");
        study_row(L, "low gear: P2 spin (rad/s)", "1785", m->steady_low[2], 1785, "%.1f", 17.85, "");
        study_row(L, "low gear: carrier (rad/s)", "0", m->steady_low[3], 0, "%.3g", 0.5,
                  "held by the one-way clutch");
        study_row(L, "low gear: output (rad/s)", "314", m->steady_low[5], 314, "%.1f", 3.14, "");
        study_row(L, "low gear ratio", "2", m->steady_low[0] / m->steady_low[5], 2, "%.4f", 0.01, "");
        study_row(L, "high gear: output (rad/s)", "628", m->steady_high[5], 628, "%.1f", 6.28, "");
        study_row(L, "high gear ratio", "1", m->steady_high[0] / m->steady_high[5], 1, "%.4f", 0.01,
                  "");
        study_row(L, "high gear: planet spin (rad/s)", "0",
                  fmax(fabs(m->steady_high[1]), fabs(m->steady_high[2])), 0, "%.3g", 1,
                  "stick creep of the penalty clutch, T/K_f");
        /* the 2 s rows judge the case only when it shifts in 2 s */
        int two = fabs(s->cases[b].P.gb.d_shift - 2) < 1e-9;
        char nb[160];
        snprintf(nb, sizeof nb, "case %s shifts in %.3g s, not 2 s: informational",
                 s->cases[b].id, s->cases[b].P.gb.d_shift);
        study_row(L, "2 s shift: time to lock-up (s)", "about 2", m->shift_duration, 2, "%.3f",
                  two ? 0.1 : NAN, two ? "" : nb);
        study_row(L, "2 s shift: overshoot (%)", "2.4 (no significant)", m->overshoot_pct, 2.4,
                  "%.2f", two ? 0.5 : NAN, two ? "calibrated (driveline stiffness)" : nb);
    } else {
        study_row(L, "baseline", "-", NAN, NAN, "%g", NAN, na);
    }
    int c47 = find_case(s, r, "study_0.47"), c99 = find_case(s, r, "study_0.99");
    if (c47 >= 0) {
        study_row(L, "0.47 s shift: overshoot (%)", "10.2", r[c47].m.overshoot_pct, 10.2, "%.2f",
                  1.0, "");
        study_row(L, "0.47 s shift: peak output (rad/s)", "692", r[c47].m.peak_output, 692,
                  "%.1f", 6.92, "");
    }
    if (c99 >= 0) {
        study_row(L, "0.99 s shift: overshoot (%)", "5.3", r[c99].m.overshoot_pct, 5.3, "%.2f", 1.0,
                  "");
        study_row(L, "0.99 s shift: peak output (rad/s)", "661", r[c99].m.peak_output, 661,
                  "%.1f", 6.61, "");
    }
    const char *dn[3] = {"duration_0.5", "duration_1", "duration_2"};
    const double dv[3] = {6.8, 4.7, 2.4};
    const char *ds[3] = {"6.8", "4.7", "2.4"};
    for (int k = 0; k < 3; k++) {
        int c = find_case(s, r, dn[k]);
        if (c < 0) continue;
        char q[96];
        snprintf(q, sizeof q, "%s s shift: peak fluctuation (%%)", k == 0 ? "0.5" : k == 1 ? "1" : "2");
        study_row(L, q, ds[k], r[c].m.overshoot_pct, dv[k], "%.2f",
                  k == 0 ? NAN : k == 1 ? 1.0 : 0.5,
                  k == 0 ? "the study's 6.8 % at 0.5 s contradicts its 10.2 % at 0.47 s; we "
                           "match the 0.47/0.99/2 s reading"
                         : "");
    }
    /* trends */
    const char *grp[3] = {"damping", "stiffness", "inertia"};
    const char *want[3] = {"more damping: smaller, shorter vibration",
                           "more stiffness: smaller, shorter vibration",
                           "less inertia: smaller, shorter vibration"};
    for (int g = 0; g < 3; g++) {
        char id[3][32];
        int c[3];
        const char *v[3] = {"0.5", "1", "2"};
        for (int k = 0; k < 3; k++) {
            snprintf(id[k], sizeof id[k], "%s_%s", grp[g], v[k]);
            c[k] = find_case(s, r, id[k]);
        }
        if (c[0] < 0 || c[1] < 0 || c[2] < 0) continue;
        double o0 = r[c[0]].m.overshoot_pct, o1 = r[c[1]].m.overshoot_pct,
               o2 = r[c[2]].m.overshoot_pct;
        int ok = g < 2 ? (o0 > o1 && o1 > o2) : (o0 < o1 && o1 < o2);
        char ours[128];
        snprintf(ours, sizeof ours, "%.2f / %.2f / %.2f %% (x0.5/x1/x2): %s", o0, o1, o2,
                 ok ? "same trend" : "DIFFERENT trend");
        tmpl_val *m = tmpl_map();
        tmpl_set_str(m, "quantity", grp[g]);
        tmpl_set_str(m, "study", want[g]);
        tmpl_set_str(m, "ours", ours);
        tmpl_set_str(m, "diff", ok ? "agrees" : "differs");
        tmpl_set_str(m, "tol", "same trend");
        tmpl_set_bool(m, "pass", ok);
        tmpl_set_bool(m, "info", 0);
        tmpl_set_str(m, "verdict", ok ? "pass" : "FAIL");
        tmpl_set_str(m, "note", g == 1 ? "the study also says the period grows with stiffness; "
                                         "a stiffer spring shortens it, as ours does"
                                       : "");
        tmpl_add(L, m);
    }
    tmpl_set(root, "study", L);
}

static void case_tables(const report_in *in, tmpl_val *root)
{
    const scenario *s = in->s;
    tmpl_val *cases = tmpl_list(), *failed = tmpl_list(), *solver = tmpl_list();
    int nfailed = 0;
    for (int i = 0; i < s->ncases; i++) {
        const sc_case *c = &s->cases[i];
        const run_case_result *r = &in->res[i];
        tmpl_val *m = tmpl_map();
        tmpl_set_str(m, "id", c->id);
        tmpl_set_bool(m, "ok", r->ok);
        tmpl_set_str(m, "error", r->ok ? "" : r->error);
        sl_buf ov = {0};
        for (int k = 0; k < c->nover; k++)
            sl_buf_printf(&ov, "%s%s = %s", k ? ", " : "", c->over_key[k], c->over_val[k]);
        tmpl_set_str(m, "overrides", ov.data ? ov.data : "defaults");
        sl_buf_free(&ov);
        tmpl_val *rows = tmpl_list();
        if (r->ok && r->netlist) {
            row3(rows, in->s->trans ? "transmission (shift scorecard in section 2)" : "netlist model",
                 "see", "cases/<id>/metrics.json");
        } else if (r->ok) {
            const run_metrics *x = &r->m;
            rownum(rows, "overshoot", x->overshoot_pct, "%.3f", "%");
            rownum(rows, "peak output speed", x->peak_output, "%.2f", "rad/s");
            rownum(rows, "final output speed", x->steady_high[5], "%.2f", "rad/s");
            rownum(rows, "lock-up time", x->lockup_time, "%.3f", "s");
            rownum(rows, "shift duration (designed)", c->P.gb.d_shift, "%.3f", "s");
            rownum(rows, "shift duration (achieved)", x->shift_duration, "%.3f", "s");
            rownum(rows, "torque phase", x->torque_phase_s, "%.3f", "s");
            rownum(rows, "inertia phase", x->inertia_phase_s, "%.3f", "s");
            rownum(rows, "settling time after shift start (±1 %)", x->settling_time, "%.3f", "s");
            rownum(rows, "peak output acceleration", x->peak_accel, "%.1f", "rad/s²");
            rownum(rows, "peak output jerk", x->peak_jerk, "%.4g", "rad/s³");
            rownum(rows, "clutch friction energy", x->clutch_energy, "%.1f", "J");
            rownum(rows, "motor work", x->W_motor, "%.1f", "J");
            rownum(rows, "load work", x->W_load, "%.1f", "J");
            rownum(rows, "stored energy change", x->dE_stored, "%.1f", "J");
            for (int k = 0; k < x->ndiss; k++) {
                char nm[64];
                snprintf(nm, sizeof nm, "dissipated in %s", x->diss_name[k]);
                rownum(rows, nm, x->diss[k], "%.4g", "J");
            }
            rownum(rows, "energy-ledger residual", x->residual_pct, "%.2e", "% of motor work");
            tmpl_val *sv = tmpl_map();
            tmpl_set_str(sv, "id", c->id);
            tmpl_set_num(sv, "steps", (double)x->st.steps);
            tmpl_set_num(sv, "rhs", (double)x->st.rhs_evals);
            tmpl_set_num(sv, "jac", (double)x->st.jac_evals);
            tmpl_set_num(sv, "roots", (double)x->st.root_events);
            tmpl_set_num(sv, "restarts", (double)x->st.restarts);
            char w[32];
            tmpl_set_str(sv, "wall_ms", fmtn(w, sizeof w, x->st.wall_ms, "%.1f"));
            tmpl_add(solver, sv);
        } else {
            tmpl_val *f = tmpl_map();
            tmpl_set_str(f, "id", c->id);
            tmpl_set_str(f, "error", r->error);
            tmpl_add(failed, f);
            nfailed++;
        }
        tmpl_set(m, "rows", rows);
        tmpl_add(cases, m);
    }
    tmpl_set_bool(root, "has_failed", nfailed > 0);
    tmpl_set_num(root, "n_failed", nfailed);
    tmpl_set(root, "cases", cases);
    tmpl_set(root, "failed", failed);
    tmpl_set(root, "solver", solver);
}

static void gear_tables(const report_in *in, tmpl_val *root)
{
    const scenario *s = in->s;
    int b = 0;
    for (int i = 0; i < s->ncases; i++)
        if (strcmp(s->cases[i].id, "baseline") == 0) b = i;
    const sc_case *c = &s->cases[b];
    const gb_params *P = &c->P.gb;
    gb_derived D;
    sl_err e = {0};
    tmpl_val *g = tmpl_list(), *d = tmpl_list();
    char v[96];
    snprintf(v, sizeof v, "%d / %d / %d / %d", P->zs, P->zp1, P->zp2, P->zr);
    row3(g, "teeth sun / P1 / P2 / ring", v, "");
    rownum(g, "planet pairs", P->nplanets, "%.0f", "");
    rownum(g, "module", P->module_mm, "%.3g", "mm");
    rownum(g, "pressure angle", P->alpha_deg, "%.3g", "deg");
    rownum(g, "face width", P->face_mm, "%.3g", "mm");
    snprintf(v, sizeof v, "%.3g / %.3g / %.3g / %.3g", P->x_s, P->x_p1, P->x_p2, P->x_r);
    row3(g, "profile shift sun / P1 / P2 / ring", v, "");
    rownum(g, "Young's modulus", P->E_GPa, "%.4g", "GPa");
    rownum(g, "shear modulus G = E/(2(1+nu))", P->G_GPa, "%.4g", "GPa");
    rownum(g, "density", P->rho, "%.5g", "kg/m³");
    tmpl_set(root, "gear", g);
    if (gb_derive(P, &D, &e) == 0) {
        static const char *mn[3] = {"S-P1", "P1-P2", "P2-R"};
        for (int i = 0; i < 3; i++) {
            char nm[96];
            snprintf(nm, sizeof nm, "mesh %s: contact ratio εα", mn[i]);
            rownum(d, nm, D.mesh[i].eps_alpha, "%.4f", "");
            snprintf(nm, sizeof nm, "mesh %s: c'th / c' / cγα (ISO 6336-1 B)", mn[i]);
            snprintf(v, sizeof v, "%.3f / %.3f / %.3f", D.mesh[i].cth, D.mesh[i].cp,
                     D.mesh[i].cga);
            row3(d, nm, v, "N/(mm·µm)");
            snprintf(nm, sizeof nm, "mesh %s: stiffness, one pair / lumped", mn[i]);
            snprintf(v, sizeof v, "%.4g / %.4g", D.mesh[i].k_lin, D.k_mesh[i]);
            row3(d, nm, v, "N/m");
            snprintf(nm, sizeof nm, "mesh %s: torsional stiffness k·rb² at the first gear", mn[i]);
            rownum(d, nm, D.k_tors_sun[i], "%.4g", "N·m/rad");
            snprintf(nm, sizeof nm, "mesh %s: damping (lumped)", mn[i]);
            rownum(d, nm, D.c_mesh[i], "%.4g", "N·s/m");
        }
        rownum(d, "internal mesh clearance beyond T1", D.mesh[2].clearance_mm, "%.3f", "mm");
        snprintf(v, sizeof v, "%.2f / %.2f / %.2f", 1e3 * D.a1, 1e3 * D.a2, 1e3 * D.a3);
        row3(d, "centre distances a1 / a2 / a3", v, "mm");
        rownum(d, "angle P1-axis-P2", D.triangle_deg, "%.2f", "deg");
        snprintf(v, sizeof v, "%.2f / %.2f / %.2f / %.2f", 1e3 * D.rb_s, 1e3 * D.rb_p1,
                 1e3 * D.rb_p2, 1e3 * D.rb_r);
        row3(d, "base radii sun / P1 / P2 / ring", v, "mm");
        rownum(d, "inertia sun", D.J_s, "%.4g", "kg·m²");
        rownum(d, "inertia P1 (all planets, lumped)", D.J_p1, "%.4g", "kg·m²");
        rownum(d, "inertia P2 (all planets, lumped)", D.J_p2, "%.4g", "kg·m²");
        rownum(d, "inertia carrier (with planet orbit masses)", D.J_c, "%.4g", "kg·m²");
        rownum(d, "inertia ring", D.J_r, "%.4g", "kg·m²");
        rownum(d, "inertia output/load", D.J_o, "%.4g", "kg·m²");
        rownum(d, "effective inertia on the ring during the shift", D.J_eff_ring, "%.4g",
               "kg·m²");
        rownum(d, "input shaft stiffness GJ/L", D.k_in_shaft, "%.4g", "N·m/rad");
        rownum(d, "output shaft stiffness GJ/L", D.k_out_shaft, "%.4g", "N·m/rad");
        rownum(d, "output shaft + driveline in series", D.k_out, "%.4g", "N·m/rad");
        rownum(d, "shuffle mode (closed form, high gear)", D.shuffle_hz, "%.3f", "Hz");
        rownum(d, "clutch capacity held in the inertia phase", D.T_hold, "%.1f", "N·m");
    }
    tmpl_set(root, "derived", d);
    /* state-space summary from the compiled model */
    gb_model *M = sl_calloc(1, sizeof *M);
    tmpl_val *st = tmpl_list();
    if (gb_model_build(P, M, &e) == 0) {
        for (int i = 0; i < bg_nstates(M->prog); i++)
            row3(st, bg_state_name(M->prog, i), bg_state_unit(M->prog, i), "");
        tmpl_set_num(root, "nstates", bg_nstates(M->prog));
        sl_buf cb = {0};
        bg_describe(M->prog, &cb);
        tmpl_set_str(root, "causality", cb.data ? cb.data : "");
        sl_buf_free(&cb);
        gb_model_free(M);
    } else {
        tmpl_set_num(root, "nstates", 0);
        tmpl_set_str(root, "causality", e.msg);
    }
    free(M);
    tmpl_set(root, "states", st);
}

/* One row per declared limit (worst case, how many pass) for the summary,
** and one per limit and case for the details. */
static void limits_table(const report_in *in, tmpl_val *root)
{
    const scenario *s = in->s;
    tmpl_val *L = tmpl_list(), *S = tmpl_list();
    int any = 0, fails = 0;
    for (int i = 0; i < s->nkv; i++) {
        const sc_kv *kv = &s->kv[i];
        if (strcmp(kv->section, "limits") != 0) continue;
        int k = lim_index(kv->key);
        if (k < 0) continue;
        double lv = strtod(kv->value, NULL);
        int npass = 0, worst = -1;
        double wv = -INFINITY;
        for (int c = 0; c < s->ncases; c++) {
            tmpl_val *m = tmpl_map();
            char b[64];
            any = 1;
            tmpl_set_str(m, "case", s->cases[c].id);
            tmpl_set_str(m, "what", lim_what(k));
            tmpl_set_str(m, "limit", kv->value);
            int pass = 0;
            if (in->res[c].ok && !in->res[c].netlist) {
                double v = lim_value(&in->res[c].m, &s->cases[c], k);
                tmpl_set_str(m, "value", fmtn(b, sizeof b, v, "%.4g"));
                pass = v <= lv;
                if (!(v <= wv)) {
                    wv = v;
                    worst = c;
                }
            } else {
                tmpl_set_str(m, "value", "case failed");
                worst = c;
                wv = INFINITY;
            }
            if (!pass) fails++;
            npass += pass;
            tmpl_set_bool(m, "pass", pass);
            tmpl_add(L, m);
        }
        tmpl_val *r = tmpl_map();
        char b[96];
        tmpl_set_str(r, "what", lim_what(k));
        tmpl_set_str(r, "key", kv->key);
        tmpl_set_str(r, "limit", kv->value);
        tmpl_set_str(r, "worst_case", worst >= 0 ? s->cases[worst].id : "-");
        tmpl_set_str(r, "worst_value", isinf(wv) && wv > 0 ? "case failed"
                                                           : fmtn(b, sizeof b, wv, "%.4g"));
        snprintf(b, sizeof b, "%d of %d", npass, s->ncases);
        tmpl_set_str(r, "passing", b);
        tmpl_set_bool(r, "pass", npass == s->ncases);
        tmpl_add(S, r);
    }
    tmpl_set(root, "limits", L);
    tmpl_set(root, "limit_summary", S);
    tmpl_set_bool(root, "has_limits", any);
    tmpl_set_num(root, "limit_fails", fails);
    tmpl_set_bool(root, "limits_pass", fails == 0);
}

/* The animation's part of the tree (anim_* keys, has_anim, ...): set again
** by the report once its animation process has finished (report.h). */
int report_anim_data(const report_in *in, tmpl_val *root, sl_err *e)
{
    /* animation: the MP4 with its poster, the WebP as fallback, the contact sheet */
    tmpl_set_bool(root, "has_anim", in->anim_webp != NULL || in->anim_mp4 != NULL);
    {
        const char *rel[5] = {in->anim_webp, in->anim_sheet, in->anim_mp4, in->anim_poster,
                              in->anim_gif};
        static const char *key[5] = {"anim_webp", "anim_sheet", "anim_mp4", "anim_poster",
                                     "anim_gif"};
        static const char *has[5] = {"has_webp", "has_sheet", "has_mp4", "has_poster",
                                     "has_gif"};
        for (int i = 0; i < 5; i++) {
            char *src = NULL;
            if (rel[i] && img_src(in, rel[i], &src, e) != 0) return -1;
            tmpl_set_str(root, key[i], src ? src : "");
            tmpl_set_bool(root, has[i], src != NULL);
            free(src);
        }
        /* plain relative names for the download links (also in single-file mode) */
        tmpl_set_bool(root, "anim_links", !in->single_file); /* one file: no links out */
        tmpl_set_str(root, "anim_mp4_file", in->anim_mp4 ? in->anim_mp4 : "");
        tmpl_set_str(root, "anim_gif_file", in->anim_gif ? in->anim_gif : "");
    }
    tmpl_set_str(root, "anim_note", in->anim_note ? in->anim_note : "");
    {
        char v[64];
        tmpl_set(root, "anim_frames", tmpl_strf("%d", in->anim_frames));
        double ts = in->anim_time_scale;
        snprintf(v, sizeof v, "%.3g", ts > 0 ? 1 / ts : 0);
        tmpl_set_str(root, "anim_slowdown", v);
        snprintf(v, sizeof v, "%.4g", ts);
        tmpl_set_str(root, "anim_time_scale", v);
        snprintf(v, sizeof v, "%.3g", in->anim_spin_scale);
        tmpl_set_str(root, "anim_spin_scale", v);
        tmpl_set_str(root, "anim_size", tmpl_strf_buf(v, sizeof v, "%dx%d", in->anim_width,
                                                      in->anim_height));
        /* the contact sheet (4 frames across, each a quarter of the frame's
        ** width) at its own width, up to the 960 px the page gives it */
        int sw = in->anim_width / 4 * 4;
        tmpl_set(root, "anim_sheet_w", tmpl_strf("%d", sw > 0 && sw < 960 ? sw : 960));
        tmpl_set_str(root, "anim_mp4_mb", tmpl_strf_buf(v, sizeof v, "%.1f", in->anim_mp4_mb));
        tmpl_set_str(root, "anim_title_s", tmpl_strf_buf(v, sizeof v, "%.3g", in->anim_title_s));
        tmpl_set_str(root, "anim_chapters", tmpl_strf_buf(v, sizeof v, "%d", in->anim_chapters));
        tmpl_set_str(root, "anim_gif_choice", in->anim_gif_choice ? in->anim_gif_choice : "");
        int note = in->anim_size_note && in->anim_size_note[0];
        tmpl_set_bool(root, "has_size_note", note);
        tmpl_set_str(root, "anim_size_note", note ? in->anim_size_note : "");
    }
    return 0;
}

tmpl_val *report_data(const report_in *in, sl_err *e)
{
    const scenario *s = in->s;
    tmpl_val *root = tmpl_map();
    const char *title = sc_get(s, "report", "title", NULL);
    tmpl_set_str(root, "title", title ? title : s->name);
    tmpl_set_str(root, "scenario_name", s->name);
    tmpl_set_str(root, "scenario_path", s->path);
    const char *desc = sc_get(s, "scenario", "description", NULL);
    tmpl_set_str(root, "description", desc ? desc : "");
    tmpl_set_str(root, "hash", s->hash);
    tmpl_set_str(root, "command", in->cmdline ? in->cmdline : "");
    tmpl_set_str(root, "version", SL_VERSION);
    time_t now = time(NULL);
    const char *sde = getenv("SOURCE_DATE_EPOCH");
    if (sde && *sde) now = (time_t)strtoll(sde, NULL, 10);
    struct tm tmv;
    gmtime_r(&now, &tmv);
    char date[64];
    strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", &tmv);
    tmpl_set_str(root, "date", date);
    tmpl_set_num(root, "ncases", s->ncases);
    limits_table(in, root);
    study_table(in, root);
    /* figures */
    tmpl_val *F = tmpl_list();
    for (int i = 0; i < in->nfigs; i++) {
        tmpl_val *m = tmpl_map();
        char *src = NULL;
        if (img_src(in, in->figs[i].file, &src, e) != 0) {
            tmpl_free(&m);
            goto out;
        }
        tmpl_set_str(m, "src", src);
        free(src);
        tmpl_set_str(m, "file", in->figs[i].file);
        tmpl_set_str(m, "svg", in->figs[i].svg);
        tmpl_set_bool(m, "has_svg", in->figs[i].svg[0] != 0 && !in->single_file);
        tmpl_set_str(m, "title", in->figs[i].title);
        tmpl_set_str(m, "caption", in->figs[i].caption);
        tmpl_set_str(m, "name", in->figs[i].name);
        tmpl_add(F, m);
    }
    tmpl_set(root, "figures", F);
    tmpl_set_bool(root, "has_figures", in->nfigs > 0);
    /* the study's Robustness section */
    tmpl_set_bool(root, "has_robustness", in->robustness_html != NULL);
    tmpl_set_str(root, "robustness_html", in->robustness_html ? in->robustness_html : "");
    tmpl_val *RF = tmpl_list();
    for (int i = 0; i < in->nstudy_figs; i++) {
        tmpl_val *m = tmpl_map();
        char *src = NULL;
        if (img_src(in, in->study_figs[i].file, &src, e) != 0) {
            tmpl_free(&m);
            tmpl_free(&RF);
            goto out;
        }
        tmpl_set_str(m, "src", src);
        free(src);
        tmpl_set_str(m, "svg", in->study_figs[i].svg);
        tmpl_set_bool(m, "has_svg", in->study_figs[i].svg[0] != 0 && !in->single_file);
        tmpl_set_str(m, "title", in->study_figs[i].title);
        tmpl_set_str(m, "caption", in->study_figs[i].caption);
        tmpl_set_str(m, "name", in->study_figs[i].name);
        tmpl_add(RF, m);
    }
    tmpl_set(root, "robustness_figures", RF);
    if (report_anim_data(in, root, e) != 0) goto out;
    case_tables(in, root);
    gear_tables(in, root);
    if (model_views(in, root, e) != 0) goto out;
    tmpl_set_bool(root, "has_trans", in->trans_html != NULL);
    tmpl_set_str(root, "trans_html", in->trans_html ? in->trans_html : "");
    tmpl_set_bool(root, "has_baseline", in->baseline_html != NULL);
    tmpl_set_str(root, "baseline_html", in->baseline_html ? in->baseline_html : "");
    return root;
out:
    tmpl_free(&root);
    return NULL;
}

int report_render(const report_in *in, tmpl_val *root, sl_err *e)
{
    int rc = -1;
    /* stylesheet inline, so the page is one file plus its images */
    {
        char *cssp = sl_aprintf("%s/report.css", in->templates);
        char *css = sl_read_file(cssp, 1 << 20, NULL, e);
        free(cssp);
        if (!css) goto out;
        tmpl_set_str(root, "css", css);
        free(css);
    }
    sl_buf html = {0};
    if (tmpl_render_file(in->templates, "report.html", root, &html, e) != 0) {
        sl_buf_free(&html);
        goto out;
    }
    char *ip = sl_aprintf("%s/index.html", in->outdir);
    rc = sl_write_file_atomic(ip, html.data, html.len, e);
    free(ip);
    sl_buf_free(&html);
out:
    return rc;
}

int report_write(const report_in *in, sl_err *e)
{
    tmpl_val *root = report_data(in, e);
    if (!root) return -1;
    int rc = report_render(in, root, e);
    tmpl_free(&root);
    return rc;
}

void report_junit(const report_in *in, const tmpl_val *data, junit *j)
{
    const scenario *s = in->s;
    lim_check *L = NULL;
    int n = 0;
    sl_err e = {0};
    if (lim_eval(s, in->res, &L, &n, &e) < 0) n = 0;
    lim_junit(j, s, in->res, L, n);
    free(L);
    if (in->reference) ref_junit(in->reference, j);
    if (in->baseline) cmp_junit(in->baseline, j);
    const tmpl_val *st = tmpl_get(data, "study");
    if (!tmpl_len(st)) return;
    char sn[200], cn[200], msg[1200], b1[64], b2[64], b3[64], b4[64], b5[64], b6[64];
    snprintf(sn, sizeof sn, "%s.study", s->name);
    junit_suite(j, sn);
    for (size_t i = 0; i < tmpl_len(st); i++) {
        const tmpl_val *r = tmpl_at(st, i);
        snprintf(cn, sizeof cn, "%s.study", s->name);
        const char *q = tmpl_text(r, "quantity", b1, sizeof b1);
        snprintf(msg, sizeof msg, "%s: study %s, ours %s, difference %s, tolerance %s%s%s", q,
                 tmpl_text(r, "study", b2, sizeof b2), tmpl_text(r, "ours", b3, sizeof b3),
                 tmpl_text(r, "diff", b4, sizeof b4), tmpl_text(r, "tol", b5, sizeof b5),
                 *tmpl_text(r, "note", b6, sizeof b6) ? "; " : "", tmpl_text(r, "note", b6, sizeof b6));
        int info = tmpl_truthy(r, "info"), pass = tmpl_truthy(r, "pass");
        int stt = info ? JUNIT_SKIPPED : pass ? JUNIT_PASS : JUNIT_FAILURE;
        junit_case(j, cn, q, 0, stt, stt == JUNIT_PASS ? NULL : msg, stt == JUNIT_PASS ? msg : NULL);
    }
}

/* ---- model views ------------------------------------------------------------ */

/* Writes DIR/model/bondgraph.dot and, where Graphviz is installed,
** bondgraph.svg (atomically). Returns 1 when the SVG exists, 0 when it could
** not be drawn, -1 with *pe when DIR/model cannot be written safely (a
** symlink, a FIFO: the safe-path layer of util.h). */
static int bondgraph(const sc_case *c, const char *out, sl_err *pe)
{
    sl_err e = {0};
    if (sl_mkdirs_in(out, "model", pe) != 0) return -1;
    gb_model *M = sl_calloc(1, sizeof *M);
    int ok = 0;
    if (gb_model_build(&c->P.gb, M, &e) == 0) {
        sl_buf b = {0};
        model_dot(M->g, M->prog, "double-planetary gearbox", &b);
        char *dp = sl_aprintf("%s/model/bondgraph.dot", out);
        char *sp = sl_aprintf("%s/model/bondgraph.svg", out);
        char *tp = sl_tmp_name(sp);
        if (sl_write_file_atomic(dp, b.data, b.len, pe) != 0 || sl_check_out_file(sp, pe) != 0)
            ok = -1;
        else if (access("/usr/bin/dot", X_OK) == 0) {
            pid_t pid = sl_fork("report: dot");
            if (pid == 0) {
                int fd = open("/dev/null", O_WRONLY);
                if (fd >= 0) dup2(fd, 2);
                execl("/usr/bin/dot", "dot", "-Tsvg", "-o", tp, dp, (char *)NULL);
                _exit(127);
            }
            int st = 0;
            if (pid > 0 && waitpid(pid, &st, 0) == pid && WIFEXITED(st) && WEXITSTATUS(st) == 0 &&
                rename(tp, sp) == 0)
                ok = 1;
            else
                unlink(tp);
        }
        free(dp);
        free(sp);
        free(tp);
        sl_buf_free(&b);
        gb_model_free(M);
    }
    free(M);
    return ok;
}

/* The modal analysis of case c per gear state: the table, the closed-form
** shuffle mode, or why it failed (templates/report.html words it). */
static void modal_section(const sc_case *c, tmpl_val *root)
{
    modal_result mr[3];
    gb_derived D;
    sl_err me = {0};
    memset(mr, 0, sizeof mr);
    int nm = modal_gearbox(c, mr, &D, &me);
    tmpl_set_bool(root, "has_modal", nm > 0);
    tmpl_set_bool(root, "modal_failed", nm <= 0);
    tmpl_set_str(root, "modal_case", c->id);
    sl_buf t = {0};
    if (nm > 0) modal_table_html(mr, nm, 12, &t);
    tmpl_set_str(root, "modal_table", t.data ? t.data : "");
    sl_buf_free(&t);
    /* the same table as text, for the PDF */
    if (nm > 0) {
        modal_table_text(mr, nm, 12, &t);
        sl_buf_printf(&t, "\nClosed-form shuffle mode (output shaft + driveline on the load): "
                      "%.3f Hz.\n", D.shuffle_hz);
    }
    tmpl_set_str(root, "modal_text", t.data ? t.data : (nm > 0 ? "" : me.msg));
    sl_buf_free(&t);
    char v[64];
    snprintf(v, sizeof v, "%.3f", D.shuffle_hz);
    tmpl_set_str(root, "shuffle_hz", nm > 0 ? v : "");
    tmpl_set_str(root, "modal_error", nm > 0 ? "" : me.msg);
    for (int i = 0; i < 3; i++) modal_result_free(&mr[i]);
}

/* The model section's views of the built-in gearbox (none for a netlist):
** the bond-graph picture and the modal table of the main case. */
static int model_views(const report_in *in, tmpl_val *root, sl_err *e)
{
    char *nlp = netrun_netlist_path(in->s);
    int gearbox = nlp == NULL && !in->s->trans; /* the study's gearbox, not a description */
    free(nlp);
    const sc_case *c = &in->s->cases[sc_main_case(in->s)];
    int bgp = gearbox ? bondgraph(c, in->outdir, e) : 0;
    if (bgp < 0) return -1;
    int svg = bgp > 0;
    tmpl_set_bool(root, "has_bondgraph", svg);
    tmpl_set_str(root, "bondgraph_dot", svg ? "model/bondgraph.dot" : "");
    tmpl_set_str(root, "bondgraph", "");
    tmpl_set_str(root, "bondgraph_svg", svg ? "model/bondgraph.svg" : "");
    if (svg) {
        char *src = NULL;
        if (img_src(in, "model/bondgraph.svg", &src, e) != 0) return -1;
        tmpl_set_str(root, "bondgraph", src);
        free(src);
    }
    if (gearbox) {
        modal_section(c, root);
    } else {
        tmpl_set_bool(root, "has_modal", 0);
        tmpl_set_bool(root, "modal_failed", 0);
        tmpl_set_str(root, "modal_text", "");
    }
    return 0;
}

/* Pango markup to plain text for HTML captions: drops the tags and decodes
** the entities (&amp; &lt; &gt; &quot; &apos; &#N; &#xN;), because the
** template escapes the text again (left encoded, "A &amp; B" showed as
** "A &amp;amp; B"). The markup was validated by Pango, so every '&' starts an
** entity; anything else is copied as it is. */
static void strip_markup(char *dst, size_t n, const char *src)
{
    static const struct {
        const char *ent;
        char c;
    } ENT[] = {{"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
    size_t w = 0;
    int in_tag = 0;
    for (const char *p = src ? src : ""; *p && w + 5 < n; p++) {
        if (*p == '<') { in_tag = 1; continue; }
        if (*p == '>' && in_tag) { in_tag = 0; continue; }
        if (in_tag) continue;
        if (*p == '&') {
            int done = 0;
            for (size_t k = 0; k < sizeof ENT / sizeof ENT[0] && !done; k++) {
                size_t L = strlen(ENT[k].ent);
                if (strncmp(p, ENT[k].ent, L) == 0) {
                    dst[w++] = ENT[k].c;
                    p += L - 1;
                    done = 1;
                }
            }
            if (!done && p[1] == '#') { /* a character reference, as UTF-8 */
                char *end;
                int hex = p[2] == 'x' || p[2] == 'X';
                unsigned long cp = strtoul(p + (hex ? 3 : 2), &end, hex ? 16 : 10);
                if (*end == ';' && cp > 0 && cp < 0x110000) {
                    if (cp < 0x80) dst[w++] = (char)cp;
                    else if (cp < 0x800) {
                        dst[w++] = (char)(0xc0 | (cp >> 6));
                        dst[w++] = (char)(0x80 | (cp & 0x3f));
                    } else if (cp < 0x10000) {
                        dst[w++] = (char)(0xe0 | (cp >> 12));
                        dst[w++] = (char)(0x80 | ((cp >> 6) & 0x3f));
                        dst[w++] = (char)(0x80 | (cp & 0x3f));
                    } else {
                        dst[w++] = (char)(0xf0 | (cp >> 18));
                        dst[w++] = (char)(0x80 | ((cp >> 12) & 0x3f));
                        dst[w++] = (char)(0x80 | ((cp >> 6) & 0x3f));
                        dst[w++] = (char)(0x80 | (cp & 0x3f));
                    }
                    p = end;
                    done = 1;
                }
            }
            if (done) continue;
        }
        dst[w++] = *p;
    }
    dst[w] = 0;
}

report_fig *report_figs(const fig_result *fr)
{
    report_fig *figs = sl_calloc((size_t)fr->nfigs + 1, sizeof *figs);
    for (int i = 0; i < fr->nfigs; i++) {
        const fig_item *f = &fr->figs[i];
        snprintf(figs[i].name, sizeof figs[i].name, "%s", f->name);
        snprintf(figs[i].file, sizeof figs[i].file, "%s", f->png);
        snprintf(figs[i].svg, sizeof figs[i].svg, "%s", f->svg ? f->svg : "");
        strip_markup(figs[i].title, sizeof figs[i].title, f->title);
        strip_markup(figs[i].caption, sizeof figs[i].caption, f->caption);
    }
    return figs;
}
