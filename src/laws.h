/*
** laws.h -- time signals and the nonlinear constitutive laws used by the
** models: friction clutch, one-way clutch, load torque, speed-governed motor.
** Each law is a bg_law (see bg.h) filled by a constructor here; the engine
** evaluates it through its class callbacks.
*/
#ifndef SL_LAWS_H
#define SL_LAWS_H

#include "bg.h"

/* ---- signals ------------------------------------------------------------
** A signal is a function of time. Piecewise-linear tables cover launch ramps
** and clutch schedules; sine/step/ramp/pulse cover the MSL examples. */
enum { SIG_CONST, SIG_TABLE, SIG_SINE, SIG_STEP, SIG_RAMP, SIG_PULSE };

#define SIG_MAXPTS 256
typedef struct sl_sig_pt {
    double t, v;           /* table time (increasing) and value */
} sl_sig_pt;
/* The header comes first and a table's points follow as (t, v) pairs, so a
** table of a few points lives in the first few hundred bytes of its 4 KiB:
** the signals of a model sized for the largest transmission cost a page (a
** fault, ~10 us on this machine's VM) only for those that are used. */
/* The first 48 bytes (one cache line when the signal starts on one) answer
** a table query outside the table's span: sig_at mostly reads only those
** (in a solve the signals are cold: CVODE's vectors pass between queries). */
typedef struct sl_sig {
    int type;
    int n;                 /* table points */
    int hint;              /* sig_at: the table interval of the last query (a guess) */
    sl_sig_pt first, last; /* copies of p[0] and p[n - 1] (sig_table_add keeps them) */
    double offset, amplitude, freq_hz, phase, start, duration, width, period, height;
    sl_sig_pt p[SIG_MAXPTS]; /* table points; values held constant outside */
} sl_sig;

/* Empties s and gives it type (SIG_*): the header only, so the points'
** pages are not touched (the readers read points [0, n) only). */
void sig_reset(sl_sig *s, int type);
void sig_const(sl_sig *s, double v);
/* *dst = *src as the readers see it: the header and points [0, n) (the
** unused points' pages are not touched). */
void sig_copy(sl_sig *dst, const sl_sig *src);
/* Appends a table point; returns -1 when full or out of order. Tables are
** written only through these two (they keep first and last). */
int sig_table_add(sl_sig *s, double t, double v);
/* Multiplies a table's values by k (in place). */
void sig_table_scale(sl_sig *s, double k);
double sig_value(const sl_sig *s, double t);
/* sig_value, bit-identical, starting a table's search at the interval of the
** signal's last query (queries in a solve are mostly monotone in time); it
** writes s->hint, so s must belong to one thread (a model's own signal). */
double sig_at(sl_sig *s, double t);
/* bg_signal adapter: ctx is an sl_sig*. */
double sig_fn(void *ctx, double t, const double *x);
bg_signal sig_bind(sl_sig *s);
/* Appends the signal's discontinuities of value or slope in (t0, t1] to out
** (at most max); returns how many were added. */
int sig_breaks(const sl_sig *s, double t0, double t1, double *out, int max);

/* ---- laws ---------------------------------------------------------------
** Friction clutch (physics.md section 2, MSL Clutch semantics). Input: slip
** speed w (flow into the element); output: friction torque. The capacity
** signal gives the kinetic torque capacity T_k(t) >= 0 (cgeo*mu*fn); the
** clutch is free (zero torque) when T_k <= 0. Stuck mode: T = sat(kf*w,
** +-peak*T_k), a stiff penalty damper; when |kf*w| exceeds the static limit
** it breaks away into slip mode, T = T_k*sign(w), until w crosses zero.
** Optional first-order torque lag tau (s): tau*dT/dt = T_target - T. */
void law_clutch(bg_law *L, double kf, double peak, double tau, sl_sig *capacity);

/* One-way clutch on a ratchet angle d (physics.md section 3): engaged when
** d < 0 or w < 0, with torque into the element min(0, ko*d + co*w) (it pushes
** the inner race forward only), d' = w; free otherwise (d' = 0, torque 0),
** re-engaging where it stands. Static limit for forward torque: none. */
void law_owc(bg_law *L, double ko, double co);

/* Load torque: T = T0*ramp(t) + c1*w + c2*w*|w| (into the element), with the
** signal giving ramp(t) (NULL = 1). */
void law_load(bg_law *L, double t0, double c1, double c2, sl_sig *ramp);

/* Speed-governed motor (Scheme B): delivered torque T_ff(t) + kp*(w_ref - w)
** + ki*z, z' = w_ref - w, clamped to +-tmax; the element absorbs -T. */
void law_motor(bg_law *L, double kp, double ki, double tmax, sl_sig *tff, sl_sig *wref);

/* Quadratic speed-dependent torque (MSL QuadraticSpeedDependentTorque):
** T = tau_nominal*(w/w_nominal)^2*sign(w) into the element when
** tau_nominal < 0 ... kept as in MSL: effort into element = -tau_nom*(w/wn)^2*sign(w). */
void law_quadratic(bg_law *L, double tau_nominal, double w_nominal);

/* Modes of the friction laws (L->mode). */
enum { CLUTCH_STUCK = 0, CLUTCH_FWD = 1, CLUTCH_BWD = -1, CLUTCH_FREE = 2 };
enum { OWC_FREE = 0, OWC_ENGAGED = 1 };

#endif
