/*
** trans.c -- the gearset-level transmission description: parsing from the
** scenario's key records, name resolution with "did you mean", gear
** geometry (ISO 6336 meshes, assembly, coaxiality, clearances), the
** kinematics of every gear (Willis equations solved with LAPACKE's SVD) and
** the derivation of each shift's offgoing and oncoming elements. See
** trans.h and scenarios/transmissions/README.md.
*/
#include "trans.h"

#include "lazy.h"
#include "scenario.h"

#include <lapacke.h>
#include <stdarg.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- names --------------------------------------------------------------- */

static const char *const MEMBERS3[] = {"sun", "ring", "carrier", NULL};
static const char *const MEMBERS4[] = {"sun_small", "sun_large", "ring", "carrier", NULL};
static const char *const TYPES[] = {"simple", "double_pinion", "ravigneaux", NULL};
static const char *const ETYPES[] = {"clutch", "brake", "owc", NULL};

const char *tr_member_name(int type, int i)
{
    const char *const *m = type == TR_RAVIGNEAUX ? MEMBERS4 : MEMBERS3;
    int n = type == TR_RAVIGNEAUX ? 4 : 3;
    return i >= 0 && i < n ? m[i] : NULL;
}

const char *tr_type_name(int type) { return type >= 0 && type < 3 ? TYPES[type] : "?"; }
const char *tr_elem_type_name(int type) { return type >= 0 && type < 3 ? ETYPES[type] : "?"; }

const char *tr_order_name(int order)
{
    return order == TR_INERTIA_FIRST ? "inertia_first" : "torque_first";
}

void tr_shift_class(const tr_shift *S, char *buf, size_t n)
{
    snprintf(buf, n, "power-%s %s", S->power_on ? "on" : "off",
             S->upshift ? "upshift" : "downshift");
}

int tr_present(const scenario *s)
{
    for (int i = 0; i < s->nkv; i++)
        if (strcmp(s->kv[i].section, "transmission") == 0) return 1;
    return 0;
}

/* ---- key tables ------------------------------------------------------------
** Every key of every transmission section, with its default and meaning;
** tr_doc prints them for `shiftlab check --keys`. kind: which gearset types
** a gearset key applies to (bit 0 simple, 1 double_pinion, 2 ravigneaux). */
typedef struct tkey {
    const char *sect, *key, *dflt, *unit, *doc;
    int kinds;
} tkey;

#define ALLK 7
static const tkey KEYS[] = {
    {"transmission", "name", "", "", "display name", 0},
    {"transmission", "input", "(required)", "", "the input shaft (driven by the engine/motor)", 0},
    {"transmission", "output", "(required)", "", "the output shaft (to the load or the vehicle)", 0},
    {"transmission", "slip_warn_per_input", "0", "", "warn when an open element slips faster than this per unit input speed (0 = no check)", 0},
    {"transmission", "spin_warn_per_input", "0", "", "warn when a planet spins faster than this relative to its carrier per unit input speed (0 = no check)", 0},
    {"transmission", "scale_damping", "1", "", "multiplier on every damping: drags, bearings, mesh/shaft/half-shaft dampers, one-way clutch c_o, motor gains (derived mesh damping from the unscaled stiffness and inertias)", 0},
    {"transmission", "scale_stiffness", "1", "", "multiplier on every stiffness: meshes, input/output shafts, half-shafts, one-way clutch k_o", 0},
    {"transmission", "scale_inertia", "1", "", "multiplier on every inertia: shafts, planets, load or vehicle, motor rotor", 0},
    {"gearset.NAME", "type", "(required)", "", "simple | double_pinion | ravigneaux", ALLK},
    {"gearset.NAME", "z_sun", "(required)", "", "sun teeth (simple, double_pinion)", 3},
    {"gearset.NAME", "z_sun_small", "(required)", "", "small sun teeth (ravigneaux; meshes the short pinions)", 4},
    {"gearset.NAME", "z_sun_large", "(required)", "", "large sun teeth (ravigneaux; meshes the long pinions)", 4},
    {"gearset.NAME", "z_ring", "(required)", "", "ring teeth", ALLK},
    {"gearset.NAME", "z_planet", "(z_ring-z_sun)/2", "", "planet teeth (simple)", 1},
    {"gearset.NAME", "z_inner", "(required)", "", "inner planet teeth, meshing the sun (double_pinion)", 2},
    {"gearset.NAME", "z_outer", "(required)", "", "outer planet teeth, meshing the ring (double_pinion)", 2},
    {"gearset.NAME", "z_short", "(required)", "", "short pinion teeth, meshing the small sun and the long pinion (ravigneaux)", 4},
    {"gearset.NAME", "z_long", "(required)", "", "long pinion teeth, meshing the large sun and the ring (ravigneaux)", 4},
    {"gearset.NAME", "planets", "3", "", "planets (pairs) per set, equally spaced (assembly condition checked)", ALLK},
    {"gearset.NAME", "module_mm", "2", "mm", "normal module", ALLK},
    {"gearset.NAME", "face_width_mm", "20", "mm", "face width b (ISO 6336 mesh stiffness)", ALLK},
    {"gearset.NAME", "pressure_angle_deg", "20", "deg", "pressure angle", ALLK},
    {"gearset.NAME", "x_sun", "0", "", "profile shift of the sun (simple, double_pinion)", 3},
    {"gearset.NAME", "x_sun_small", "0", "", "profile shift of the small sun", 4},
    {"gearset.NAME", "x_sun_large", "0", "", "profile shift of the large sun", 4},
    {"gearset.NAME", "x_ring", "0", "", "profile shift of the ring", ALLK},
    {"gearset.NAME", "x_planet", "0", "", "profile shift of the planet", 1},
    {"gearset.NAME", "x_inner", "0", "", "profile shift of the inner planet", 2},
    {"gearset.NAME", "x_outer", "0", "", "profile shift of the outer planet", 2},
    {"gearset.NAME", "x_short", "0", "", "profile shift of the short pinion", 4},
    {"gearset.NAME", "x_long", "0", "", "profile shift of the long pinion", 4},
    {"gearset.NAME", "J_sun", "0", "kg*m^2", "sun inertia (0 = from geometry; ravigneaux: small sun)", ALLK},
    {"gearset.NAME", "J_sun_large", "0", "kg*m^2", "large sun inertia (0 = from geometry)", 4},
    {"gearset.NAME", "J_ring", "0", "kg*m^2", "ring inertia (0 = from geometry, 8 mm rim)", ALLK},
    {"gearset.NAME", "J_carrier", "0", "kg*m^2", "carrier inertia without planets' orbit (0 = from geometry)", ALLK},
    {"gearset.NAME", "J_planet", "0", "kg*m^2", "one planet (simple) / inner / short pinion inertia about its axis (0 = geometry)", ALLK},
    {"gearset.NAME", "J_planet2", "0", "kg*m^2", "one outer planet / long pinion inertia (0 = geometry)", 6},
    {"gearset.NAME", "m_planet", "0", "kg", "one planet (inner, short) mass for the carrier's orbit inertia (0 = geometry)", ALLK},
    {"gearset.NAME", "m_planet2", "0", "kg", "one outer planet / long pinion mass (0 = geometry)", 6},
    {"gearset.NAME", "planet_bearing_Nms_rad", "1e-4 x planets", "N*m*s/rad", "drag of the planets relative to their carrier (all planets of one kind); 0 = none", ALLK},
    {"gearset.NAME", "J_planets_total", "0", "kg*m^2", "all planets (simple) / inner / short pinions together, given (0 = planets x J_planet)", ALLK},
    {"gearset.NAME", "J_planets2_total", "0", "kg*m^2", "all outer planets / long pinions together, given (0 = planets x J_planet2)", 6},
    {"gearset.NAME", "mesh_stiffness_N_m", "ISO 6336", "N/m", "per mesh (sun-planet first, ring mesh last), all planets together: given stiffness (0 = planets x ISO 6336 c_gamma_alpha x b)", ALLK},
    {"gearset.NAME", "mesh_damping_Ns_m", "from ratio", "N*s/m", "per mesh, all planets together: given damping (0 = from mesh_damping_ratio)", ALLK},
    {"gearset.NAME", "mesh_damping_ratio", "0.05", "", "damping ratio of every mesh on its two wheels' reduced mass (physics.md 4.1)", ALLK},
    {"shaft.NAME", "members", "(required)", "", "members joined rigidly, e.g. PS1.sun, PS2.sun", 0},
    {"shaft.NAME", "inertia", "0", "kg*m^2", "drum/hub inertia added to the shaft", 0},
    {"shaft.NAME", "drag_Nms_rad", "2e-3", "N*m*s/rad", "bearing/churning drag of the shaft (the input: drive.engine_drag_Nms_rad); 0 = none", 0},
    {"shaft.NAME", "inertia_total", "0", "kg*m^2", "the shaft's whole inertia (members, planets' orbit, drums), given; 0 = their sum", 0},
    {"element.NAME", "type", "(required)", "", "clutch (shaft-shaft) | brake (shaft-housing) | owc (one-way clutch)", 0},
    {"element.NAME", "between", "(required)", "", "two shafts, or one shaft and `housing` (a brake may name one shaft)", 0},
    {"element.NAME", "capacity_Nm", "2000", "N*m", "full-pressure kinetic torque capacity", 0},
    {"element.NAME", "kf", "1e4", "N*m*s/rad", "penalty slope in stick (physics.md 2.2)", 0},
    {"element.NAME", "peak", "1.1", "", "static/kinetic capacity ratio", 0},
    {"element.NAME", "fill_s", "0", "s", "fill delay of an oncoming element (no torque until filled)", 0},
    {"element.NAME", "tau_s", "0", "s", "first-order pressure (torque) lag; 0 = none", 0},
    {"element.NAME", "ko", "1e6", "N*m/rad", "one-way clutch stiffness", 0},
    {"element.NAME", "co", "40", "N*m*s/rad", "one-way clutch damping", 0},
    {"element.NAME", "friction_factor", "1", "", "actual / design friction coefficient: scales every torque the element transmits for a commanded capacity (the scheduler and a capacity_schedule plan with 1; for robustness studies)", 0},
    {"element.NAME", "capacity_schedule", "", "N*m", "TIME:CAPACITY, ... an explicit capacity table; the element then takes no part in the shift scheduler", 0},
    {"gears", "GEAR", "", "", "R, 1, 2, ... = the engaged elements of that gear, e.g. `1 = A, B, C`", 0},
    {"drive", "launch_gear", "1", "", "gear at t = 0", 0},
    {"drive", "input", "torque", "", "torque: an engine torque on the input shaft; speed: a speed source (ramp over launch_s to input_speed_rad_s) through an input shaft; motor: a PI speed-governed motor on its rotor through an input shaft", 0},
    {"drive", "input_speed_rad_s", "628", "rad/s", "input = speed | motor: the (set) speed after the launch ramp", 0},
    {"drive", "input_shaft_stiffness_Nm_rad", "3e4", "N*m/rad", "input = speed | motor: the input shaft between the source and the input shaft's members", 0},
    {"drive", "input_shaft_damping_Nms_rad", "1", "N*m*s/rad", "input = speed | motor: its damping", 0},
    {"drive", "motor_inertia", "0.05", "kg*m^2", "input = motor: rotor inertia", 0},
    {"drive", "motor_kp", "4", "N*m*s/rad", "input = motor: speed governor gain", 0},
    {"drive", "motor_ki", "2", "N*m/rad", "input = motor: governor integral gain", 0},
    {"drive", "motor_max_torque_Nm", "2000", "N*m", "input = motor: torque limit", 0},
    {"drive", "motor_feedforward", "", "N*m", "input = motor: TIME:TORQUE, ... feed-forward torque table added to the governor's (default none)", 0},
    {"drive", "output_drag_Nms_rad", "0", "N*m*s/rad", "drag on the load inertia (no vehicle)", 0},
    {"drive", "shifts", "", "", "FROM>TO@START:DURATION[:ORDER], ... e.g. `1>2@3:0.6, 6>4@10:0.6` (s); ORDER torque_first | inertia_first, default from the shift's class (power-on downshifts and power-off upshifts: inertia_first)", 0},
    {"drive", "input_torque_Nm", "200", "N*m", "engine/motor torque after the launch ramp", 0},
    {"drive", "launch_s", "0.5", "s", "input torque ramp 0 -> input_torque_Nm", 0},
    {"drive", "torque_profile", "", "N*m", "TIME:TORQUE, ... piecewise-linear engine torque replacing input_torque_Nm and launch_s (power-off: negative)", 0},
    {"drive", "engine_inertia", "0.2", "kg*m^2", "engine/motor rotor inertia on the input shaft", 0},
    {"drive", "engine_drag_Nms_rad", "0.02", "N*m*s/rad", "viscous drag on the input", 0},
    {"drive", "torque_reduction", "0", "", "fraction of input torque removed during each inertia phase (0..0.9)", 0},
    {"drive", "torque_phase_fraction", "0.2", "", "torque phase length as a fraction of each shift (after the fill)", 0},
    {"drive", "torque_blip_Nm", "0", "N*m", "engine torque added during the inertia phase of power-off downshifts (rev matching)", 0},
    {"drive", "output_inertia", "1.0", "kg*m^2", "load inertia at the output (no vehicle)", 0},
    {"drive", "load_torque_Nm", "50", "N*m", "load at the output (no vehicle): T0 + c1*w + c2*w|w|", 0},
    {"drive", "load_c1", "0", "N*m*s/rad", "linear load coefficient (no vehicle)", 0},
    {"drive", "load_c2", "0", "N*m*s^2/rad^2", "quadratic load coefficient (no vehicle)", 0},
    {"drive", "output_stiffness_Nm_rad", "2e4", "N*m/rad", "output shaft stiffness to the load (no vehicle)", 0},
    {"drive", "output_damping_Nms_rad", "20", "N*m*s/rad", "output shaft damping (no vehicle)", 0},
    {"vehicle", "mass_kg", "(required for a vehicle)", "kg", "vehicle mass", 0},
    {"vehicle", "wheel_radius_m", "0.33", "m", "rolling radius", 0},
    {"vehicle", "final_drive", "3.15", "", "axle ratio", 0},
    {"vehicle", "rolling_resistance", "0.012", "", "rolling resistance coefficient c_rr", 0},
    {"vehicle", "drag_area_m2", "0.7", "m^2", "c_d*A", 0},
    {"vehicle", "air_density", "1.2", "kg/m^3", "air density", 0},
    {"vehicle", "grade_pct", "0", "%", "road grade", 0},
    {"vehicle", "halfshaft_stiffness_Nm_rad", "1.2e4", "N*m/rad", "half-shafts referred to the wheels (both sides)", 0},
    {"vehicle", "halfshaft_damping_Nms_rad", "60", "N*m*s/rad", "half-shaft damping at the wheels", 0},
    {"vehicle", "wheel_inertia", "4", "kg*m^2", "wheels, brakes and axle at the wheels", 0},
};
#define NKEYS ((int)(sizeof KEYS / sizeof KEYS[0]))

static const char *generic(const char *sec)
{
    if (strncmp(sec, "gearset.", 8) == 0) return "gearset.NAME";
    if (strncmp(sec, "shaft.", 6) == 0) return "shaft.NAME";
    if (strncmp(sec, "element.", 8) == 0) return "element.NAME";
    return sec;
}

void tr_doc(sl_buf *out)
{
    sl_buf_puts(out, "\ntransmission description (scenarios/transmissions/README.md):\n");
    for (int i = 0; i < NKEYS; i++) {
        const tkey *k = &KEYS[i];
        sl_buf_printf(out, "%-13s %-26s %-12s %-14s %s\n", k->sect, k->key, k->dflt,
                      k->unit[0] ? k->unit : "-", k->doc);
    }
    sl_buf_puts(out, "shift.N       start_s, duration_s          -            s              "
                     "[case.*] and [vary] only: start or duration of shift N (1-based) of "
                     "drive.shifts\n"
                     "\n[case.*] sections and [vary] may set the numeric keys above of an existing "
                     "gearset, shaft, element, [drive] and [vehicle] as SECTION.KEY (e.g. "
                     "element.C.friction_factor, vehicle.mass_kg), and shift.N.*; type, members, "
                     "between, capacity_schedule, [gears], [transmission], drive.shifts, "
                     "launch_gear, input and torque_profile are the structure and cannot vary.\n");
}

/* ---- parser helpers ------------------------------------------------------ */

typedef struct pctx {
    const scenario *s;
    tr_desc *t;
    sl_err *e;
} pctx;

static void where_of(const sc_kv *kv, tr_where *w)
{
    snprintf(w->file, sizeof w->file, "%s", kv->file);
    w->line = kv->line;
}

/* The closest of n names to s (edit distance <= 3 or a prefix), as
** " (did you mean X?)", or "". */
static void suggest(const char *s, const char *const *names, int n, char *buf, size_t len)
{
    int best = 4;
    const char *b = NULL;
    for (int i = 0; i < n; i++) {
        if (!names[i]) continue;
        int d = sl_edit_distance(s, names[i]);
        if (d < best) {
            best = d;
            b = names[i];
        }
    }
    if (b) snprintf(buf, len, " (did you mean %s?)", b);
    else buf[0] = 0;
}

static int fail_kv(pctx *P, const sc_kv *kv, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int fail_kv(pctx *P, const sc_kv *kv, const char *fmt, ...)
{
    char m[800];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m, sizeof m, fmt, ap);
    va_end(ap);
    if (kv)
        return sl_seterr(P->e, SL_EXIT_INPUT, "%s:%d: %s.%s: %s", kv->file, kv->line, kv->section,
                         kv->key, m);
    return sl_seterr(P->e, SL_EXIT_INPUT, "%s:0: %s", P->s->path, m);
}

/* Error at a section's first line (for a missing key). */
static int fail_sec(pctx *P, const tr_where *w, const char *sk, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int fail_sec(pctx *P, const tr_where *w, const char *sk, const char *fmt, ...)
{
    char m[800];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(m, sizeof m, fmt, ap);
    va_end(ap);
    return sl_seterr(P->e, SL_EXIT_INPUT, "%s:%d: %s: %s", w->file, w->line, sk, m);
}

static const sc_kv *get(const pctx *P, const char *sec, const char *key)
{
    const sc_kv *kv;
    return sc_get(P->s, sec, key, &kv) ? kv : NULL;
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    size_t n = strlen(s);
    while (n && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r')) s[--n] = 0;
    return s;
}

/* A number from key sec.key (default d when absent) in [lo, hi]. */
static int num(pctx *P, const char *sec, const char *key, double d, double lo, double hi,
               double *out)
{
    const sc_kv *kv = get(P, sec, key);
    *out = d;
    if (!kv) return 0;
    char *end;
    double v = strtod(kv->value, &end);
    if (end == kv->value || *trim(end)) return fail_kv(P, kv, "expected a number, got '%s'", kv->value);
    if (!isfinite(v)) return fail_kv(P, kv, "value must be finite, got '%s'", kv->value);
    if (!(v >= lo && v <= hi)) return fail_kv(P, kv, "must be in [%g, %g], got %s", lo, hi, kv->value);
    *out = v;
    return 0;
}

static int integer(pctx *P, const char *sec, const char *key, int d, int lo, int hi, int *out)
{
    double v;
    if (num(P, sec, key, d, lo, hi, &v) != 0) return -1;
    if (v != floor(v)) return fail_kv(P, get(P, sec, key), "expected an integer, got '%s'",
                                      get(P, sec, key)->value);
    *out = (int)v;
    return 0;
}

/* Splits a copy of v on commas into trimmed items; returns the count. */
static int split(char *v, char **items, int max)
{
    int n = 0;
    char *p = v;
    while (n < max) {
        char *c = strchr(p, ',');
        if (c) *c = 0;
        items[n++] = trim(p);
        if (!c) break;
        p = c + 1;
    }
    return n;
}

/* n numbers in [lo, hi] (or 0 = derived) from key sec.key; all 0 when absent. */
static int num_list(pctx *P, const char *sec, const char *key, int n, double lo, double hi,
                    double *out)
{
    for (int i = 0; i < n; i++) out[i] = 0;
    const sc_kv *kv = get(P, sec, key);
    if (!kv) return 0;
    char buf[1024], *it[9];
    snprintf(buf, sizeof buf, "%s", kv->value);
    int ni = split(buf, it, 9);
    if (ni != n)
        return fail_kv(P, kv, "expected %d values (one per mesh, the sun mesh first), got %d", n,
                       ni);
    for (int i = 0; i < n; i++) {
        char *end;
        double v = strtod(it[i], &end);
        if (end == it[i] || *trim(end) || !isfinite(v) || (v != 0 && !(v >= lo && v <= hi)))
            return fail_kv(P, kv, "value %d: expected 0 (derived) or a number in [%g, %g], got "
                           "'%s'", i + 1, lo, hi, it[i]);
        out[i] = v;
    }
    return 0;
}

/* Unknown keys of a section, checked against the table (for the type). */
static int check_keys(pctx *P, const char *sec, int kindbit)
{
    const char *g = generic(sec);
    const char *names[NKEYS];
    int nn = 0;
    for (int i = 0; i < NKEYS; i++)
        if (strcmp(KEYS[i].sect, g) == 0 && (!kindbit || (KEYS[i].kinds & kindbit)))
            names[nn++] = KEYS[i].key;
    for (int i = 0; i < P->s->nkv; i++) {
        const sc_kv *kv = &P->s->kv[i];
        if (strcmp(kv->section, sec) != 0) continue;
        int ok = 0;
        for (int k = 0; k < nn; k++)
            if (strcmp(names[k], kv->key) == 0) ok = 1;
        if (!ok) {
            char h[96];
            suggest(kv->key, names, nn, h, sizeof h);
            if (kindbit)
                return fail_kv(P, kv, "unknown key for a %s gearset%s", TYPES[kindbit == 1 ? 0 :
                               kindbit == 2 ? 1 : 2], h);
            return fail_kv(P, kv, "unknown key%s", h);
        }
    }
    return 0;
}

/* Section names with a prefix, in order of first appearance. */
static int sections(const scenario *s, const char *prefix, const char **out, int max,
                    const sc_kv **first)
{
    int n = 0;
    size_t pl = strlen(prefix);
    for (int i = 0; i < s->nkv; i++) {
        const char *sec = s->kv[i].section;
        if (strncmp(sec, prefix, pl) != 0) continue;
        int seen = 0;
        for (int k = 0; k < n; k++)
            if (strcmp(out[k], sec) == 0) seen = 1;
        if (seen) continue;
        if (n >= max) return -1 - i;
        first[n] = &s->kv[i];
        out[n++] = sec;
    }
    return n;
}

static int parse_table(pctx *P, const sc_kv *kv, sl_sig *out);

/* ---- gearsets ------------------------------------------------------------ */

static int parse_set(pctx *P, const char *sec, const sc_kv *first, tr_gearset *G)
{
    memset(G, 0, sizeof *G);
    snprintf(G->name, sizeof G->name, "%s", sec + 8);
    where_of(first, &G->at);
    if (!sl_safe_name(G->name) || strchr(G->name, '.') || strlen(G->name) >= TR_NAME)
        return fail_sec(P, &G->at, sec, "gearset names use letters, digits, _ and - only (at "
                        "most %d)", TR_NAME - 1);
    const sc_kv *tk = get(P, sec, "type");
    if (!tk) return fail_sec(P, &G->at, sec, "missing key `type` (simple, double_pinion or "
                             "ravigneaux)");
    G->type = -1;
    for (int i = 0; TYPES[i]; i++)
        if (strcmp(tk->value, TYPES[i]) == 0) G->type = i;
    if (G->type < 0) {
        char h[96];
        suggest(tk->value, TYPES, 3, h, sizeof h);
        return fail_kv(P, tk, "unknown gearset type '%s'%s", tk->value, h);
    }
    if (check_keys(P, sec, 1 << G->type) != 0) return -1;
    static const char *zkey[3][TR_NG] = {
        {"z_sun", "z_ring", "z_planet", NULL, NULL},
        {"z_sun", "z_ring", "z_inner", "z_outer", NULL},
        {"z_sun_small", "z_ring", "z_short", "z_long", "z_sun_large"}};
    static const char *xkey[3][TR_NG] = {
        {"x_sun", "x_ring", "x_planet", NULL, NULL},
        {"x_sun", "x_ring", "x_inner", "x_outer", NULL},
        {"x_sun_small", "x_ring", "x_short", "x_long", "x_sun_large"}};
    for (int w = 0; w < TR_NG; w++) {
        const char *zk = zkey[G->type][w];
        if (!zk) continue;
        if (num(P, sec, xkey[G->type][w], 0, -1, 1.5, &G->x[w]) != 0) return -1;
        if (!get(P, sec, zk)) {
            if (G->type == TR_SIMPLE && w == TR_G_P1) continue; /* derived below */
            return fail_sec(P, &G->at, sec, "missing key `%s`", zk);
        }
        if (integer(P, sec, zk, 0, w == TR_G_RING ? 12 : 6, 800, &G->z[w]) != 0) return -1;
    }
    if (G->type == TR_SIMPLE && !get(P, sec, "z_planet")) {
        int d = G->z[TR_G_RING] - G->z[TR_G_SUN];
        if (d <= 0 || d % 2)
            return fail_kv(P, get(P, sec, "z_ring"),
                           "z_ring - z_sun = %d: give z_planet (and profile shifts) when it is "
                           "not a positive even number", d);
        G->z[TR_G_P1] = d / 2;
    }
    if (integer(P, sec, "planets", 3, 1, 12, &G->planets) != 0) return -1;
    if (num(P, sec, "module_mm", 2, 0.2, 50, &G->module_mm) != 0) return -1;
    if (num(P, sec, "face_width_mm", 20, 1, 500, &G->face_mm) != 0) return -1;
    if (num(P, sec, "pressure_angle_deg", 20, 10, 35, &G->alpha_deg) != 0) return -1;
    static const char *jkey[TR_NG + 1] = {"J_sun", "J_ring", "J_planet", "J_planet2",
                                          "J_sun_large", "J_carrier"};
    for (int w = 0; w <= TR_NG; w++)
        if (num(P, sec, jkey[w], 0, 0, 1e4, &G->J_given[w]) != 0) return -1;
    if (num(P, sec, "m_planet", 0, 0, 1e4, &G->m_given[0]) != 0) return -1;
    if (num(P, sec, "m_planet2", 0, 0, 1e4, &G->m_given[1]) != 0) return -1;
    if (integer(P, sec, "planets", 3, 1, 12, &G->planets) != 0) return -1;
    if (num(P, sec, "planet_bearing_Nms_rad", 1e-4 * G->planets, 0, 1e4, &G->c_planet) != 0)
        return -1;
    if (num(P, sec, "J_planets_total", 0, 0, 1e4, &G->J_lumped[0]) != 0) return -1;
    if (num(P, sec, "J_planets2_total", 0, 0, 1e4, &G->J_lumped[1]) != 0) return -1;
    if (num(P, sec, "mesh_damping_ratio", 0.05, 0, 2, &G->mesh_zeta) != 0) return -1;
    G->nmem = G->type == TR_RAVIGNEAUX ? 4 : 3;
    return 0;
}

static double tip_radius(const tr_gearset *G, int w)
{
    double m = G->module_mm, r = 0.5 * m * G->z[w];
    return w == TR_G_RING ? r - m * (1 - G->x[w]) : r + m * (1 + G->x[w]);
}

static double disc_J(double rho, double b, double ro, double ri)
{
    return rho * M_PI * b * (pow(ro, 4) - pow(ri, 4)) / 2;
}

/* Geometry of one set: meshes per ISO 6336-1 Method B, assembly condition,
** coaxial / triangle condition, clearances, neighbouring planets, internal
** interference; inertias from geometry where not given. */
static int derive_set(pctx *P, tr_gearset *G)
{
    const char *sec = NULL;
    char secbuf[64];
    snprintf(secbuf, sizeof secbuf, "gearset.%s", G->name);
    sec = secbuf;
    const sc_kv *kz = get(P, sec, "z_ring"), *kp = get(P, sec, "planets");
    const sc_kv *kpk = kp ? kp : kz;
    int *z = G->z, n = G->planets;
    double m = G->module_mm;
    /* meshes: (pinion, wheel); the ring is the wheel of the internal mesh */
    int nm = 0;
    int ma[4], mb[4];
    switch (G->type) {
    case TR_SIMPLE:
        ma[nm] = TR_G_SUN, mb[nm++] = TR_G_P1;
        ma[nm] = TR_G_P1, mb[nm++] = TR_G_RING;
        break;
    case TR_DOUBLE_PINION:
        ma[nm] = TR_G_SUN, mb[nm++] = TR_G_P1;
        ma[nm] = TR_G_P1, mb[nm++] = TR_G_P2;
        ma[nm] = TR_G_P2, mb[nm++] = TR_G_RING;
        break;
    default:
        ma[nm] = TR_G_SUN, mb[nm++] = TR_G_P1;
        ma[nm] = TR_G_P1, mb[nm++] = TR_G_P2;
        ma[nm] = TR_G_SUNL, mb[nm++] = TR_G_P2;
        ma[nm] = TR_G_P2, mb[nm++] = TR_G_RING;
        break;
    }
    /* assembly condition for equally spaced planets */
    int sun_for_simple = G->type == TR_RAVIGNEAUX ? z[TR_G_SUNL] : z[TR_G_SUN];
    if (G->type == TR_SIMPLE || G->type == TR_RAVIGNEAUX) {
        if ((z[TR_G_RING] + sun_for_simple) % n)
            return fail_kv(P, kpk, "assembly condition fails: (z_ring + z_sun%s)/planets = "
                           "%d/%d is not an integer",
                           G->type == TR_RAVIGNEAUX ? "_large" : "",
                           z[TR_G_RING] + sun_for_simple, n);
    }
    if (G->type == TR_DOUBLE_PINION || G->type == TR_RAVIGNEAUX) {
        if ((z[TR_G_RING] - z[TR_G_SUN]) % n)
            return fail_kv(P, kpk, "assembly condition fails: (z_ring - z_sun%s)/planets = "
                           "%d/%d is not an integer",
                           G->type == TR_RAVIGNEAUX ? "_small" : "",
                           z[TR_G_RING] - z[TR_G_SUN], n);
    }
    double CB = iso_cb(1.25, G->alpha_deg);
    for (int i = 0; i < nm; i++) {
        int a = ma[i], b = mb[i];
        int internal = b == TR_G_RING;
        int z1 = z[a], z2 = internal ? -z[b] : z[b];
        double x1 = G->x[a], x2 = G->x[b];
        if (!internal && z[b] < z[a]) { /* ISO index 1 = the smaller wheel */
            z1 = z[b], z2 = z[a], x1 = G->x[b], x2 = G->x[a];
        }
        sl_err me = {0};
        if (iso_mesh_stiffness(z1, z2, x1, x2, 0, m, G->alpha_deg, 0, G->face_mm, 0.8, 1.0, CB,
                               &G->mesh[i], &me) != 0)
            return fail_kv(P, kz, "mesh %d: %s", i + 1, me.msg);
        if (G->mesh[i].eps_alpha < 1.0)
            return fail_kv(P, kz, "mesh %d contact ratio %.3f < 1", i + 1, G->mesh[i].eps_alpha);
        if (internal && G->mesh[i].clearance_mm <= 0)
            return fail_kv(P, kz, "internal mesh interferes (ring-tip contact %.3f mm inside "
                           "the tangency point); raise the planet's profile shift",
                           -G->mesh[i].clearance_mm);
        G->mesh_a[i] = a;
        G->mesh_b[i] = b;
    }
    G->nmesh = nm;
    if (num_list(P, sec, "mesh_stiffness_N_m", nm, 1, 1e13, G->k_mesh) != 0 ||
        num_list(P, sec, "mesh_damping_Ns_m", nm, 0, 1e9, G->c_mesh) != 0)
        return -1;
    double ca = cos(G->alpha_deg * M_PI / 180);
    for (int w = 0; w < TR_NG; w++) G->rb[w] = 0.5e-3 * m * z[w] * ca;
    double tol = 0.02 * m; /* mm */
    double ar = 0, a1 = G->mesh[0].aw_mm;
    if (G->type == TR_SIMPLE) {
        ar = G->mesh[1].aw_mm;
        if (fabs(ar - a1) > tol)
            return fail_kv(P, kz, "not coaxial: centre distances sun-planet %.3f mm and "
                           "planet-ring %.3f mm differ (adjust teeth or profile shifts)", a1, ar);
        G->orbit[0] = 1e-3 * a1;
    } else {
        /* the second planet's axis: on the ring mesh's centre distance */
        double a2 = G->mesh[1].aw_mm;
        double a3 = G->mesh[nm - 1].aw_mm;
        if (G->type == TR_RAVIGNEAUX && fabs(G->mesh[2].aw_mm - a3) > tol)
            return fail_kv(P, kz, "not coaxial: large sun-long pinion %.3f mm and long "
                           "pinion-ring %.3f mm differ (adjust teeth or profile shifts)",
                           G->mesh[2].aw_mm, a3);
        if (!(fabs(a3 - a1) < a2 && a2 < a3 + a1))
            return fail_kv(P, kz, "centre distances %.2f, %.2f, %.2f mm do not form a "
                           "triangle: the planets cannot be placed", a1, a2, a3);
        G->orbit[0] = 1e-3 * a1;
        G->orbit[1] = 1e-3 * a3;
        /* first planet tips clear the ring tips, second planet tips the sun tips */
        if (a1 + tip_radius(G, TR_G_P1) >= tip_radius(G, TR_G_RING))
            return fail_kv(P, kz, "the %s tips overlap the ring tips by %.2f mm",
                           G->type == TR_RAVIGNEAUX ? "short pinion" : "inner planet",
                           a1 + tip_radius(G, TR_G_P1) - tip_radius(G, TR_G_RING));
        if (a3 - tip_radius(G, TR_G_P2) <= tip_radius(G, TR_G_SUN))
            return fail_kv(P, kz, "the %s tips overlap the %ssun tips by %.2f mm",
                           G->type == TR_RAVIGNEAUX ? "long pinion" : "outer planet",
                           G->type == TR_RAVIGNEAUX ? "small " : "",
                           tip_radius(G, TR_G_SUN) - (a3 - tip_radius(G, TR_G_P2)));
    }
    /* neighbouring planets must not touch */
    double chord = 2 * 1e3 * G->orbit[0] * sin(M_PI / n);
    if (n > 1 && chord <= 2 * tip_radius(G, TR_G_P1))
        return fail_kv(P, kpk, "%d planets do not fit: neighbouring tips overlap (%.2f mm "
                       "apart, tip diameter %.2f mm)", n, chord, 2 * tip_radius(G, TR_G_P1));
    /* inertias from geometry (steel, one planet about its own axis) */
    double rho = 7850, b = 1e-3 * G->face_mm;
    double r[TR_NG];
    for (int w = 0; w < TR_NG; w++) r[w] = 0.5e-3 * m * z[w];
    double Jg[TR_NG + 1] = {0};
    Jg[TR_G_SUN] = disc_J(rho, b, r[TR_G_SUN], 0);
    Jg[TR_G_SUNL] = z[TR_G_SUNL] ? disc_J(rho, b, r[TR_G_SUNL], 0) : 0;
    Jg[TR_G_RING] = disc_J(rho, b, r[TR_G_RING] + 8e-3, r[TR_G_RING]);
    double bore = 0.35;
    Jg[TR_G_P1] = disc_J(rho, b, r[TR_G_P1], bore * r[TR_G_P1]);
    Jg[TR_G_P2] = z[TR_G_P2] ? disc_J(rho, b, r[TR_G_P2], bore * r[TR_G_P2]) : 0;
    for (int k = 0; k < 2; k++) {
        int w = k ? TR_G_P2 : TR_G_P1;
        G->mass_p[k] = G->m_given[k] > 0 ? G->m_given[k]
                                          : (z[w] ? rho * M_PI * b * r[w] * r[w] * (1 - bore * bore) : 0);
    }
    /* carrier plates: two discs of thickness 0.3 b out to the orbit radius */
    double ro = G->orbit[G->type == TR_SIMPLE ? 0 : 1] + r[G->type == TR_SIMPLE ? TR_G_P1 : TR_G_P2];
    Jg[TR_NG] = 2 * disc_J(rho, 0.3 * b, ro, 0);
    for (int w = 0; w <= TR_NG; w++) G->J[w] = G->J_given[w] > 0 ? G->J_given[w] : Jg[w];
    return 0;
}

/* ---- shafts, elements, gears -------------------------------------------- */

static int find_member(const tr_desc *t, const char *name)
{
    for (int i = 0; i < t->nmembers; i++)
        if (strcmp(t->mem_name[i], name) == 0) return i;
    return -1;
}

static int find_shaft(const tr_desc *t, const char *name)
{
    for (int i = 0; i < t->nshafts; i++)
        if (strcmp(t->shaft[i].name, name) == 0) return i;
    return -1;
}

static int find_elem(const tr_desc *t, const char *name)
{
    for (int i = 0; i < t->nelems; i++)
        if (strcmp(t->elem[i].name, name) == 0) return i;
    return -1;
}

static int find_gear(const tr_desc *t, const char *name)
{
    for (int i = 0; i < t->ngears; i++)
        if (strcmp(t->gear[i].name, name) == 0) return i;
    return -1;
}

static void shaft_hint(const tr_desc *t, const char *s, char *h, size_t n, int housing)
{
    const char *names[TR_MAX_SHAFTS + 1];
    int k = 0;
    for (int i = 0; i < t->nshafts; i++) names[k++] = t->shaft[i].name;
    if (housing) names[k++] = "housing";
    suggest(s, names, k, h, n);
}

static int parse_shafts(pctx *P)
{
    tr_desc *t = P->t;
    const char *secs[TR_MAX_SHAFTS];
    const sc_kv *first[TR_MAX_SHAFTS];
    int n = sections(P->s, "shaft.", secs, TR_MAX_SHAFTS, first);
    if (n < 0) return fail_kv(P, &P->s->kv[-1 - n], "more than %d shafts", TR_MAX_SHAFTS);
    for (int i = 0; i < t->nmembers; i++) t->mem_shaft[i] = -1;
    for (int i = 0; i < n; i++) {
        tr_shaft *S = &t->shaft[t->nshafts];
        memset(S, 0, sizeof *S);
        snprintf(S->name, sizeof S->name, "%s", secs[i] + 6);
        where_of(first[i], &S->at);
        if (!sl_safe_name(S->name) || strchr(S->name, '.') || strlen(secs[i] + 6) >= TR_NAME)
            return fail_sec(P, &S->at, secs[i], "shaft names use letters, digits, _ and - only "
                            "(at most %d)", TR_NAME - 1);
        S->grounded = strcmp(S->name, "housing") == 0;
        if (check_keys(P, secs[i], 0) != 0) return -1;
        const sc_kv *mk = get(P, secs[i], "members");
        if (!mk) return fail_sec(P, &S->at, secs[i], "missing key `members` (may be empty for a "
                                 "drum that only carries shift elements)");
        if (num(P, secs[i], "inertia", 0, 0, 1e4, &S->J_extra) != 0) return -1;
        if (num(P, secs[i], "drag_Nms_rad", 2e-3, 0, 1e4, &S->drag) != 0) return -1;
        if (num(P, secs[i], "inertia_total", 0, 0, 1e4, &S->J_total) != 0) return -1;
        char buf[1024];
        snprintf(buf, sizeof buf, "%s", mk->value);
        char *items[TR_MAX_MEMBERS + 1];
        int ni = split(buf, items, TR_MAX_MEMBERS + 1);
        if (ni == 1 && !items[0][0]) ni = 0; /* a drum that only carries elements */
        for (int k = 0; k < ni; k++) {
            int m = find_member(t, items[k]);
            if (m < 0) {
                const char *names[TR_MAX_MEMBERS];
                for (int q = 0; q < t->nmembers; q++) names[q] = t->mem_name[q];
                char h[96];
                suggest(items[k], names, t->nmembers, h, sizeof h);
                return fail_kv(P, mk, "unknown member '%s'%s (members are GEARSET.sun, .ring, "
                               ".carrier; ravigneaux: .sun_small, .sun_large)", items[k], h);
            }
            if (t->mem_shaft[m] >= 0)
                return fail_kv(P, mk, "member %s is already in shaft %s (line %d); a member "
                               "belongs to one shaft", items[k], t->shaft[t->mem_shaft[m]].name,
                               t->shaft[t->mem_shaft[m]].at.line);
            t->mem_shaft[m] = t->nshafts;
            S->mem[S->nmem++] = m;
        }
        t->nshafts++;
    }
    /* members left out become free shafts of their own */
    for (int m = 0; m < t->nmembers; m++) {
        if (t->mem_shaft[m] >= 0) continue;
        if (t->nshafts >= TR_MAX_SHAFTS)
            return sl_seterr(P->e, SL_EXIT_INPUT, "%s:0: more than %d shafts", P->s->path,
                             TR_MAX_SHAFTS);
        tr_shaft *S = &t->shaft[t->nshafts];
        memset(S, 0, sizeof *S);
        char nm[sizeof t->mem_name[0]]; /* a copy: both live in *t (-Wrestrict) */
        memcpy(nm, t->mem_name[m], sizeof nm);
        snprintf(S->name, sizeof S->name, "%.*s", (int)sizeof S->name - 1, nm);
        S->mem[S->nmem++] = m;
        S->drag = 2e-3;
        S->at = t->set[t->mem_set[m]].at;
        t->mem_shaft[m] = t->nshafts++;
    }
    return 0;
}

static int parse_elements(pctx *P)
{
    tr_desc *t = P->t;
    const char *secs[TR_MAX_ELEMS];
    const sc_kv *first[TR_MAX_ELEMS];
    int n = sections(P->s, "element.", secs, TR_MAX_ELEMS, first);
    if (n < 0) return fail_kv(P, &P->s->kv[-1 - n], "more than %d shift elements", TR_MAX_ELEMS);
    for (int i = 0; i < n; i++) {
        tr_element *E = &t->elem[t->nelems];
        memset(E, 0, sizeof *E);
        snprintf(E->name, sizeof E->name, "%s", secs[i] + 8);
        where_of(first[i], &E->at);
        if (!sl_safe_name(E->name) || strchr(E->name, '.') || strlen(secs[i] + 8) >= TR_NAME)
            return fail_sec(P, &E->at, secs[i], "element names use letters, digits, _ and - only");
        if (check_keys(P, secs[i], 0) != 0) return -1;
        const sc_kv *tk = get(P, secs[i], "type");
        if (!tk) return fail_sec(P, &E->at, secs[i], "missing key `type` (clutch, brake, owc)");
        E->type = -1;
        for (int k = 0; ETYPES[k]; k++)
            if (strcmp(tk->value, ETYPES[k]) == 0) E->type = k;
        if (E->type < 0) {
            char h[96];
            suggest(tk->value, ETYPES, 3, h, sizeof h);
            return fail_kv(P, tk, "unknown element type '%s'%s", tk->value, h);
        }
        const sc_kv *bk = get(P, secs[i], "between");
        if (!bk) return fail_sec(P, &E->at, secs[i], "missing key `between`");
        char buf[512];
        snprintf(buf, sizeof buf, "%s", bk->value);
        char *it[3];
        int ni = split(buf, it, 3);
        if (ni > 2 || (ni == 1 && E->type == TR_CLUTCH))
            return fail_kv(P, bk, "expected two shafts (a brake or one-way clutch may name one "
                           "shaft and `housing`)");
        int ids[2] = {-1, -1};
        for (int k = 0; k < ni; k++) {
            if (strcmp(it[k], "housing") == 0) continue;
            ids[k] = find_shaft(t, it[k]);
            if (ids[k] >= 0 && t->shaft[ids[k]].grounded) {
                ids[k] = -1;
                continue;
            }
            if (ids[k] < 0) {
                char h[96];
                shaft_hint(t, it[k], h, sizeof h, 1);
                return fail_kv(P, bk, "unknown shaft '%s'%s", it[k], h);
            }
        }
        if (ni == 2 && strcmp(it[0], it[1]) == 0)
            return fail_kv(P, bk, "element between shaft %s and itself", it[0]);
        if (ids[0] < 0) {
            ids[0] = ids[1];
            ids[1] = -1;
        }
        if (ids[0] < 0) return fail_kv(P, bk, "element between the housing and itself");
        if (E->type == TR_CLUTCH && ids[1] < 0)
            return fail_kv(P, bk, "a clutch joins two shafts; use type = brake to hold a shaft "
                           "to the housing");
        if (E->type == TR_BRAKE && ids[1] >= 0)
            return fail_kv(P, bk, "a brake holds one shaft to the housing; use type = clutch "
                           "between two shafts");
        E->a = ids[0];
        E->b = ids[1];
        if (num(P, secs[i], "capacity_Nm", 2000, 1e-3, 1e7, &E->capacity) != 0) return -1;
        if (num(P, secs[i], "kf", 1e4, 1, 1e9, &E->kf) != 0) return -1;
        if (num(P, secs[i], "peak", 1.1, 1, 10, &E->peak) != 0) return -1;
        if (num(P, secs[i], "fill_s", 0, 0, 10, &E->fill_s) != 0) return -1;
        if (num(P, secs[i], "tau_s", 0, 0, 10, &E->tau_s) != 0) return -1;
        if (num(P, secs[i], "ko", 1e6, 1, 1e10, &E->ko) != 0) return -1;
        if (num(P, secs[i], "co", 40, 0, 1e6, &E->co) != 0) return -1;
        if (num(P, secs[i], "friction_factor", 1, 0.2, 5, &E->mu_factor) != 0) return -1;
        const sc_kv *ck = get(P, secs[i], "capacity_schedule");
        if (ck) {
            if (E->type == TR_OWC) return fail_kv(P, ck, "a one-way clutch has no capacity");
            if (parse_table(P, ck, &t->schedule[t->nelems]) != 0) return -1;
            E->has_schedule = 1;
        }
        t->nelems++;
    }
    if (t->nelems == 0)
        return sl_seterr(P->e, SL_EXIT_INPUT, "%s:0: transmission: no shift elements "
                         "([element.NAME] sections)", P->s->path);
    return 0;
}

static int gear_order(const char *a)
{
    if (strcmp(a, "R") == 0) return -1;
    return atoi(a);
}

static int parse_gears(pctx *P)
{
    tr_desc *t = P->t;
    const char *enames[TR_MAX_ELEMS];
    for (int i = 0; i < t->nelems; i++) enames[i] = t->elem[i].name;
    for (int i = 0; i < P->s->nkv; i++) {
        const sc_kv *kv = &P->s->kv[i];
        if (strcmp(kv->section, "gears") != 0) continue;
        const char *g = kv->key;
        int ok = strcmp(g, "R") == 0;
        if (!ok && g[0] >= '1' && g[0] <= '9' && strlen(g) <= 2) {
            ok = 1;
            for (const char *c = g; *c; c++)
                if (*c < '0' || *c > '9') ok = 0;
        }
        if (!ok) return fail_kv(P, kv, "gear names are R, 1, 2, ... (got '%s')", g);
        if (t->ngears >= TR_MAX_GEARS) return fail_kv(P, kv, "more than %d gears", TR_MAX_GEARS);
        tr_gear *G = &t->gear[t->ngears];
        memset(G, 0, sizeof *G);
        snprintf(G->name, sizeof G->name, "%s", g);
        where_of(kv, &G->at);
        char buf[1024];
        snprintf(buf, sizeof buf, "%s", kv->value);
        char *it[TR_MAX_ELEMS + 1];
        int ni = split(buf, it, TR_MAX_ELEMS + 1);
        if (ni == 1 && !it[0][0]) ni = 0; /* nothing engaged: the kinematics say what is missing */
        for (int k = 0; k < ni; k++) {
            if (!it[k][0]) return fail_kv(P, kv, "empty element name in the list");
            int e = find_elem(t, it[k]);
            if (e < 0) {
                char h[96];
                suggest(it[k], enames, t->nelems, h, sizeof h);
                return fail_kv(P, kv, "unknown element '%s'%s", it[k], h);
            }
            for (int q = 0; q < G->neng; q++)
                if (G->eng[q] == e) return fail_kv(P, kv, "element %s listed twice", it[k]);
            G->eng[G->neng++] = e;
        }
        t->ngears++;
    }
    if (t->ngears == 0)
        return sl_seterr(P->e, SL_EXIT_INPUT, "%s:0: gears: no gear table ([gears] R = ..., "
                         "1 = ...)", P->s->path);
    /* order: R, 1, 2, ... */
    for (int i = 1; i < t->ngears; i++)
        for (int j = i; j > 0 && gear_order(t->gear[j].name) < gear_order(t->gear[j - 1].name); j--) {
            tr_gear tmp = t->gear[j];
            t->gear[j] = t->gear[j - 1];
            t->gear[j - 1] = tmp;
        }
    return 0;
}

/* ---- kinematics ------------------------------------------------------------
** Unknowns: the shaft speeds. Rows: the Willis equation of every simple or
** double-pinion set (two for a Ravigneaux set) and one row per engaged
** element (w_a - w_b = 0, or w_a = 0 against the housing). A gear is fully
** determined when the null space of these rows has dimension one; the null
** vector scaled to unit input speed gives every speed. */

static void willis_rows(const tr_desc *t, double *A, int ncol, int *nrow)
{
    for (int s = 0; s < t->nsets; s++) {
        const tr_gearset *G = &t->set[s];
        double *r = A + (size_t)(*nrow) * (size_t)ncol;
        memset(r, 0, sizeof(double) * (size_t)ncol);
        int sh_s = t->mem_shaft[G->member[0]];
        if (G->type == TR_RAVIGNEAUX) {
            int sh_l = t->mem_shaft[G->member[1]], sh_r = t->mem_shaft[G->member[2]],
                sh_c = t->mem_shaft[G->member[3]];
            double zs = G->z[TR_G_SUN], zl = G->z[TR_G_SUNL], zr = G->z[TR_G_RING];
            /* small sun - short - long - ring: a double-pinion train */
            r[sh_s] += zs;
            r[sh_r] -= zr;
            r[sh_c] += zr - zs;
            (*nrow)++;
            r = A + (size_t)(*nrow) * (size_t)ncol;
            memset(r, 0, sizeof(double) * (size_t)ncol);
            /* large sun - long - ring: a simple train */
            r[sh_l] += zl;
            r[sh_r] += zr;
            r[sh_c] -= zl + zr;
            (*nrow)++;
            continue;
        }
        int sh_r = t->mem_shaft[G->member[1]], sh_c = t->mem_shaft[G->member[2]];
        double zs = G->z[TR_G_SUN], zr = G->z[TR_G_RING];
        if (G->type == TR_SIMPLE) {
            r[sh_s] += zs;
            r[sh_r] += zr;
            r[sh_c] -= zs + zr;
        } else {
            r[sh_s] += zs;
            r[sh_r] -= zr;
            r[sh_c] += zr - zs;
        }
        (*nrow)++;
    }
}

static void elem_row(const tr_desc *t, int e, double *r, int ncol)
{
    memset(r, 0, sizeof(double) * (size_t)ncol);
    r[t->elem[e].a] += 1;
    if (t->elem[e].b >= 0) r[t->elem[e].b] -= 1;
}

int tr_dgesvd(int m, int n, double *a, double *s, double *vt, double *superb)
{
    /* LAPACKE is loaded on first use (lazy.h), as for the modal analysis */
    static lazy_lib LAPACKE = LAZY_LIB("liblapacke.so.3");
    sl_err e = {0};
    void *sym = lazy_sym(&LAPACKE, "LAPACKE_dgesvd", &e);
    if (!sym) return -1000;
    __typeof__(LAPACKE_dgesvd) *svd;
    memcpy(&svd, &sym, sizeof svd);
    double u[1];
    return (int)svd(LAPACK_ROW_MAJOR, 'N', 'A', m, n, a, n, s, u, 1, vt, n, superb);
}

/* Rank and the right singular vectors (row-major vt, n x n) of A (m x n). */
static int svd_rank(const double *A, int m, int n, double *vt)
{
    int mm = m > 0 ? m : 1;
    double *a = sl_calloc((size_t)mm * (size_t)n, sizeof(double));
    double *s = sl_calloc((size_t)n + 1, sizeof(double));
    double *sup = sl_calloc((size_t)n + 1, sizeof(double));
    memcpy(a, A, sizeof(double) * (size_t)m * (size_t)n);
    int info = tr_dgesvd(mm, n, a, s, vt, sup);
    int rank = 0;
    if (info == 0) {
        double smax = s[0];
        int k = mm < n ? mm : n;
        for (int i = 0; i < k; i++)
            if (s[i] > 1e-9 * smax && s[i] > 1e-12) rank++;
    } else {
        rank = -1;
    }
    free(a);
    free(s);
    free(sup);
    return rank;
}

static void gear_label(const tr_desc *t, const tr_gear *G, char *buf, size_t n)
{
    size_t w = (size_t)snprintf(buf, n, "gear %s (", G->name);
    for (int k = 0; k < G->neng && w < n; k++)
        w += (size_t)snprintf(buf + w, n - w, "%s%s", k ? ", " : "", t->elem[G->eng[k]].name);
    if (w < n) snprintf(buf + w, n - w, "%s)", G->neng ? "" : "nothing engaged");
}

int tr_kinematics(tr_desc *t, int g, sl_err *e)
{
    tr_gear *G = &t->gear[g];
    int n = t->nshafts;
    int maxrow = 2 * t->nsets + G->neng + t->nshafts + 1;
    double *A = sl_calloc((size_t)maxrow * (size_t)n, sizeof(double));
    double *vt = sl_calloc((size_t)n * (size_t)n, sizeof(double));
    int nr = 0;
    willis_rows(t, A, n, &nr);
    for (int i = 0; i < n; i++)
        if (t->shaft[i].grounded) {
            double *r = A + (size_t)nr * (size_t)n;
            memset(r, 0, sizeof(double) * (size_t)n);
            r[i] = 1;
            nr++;
        }
    int rank0 = svd_rank(A, nr, n, vt);
    int rc = -1;
    if (rank0 < 0) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "gears.%s: the kinematics need LAPACKE "
                  "(liblapacke.so.3, Debian liblapacke), which could not be loaded", G->name);
        free(A);
        free(vt);
        return -1;
    }
    char lab[400];
    gear_label(t, G, lab, sizeof lab);
    int need = n - rank0 - 1; /* independent element constraints a gear needs */
    int rank = rank0;
    for (int k = 0; k < G->neng; k++) {
        elem_row(t, G->eng[k], A + (size_t)nr * (size_t)n, n);
        nr++;
        int r = svd_rank(A, nr, n, vt);
        if (r == rank) {
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: gears.%s: %s: too many engaged elements: %s "
                      "adds no constraint (the others already fix its slip); the gear needs %d "
                      "element%s", G->at.file, G->at.line, G->name, lab, t->elem[G->eng[k]].name,
                      need, need == 1 ? "" : "s");
            goto out;
        }
        rank = r;
    }
    int nullity = n - rank;
    if (nullity == 0) {
        sl_seterr(e, SL_EXIT_INPUT, "%s:%d: gears.%s: %s locks the transmission (no shaft can "
                  "turn); it needs %d element%s, not %d", G->at.file, G->at.line, G->name, lab,
                  need, need == 1 ? "" : "s", G->neng);
        goto out;
    }
    if (nullity > 1) {
        sl_seterr(e, SL_EXIT_INPUT, "%s:%d: gears.%s: %s is not fully determined: %d degrees "
                  "of freedom remain; engage %d more element%s (the gear needs %d)", G->at.file,
                  G->at.line, G->name, lab, nullity, nullity - 1, nullity - 1 == 1 ? "" : "s",
                  need);
        goto out;
    }
    svd_rank(A, nr, n, vt);
    const double *v = vt + (size_t)(n - 1) * (size_t)n; /* the null vector */
    double vin = v[t->input], vout = v[t->output];
    double vmax = 0;
    for (int i = 0; i < n; i++) vmax = fmax(vmax, fabs(v[i]));
    if (fabs(vin) < 1e-9 * vmax) {
        sl_seterr(e, SL_EXIT_INPUT, "%s:%d: gears.%s: %s holds the input shaft %s still: the "
                  "engine could not turn", G->at.file, G->at.line, G->name, lab,
                  t->shaft[t->input].name);
        goto out;
    }
    if (fabs(vout) < 1e-9 * fabs(vin)) {
        sl_seterr(e, SL_EXIT_INPUT, "%s:%d: gears.%s: %s leaves the output shaft %s standing "
                  "(a neutral, not a gear)", G->at.file, G->at.line, G->name, lab,
                  t->shaft[t->output].name);
        goto out;
    }
    for (int i = 0; i < n; i++) {
        G->shaft_w[i] = v[i] / vin;
        if (fabs(G->shaft_w[i]) < 1e-12) G->shaft_w[i] = 0;
    }
    G->ratio = 1.0 / G->shaft_w[t->output];
    for (int k = 0; k < t->nelems; k++) {
        const tr_element *E = &t->elem[k];
        G->slip[k] = G->shaft_w[E->a] - (E->b >= 0 ? G->shaft_w[E->b] : 0);
        if (fabs(G->slip[k]) < 1e-12) G->slip[k] = 0;
    }
    for (int s = 0; s < t->nsets; s++) {
        const tr_gearset *S = &t->set[s];
        double wc = G->shaft_w[t->mem_shaft[S->member[S->nmem - 1]]];
        double ws = G->shaft_w[t->mem_shaft[S->member[0]]] - wc;
        const int *z = S->z;
        if (S->type == TR_SIMPLE) {
            G->spin[s][0] = -(double)z[TR_G_SUN] / z[TR_G_P1] * ws;
            G->spin[s][1] = 0;
        } else if (S->type == TR_DOUBLE_PINION) {
            G->spin[s][0] = -(double)z[TR_G_SUN] / z[TR_G_P1] * ws;
            G->spin[s][1] = (double)z[TR_G_SUN] / z[TR_G_P2] * ws;
        } else {
            double wl = G->shaft_w[t->mem_shaft[S->member[1]]] - wc;
            G->spin[s][0] = -(double)z[TR_G_SUN] / z[TR_G_P1] * ws;
            G->spin[s][1] = -(double)z[TR_G_SUNL] / z[TR_G_P2] * wl;
        }
        for (int k = 0; k < 2; k++)
            if (fabs(G->spin[s][k]) < 1e-12) G->spin[s][k] = 0;
    }
    rc = 0;
out:
    free(A);
    free(vt);
    return rc;
}

/* ---- drive, vehicle --------------------------------------------------------- */

/* A piecewise-linear table TIME:VALUE, ... (2..SIG_MAXPTS points). */
static int parse_table(pctx *P, const sc_kv *kv, sl_sig *out)
{
    char buf[2048];
    snprintf(buf, sizeof buf, "%s", kv->value);
    char *it[SIG_MAXPTS + 1];
    int ni = split(buf, it, SIG_MAXPTS + 1);
    if (ni < 2 || ni > SIG_MAXPTS)
        return fail_kv(P, kv, "expected 2 to %d points TIME:VALUE, e.g. 0:0, 0.5:300, 8:300",
                       SIG_MAXPTS);
    sig_reset(out, SIG_CONST);
    for (int k = 0; k < ni; k++) {
        char *c = strchr(it[k], ':'), *end1, *end2;
        if (!c) return fail_kv(P, kv, "'%s': expected TIME:VALUE", it[k]);
        *c = 0;
        char *a = trim(it[k]), *b = trim(c + 1);
        double tv = strtod(a, &end1), v = strtod(b, &end2);
        if (end1 == a || end2 == b || *trim(end1) || *trim(end2) || !isfinite(tv) ||
            !isfinite(v) || tv < 0 || fabs(v) > 1e7)
            return fail_kv(P, kv, "point %d: expected a time >= 0 s and a finite value", k + 1);
        if (sig_table_add(out, tv, v) != 0)
            return fail_kv(P, kv, "point %d: times must not decrease", k + 1);
    }
    return 0;
}

static int parse_shift_item(pctx *P, const sc_kv *kv, char *it, tr_shift *S)
{
    tr_desc *t = P->t;
    char *gt = strchr(it, '>'), *at = strchr(it, '@'), *co = at ? strchr(at, ':') : NULL;
    if (!gt || !at || !co || gt > at)
        return fail_kv(P, kv, "'%s': expected FROM>TO@START:DURATION, e.g. 1>2@3.0:0.6", it);
    *gt = *at = *co = 0;
    char *from = trim(it), *to = trim(gt + 1);
    const char *gnames[TR_MAX_GEARS];
    for (int i = 0; i < t->ngears; i++) gnames[i] = t->gear[i].name;
    char h[96];
    S->from = find_gear(t, from);
    if (S->from < 0) {
        suggest(from, gnames, t->ngears, h, sizeof h);
        return fail_kv(P, kv, "shift %s>%s: gear %s is not in the gear table%s", from, to, from, h);
    }
    S->to = find_gear(t, to);
    if (S->to < 0) {
        suggest(to, gnames, t->ngears, h, sizeof h);
        return fail_kv(P, kv, "shift %s>%s: gear %s is not in the gear table%s", from, to, to, h);
    }
    if (S->from == S->to) return fail_kv(P, kv, "shift %s>%s: from and to are the same gear", from, to);
    char *end;
    S->start = strtod(trim(at + 1), &end);
    if (end == trim(at + 1) || *trim(end) || !isfinite(S->start) || S->start <= 0)
        return fail_kv(P, kv, "shift %s>%s: start must be a time > 0 s", from, to);
    char *co2 = strchr(co + 1, ':');
    if (co2) {
        *co2 = 0;
        const char *o = trim(co2 + 1);
        if (strcmp(o, "torque_first") == 0) S->order = TR_TORQUE_FIRST;
        else if (strcmp(o, "inertia_first") == 0) S->order = TR_INERTIA_FIRST;
        else {
            static const char *const orders[] = {"torque_first", "inertia_first"};
            suggest(o, orders, 2, h, sizeof h);
            return fail_kv(P, kv, "shift %s>%s: unknown phase order '%s' (torque_first or "
                           "inertia_first)%s", from, to, o, h);
        }
        S->order_given = 1;
    }
    S->duration = strtod(trim(co + 1), &end);
    if (end == trim(co + 1) || *trim(end) || !(S->duration >= 0.05 && S->duration <= 100))
        return fail_kv(P, kv, "shift %s>%s: duration must be in [0.05, 100] s", from, to);
    return 0;
}

/* Offgoing and oncoming elements of a shift, from the gear table. */
static int shift_elements(pctx *P, const sc_kv *kv, tr_shift *S)
{
    tr_desc *t = P->t;
    const char *from = t->gear[S->from].name, *to = t->gear[S->to].name;
    const tr_gear *A = &t->gear[S->from], *B = &t->gear[S->to];
    int off[TR_MAX_ELEMS], on[TR_MAX_ELEMS], noff = 0, non = 0;
    for (int i = 0; i < A->neng; i++) {
        int in = 0;
        for (int j = 0; j < B->neng; j++) in |= A->eng[i] == B->eng[j];
        if (!in) off[noff++] = A->eng[i];
    }
    for (int j = 0; j < B->neng; j++) {
        int in = 0;
        for (int i = 0; i < A->neng; i++) in |= A->eng[i] == B->eng[j];
        if (!in) on[non++] = B->eng[j];
    }
    if (noff != 1 || non != 1)
        return fail_kv(P, kv, "shift %s>%s: changes %d element%s off and %d on; a shift swaps "
                       "exactly one element (shift through the gears in between)", from, to,
                       noff, noff == 1 ? "" : "s", non);
    if (t->elem[on[0]].type == TR_OWC && t->elem[off[0]].type == TR_OWC)
        return fail_kv(P, kv, "shift %s>%s: both elements are one-way clutches; nothing could "
                       "control the shift", from, to);
    S->off = off[0];
    S->on = on[0];
    return 0;
}

static int parse_drive(pctx *P)
{
    tr_desc *t = P->t;
    tr_drive *D = &t->drive;
    if (check_keys(P, "drive", 0) != 0) return -1;
    const sc_kv *lk = get(P, "drive", "launch_gear");
    const char *lg = lk ? lk->value : "1";
    D->launch = find_gear(t, lg);
    if (D->launch < 0) {
        const char *gnames[TR_MAX_GEARS];
        for (int i = 0; i < t->ngears; i++) gnames[i] = t->gear[i].name;
        char h[96];
        suggest(lg, gnames, t->ngears, h, sizeof h);
        if (!lk) D->launch = 0;
        else return fail_kv(P, lk, "gear %s is not in the gear table%s", lg, h);
    }
    if (num(P, "drive", "input_torque_Nm", 200, 0, 1e5, &D->torque) != 0) return -1;
    if (num(P, "drive", "launch_s", 0.5, 1e-3, 100, &D->launch_s) != 0) return -1;
    if (num(P, "drive", "engine_inertia", 0.2, 1e-4, 100, &D->J_engine) != 0) return -1;
    if (num(P, "drive", "engine_drag_Nms_rad", 0.02, 0, 100, &D->c_engine) != 0) return -1;
    if (num(P, "drive", "torque_reduction", 0, 0, 0.9, &D->torque_reduction) != 0) return -1;
    if (num(P, "drive", "torque_phase_fraction", 0.2, 0.02, 0.6, &D->torque_fraction) != 0) return -1;
    if (num(P, "drive", "torque_blip_Nm", 0, 0, 1e5, &D->torque_blip) != 0) return -1;
    if (num(P, "drive", "output_inertia", 1.0, 1e-4, 1e5, &D->J_output) != 0) return -1;
    if (num(P, "drive", "load_torque_Nm", 50, 0, 1e6, &D->load_torque) != 0) return -1;
    if (num(P, "drive", "load_c1", 0, 0, 1e6, &D->load_c1) != 0) return -1;
    if (num(P, "drive", "load_c2", 0, 0, 1e6, &D->load_c2) != 0) return -1;
    if (num(P, "drive", "output_stiffness_Nm_rad", 2e4, 1, 1e9, &D->k_output) != 0) return -1;
    if (num(P, "drive", "output_damping_Nms_rad", 20, 0, 1e7, &D->c_output) != 0) return -1;
    const sc_kv *pk = get(P, "drive", "torque_profile");
    if (pk) {
        if (parse_table(P, pk, &t->profile) != 0) return -1;
        D->has_profile = 1;
        /* the profile replaces the constant torque (a base file's, or one in
        ** the same file: a run directory's scenario.ini holds the merged keys);
        ** a case that varies it is refused in tr_parse_over */
    }
    const sc_kv *ik = get(P, "drive", "input");
    if (ik) {
        if (strcmp(ik->value, "speed") == 0) D->speed_input = 1;
        else if (strcmp(ik->value, "motor") == 0) D->motor_input = 1;
        else if (strcmp(ik->value, "torque") != 0)
            return fail_kv(P, ik, "expected torque, speed or motor, got '%s'", ik->value);
    }
    if (num(P, "drive", "motor_inertia", 0.05, 1e-4, 100, &D->J_motor) != 0) return -1;
    if (num(P, "drive", "motor_kp", 4, 0, 1e6, &D->motor_kp) != 0) return -1;
    if (num(P, "drive", "motor_ki", 2, 0, 1e6, &D->motor_ki) != 0) return -1;
    if (num(P, "drive", "motor_max_torque_Nm", 2000, 1, 1e6, &D->motor_tmax) != 0) return -1;
    const sc_kv *fk = get(P, "drive", "motor_feedforward");
    if (fk && parse_table(P, fk, &t->motor_ff) != 0) return -1;
    if (num(P, "drive", "input_speed_rad_s", 628, 0, 1e5, &D->w_in) != 0) return -1;
    if (num(P, "drive", "input_shaft_stiffness_Nm_rad", 3e4, 1, 1e10, &D->k_in) != 0) return -1;
    if (num(P, "drive", "input_shaft_damping_Nms_rad", 1, 0, 1e7, &D->c_in) != 0) return -1;
    if (num(P, "drive", "output_drag_Nms_rad", 0, 0, 1e6, &D->c_load_drag) != 0) return -1;
    const sc_kv *sk = get(P, "drive", "shifts");
    if (sk && *sk->value) {
        char buf[4096];
        snprintf(buf, sizeof buf, "%s", sk->value);
        char *it[TR_MAX_SHIFTS + 1];
        int ni = split(buf, it, TR_MAX_SHIFTS + 1);
        if (ni > TR_MAX_SHIFTS) return fail_kv(P, sk, "more than %d shifts", TR_MAX_SHIFTS);
        int cur = D->launch;
        for (int k = 0; k < ni; k++) {
            tr_shift *S = &t->shift[t->nshifts];
            memset(S, 0, sizeof *S);
            where_of(sk, &S->at);
            char itc[256];
            snprintf(itc, sizeof itc, "%s", it[k]);
            if (parse_shift_item(P, sk, it[k], S) != 0) return -1;
            if (S->from != cur)
                return fail_kv(P, sk, "shift %s>%s starts from gear %s, but gear %s is engaged "
                               "then", t->gear[S->from].name, t->gear[S->to].name,
                               t->gear[S->from].name, t->gear[cur].name);
            if (t->nshifts > 0) {
                const tr_shift *Q = &t->shift[t->nshifts - 1];
                if (S->start < Q->start + Q->duration * 1.2)
                    return fail_kv(P, sk, "shifts overlap: %s>%s starts at %g s, before %s>%s "
                                   "has finished (%g s + %g s and its 20 %% settling margin)",
                                   t->gear[S->from].name, t->gear[S->to].name, S->start,
                                   t->gear[Q->from].name, t->gear[Q->to].name, Q->start,
                                   Q->duration);
            }
            if (S->start <= D->launch_s)
                return fail_kv(P, sk, "shift %s>%s starts at %g s, during the launch ramp (%g s)",
                               t->gear[S->from].name, t->gear[S->to].name, S->start, D->launch_s);
            if (shift_elements(P, sk, S) != 0) return -1;
            /* the class: up or down by |ratio|, power on or off by the engine
            ** torque at the start; the order follows from it unless given */
            S->upshift = fabs(t->gear[S->to].ratio) < fabs(t->gear[S->from].ratio);
            double T0 = D->has_profile ? sig_value(&t->profile, S->start) : D->torque;
            S->power_on = D->speed_input || T0 >= 0;
            if (!S->order_given)
                S->order = S->upshift == S->power_on ? TR_TORQUE_FIRST : TR_INERTIA_FIRST;
            if (S->order == TR_INERTIA_FIRST &&
                (t->elem[S->off].type == TR_OWC || t->elem[S->off].has_schedule ||
                 t->elem[S->on].type == TR_OWC || t->elem[S->on].has_schedule)) {
                if (S->order_given)
                    return fail_kv(P, sk, "shift %s>%s: inertia_first needs a scheduled "
                                   "friction element on both sides (a one-way clutch or a "
                                   "capacity_schedule cannot control the speed change)",
                                   t->gear[S->from].name, t->gear[S->to].name);
                S->order = TR_TORQUE_FIRST;
            }
            cur = S->to;
            t->nshifts++;
        }
    }
    return 0;
}

static int parse_vehicle(pctx *P)
{
    tr_vehicle *V = &P->t->veh;
    int any = 0;
    for (int i = 0; i < P->s->nkv; i++)
        if (strcmp(P->s->kv[i].section, "vehicle") == 0) any = 1;
    if (!any) return 0;
    if (check_keys(P, "vehicle", 0) != 0) return -1;
    V->present = 1;
    const sc_kv *mk = get(P, "vehicle", "mass_kg");
    if (!mk) {
        tr_where w;
        where_of(get(P, "vehicle", P->s->kv[0].key) ? get(P, "vehicle", P->s->kv[0].key)
                                                     : &P->s->kv[0], &w);
        for (int i = 0; i < P->s->nkv; i++)
            if (strcmp(P->s->kv[i].section, "vehicle") == 0) {
                where_of(&P->s->kv[i], &w);
                break;
            }
        return fail_sec(P, &w, "vehicle.mass_kg", "a vehicle needs its mass");
    }
    if (num(P, "vehicle", "mass_kg", 1500, 1, 1e6, &V->mass) != 0) return -1;
    if (num(P, "vehicle", "wheel_radius_m", 0.33, 0.05, 5, &V->wheel_r) != 0) return -1;
    if (num(P, "vehicle", "final_drive", 3.15, 0.1, 50, &V->final_drive) != 0) return -1;
    if (num(P, "vehicle", "rolling_resistance", 0.012, 0, 0.5, &V->crr) != 0) return -1;
    if (num(P, "vehicle", "drag_area_m2", 0.7, 0, 50, &V->cd_a) != 0) return -1;
    if (num(P, "vehicle", "air_density", 1.2, 0, 10, &V->rho_air) != 0) return -1;
    if (num(P, "vehicle", "grade_pct", 0, -50, 50, &V->grade_pct) != 0) return -1;
    if (num(P, "vehicle", "halfshaft_stiffness_Nm_rad", 1.2e4, 1, 1e9, &V->k_half) != 0) return -1;
    if (num(P, "vehicle", "halfshaft_damping_Nms_rad", 60, 0, 1e7, &V->c_half) != 0) return -1;
    if (num(P, "vehicle", "wheel_inertia", 4, 0, 1e4, &V->J_wheels) != 0) return -1;
    return 0;
}

/* ---- the whole description ------------------------------------------------- */

static int parse_all(pctx *P)
{
    const scenario *s = P->s;
    tr_desc *t = P->t;
    if (check_keys(P, "transmission", 0) != 0) return -1;
    const sc_kv *nk = get(P, "transmission", "name");
    snprintf(t->name, sizeof t->name, "%s", nk ? nk->value : s->name);
    /* the sections this module owns: unknown ones get a hint */
    for (int i = 0; i < s->nkv; i++) {
        const char *sec = s->kv[i].section;
        if (strcmp(sec, "gears") == 0 || strcmp(sec, "drive") == 0 ||
            strcmp(sec, "vehicle") == 0 || strcmp(sec, "transmission") == 0)
            continue;
        if (strncmp(sec, "gearset.", 8) == 0 || strncmp(sec, "shaft.", 6) == 0 ||
            strncmp(sec, "element.", 8) == 0)
            continue;
    }
    const char *secs[TR_MAX_SETS];
    const sc_kv *first[TR_MAX_SETS];
    int n = sections(s, "gearset.", secs, TR_MAX_SETS, first);
    if (n < 0) return fail_kv(P, &s->kv[-1 - n], "more than %d gearsets", TR_MAX_SETS);
    if (n == 0)
        return fail_kv(P, get(P, "transmission", "input") ? get(P, "transmission", "input")
                                                           : s->kv,
                       "no gearsets ([gearset.NAME] sections)");
    for (int i = 0; i < n; i++) {
        if (parse_set(P, secs[i], first[i], &t->set[i]) != 0) return -1;
        tr_gearset *G = &t->set[i];
        for (int k = 0; k < G->nmem; k++) {
            int m = t->nmembers++;
            G->member[k] = m;
            t->mem_set[m] = i;
            t->mem_local[m] = k;
            char gn[sizeof G->name]; /* a copy: both live in *t (-Wrestrict) */
            memcpy(gn, G->name, sizeof gn);
            snprintf(t->mem_name[m], sizeof t->mem_name[m], "%s.%s", gn,
                     tr_member_name(G->type, k));
        }
        t->nsets++;
    }
    for (int i = 0; i < t->nsets; i++)
        if (derive_set(P, &t->set[i]) != 0) return -1;
    if (parse_shafts(P) != 0) return -1;
    static const char *io[2] = {"input", "output"};
    for (int k = 0; k < 2; k++) {
        const sc_kv *kv = get(P, "transmission", io[k]);
        if (!kv) {
            tr_where w;
            where_of(get(P, "transmission", "name") ? get(P, "transmission", "name") : s->kv, &w);
            for (int i = 0; i < s->nkv; i++)
                if (strcmp(s->kv[i].section, "transmission") == 0) {
                    where_of(&s->kv[i], &w);
                    break;
                }
            return fail_sec(P, &w, k ? "transmission.output" : "transmission.input",
                            "missing: name the %s shaft", io[k]);
        }
        int sh = find_shaft(t, kv->value);
        if (sh < 0) {
            char h[96];
            shaft_hint(t, kv->value, h, sizeof h, 0);
            return fail_kv(P, kv, "unknown shaft '%s'%s", kv->value, h);
        }
        if (k) t->output = sh;
        else t->input = sh;
    }
    if (t->input == t->output)
        return fail_kv(P, get(P, "transmission", "output"), "the output is the input shaft");
    if (num(P, "transmission", "slip_warn_per_input", 0, 0, 1e3, &t->slip_limit) != 0) return -1;
    if (num(P, "transmission", "spin_warn_per_input", 0, 0, 1e3, &t->spin_limit) != 0) return -1;
    if (num(P, "transmission", "scale_damping", 1, 0.01, 100, &t->s_damp) != 0 ||
        num(P, "transmission", "scale_stiffness", 1, 0.01, 100, &t->s_stiff) != 0 ||
        num(P, "transmission", "scale_inertia", 1, 0.01, 100, &t->s_inertia) != 0)
        return -1;
    if (parse_elements(P) != 0) return -1;
    if (parse_gears(P) != 0) return -1;
    for (int g = 0; g < t->ngears; g++)
        if (tr_kinematics(t, g, P->e) != 0) return -1;
    if (parse_drive(P) != 0) return -1;
    if (parse_vehicle(P) != 0) return -1;
    return 0;
}

tr_desc *tr_parse(const scenario *s, sl_err *e)
{
    tr_desc *t = sl_calloc(1, sizeof *t);
    pctx P = {s, t, e};
    if (parse_all(&P) != 0) {
        free(t);
        return NULL;
    }
    return t;
}

void tr_free(tr_desc **t)
{
    if (!t || !*t) return;
    free(*t);
    *t = NULL;
}

/* ---- keys a case or a study may vary -------------------------------------- */

static int is_structural(const char *g, const char *key)
{
    static const char *const S[][2] = {
        {"gearset.NAME", "type"}, {"shaft.NAME", "members"}, {"element.NAME", "type"},
        {"element.NAME", "between"}, {"element.NAME", "capacity_schedule"},
        {"drive", "shifts"}, {"drive", "launch_gear"}, {"drive", "input"},
        {"drive", "torque_profile"}};
    for (size_t i = 0; i < sizeof S / sizeof S[0]; i++)
        if (strcmp(S[i][0], g) == 0 && strcmp(S[i][1], key) == 0) return 1;
    return 0;
}

int tr_key_check(const tr_desc *t, const char *sectkey, char *h, size_t n)
{
    if (n) h[0] = 0;
    const char *dot = strrchr(sectkey, '.');
    if (!dot || dot == sectkey) return 0;
    char sec[128];
    snprintf(sec, sizeof sec, "%.*s", (int)(dot - sectkey), sectkey);
    const char *key = dot + 1;
    if (strncmp(sec, "shift.", 6) == 0) {
        char *end;
        long k = strtol(sec + 6, &end, 10);
        if (end == sec + 6 || *end) return 0;
        if (k < 1 || k > t->nshifts) {
            if (t->nshifts == 0) snprintf(h, n, ": the drive has no shifts");
            else if (t->nshifts == 1) snprintf(h, n, ": the drive has one shift (shift.1)");
            else snprintf(h, n, ": the drive has shifts 1..%d", t->nshifts);
            return -1;
        }
        static const char *const SK[] = {"start_s", "duration_s"};
        if (strcmp(key, SK[0]) == 0 || strcmp(key, SK[1]) == 0) return 1;
        int d0 = sl_edit_distance(key, SK[0]), d1 = sl_edit_distance(key, SK[1]);
        if (d0 <= 3 || d1 <= 3) snprintf(h, n, " (did you mean %s.%s?)", sec, SK[d1 < d0]);
        return 0;
    }
    if (strcmp(sec, "gears") == 0 || strcmp(sec, "transmission") == 0) {
        snprintf(h, n, ": [%s] is the transmission's structure and cannot vary by case", sec);
        return -1;
    }
    const char *g = generic(sec);
    int kindbit = 0;
    if (g != sec) {
        /* the named gearset, element or shaft must exist */
        const char *nm = sec + strlen(g) - 4, *names[TR_MAX_SHAFTS];
        int nn = 0, found = 0;
        if (strncmp(g, "gearset.", 8) == 0) {
            for (int i = 0; i < t->nsets; i++) {
                names[nn++] = t->set[i].name;
                if (strcmp(t->set[i].name, nm) == 0) found = 1, kindbit = 1 << t->set[i].type;
            }
        } else if (strncmp(g, "element.", 8) == 0) {
            for (int i = 0; i < t->nelems; i++) {
                names[nn++] = t->elem[i].name;
                if (strcmp(t->elem[i].name, nm) == 0) found = 1;
            }
        } else {
            for (int i = 0; i < t->nshafts; i++) {
                names[nn++] = t->shaft[i].name;
                if (strcmp(t->shaft[i].name, nm) == 0) found = 1;
            }
        }
        if (!found) {
            char hh[96];
            suggest(nm, names, nn, hh, sizeof hh);
            snprintf(h, n, ": the transmission has no %.*s '%s'%s", (int)(strlen(g) - 5), g, nm,
                     hh);
            return -1;
        }
    } else if (strcmp(sec, "drive") != 0 && strcmp(sec, "vehicle") != 0) {
        return 0;
    } else if (strcmp(sec, "vehicle") == 0 && !t->veh.present) {
        snprintf(h, n, ": the transmission has no [vehicle] (adding one changes its outputs)");
        return -1;
    }
    const char *names[NKEYS];
    int nn = 0;
    for (int i = 0; i < NKEYS; i++)
        if (strcmp(KEYS[i].sect, g) == 0 && (!kindbit || (KEYS[i].kinds & kindbit))) {
            names[nn++] = KEYS[i].key;
            if (strcmp(KEYS[i].key, key) == 0) {
                if (is_structural(g, key)) {
                    snprintf(h, n, ": %s.%s is the transmission's structure and cannot vary by "
                             "case%s", sec, key, strcmp(key, "shifts") == 0
                             ? " (vary shift.N.start_s or shift.N.duration_s)" : "");
                    return -1;
                }
                return 1;
            }
        }
    char hh[96];
    suggest(key, names, nn, hh, sizeof hh);
    /* " (did you mean X?)" -> " (did you mean sec.X?)" */
    size_t L = strlen(hh);
    if (L > 17) snprintf(h, n, " (did you mean %s.%.*s?)", sec, (int)(L - 17), hh + 15);
    return 0;
}
