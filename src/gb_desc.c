/*
** gb_desc.c -- the study's gearbox as a transmission description, built by
** trb_build; the study's trajectory columns from the built model (gb_desc.h).
*/
#include "gb_desc.h"

#include <math.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

enum { SH_SUN, SH_CARRIER, SH_RING };
enum { EL_CL, EL_OWC };

/* Load torque at the ring for speed w (N*m): the load law T0 + c1 w + c2 w|w|. */
static double load_at(const gb_params *P, double w)
{
    return P->T_load + P->c1_load * w + P->c2_load * w * fabs(w);
}

/* A schedule table from (time, value) pairs. The scenario's checks keep the
** points in time order (launch before the pre-shift cut, ramp_fraction and
** hold_margin ranges); a point out of order is refused here rather than left
** out, so a check that misses a case cannot change the schedule silently. */
static int table(sl_sig *s, const double *tv, int n, const char *what, sl_err *e)
{
    sig_reset(s, SIG_CONST);
    for (int i = 0; i < n; i++)
        if (sig_table_add(s, tv[2 * i], tv[2 * i + 1]) != 0)
            return sl_seterr(e, SL_EXIT_INPUT,
                             "%s: point %d (t = %.6g s) is before point %d (t = %.6g s); "
                             "check shift.start, shift.duration, input.launch_s and the clutch "
                             "ramp keys", what, i + 1, tv[2 * i], i, tv[2 * i - 2]);
    return 0;
}

static void shaft(tr_desc *t, int i, const char *name, int member, double J, double drag)
{
    tr_shaft *S = &t->shaft[i];
    snprintf(S->name, sizeof S->name, "%s", name);
    S->nmem = 1;
    S->mem[0] = member;
    S->J_total = J;
    S->drag = drag;
    t->mem_shaft[member] = i;
}

/* The gear set, its members and the three shafts. */
static void desc_set(const gb_params *P, const gb_derived *D, tr_desc *t)
{
    tr_gearset *G = &t->set[0];
    t->nsets = 1;
    snprintf(G->name, sizeof G->name, "DP");
    G->type = TR_DOUBLE_PINION;
    G->z[TR_G_SUN] = P->zs, G->z[TR_G_RING] = P->zr, G->z[TR_G_P1] = P->zp1,
    G->z[TR_G_P2] = P->zp2;
    G->x[TR_G_SUN] = P->x_s, G->x[TR_G_RING] = P->x_r, G->x[TR_G_P1] = P->x_p1,
    G->x[TR_G_P2] = P->x_p2;
    G->planets = P->nplanets;
    G->module_mm = P->module_mm;
    G->alpha_deg = P->alpha_deg;
    G->face_mm = P->face_mm;
    G->nmem = 3;
    G->nmesh = 3;
    static const int ma[3] = {TR_G_SUN, TR_G_P1, TR_G_P2}, mb[3] = {TR_G_P1, TR_G_P2, TR_G_RING};
    for (int q = 0; q < 3; q++) {
        G->mesh_a[q] = ma[q];
        G->mesh_b[q] = mb[q];
        G->mesh[q] = D->mesh[q];
        G->k_mesh[q] = D->k_mesh[q];
        G->c_mesh[q] = D->c_mesh[q];
    }
    G->rb[TR_G_SUN] = D->rb_s, G->rb[TR_G_P1] = D->rb_p1, G->rb[TR_G_P2] = D->rb_p2,
    G->rb[TR_G_RING] = D->rb_r;
    G->orbit[0] = D->a1;
    G->orbit[1] = D->a3;
    G->J[TR_G_SUN] = D->J_s, G->J[TR_G_RING] = D->J_r, G->J[TR_NG] = D->J_c;
    G->J[TR_G_P1] = D->J_p1 / P->nplanets, G->J[TR_G_P2] = D->J_p2 / P->nplanets;
    G->J_lumped[0] = D->J_p1;
    G->J_lumped[1] = D->J_p2;
    G->mass_p[0] = D->m_p1;
    G->mass_p[1] = D->m_p2;
    G->c_planet = P->c_planet * P->s_damp;
    G->mesh_zeta = P->mesh_zeta;
    t->nmembers = 3;
    for (int i = 0; i < 3; i++) {
        G->member[i] = i;
        t->mem_set[i] = 0;
        t->mem_local[i] = i;
        snprintf(t->mem_name[i], sizeof t->mem_name[i], "DP.%s", tr_member_name(G->type, i));
    }
    /* members: 0 sun, 1 ring, 2 carrier (tr_member_name) */
    double cb = P->c_bearing * P->s_damp;
    t->nshafts = 3;
    shaft(t, SH_SUN, "sun", 0, D->J_s, cb);
    shaft(t, SH_CARRIER, "carrier", 2, D->J_c, cb);
    shaft(t, SH_RING, "ring", 1, D->J_r, cb);
    t->input = SH_SUN;
    t->output = SH_RING;
}

/* The two gears and their kinematics (per unit input speed, closed form). */
static void desc_gears(const gb_params *P, tr_desc *t)
{
    t->ngears = 2;
    tr_gear *g1 = &t->gear[0], *g2 = &t->gear[1];
    snprintf(g1->name, sizeof g1->name, "1");
    snprintf(g2->name, sizeof g2->name, "2");
    g1->neng = 1, g1->eng[0] = EL_OWC;
    g2->neng = 1, g2->eng[0] = EL_CL;
    double wr = (double)P->zs / P->zr; /* 1st: carrier held, ring = zs/zr of the sun */
    g1->shaft_w[SH_SUN] = 1, g1->shaft_w[SH_CARRIER] = 0, g1->shaft_w[SH_RING] = wr;
    g1->ratio = 1 / wr;
    g1->slip[EL_CL] = wr;
    g1->spin[0][0] = -(double)P->zs / P->zp1;
    g1->spin[0][1] = (double)P->zs / P->zp2;
    for (int i = 0; i < 3; i++) g2->shaft_w[i] = 1;
    g2->ratio = 1;
    g2->slip[EL_OWC] = 1;
}

int gb_desc(const gb_params *P, const gb_derived *D, tr_desc *t, sl_err *e)
{
    /* t is zeroed by the caller (fresh pages: most of it stays unused) */
    snprintf(t->name, sizeof t->name, "study double-pinion gearbox");
    t->s_damp = t->s_stiff = t->s_inertia = 1; /* the scalings are gb_derive's */
    desc_set(P, D, t);
    desc_gears(P, t);
    double ts = P->t_shift, dd = P->d_shift, tl = P->t_launch;
    /* the shift clutch ring -> carrier: the derived schedule (zero until the
    ** shift, a ramp over ramp_fraction to the held torque, held with a margin,
    ** then full capacity) */
    t->nelems = 2;
    tr_element *C = &t->elem[EL_CL], *O = &t->elem[EL_OWC];
    snprintf(C->name, sizeof C->name, "CL");
    C->type = TR_CLUTCH;
    C->a = SH_RING, C->b = SH_CARRIER;
    C->capacity = P->cap_max;
    C->kf = P->kf, C->peak = P->peak, C->tau_s = P->tau;
    C->mu_factor = P->friction_factor > 0 ? P->friction_factor : 1;
    double th_end = ts + dd * (1 + P->hold_margin);
    double cap[] = {0, 0, ts, 0, ts + P->ramp_fraction * dd, D->T_hold, th_end, D->T_hold,
                    th_end + 0.2, P->cap_max};
    if (table(&t->schedule[EL_CL], cap, 5, "the clutch capacity schedule", e) != 0) return -1;
    C->has_schedule = 1;
    snprintf(O->name, sizeof O->name, "OWC");
    O->type = TR_OWC;
    O->a = SH_CARRIER, O->b = -1;
    O->ko = P->ko * P->s_stiff, O->co = P->co * P->s_damp;
    O->capacity = P->cap_max;
    O->mu_factor = 1;
    /* the drive: launch in 1st, one upshift released by the OWC's overrun */
    tr_drive *R = &t->drive;
    R->launch = 0;
    R->launch_s = tl;
    R->w_in = P->w_in;
    R->k_in = D->k_in, R->c_in = D->c_in;
    R->J_output = D->J_o;
    R->k_output = D->k_out, R->c_output = D->c_out;
    R->c_load_drag = P->c_bearing * P->s_damp;
    R->load_torque = P->T_load, R->load_c1 = P->c1_load, R->load_c2 = P->c2_load;
    R->torque_fraction = 0.2;
    if (P->scheme == 'B') {
        /* the motor: PI on its rotor, feed-forward: the low-gear demand, a
        ** pre-shift cut, during the inertia phase the sun's share (kappa-1) of
        ** the held clutch torque, then the high-gear demand */
        R->motor_input = 1;
        R->motor_kp = P->motor_kp * P->s_damp;
        R->motor_ki = P->motor_ki * P->s_damp;
        R->motor_tmax = P->motor_tmax;
        R->J_motor = D->J_m;
        double wr0 = P->w_in * P->zs / P->zr;
        double Tlow = load_at(P, wr0) * P->zs / P->zr, Thigh = load_at(P, P->w_in);
        double Tsh = (D->kappa - 1) * D->T_hold;
        double ff[] = {0, 0, tl, Tlow, ts - P->b_pre, Tlow, ts, Tlow * (1 - P->b_cut),
                       ts + P->ramp_fraction * dd, Tsh, ts + dd, Tsh, ts + dd + 0.3, Thigh};
        if (table(&t->motor_ff, ff, 7, "Scheme B's feed-forward torque", e) != 0) return -1;
    } else {
        R->speed_input = 1;
    }
    t->nshifts = 1;
    tr_shift *S = &t->shift[0];
    S->from = 0, S->to = 1;
    S->start = ts, S->duration = dd;
    S->off = EL_OWC, S->on = EL_CL;
    return 0;
}

int gb_model_build(const gb_params *P, gb_model *M, sl_err *e)
{
    M->P = *P;
    if (gb_derive(P, &M->D, e) != 0) return -1;
    M->t = sl_calloc_pages(sizeof *M->t); /* tables for the largest description */
    if (gb_desc(P, &M->D, M->t, e) != 0 || trb_build(M->t, &M->tm, e) != 0) {
        sl_free_pages(M->t, sizeof *M->t);
        M->t = NULL;
        return -1;
    }
    tr_model *T = &M->tm;
    M->g = T->g;
    M->prog = T->prog;
    M->s_in = &T->speed;
    M->s_cap = &T->cap[EL_CL];
    M->s_load = &T->load_ramp;
    M->s_tff = M->t->drive.motor_input ? &T->motor_ff : NULL;
    M->clutch = &T->law[EL_CL];
    M->owc = &T->law[EL_OWC];
    M->n_src = T->n_src;
    M->n_sun = T->n_shaft_I[SH_SUN];
    M->n_p1 = T->n_planet_I[0][0];
    M->n_p2 = T->n_planet_I[0][1];
    M->n_car = T->n_shaft_I[SH_CARRIER];
    M->n_ring = T->n_shaft_I[SH_RING];
    M->n_out = T->n_load_I;
    M->n_clutch = T->n_elem[EL_CL];
    M->n_owc = T->n_elem[EL_OWC];
    M->n_load = T->n_load;
    M->n_kin = T->n_kin;
    M->n_kout = T->n_kout;
    M->n_rout = T->n_rout;
    for (int i = 0; i < 3; i++) {
        M->n_m[i] = T->n_mesh_K[0][i];
        M->n_rm[i] = T->n_mesh_R[0][i];
    }
    M->x_out = T->x_load;
    M->n_Rs = T->n_R;
    M->nR = T->nR;
    M->breaks = T->breaks;
    M->nbreaks = T->nbreaks;
    return 0;
}

void gb_model_free(gb_model *M)
{
    trb_free(&M->tm);
    M->g = NULL;
    M->prog = NULL;
    sl_free_pages(M->t, sizeof *M->t);
    M->t = NULL;
}

/* The quantities a row reads (bg_set_probes), in this order. */
enum { PR_CAR, PR_SUN, PR_P1, PR_P2, PR_RING, PR_OUT, PR_SRC_F, PR_SRC_E, PR_CL_E, PR_OWC_E,
       PR_CL_F, PR_KOUT, PR_ROUT, PR_M, PR_RM = PR_M + 3, PR_XOUT = PR_RM + 3, PR_N };

static void set_probes(gb_model *M)
{
    int kind[PR_N], id[PR_N];
    const int F = BG_PROBE_FLOW, E = BG_PROBE_EFFORT;
    const int node[PR_XOUT] = {M->n_car, M->n_sun, M->n_p1, M->n_p2, M->n_ring, M->n_out,
                               M->n_src, M->n_src, M->n_clutch, M->n_owc, M->n_clutch,
                               M->n_kout, M->n_rout, M->n_m[0], M->n_m[1], M->n_m[2],
                               M->n_rm[0], M->n_rm[1], M->n_rm[2]};
    for (int i = 0; i < PR_XOUT; i++) {
        id[i] = node[i];
        kind[i] = (i <= PR_SRC_F || i == PR_CL_F) ? F : E;
    }
    kind[PR_XOUT] = BG_PROBE_XDOT;
    id[PR_XOUT] = M->x_out;
    bg_set_probes(M->prog, M->x_out >= 0 ? PR_N : PR_XOUT, kind, id);
    M->probes_set = 1;
}

void gb_model_sample(gb_model *M, int n, const double *t, const double *x, double *rows)
{
    bg_prog *p = M->prog;
    double vv[BG_BATCH * PR_N];
    const int nx = bg_nstates(p);
    if (!M->probes_set) set_probes(M);
    /* the motor's R element sees the rotor speed; the speed source's flow is
    ** taken out of it */
    const double in_sign = M->t->drive.motor_input ? 1 : -1, J_o = M->D.J_o;
    const double cl_mode = M->clutch->mode, owc_mode = M->owc->mode;
    for (int r0 = 0; r0 < n; r0 += BG_BATCH) {
        int m = n - r0 < BG_BATCH ? n - r0 : BG_BATCH;
        bg_probe_eval(p, m, t + r0, x + (size_t)r0 * nx, vv);
        for (int r = 0; r < m; r++) {
            const double *v = vv + r;
#define V(k) v[(k) * BG_BATCH] /* probe k at this point */
            double *row = rows + (size_t)(r0 + r) * GB_NCOLS, tr = t[r0 + r];
            double wc = V(PR_CAR);
            row[GB_T] = tr;
            row[GB_SUN] = V(PR_SUN);
            row[GB_P1] = V(PR_P1) - wc;
            row[GB_P2] = V(PR_P2) - wc;
            row[GB_CAR] = wc;
            row[GB_RING] = V(PR_RING);
            row[GB_OUT] = V(PR_OUT);
            row[GB_IN] = in_sign * V(PR_SRC_F);
            row[GB_T_IN] = -V(PR_SRC_E);
            row[GB_T_CL] = V(PR_CL_E);
            row[GB_T_OWC] = -V(PR_OWC_E);
            row[GB_SLIP] = V(PR_CL_F);
            row[GB_CAP] = sig_at(M->s_cap, tr);
            /* output shaft torque: spring + damper on the relative-speed junction */
            row[GB_T_SHAFT] = V(PR_KOUT) + V(PR_ROUT);
            for (int i = 0; i < 3; i++) row[GB_F1 + i] = V(PR_M + i) + V(PR_RM + i);
            /* output acceleration: the load momentum derivative over its inertia */
            row[GB_OUT_ACC] = M->x_out >= 0 ? V(PR_XOUT) / J_o : NAN;
            row[GB_CL_MODE] = cl_mode;
            row[GB_OWC_MODE] = owc_mode;
#undef V
        }
    }
}
