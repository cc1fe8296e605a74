/*
** gearbox.c -- geometry checks, ISO 6336 mesh stiffness, derived parameters
** and the clutch schedule of the double-planetary gearbox (gb_derive). The
** bond graph is built from these by the transmission builder (gb_desc.c,
** trans_build.c).
*/
#include "gearbox.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

const char *const GB_COLUMNS[GB_NCOLS] = {
    "time_s", "input_rad_s", "sun_rad_s", "planet1_rad_s", "planet2_rad_s", "carrier_rad_s",
    "ring_rad_s", "output_rad_s", "output_accel_rad_s2", "input_torque_Nm", "clutch_torque_Nm",
    "owc_torque_Nm", "clutch_slip_rad_s", "clutch_capacity_Nm", "output_shaft_torque_Nm",
    "mesh1_force_N", "mesh2_force_N", "mesh3_force_N", "clutch_mode", "owc_mode"};

static double deg(double d) { return d * M_PI / 180.0; }
static double inv(double a) { return tan(a) - a; }

static double inv_inverse(double y)
{
    double a = cbrt(3 * y); /* good start for small angles */
    for (int i = 0; i < 50; i++) {
        double f = tan(a) - a - y, df = tan(a) * tan(a);
        if (df < 1e-300) break;
        double na = a - f / df;
        if (fabs(na - a) < 1e-15) {
            a = na;
            break;
        }
        a = na;
    }
    return a;
}

double iso_cb(double hfp, double alpha_n_deg)
{
    return (1 + 0.5 * (1.2 - hfp)) * (1 - 0.02 * (20 - alpha_n_deg));
}

int iso_mesh_stiffness(int z1, int z2, double x1, double x2, double beta_deg, double mn,
                       double alpha_n_deg, double aw_mm, double b_mm, double CM, double CR,
                       double CB, iso_mesh *o, sl_err *e)
{
    static const double C[9] = {0.04723, 0.15551, 0.25791, -0.00635, -0.11654,
                                -0.00193, -0.24188, 0.00529, 0.00182};
    memset(o, 0, sizeof *o);
    int internal = z2 < 0;
    int Z2 = internal ? -z2 : z2;
    double beta = deg(beta_deg), an = deg(alpha_n_deg);
    double at = atan(tan(an) / cos(beta));
    double bb = atan(tan(beta) * cos(at));
    double k = cos(bb) * cos(bb) * cos(beta);
    o->zn1 = z1 / k;
    o->zn2 = internal ? 0 : Z2 / k;
    double q = C[0] + C[1] / o->zn1 + C[3] * x1 + C[4] * x1 / o->zn1 + C[5] * x2 + C[7] * x1 * x1 +
               C[8] * x2 * x2;
    if (!internal) q += C[2] / o->zn2 + C[6] * x2 / o->zn2;
    if (!(q > 0)) return sl_seterr(e, SL_EXIT_INPUT, "ISO 6336: q' = %g is not positive", q);
    o->qp = q;
    o->cth = 1 / q;
    o->cp = o->cth * CM * CR * CB * cos(beta);
    double mt = mn / cos(beta);
    double d1 = z1 * mt, d2 = Z2 * mt;
    double rb1 = d1 / 2 * cos(at), rb2 = d2 / 2 * cos(at);
    double a, awt, ra1, ra2, eps;
    ra1 = d1 / 2 + mn * (1 + x1);
    if (!internal) {
        a = (d1 + d2) / 2;
        if (aw_mm > 0) {
            double c = a * cos(at) / aw_mm;
            if (c >= 1) return sl_seterr(e, SL_EXIT_INPUT, "ISO 6336: centre distance too small");
            awt = acos(c);
        } else {
            awt = inv_inverse(inv(at) + 2 * tan(an) * (x1 + x2) / (z1 + Z2));
            aw_mm = a * cos(at) / cos(awt);
        }
        ra2 = d2 / 2 + mn * (1 + x2);
        eps = (sqrt(ra1 * ra1 - rb1 * rb1) + sqrt(ra2 * ra2 - rb2 * rb2) - aw_mm * sin(awt)) /
              (M_PI * mt * cos(at));
    } else {
        if (Z2 <= z1) return sl_seterr(e, SL_EXIT_INPUT, "internal gear must have more teeth");
        a = (d2 - d1) / 2;
        if (aw_mm > 0) {
            awt = acos(a * cos(at) / aw_mm);
        } else {
            awt = inv_inverse(inv(at) + 2 * tan(an) * (x2 - x1) / (Z2 - z1));
            aw_mm = a * cos(at) / cos(awt);
        }
        ra2 = d2 / 2 - mn * (1 - x2);
        if (ra2 <= rb2) return sl_seterr(e, SL_EXIT_INPUT, "ring tip circle inside its base circle");
        double s2 = sqrt(ra2 * ra2 - rb2 * rb2);
        o->clearance_mm = s2 - aw_mm * sin(awt);
        eps = (sqrt(ra1 * ra1 - rb1 * rb1) - s2 + aw_mm * sin(awt)) / (M_PI * mt * cos(at));
    }
    o->aw_mm = aw_mm;
    o->alpha_w = awt;
    o->eps_alpha = eps;
    o->cga = o->cp * (0.75 * eps + 0.25);
    o->cgb = 0.85 * o->cga;
    o->k_lin = o->cga * b_mm * 1e6;
    return 0;
}

/* Solid disc (or annulus) inertia about its axis: rho*pi*b*(ro^4 - ri^4)/2. */
static double disc_J(double rho, double b, double ro, double ri)
{
    return rho * M_PI * b * (pow(ro, 4) - pow(ri, 4)) / 2;
}

/* Load torque at the ring for speed w (N*m). */
static double load_at(const gb_params *P, double w)
{
    return P->T_load + P->c1_load * w + P->c2_load * w * fabs(w);
}

/* gb_derive, step 1: tooth numbers, planet count and assembly condition. */
static int derive_check_counts(const gb_params *P, sl_err *e)
{
    if (P->zs < 6 || P->zp1 < 6 || P->zp2 < 6 || P->zr < 12)
        return sl_seterr(e, SL_EXIT_INPUT, "gear: tooth numbers must be >= 6 (ring >= 12)");
    if (P->nplanets < 1 || P->nplanets > 12)
        return sl_seterr(e, SL_EXIT_INPUT, "gear.planets: must be 1..12 (got %d)", P->nplanets);
    if (P->zr <= P->zs)
        return sl_seterr(e, SL_EXIT_INPUT, "gear.z_ring: must exceed gear.z_sun (%d <= %d)",
                         P->zr, P->zs);
    if ((P->zr - P->zs) % P->nplanets != 0)
        return sl_seterr(e, SL_EXIT_INPUT,
                         "gear.planets: assembly condition fails: (z_ring - z_sun)/planets = "
                         "%d/%d is not an integer",
                         P->zr - P->zs, P->nplanets);
    return 0;
}

/* Step 2: the three meshes (ISO 6336 stiffness, contact ratio) and the
** internal mesh's clearance. */
static int derive_meshes(const gb_params *P, gb_derived *D, sl_err *e)
{
    double m = P->module_mm, b = P->face_mm;
    double CB = iso_cb(P->rack_hfp, P->alpha_deg);
    /* the three meshes: smaller gear first (ISO index 1 = pinion) */
    int za[3] = {P->zp1, P->zp2 < P->zp1 ? P->zp2 : P->zp1, P->zp2};
    int zb[3] = {P->zs, P->zp2 < P->zp1 ? P->zp1 : P->zp2, -P->zr};
    double xa[3] = {P->x_p1, P->zp2 < P->zp1 ? P->x_p2 : P->x_p1, P->x_p2};
    double xb[3] = {P->x_s, P->zp2 < P->zp1 ? P->x_p1 : P->x_p2, P->x_r};
    if (P->zs < P->zp1) {
        za[0] = P->zs; zb[0] = P->zp1; xa[0] = P->x_s; xb[0] = P->x_p1;
    }
    static const char *mesh_key[3] = {"gear.z_p1", "gear.z_p2", "gear.z_ring"};
    for (int i = 0; i < 3; i++) {
        sl_err me = {0};
        if (iso_mesh_stiffness(za[i], zb[i], xa[i], xb[i], 0, m, P->alpha_deg, 0, b, P->CM, P->CR,
                               CB, &D->mesh[i], &me) != 0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: mesh %d: %s", mesh_key[i], i + 1, me.msg);
        if (D->mesh[i].eps_alpha < 1.0)
            return sl_seterr(e, SL_EXIT_INPUT, "%s: mesh %d contact ratio %.3f < 1", mesh_key[i],
                             i + 1, D->mesh[i].eps_alpha);
    }
    if (D->mesh[2].clearance_mm <= 0)
        return sl_seterr(e, SL_EXIT_INPUT,
                         "gear.x_p2: internal mesh P2-ring interferes (ring-tip contact %.3f mm "
                         "inside the tangency point T1); raise the P2 profile shift",
                         -D->mesh[2].clearance_mm);
    return 0;
}

/* Step 3: base radii, centre distances, the planet triangle, tip clearances
** and whether the planet pairs fit around the sun. */
static int derive_geometry(const gb_params *P, gb_derived *D, sl_err *e)
{
    double m = P->module_mm;
    double ca = cos(deg(P->alpha_deg));
    D->rb_s = 0.5e-3 * m * P->zs * ca;
    D->rb_p1 = 0.5e-3 * m * P->zp1 * ca;
    D->rb_p2 = 0.5e-3 * m * P->zp2 * ca;
    D->rb_r = 0.5e-3 * m * P->zr * ca;
    D->a1 = 1e-3 * D->mesh[0].aw_mm;
    D->a2 = 1e-3 * D->mesh[1].aw_mm;
    D->a3 = 1e-3 * D->mesh[2].aw_mm;
    if (!(fabs(D->a3 - D->a1) < D->a2 && D->a2 < D->a3 + D->a1))
        return sl_seterr(e, SL_EXIT_INPUT,
                         "gear.z_p2: centre distances a1 = %.2f, a2 = %.2f, a3 = %.2f mm do not "
                         "form a triangle",
                         1e3 * D->a1, 1e3 * D->a2, 1e3 * D->a3);
    double cosang = (D->a1 * D->a1 + D->a3 * D->a3 - D->a2 * D->a2) / (2 * D->a1 * D->a3);
    D->triangle_deg = acos(cosang) * 180 / M_PI;
    /* clearances (mm): P1 tips inside the ring's tip circle, P2 tips outside the sun's */
    double ra_s = 0.5 * m * P->zs + m * (1 + P->x_s), ra_p1 = 0.5 * m * P->zp1 + m * (1 + P->x_p1);
    double ra_p2 = 0.5 * m * P->zp2 + m * (1 + P->x_p2), ra_r = 0.5 * m * P->zr - m * (1 - P->x_r);
    if (1e3 * D->a1 + ra_p1 >= ra_r)
        return sl_seterr(e, SL_EXIT_INPUT, "gear.z_p1: P1 tips (%.2f mm) hit the ring tips "
                         "(%.2f mm)", 1e3 * D->a1 + ra_p1, ra_r);
    if (1e3 * D->a3 - ra_p2 <= ra_s)
        return sl_seterr(e, SL_EXIT_INPUT, "gear.z_p2: P2 tips (%.2f mm) hit the sun tips "
                         "(%.2f mm)", 1e3 * D->a3 - ra_p2, ra_s);
    {
        double th = acos(cosang), step = 2 * M_PI / P->nplanets;
        double x2 = D->a3 * cos(th), y2 = D->a3 * sin(th);
        double x1 = D->a1 * cos(step), y1 = D->a1 * sin(step);
        double dist = 1e3 * hypot(x2 - x1, y2 - y1);
        if (P->nplanets > 1 && dist <= ra_p1 + ra_p2)
            return sl_seterr(e, SL_EXIT_INPUT,
                             "gear.planets: %d planet pairs do not fit (P2 of one pair and P1 "
                             "of the next are %.1f mm apart, tips need %.1f mm)",
                             P->nplanets, dist, ra_p1 + ra_p2);
    }
    return 0;
}

/* Step 4: inertias (from the geometry unless given) and planet masses; the
** unscaled member inertias go to J for the damping in step 5. */
static void derive_inertias(const gb_params *P, gb_derived *D, double J[4])
{
    double m = P->module_mm, b = P->face_mm;
    /* inertias */
    double rho = P->rho, bm = 1e-3 * b, N = P->nplanets, si = P->s_inertia;
    double rs = 0.5e-3 * m * P->zs, rp1 = 0.5e-3 * m * P->zp1, rp2 = 0.5e-3 * m * P->zp2;
    double rr = 0.5e-3 * m * P->zr;
    double rbs = 0.5e-3 * P->bore_s_mm, rbp = 0.5e-3 * P->bore_p_mm;
    D->m_p1 = rho * M_PI * bm * (rp1 * rp1 - rbp * rbp);
    D->m_p2 = rho * M_PI * bm * (rp2 * rp2 - rbp * rbp);
    double Js = P->J_sun > 0 ? P->J_sun : disc_J(rho, bm, rs, rbs);
    double Jp1 = P->J_p1 > 0 ? P->J_p1 : disc_J(rho, bm, rp1, rbp);
    double Jp2 = P->J_p2 > 0 ? P->J_p2 : disc_J(rho, bm, rp2, rbp);
    double Jr = P->J_ring > 0 ? P->J_ring : disc_J(rho, bm, rr + 1e-3 * P->rim_mm, rr);
    double Jc = P->J_carrier > 0 ? P->J_carrier
                                 : P->J_carrier_body + N * (D->m_p1 * D->a1 * D->a1 +
                                                            D->m_p2 * D->a3 * D->a3);
    D->J_s = si * Js;
    D->J_p1 = si * N * Jp1;
    D->J_p2 = si * N * Jp2;
    D->J_r = si * Jr;
    D->J_c = si * Jc;
    D->J_o = si * P->J_out;
    D->J_m = si * P->J_motor;
    J[0] = Js;
    J[1] = Jp1;
    J[2] = Jp2;
    J[3] = Jr;
}

/* Step 5: lumped mesh stiffness and damping, shaft and driveline stiffness,
** the shuffle frequency. */
static void derive_stiffness(const gb_params *P, gb_derived *D, const double J[4])
{
    double N = P->nplanets, Js = J[0], Jp1 = J[1], Jp2 = J[2], Jr = J[3];
    /* meshes: lumped stiffness and damping (damping from the unscaled values) */
    double rbA[3] = {D->rb_s, D->rb_p1, D->rb_p2}, rbB[3] = {D->rb_p1, D->rb_p2, D->rb_r};
    double JA[3] = {Js, N * Jp1, N * Jp2}, JB[3] = {N * Jp1, N * Jp2, Jr};
    for (int i = 0; i < 3; i++) {
        double k = N * D->mesh[i].k_lin;
        double me = 1 / (rbA[i] * rbA[i] / JA[i] + rbB[i] * rbB[i] / JB[i]);
        D->k_mesh[i] = P->s_stiff * k;
        D->c_mesh[i] = P->s_damp * 2 * P->mesh_zeta * sqrt(k * me);
        D->k_tors_sun[i] = D->mesh[i].k_lin * rbA[i] * rbA[i];
    }
    double G = 1e9 * P->G_GPa;
    D->k_in_shaft = G * M_PI * pow(1e-3 * P->in_d_mm, 4) / 32 / (1e-3 * P->in_L_mm);
    D->k_out_shaft = G * M_PI * pow(1e-3 * P->out_d_mm, 4) / 32 / (1e-3 * P->out_L_mm);
    double kin = D->k_in_shaft;
    double kout = 1 / (1 / D->k_out_shaft + 1 / P->k_driveline);
    D->k_in = P->s_stiff * kin;
    D->k_out = P->s_stiff * kout;
    D->c_in = P->s_damp * 2 * P->in_zeta * sqrt(kin * Js);
    D->c_out = P->s_damp * 2 * P->out_zeta * sqrt(kout * P->J_out);
    D->shuffle_hz = sqrt(D->k_out / D->J_o) / (2 * M_PI);
}

/* Step 6: the clutch schedule's held torque T_hold. */
static int derive_schedule(const gb_params *P, gb_derived *D, sl_err *e)
{
    /* clutch schedule: the capacity ramps to T_hold over ramp_fraction*D and
    ** holds; T_hold is solved from the rigid-body inertia phase so that the
    ** ring reaches the input speed at t_shift + d_shift. */
    double kap = (double)P->zr / (P->zr - P->zs);
    D->kappa = kap;
    double Jeff = D->J_r + D->J_o + kap * kap * D->J_c +
                  D->J_p1 * pow(kap * (1 + (double)P->zs / P->zp1), 2) +
                  D->J_p2 * pow(kap * (1 - (double)P->zs / P->zp2), 2);
    D->J_eff_ring = Jeff;
    double wr0 = P->w_in * P->zs / P->zr, dw = P->w_in - wr0;
    /* resisting torque on the ring coordinate at the mid-shift ring speed:
    ** the load plus the drag of ring, output and carrier (generalised force
    ** of the carrier's drag is kappa times its torque) */
    double wrm = 0.5 * (wr0 + P->w_in), wcm = kap * wrm - (kap - 1) * P->w_in;
    double cbs = P->s_damp * P->c_bearing;
    double TL = 0.5 * (load_at(P, wr0) + load_at(P, P->w_in)) + cbs * (2 * wrm + kap * wcm);
    double Dd = P->d_shift, tr = P->ramp_fraction * Dd;
    double lo = TL * (1 + 1e-9) + 1e-9, hi = TL + 1e8;
    for (int it = 0; it < 200; it++) {
        double a = 0.5 * (lo + hi);
        double f = tr / (2 * a) * (a - TL) * (a - TL) + (a - TL) * (Dd - tr) - Jeff * dw;
        if (f > 0) hi = a; else lo = a;
    }
    /* The rigid estimate ignores the output compliance: for shifts short
    ** against the shuffle period the ring side runs ahead of the load. Refine
    ** on the two-mass model (ring side J1, load J_o, driveline k_out, c_out)
    ** by bisection on the held torque so the ring side reaches the input speed
    ** at t_shift + d_shift. */
    {
        double a_rigid = 0.5 * (lo + hi);
        double J1 = Jeff - D->J_o, J2 = D->J_o, k = D->k_out, c = D->c_out;
        double Tload = 0.5 * (load_at(P, wr0) + load_at(P, P->w_in));
        double Tdrag = TL - Tload;
        double alo = TL, ahi = 4 * a_rigid + 10;
        for (int it = 0; it < 40; it++) {
            double a = 0.5 * (alo + ahi);
            double w1 = wr0, w2 = wr0, th = Tload / k, t = 0;
            int n = 2000;
            double h = 2 * Dd / n, tl = 1e300;
            for (int i = 0; i < n; i++) {
                /* explicit midpoint on the smooth two-mass model */
                double Tc = (t < tr ? a * t / tr : a);
                double Ts = k * th + c * (w1 - w2);
                double d1 = (Tc > Ts + Tdrag || w1 > wr0) ? (Tc - Ts - Tdrag) / J1 : 0;
                double d2 = (Ts - Tload) / J2;
                double tm = t + h / 2, w1m = w1 + h / 2 * d1, w2m = w2 + h / 2 * d2;
                double thm = th + h / 2 * (w1 - w2);
                double Tcm = (tm < tr ? a * tm / tr : a), Tsm = k * thm + c * (w1m - w2m);
                double d1m = (Tcm > Tsm + Tdrag || w1m > wr0) ? (Tcm - Tsm - Tdrag) / J1 : 0;
                double d2m = (Tsm - Tload) / J2;
                w1 += h * d1m;
                w2 += h * d2m;
                th += h * (w1m - w2m);
                t += h;
                if (w1 >= P->w_in) {
                    tl = t;
                    break;
                }
            }
            if (tl > Dd) alo = a; else ahi = a;
        }
        lo = hi = 0.5 * (alo + ahi);
    }
    D->T_hold = 0.5 * (lo + hi) / (kap - 1);
    D->t_lock_design = P->t_shift + P->d_shift;
    if (D->T_hold > P->cap_max)
        return sl_seterr(e, SL_EXIT_INPUT,
                         "shift.duration: %.3g s needs a clutch capacity of %.0f N*m, above "
                         "clutch.max_capacity_Nm = %.0f",
                         P->d_shift, D->T_hold, P->cap_max);
    return 0;
}

static int derive(const gb_params *P, gb_derived *D, sl_err *e)
{
    memset(D, 0, sizeof *D);
    if (derive_check_counts(P, e) != 0) return -1;
    if (derive_meshes(P, D, e) != 0) return -1;
    if (derive_geometry(P, D, e) != 0) return -1;
    double J[4];
    derive_inertias(P, D, J);
    derive_stiffness(P, D, J);
    return derive_schedule(P, D, e);
}

/* gb_derive is a pure function of the parameters, and its clutch-schedule
** solve (a bisection over a two-mass model, about a millisecond) runs twice
** per case: when the scenario is validated and when the model is built. The
** last few successful results are kept (compared byte for byte), so the
** second call is a copy: the same numbers, once. */
#define DERIVE_MEMO 8
static struct {
    gb_params P;
    gb_derived D;
    int used;
} memo[DERIVE_MEMO];
static int memo_next;
static pthread_mutex_t memo_mu = PTHREAD_MUTEX_INITIALIZER;

int gb_derive(const gb_params *P, gb_derived *D, sl_err *e)
{
    pthread_mutex_lock(&memo_mu);
    for (int i = 0; i < DERIVE_MEMO; i++)
        if (memo[i].used && memcmp(&memo[i].P, P, sizeof *P) == 0) {
            *D = memo[i].D;
            pthread_mutex_unlock(&memo_mu);
            return 0;
        }
    pthread_mutex_unlock(&memo_mu);
    int rc = derive(P, D, e);
    if (rc == 0) {
        pthread_mutex_lock(&memo_mu);
        memo[memo_next].P = *P;
        memo[memo_next].D = *D;
        memo[memo_next].used = 1;
        memo_next = (memo_next + 1) % DERIVE_MEMO;
        pthread_mutex_unlock(&memo_mu);
    }
    return rc;
}

