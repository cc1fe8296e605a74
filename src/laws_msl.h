/*
** laws_msl.h -- friction laws with Modelica Standard Library semantics
** (Modelica.Mechanics.Rotational: Clutch, Brake, BearingFriction,
** OneWayClutch; see ../shared/validation/modelica/README.md section 3) and the
** QuadraticSpeedDependentTorque source, as bg_law classes for R elements.
**
** The MSL stuck state is an exact constraint (a Lagrange multiplier). Here it
** is a stiff penalty: while stuck the torque is kf*w, saturated at the static
** limit, so the relative speed creeps at w = tau/kf. With kf = 1e4..1e5
** N*m*s/rad and the inertias of the MSL examples the error is ~1e-5 of the
** signal ranges. Everything else follows MSL:
**   fn    = fn_max * u(t)            (u: normalised force signal; NULL = 1)
**   free  when fn <= 0               (torque 0; bearing friction is never free)
**   tau0  = cgeo * mu(0) * fn        (kinetic torque at w = 0)
**   limit = peak * tau0              (static breakaway limit)
**   slip  torque = sign(w) * cgeo * fn * mu(|w|), mu from a linear table
** Modes (L->mode) use the MSL numbering: -1 backward, 0 stuck, 1 forward,
** 2 free. Stuck -> forward when kf*w reaches the limit (a located root), a
** slipping element sticks when w crosses zero. Modes change only in the event
** callback, which evaluates u at the right limit (t + 1e-9 s) so a schedule
** that starts rising exactly at a breakpoint engages there.
**
** One-way clutch (MSL OneWayClutch): rigid against backward relative motion
** (w < 0) with unlimited torque, holds forward torque up to peak2*tau0
** (peak2 = max(peak, 1 + 1e-4); when free 1e-4*mu0*cgeo*fn_max), and
** overruns forward with the kinetic torque (0 when free).
**
** Input of every law: the flow into its R element (the relative speed
** w_rel = w_b - w_a when the bonds are oriented so); output: the torque
** absorbed by the element (MSL tau = flange_b.tau).
**
** Every mode change is appended to an event log inside the law (time, old
** mode, new mode), so callers can report exact stick/slip switching times.
*/
#ifndef SL_LAWS_MSL_H
#define SL_LAWS_MSL_H

#include "laws.h"

enum { LAW_MSL_CLUTCH = 0, LAW_MSL_BRAKE = 1, LAW_MSL_BEARING = 2, LAW_MSL_ONEWAY = 3 };
enum { MSL_BWD = -1, MSL_STUCK = 0, MSL_FWD = 1, MSL_FREE = 2 };

#define LAW_MSL_MAXMU 8
#define LAW_MSL_MAXEV 256

/* A friction law. `base` must stay the first member: a law_msl* is usable
** wherever a bg_law* is expected (bg_set_law(g, node, &L->base, e)). */
typedef struct law_msl {
    bg_law base;
    int kind;                        /* LAW_MSL_* */
    double kf, peak, cgeo, fn_max;
    int nmu;                         /* mu_pos table rows (>= 1) */
    double mu_w[LAW_MSL_MAXMU], mu_v[LAW_MSL_MAXMU];
    const sl_sig *u;                 /* normalised normal force; NULL = 1 */
    /* event log (entries beyond LAW_MSL_MAXEV are counted but not stored) */
    int nev;
    double ev_t[LAW_MSL_MAXEV];
    signed char ev_from[LAW_MSL_MAXEV], ev_to[LAW_MSL_MAXEV];
} law_msl;

/* Fills L (zeroing it first). kind LAW_MSL_*; kf > 0 the penalty slope;
** peak >= 1 (the one-way clutch uses max(peak, 1 + 1e-4)); cgeo, fn_max, mu0
** as in MSL (for a bearing: cgeo = fn_max = 1, mu0 = tau_pos). u is borrowed
** and must outlive L; NULL means a constant 1. Starting mode: stuck (the
** first event at t0 resolves it like MSL's Unknown start). */
void law_msl_friction(law_msl *L, int kind, double kf, double peak, double cgeo, double fn_max,
                      double mu0, const sl_sig *u);
/* Replaces the mu_pos table: n rows (w >= 0 increasing, mu), 1 <= n <= 8.
** Interpolated linearly and extrapolated linearly like MSL. Returns 0 or -1. */
int law_msl_mu_table(law_msl *L, const double *w, const double *mu, int n);
/* Is L a law_msl (so it may be cast)? */
int law_is_msl(const bg_law *L);
/* Clears the event log (e.g. before re-running). */
void law_msl_clear_log(law_msl *L);

/* MSL QuadraticSpeedDependentTorque: the source drives its flange with
** tau = tau_nominal*(w/w_nominal)^2, times sign(w) unless direction != 0
** (MSL TorqueDirection = true keeps the sign of tau_nominal for both
** directions). As an R law the element absorbs -tau. */
void law_msl_quadratic(bg_law *L, double tau_nominal, double w_nominal, int direction);

#endif
