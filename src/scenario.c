/*
** scenario.c -- INI scenarios: parsing (libinih, with our own line reader so
** every key keeps its file:line), inheritance, overrides, validation against
** the parameter table, and case expansion. See scenario.h.
*/
#include "scenario.h"
#include "csv.h"

#include "trans.h"

#include <ini.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

enum { T_NUM, T_INT, T_LONG, T_SCHEME };
enum { R_NONE = 0, R_POS = 1, R_NONNEG = 2, R_RANGE = 3 };

typedef struct pdef {
    const char *section, *key;
    int type;
    size_t off;
    double dflt;
    int range;
    double lo, hi;
    const char *unit;
    const char *doc;
} pdef;

#define G(f) offsetof(sc_params, gb.f)
#define S(f) offsetof(sc_params, sim.f)

/* Every key: section, name, type, field, default, range, unit, meaning and
** source of the default. `shiftlab check --keys` prints this table. */
static const pdef PARAMS[] = {
    {"gear", "z_sun", T_INT, G(zs), 54, R_RANGE, 6, 400, "", "sun teeth (physics.md 1.3: unique set 54/21/19/108)"},
    {"gear", "z_p1", T_INT, G(zp1), 21, R_RANGE, 6, 400, "", "inner planet P1 teeth"},
    {"gear", "z_p2", T_INT, G(zp2), 19, R_RANGE, 6, 400, "", "outer planet P2 teeth"},
    {"gear", "z_ring", T_INT, G(zr), 108, R_RANGE, 12, 800, "", "ring teeth"},
    {"gear", "planets", T_INT, G(nplanets), 3, R_RANGE, 1, 12, "", "planet pairs (assembly: (z_ring-z_sun)/planets integer)"},
    {"gear", "module_mm", T_NUM, G(module_mm), 2, R_RANGE, 0.2, 50, "mm", "normal module (physics.md 5: 1.5-2.5 typical)"},
    {"gear", "pressure_angle_deg", T_NUM, G(alpha_deg), 20, R_RANGE, 10, 35, "deg", "pressure angle"},
    {"gear", "face_width_mm", T_NUM, G(face_mm), 20, R_RANGE, 1, 500, "mm", "face width b"},
    {"gear", "x_sun", T_NUM, G(x_s), 0, R_RANGE, -1, 1.5, "", "profile shift coefficient, sun"},
    {"gear", "x_p1", T_NUM, G(x_p1), 0, R_RANGE, -1, 1.5, "", "profile shift, P1"},
    {"gear", "x_p2", T_NUM, G(x_p2), 0, R_RANGE, -1, 1.5, "", "profile shift, P2"},
    {"gear", "x_ring", T_NUM, G(x_r), 0, R_RANGE, -1, 1.5, "", "profile shift, ring"},
    {"gear", "youngs_GPa", T_NUM, G(E_GPa), 206, R_RANGE, 1, 1000, "GPa", "Young's modulus (steel 206; ISO 6336 scales c' by E/206)"},
    {"gear", "poisson", T_NUM, G(nu), 0.3, R_RANGE, 0, 0.5, "", "Poisson ratio (shear modulus G = E/(2(1+nu)) for the shafts)"},
    {"gear", "density_kg_m3", T_NUM, G(rho), 7850, R_RANGE, 100, 30000, "kg/m^3", "density for inertias from geometry"},
    {"gear", "CM", T_NUM, G(CM), 0.8, R_RANGE, 0.1, 2, "", "ISO 6336-1 correction factor C_M"},
    {"gear", "CR", T_NUM, G(CR), 1.0, R_RANGE, 0.1, 2, "", "ISO 6336-1 gear blank factor C_R (1 = solid disc)"},
    {"gear", "rack_dedendum", T_NUM, G(rack_hfp), 1.25, R_RANGE, 0.8, 2, "mn", "basic rack dedendum h_fP/m_n (ISO 53 A: 1.25 -> C_B = 0.975)"},
    {"gear", "mesh_zeta", T_NUM, G(mesh_zeta), 0.05, R_RANGE, 0, 1, "", "mesh damping ratio (physics.md 4.1: 0.03-0.1)"},
    {"gear", "rim_mm", T_NUM, G(rim_mm), 10, R_POS, 0, 0, "mm", "ring rim thickness beyond the pitch circle (ring inertia)"},
    {"gear", "bore_sun_mm", T_NUM, G(bore_s_mm), 0, R_NONNEG, 0, 0, "mm", "sun bore (0 = solid with its shaft)"},
    {"gear", "bore_planet_mm", T_NUM, G(bore_p_mm), 12, R_NONNEG, 0, 0, "mm", "planet bore for the pin"},
    {"inertia", "sun", T_NUM, G(J_sun), 0, R_NONNEG, 0, 0, "kg*m^2", "0 = from geometry (about 2.1e-3, physics.md 5)"},
    {"inertia", "planet1", T_NUM, G(J_p1), 0, R_NONNEG, 0, 0, "kg*m^2", "one P1, 0 = from geometry"},
    {"inertia", "planet2", T_NUM, G(J_p2), 0, R_NONNEG, 0, 0, "kg*m^2", "one P2, 0 = from geometry"},
    {"inertia", "ring", T_NUM, G(J_ring), 0, R_NONNEG, 0, 0, "kg*m^2", "0 = from geometry (rim)"},
    {"inertia", "carrier", T_NUM, G(J_carrier), 0, R_NONNEG, 0, 0, "kg*m^2", "0 = carrier_body + planet masses x orbit radius^2"},
    {"inertia", "carrier_body", T_NUM, G(J_carrier_body), 0.02, R_NONNEG, 0, 0, "kg*m^2", "carrier plates and pins (physics.md 5: 0.01-0.05)"},
    {"inertia", "output", T_NUM, G(J_out), 1.0, R_POS, 0, 0, "kg*m^2", "load/vehicle inertia at the gearbox output (bench-size; physics.md 5: 0.1-8)"},
    {"inertia", "motor", T_NUM, G(J_motor), 0.05, R_POS, 0, 0, "kg*m^2", "motor rotor (Scheme B only; physics.md 5: 0.02-0.05)"},
    {"shaft", "in_diameter_mm", T_NUM, G(in_d_mm), 30, R_POS, 0, 0, "mm", "input shaft diameter (k = G*J/L)"},
    {"shaft", "in_length_mm", T_NUM, G(in_L_mm), 200, R_POS, 0, 0, "mm", "input shaft length"},
    {"shaft", "out_diameter_mm", T_NUM, G(out_d_mm), 35, R_POS, 0, 0, "mm", "output shaft diameter"},
    {"shaft", "out_length_mm", T_NUM, G(out_L_mm), 150, R_POS, 0, 0, "mm", "output shaft length"},
    {"shaft", "driveline_stiffness_Nm_rad", T_NUM, G(k_driveline), 105, R_POS, 0, 0, "N*m/rad", "half-shafts and tyres referred to the gearbox output, in series with the output shaft; CALIBRATED so a 2 s shift gives the study's 2.4 % overshoot"},
    {"shaft", "in_zeta", T_NUM, G(in_zeta), 0.05, R_RANGE, 0, 2, "", "input shaft damping ratio (physics.md 5: 0.02-0.05)"},
    {"shaft", "out_zeta", T_NUM, G(out_zeta), 0.08, R_RANGE, 0, 2, "", "output shaft/driveline damping ratio"},
    {"damping", "bearing_Nms_rad", T_NUM, G(c_bearing), 5e-3, R_NONNEG, 0, 0, "N*m*s/rad", "bearing/churning drag of sun, carrier, ring, output (physics.md 5: 1e-3-1e-2)"},
    {"damping", "planet_bearing_Nms_rad", T_NUM, G(c_planet), 1e-4, R_NONNEG, 0, 0, "N*m*s/rad", "planet pin bearing drag, relative to the carrier"},
    {"clutch", "kf", T_NUM, G(kf), 1e4, R_POS, 0, 0, "N*m*s/rad", "penalty slope K_f in stick (physics.md 2.2: 1e3-1e5)"},
    {"clutch", "peak", T_NUM, G(peak), 1.1, R_RANGE, 1, 10, "", "static/kinetic capacity ratio (MSL peak)"},
    {"clutch", "tau_s", T_NUM, G(tau), 0, R_NONNEG, 0, 0, "s", "first-order torque lag tau (0 = none; physics.md 2.1 reading (a))"},
    {"clutch", "max_capacity_Nm", T_NUM, G(cap_max), 2000, R_POS, 0, 0, "N*m", "full-pressure kinetic capacity"},
    {"clutch", "ramp_fraction", T_NUM, G(ramp_fraction), 0.2, R_RANGE, 0.01, 0.9, "", "capacity ramp length as a fraction of shift.duration"},
    {"clutch", "friction_factor", T_NUM, G(friction_factor), 1, R_RANGE, 0.1, 10, "", "actual/designed friction coefficient: the clutch delivers this times the commanded capacity (production scatter; the schedule is designed for 1)"},
    {"clutch", "hold_margin", T_NUM, G(hold_margin), 0.1, R_RANGE, 0, 2, "", "hold the designed capacity until start + duration*(1+margin), then raise to full"},
    {"owc", "ko", T_NUM, G(ko), 1e6, R_POS, 0, 0, "N*m/rad", "one-way clutch stiffness K_o (physics.md 3: 1e5-1e7)"},
    {"owc", "co", T_NUM, G(co), 40, R_NONNEG, 0, 0, "N*m*s/rad", "one-way clutch damping C_o (physics.md 3: 20-90)"},
    {"input", "scheme", T_SCHEME, G(scheme), 'A', R_NONE, 0, 0, "", "A: speed source, torque follows; B: speed-governed motor with a torque schedule"},
    {"input", "speed_rad_s", T_NUM, G(w_in), 628, R_POS, 0, 0, "rad/s", "input speed after launch (study: 628)"},
    {"input", "launch_s", T_NUM, G(t_launch), 2, R_POS, 0, 0, "s", "launch ramp 0 -> speed (load torque ramps with it)"},
    {"input", "motor_kp", T_NUM, G(motor_kp), 4, R_NONNEG, 0, 0, "N*m*s/rad", "Scheme B speed governor gain"},
    {"input", "motor_ki", T_NUM, G(motor_ki), 2, R_NONNEG, 0, 0, "N*m/rad", "Scheme B governor integral gain"},
    {"input", "motor_tmax", T_NUM, G(motor_tmax), 2000, R_POS, 0, 0, "N*m", "Scheme B torque limit"},
    {"input", "b_pre_s", T_NUM, G(b_pre), 0.5, R_POS, 0, 0, "s", "Scheme B: torque reduction starts this long before the shift"},
    {"input", "b_cut", T_NUM, G(b_cut), 0.3, R_RANGE, 0, 0.95, "", "Scheme B: fraction of low-gear torque removed before the shift"},
    {"load", "torque_Nm", T_NUM, G(T_load), 100, R_NONNEG, 0, 0, "N*m", "constant load torque at the output (physics.md 5: 50-150)"},
    {"load", "c1_Nms_rad", T_NUM, G(c1_load), 0, R_NONNEG, 0, 0, "N*m*s/rad", "linear speed-dependent load"},
    {"load", "c2_Nms2_rad2", T_NUM, G(c2_load), 0, R_NONNEG, 0, 0, "N*m*s^2/rad^2", "quadratic (aerodynamic) load"},
    {"shift", "start", T_NUM, G(t_shift), 10, R_POS, 0, 0, "s", "upshift start (study: 10 s)"},
    {"shift", "duration", T_NUM, G(d_shift), 2, R_RANGE, 0.05, 100, "s", "engagement time from shift start to lock-up (study: 0.5/1/2 s)"},
    {"scale", "damping", T_NUM, G(s_damp), 1, R_RANGE, 1e-3, 1e3, "", "multiplier on every damping"},
    {"scale", "stiffness", T_NUM, G(s_stiff), 1, R_RANGE, 1e-3, 1e3, "", "multiplier on every stiffness"},
    {"scale", "inertia", T_NUM, G(s_inertia), 1, R_RANGE, 1e-3, 1e3, "", "multiplier on every inertia"},
    {"sim", "end", T_NUM, S(end), 20, R_POS, 0, 0, "s", "simulated time (study: 20 s)"},
    {"sim", "output_dt", T_NUM, S(output_dt), 1e-3, R_RANGE, 1e-6, 10, "s", "uniform output grid"},
    {"sim", "rtol", T_NUM, S(rtol), 1e-6, R_RANGE, 1e-12, 1e-1, "", "CVODE relative tolerance"},
    {"sim", "atol_speed", T_NUM, S(atol_speed), 1e-3, R_POS, 0, 0, "rad/s", "absolute tolerance on speeds (momenta scaled by inertia)"},
    {"sim", "atol_torque", T_NUM, S(atol_torque), 1.0, R_POS, 0, 0, "N*m", "absolute tolerance on efforts (displacements scaled by 1/stiffness)"},
    {"sim", "max_step", T_NUM, S(max_step), 0.05, R_NONNEG, 0, 0, "s", "largest solver step (0 = unlimited)"},
    {"sim", "max_steps", T_LONG, S(max_steps), 500000, R_RANGE, 1, 1e9, "", "solver step budget per case"},
    {"sim", "max_samples", T_LONG, S(max_samples), 2000000, R_RANGE, 2, 1e9, "", "cap on output rows per case"},
    {"sim", "max_cases", T_INT, S(max_cases), 64, R_RANGE, 1, 1e8, "", "cap on the number of cases a scenario (or a [study]) expands to"},
};
#define NPARAMS ((int)(sizeof PARAMS / sizeof PARAMS[0]))

/* Sections handled by other modules, kept verbatim. */
static const char *PASS_SECTIONS[] = {"report", "animation", "limits", "compare", "model", "param",
                                      "transmission", "gears", "drive", "vehicle", "study", "vary", NULL};
/* gearset., shaft., element.: the transmission description (trans.c validates them) */
static const char *PASS_PREFIXES[] = {"figure.", "gearset.", "shaft.", "element.", NULL};

/* The keys other modules read from fixed sections: any other key there is a
** typo (never ignored silently; "did you mean"). [limits] (the report module),
** [compare] (tolerance patterns), [param] (netlist names) and [figure.*]
** (the figures module) and [animation] (the animation module's own key list, reached
** through cli_check_draw by check and run) are checked by their readers. Add a key here when a
** module starts reading it. */
static const struct {
    const char *section;
    const char *keys[24];
} PASS_KEYS[] = {
    {"report", {"title", NULL}},
    {"model", {"netlist", "modal_at", "max_states", "max_elements", NULL}},
};

/* 0 when section.key may be used; -1 with e (did you mean) when the section
** has a fixed key list without it. */
static int check_pass_key(const sc_kv *kv, sl_err *e)
{
    for (size_t i = 0; i < sizeof PASS_KEYS / sizeof PASS_KEYS[0]; i++) {
        if (strcmp(PASS_KEYS[i].section, kv->section) != 0) continue;
        const char *best = NULL;
        int bd = 1 << 30;
        char list[512] = "";
        for (int k = 0; PASS_KEYS[i].keys[k]; k++) {
            const char *c = PASS_KEYS[i].keys[k];
            if (strcmp(c, kv->key) == 0) return 0;
            int d = sl_edit_distance(kv->key, c);
            if (d < bd) bd = d, best = c;
            snprintf(list + strlen(list), sizeof list - strlen(list), "%s%s", k ? ", " : "", c);
        }
        int lim = (int)strlen(kv->key) / 3 + 1;
        if (lim < 2) lim = 2;
        if (best && bd <= lim)
            return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: unknown key (did you mean %s.%s?)",
                             kv->file, kv->line, kv->section, kv->key, kv->section, best);
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: unknown key (known: %s)", kv->file,
                         kv->line, kv->section, kv->key, list);
    }
    return 0;
}

static const pdef *find_param(const char *section, const char *key)
{
    for (int i = 0; i < NPARAMS; i++)
        if (strcmp(PARAMS[i].section, section) == 0 && strcmp(PARAMS[i].key, key) == 0)
            return &PARAMS[i];
    return NULL;
}

static int is_known_section(const char *s)
{
    for (int i = 0; i < NPARAMS; i++)
        if (strcmp(PARAMS[i].section, s) == 0) return 1;
    return strcmp(s, "scenario") == 0;
}

static int is_pass_section(const char *s)
{
    for (int i = 0; PASS_SECTIONS[i]; i++)
        if (strcmp(s, PASS_SECTIONS[i]) == 0) return 1;
    for (int i = 0; PASS_PREFIXES[i]; i++)
        if (strncmp(s, PASS_PREFIXES[i], strlen(PASS_PREFIXES[i])) == 0) return 1;
    return 0;
}

void sc_defaults(sc_params *P)
{
    memset(P, 0, sizeof *P);
    for (int i = 0; i < NPARAMS; i++) {
        char *f = (char *)P + PARAMS[i].off;
        switch (PARAMS[i].type) {
        case T_NUM: *(double *)f = PARAMS[i].dflt; break;
        case T_INT: *(int *)f = (int)PARAMS[i].dflt; break;
        case T_LONG: *(long *)f = (long)PARAMS[i].dflt; break;
        case T_SCHEME: *(int *)f = (int)PARAMS[i].dflt; break;
        }
    }
    P->gb.G_GPa = P->gb.E_GPa / (2 * (1 + P->gb.nu));
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    size_t n = strlen(s);
    while (n && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r')) s[--n] = 0;
    return s;
}

/* Parses one scalar into its field. */
static int set_value(const pdef *d, sc_params *P, const char *raw, char *why, size_t n)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", raw);
    char *v = trim(buf);
    char *f = (char *)P + d->off;
    if (!*v) {
        snprintf(why, n, "empty value");
        return -1;
    }
    if (d->type == T_SCHEME) {
        if ((v[0] == 'A' || v[0] == 'B' || v[0] == 'a' || v[0] == 'b') && v[1] == 0) {
            *(int *)f = v[0] & ~0x20;
            return 0;
        }
        snprintf(why, n, "expected A or B, got '%s'", v);
        return -1;
    }
    char *end;
    double x = strtod(v, &end);
    if (end == v || *trim(end) != 0) {
        snprintf(why, n, "expected a number%s, got '%s'", d->unit[0] ? " in " : "", v);
        if (d->unit[0]) snprintf(why, n, "expected a number in %s, got '%s'", d->unit, v);
        return -1;
    }
    if (!isfinite(x)) {
        snprintf(why, n, "value must be finite, got '%s'", v);
        return -1;
    }
    if ((d->type == T_INT || d->type == T_LONG) && x != floor(x)) {
        snprintf(why, n, "expected an integer, got '%s'", v);
        return -1;
    }
    int bad = 0;
    switch (d->range) {
    case R_POS: bad = !(x > 0); break;
    case R_NONNEG: bad = !(x >= 0); break;
    case R_RANGE: bad = !(x >= d->lo && x <= d->hi); break;
    default: break;
    }
    if (bad) {
        if (d->range == R_POS) snprintf(why, n, "must be > 0, got %s", v);
        else if (d->range == R_NONNEG) snprintf(why, n, "must be >= 0, got %s", v);
        else snprintf(why, n, "must be in [%g, %g], got %s", d->lo, d->hi, v);
        return -1;
    }
    if (d->type == T_NUM) *(double *)f = x;
    else if (d->type == T_INT) *(int *)f = (int)x;
    else *(long *)f = (long)x;
    return 0;
}

int sc_apply(sc_params *P, const char *sectkey, const char *value, sl_err *e)
{
    const char *dot = strrchr(sectkey, '.');
    if (!dot) return sl_seterr(e, SL_EXIT_INPUT, "%s: expected section.key", sectkey);
    char sec[128];
    snprintf(sec, sizeof sec, "%.*s", (int)(dot - sectkey), sectkey);
    const pdef *d = find_param(sec, dot + 1);
    if (!d) return sl_seterr(e, SL_EXIT_INPUT, "%s: unknown key", sectkey);
    char why[256];
    if (set_value(d, P, value, why, sizeof why) != 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: %s", sectkey, why);
    if (strcmp(sec, "gear") == 0) P->gb.G_GPa = P->gb.E_GPa / (2 * (1 + P->gb.nu));
    return 0;
}

/* ---- parsing ----------------------------------------------------------- */

typedef struct pstate {
    scenario *s;
    const char *file;
    const char *text, *pos, *end;
    int line;
    int toolong;
    int longsec;    /* line of a section name inih would cut (INI_MAX_SECTION) */
    int first_kv;   /* index of this file's first key */
    sl_err *e;
    int failed;
} pstate;

static char *reader(char *str, int num, void *stream)
{
    pstate *ps = stream;
    if (ps->pos >= ps->end) return NULL;
    const char *nl = memchr(ps->pos, '\n', (size_t)(ps->end - ps->pos));
    size_t len = nl ? (size_t)(nl - ps->pos) + 1 : (size_t)(ps->end - ps->pos);
    ps->line++;
    if (len + 1 > (size_t)num) {
        ps->toolong = ps->line;
        str[0] = '\n';
        str[1] = 0;
        ps->pos += len;
        return str;
    }
    memcpy(str, ps->pos, len);
    str[len] = 0;
    /* inih keeps 49 characters of a section name and drops the rest: two long
    ** case names would then collide (or one silently lose its tail) */
    {
        const char *b = str;
        while (*b == ' ' || *b == '\t') b++;
        const char *c = *b == '[' ? strchr(b, ']') : NULL;
        if (c && c - b - 1 > SC_MAX_SECTION && !ps->longsec) ps->longsec = ps->line;
    }
    if (memchr(str, 0, len)) {
        /* NUL bytes: treat as garbage */
        ps->toolong = -ps->line;
        str[0] = '\n';
        str[1] = 0;
    }
    ps->pos += len;
    return str;
}

static void add_kv(scenario *s, const char *sec, const char *key, const char *val, const char *file,
                   int line)
{
    s->kv = sl_reallocarray(s->kv, (size_t)s->nkv + 1, sizeof(sc_kv));
    sc_kv *k = &s->kv[s->nkv++];
    k->section = sl_strdup(sec);
    k->key = sl_strdup(key);
    k->value = sl_strdup(val);
    k->file = sl_strdup(file);
    k->line = line;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    pstate *ps = user;
    scenario *s = ps->s;
    if (ps->failed) return 0;
    if (strlen(section) > 100 || strlen(name) > 100) {
        sl_seterr(ps->e, SL_EXIT_INPUT, "%s:%d: section or key name too long", ps->file, ps->line);
        ps->failed = 1;
        return 0;
    }
    for (int i = ps->first_kv; i < s->nkv; i++)
        if (strcmp(s->kv[i].section, section) == 0 && strcmp(s->kv[i].key, name) == 0) {
            sl_seterr(ps->e, SL_EXIT_INPUT, "%s:%d: %s.%s: duplicate key (first at line %d)",
                      ps->file, ps->line, section, name, s->kv[i].line);
            ps->failed = 1;
            return 0;
        }
    add_kv(s, section, name, value, ps->file, ps->line);
    return 1;
}

static int parse_file(scenario *s, const char *path, int depth, sl_err *e);

/* Replaces earlier definitions (from a base file) of keys redefined later. */
static void drop_overridden(scenario *s, int from)
{
    int w = 0;
    for (int i = 0; i < s->nkv; i++) {
        int dead = 0;
        if (i < from)
            for (int j = from; j < s->nkv; j++)
                if (strcmp(s->kv[i].section, s->kv[j].section) == 0 &&
                    strcmp(s->kv[i].key, s->kv[j].key) == 0) {
                    dead = 1;
                    break;
                }
        if (dead) {
            free(s->kv[i].section);
            free(s->kv[i].key);
            free(s->kv[i].value);
            free(s->kv[i].file);
        } else {
            s->kv[w++] = s->kv[i];
        }
    }
    s->nkv = w;
}

static int parse_text(scenario *s, const char *path, char *text, size_t len, int depth,
                      int allow_base, sl_err *e);

static int parse_file(scenario *s, const char *path, int depth, sl_err *e)
{
    if (depth > 8) return sl_seterr(e, SL_EXIT_INPUT, "%s: base chain deeper than 8", path);
    size_t len;
    char *text = sl_read_file(path, 4u << 20, &len, e);
    if (!text) return -1;
    return parse_text(s, path, text, len, depth, 1, e);
}

/* Parses text (takes ownership) as the scenario file `path`. */
static int parse_text(scenario *s, const char *path, char *text, size_t len, int depth,
                      int allow_base, sl_err *e)
{
    if (len == 0) {
        free(text);
        return sl_seterr(e, SL_EXIT_INPUT, "%s:1: empty scenario file", path);
    }
    /* a leading `base = FILE` (outside any section) is resolved first */
    ini_use_stack = 0;
    ini_max_line = 4096;
    ini_initial_alloc = 4096;
    ini_allow_multiline = 0;
    ini_stop_on_first_error = 1;
    int start = s->nkv;
    /* old Mac line ends (CR only) are line ends: otherwise the whole file is
    ** one line and the scenario silently runs the defaults */
    for (size_t i = 0; i < len; i++)
        if (text[i] == '\r' && (i + 1 == len || text[i + 1] != '\n')) text[i] = '\n';
    pstate ps = {s, path, text, text, text + len, 0, 0, 0, s->nkv, e, 0};
    int rc = ini_parse_stream(reader, &ps, handler, &ps);
    if (ps.longsec) {
        free(text);
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: section name longer than %d characters "
                         "(case names: at most %d)", path, ps.longsec, SC_MAX_SECTION,
                         SC_MAX_SECTION - 5);
    }
    if (ps.failed) {
        free(text);
        return -1;
    }
    if (ps.toolong) {
        int ln = ps.toolong > 0 ? ps.toolong : -ps.toolong;
        free(text);
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s", path, ln,
                         ps.toolong > 0 ? "line longer than 4094 characters"
                                        : "binary data (NUL byte) in the scenario");
    }
    if (rc != 0) {
        free(text);
        return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: syntax error (expected [section] or key = "
                         "value)", path, rc > 0 ? rc : 0);
    }
    free(text);
    /* base = FILE in the preamble */
    for (int i = start; i < s->nkv; i++) {
        if (s->kv[i].section[0] == 0 && strcmp(s->kv[i].key, "base") == 0) {
            if (!allow_base)
                return sl_seterr(e, SL_EXIT_INPUT, "%s:%d: base: not allowed here", path,
                                 s->kv[i].line);
            char *dir = sl_dirname(path);
            char *bp = s->kv[i].value[0] == '/' ? sl_strdup(s->kv[i].value)
                                                 : sl_aprintf("%s/%s", dir, s->kv[i].value);
            free(dir);
            /* parse the base into a temporary scenario, then put it first */
            scenario tmp = {0};
            sl_err be = {0};
            int brc = parse_file(&tmp, bp, depth + 1, &be);
            free(bp);
            if (brc != 0) {
                sl_seterr(e, SL_EXIT_INPUT, "%s:%d: base: %s", path, s->kv[i].line, be.msg);
                for (int k = 0; k < tmp.nkv; k++) {
                    free(tmp.kv[k].section); free(tmp.kv[k].key);
                    free(tmp.kv[k].value); free(tmp.kv[k].file);
                }
                free(tmp.kv);
                return -1;
            }
            int nmine = s->nkv - start;
            sc_kv *merged = sl_calloc((size_t)(start + tmp.nkv + nmine) + 1, sizeof(sc_kv));
            memcpy(merged, s->kv, sizeof(sc_kv) * (size_t)start);
            memcpy(merged + start, tmp.kv, sizeof(sc_kv) * (size_t)tmp.nkv);
            memcpy(merged + start + tmp.nkv, s->kv + start, sizeof(sc_kv) * (size_t)nmine);
            free(s->kv);
            free(tmp.kv);
            s->kv = merged;
            s->nkv = start + tmp.nkv + nmine;
            drop_overridden(s, start + tmp.nkv);
            break;
        }
    }
    return 0;
}

/* ---- validation and expansion ----------------------------------------- */

static void hint(const char *section, const char *key, char *buf, size_t n)
{
    int best = 4;
    const pdef *bd = NULL;
    for (int i = 0; i < NPARAMS; i++) {
        int d = sl_edit_distance(key, PARAMS[i].key);
        if (strlen(key) >= 3 && strncmp(key, PARAMS[i].key, strlen(key)) == 0) d = 1; /* prefix */
        d += strcmp(section, PARAMS[i].section) ? 1 : 0;
        if (d < best) {
            best = d;
            bd = &PARAMS[i];
        }
    }
    if (bd) snprintf(buf, n, " (did you mean %s.%s?)", bd->section, bd->key);
    else buf[0] = 0;
}

static void section_hint(const char *section, char *buf, size_t n)
{
    static const char *all[] = {"gear", "inertia", "shaft", "damping", "clutch", "owc", "input",
                                "load", "shift", "scale", "sim", "scenario", "report",
                                "animation", "limits", "compare", "model", "study", "vary", "case.NAME",
                                "figure.NAME", "transmission", "gears", "drive", "vehicle",
                                "gearset.NAME", "shaft.NAME", "element.NAME", NULL};
    int best = 4;
    const char *b = NULL;
    for (int i = 0; all[i]; i++) {
        int d = sl_edit_distance(section, all[i]);
        if (d < best) {
            best = d;
            b = all[i];
        }
    }
    if (b) snprintf(buf, n, " (did you mean [%s]?)", b);
    else buf[0] = 0;
}

int sc_key_check(const char *sectkey, char *h, size_t n)
{
    const char *dot = strrchr(sectkey, '.');
    char sec[128];
    snprintf(sec, sizeof sec, "%.*s", dot ? (int)(dot - sectkey) : 0, sectkey);
    if (dot && find_param(sec, dot + 1)) {
        if (n) h[0] = 0;
        return 1;
    }
    hint(sec, dot ? dot + 1 : sectkey, h, n);
    return 0;
}

int sc_find_case(const scenario *s, const char *id)
{
    for (int i = 0; i < s->ncases; i++)
        if (strcmp(s->cases[i].id, id) == 0) return i;
    return -1;
}

int sc_main_case(const scenario *s)
{
    int i = sc_find_case(s, "baseline");
    return i < 0 ? 0 : i;
}

const char *sc_get(const scenario *s, const char *section, const char *key, const sc_kv **kv)
{
    for (int i = s->nkv - 1; i >= 0; i--)
        if (strcmp(s->kv[i].section, section) == 0 && strcmp(s->kv[i].key, key) == 0) {
            if (kv) *kv = &s->kv[i];
            return s->kv[i].value;
        }
    if (kv) *kv = NULL;
    return NULL;
}

void sc_where(const scenario *s, const char *section, const char *key, char *buf, size_t n)
{
    const sc_kv *kv;
    buf[0] = 0;
    if (sc_get(s, section, key, &kv) && kv) snprintf(buf, n, "%s:%d: ", kv->file, kv->line);
}

/* Splits a value on commas into trimmed items (in place); *items is a heap
** array of every item (the caller frees it, not the strings). */
static int split_list(char *v, char ***items)
{
    int n = 0;
    char *p = v;
    *items = NULL;
    for (;;) {
        char *c = strchr(p, ',');
        if (c) *c = 0;
        *items = sl_reallocarray(*items, (size_t)n + 1, sizeof **items);
        (*items)[n++] = trim(p);
        if (!c) break;
        p = c + 1;
    }
    return n;
}

/* The stand-in definition of a transmission key in a case section (its
** value is checked per case by tr_for_case, never set in sc_params). */
static const pdef TR_PDEF = {0};

typedef struct swept {
    const pdef *d;
    const sc_kv *kv;
    char *buf;
    char **items;
    int n;
} swept;

static int expand_group(scenario *s, const char *group, const char *case_sec, const sc_params *base,
                        sl_err *e)
{
    swept sw[16];
    int nsw = 0, rc = 0;
    sc_params P = *base;
    char why[300];
    /* collect this group's overrides */
    const char *ok[16], *ov[16];
    int nov = 0;
    for (int i = 0; i < s->nkv; i++) {
        const sc_kv *kv = &s->kv[i];
        int in_group = case_sec && strcmp(kv->section, case_sec) == 0;
        int in_base = !in_group && find_param(kv->section, kv->key) != NULL;
        if (!in_group && !in_base) continue;
        const pdef *d;
        char sec[128], key[128];
        if (in_group) {
            const char *dot = strrchr(kv->key, '.');
            if (!dot) {
                { rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: keys in a case section are "
                                 "section.key", kv->file, kv->line, kv->section, kv->key); goto out_rc; }
            }
            snprintf(sec, sizeof sec, "%.*s", (int)(dot - kv->key), kv->key);
            snprintf(key, sizeof key, "%s", dot + 1);
            d = find_param(sec, key);
            if (!d && s->trans) {
                /* a transmission key: checked here, applied by tr_for_case */
                char th[300];
                int r = tr_key_check(s->trans, kv->key, th, sizeof th);
                if (r < 0) {
                    rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s%s",
                                   kv->file, kv->line, kv->section, kv->key, th);
                    goto out_rc;
                }
                if (r == 0 && th[0]) {
                    rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: unknown key%s", kv->file,
                                   kv->line, kv->section, kv->key, th);
                    goto out_rc;
                }
                if (r == 1) d = &TR_PDEF;
            }
            if (!d) {
                char h[128];
                hint(sec, key, h, sizeof h);
                { rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: unknown key%s", kv->file,
                                 kv->line, kv->section, kv->key, h); goto out_rc; }
            }
        } else {
            d = find_param(kv->section, kv->key);
            /* a base key overridden by the case section is handled there */
            if (case_sec) {
                char full[256];
                snprintf(full, sizeof full, "%s.%s", kv->section, kv->key);
                const sc_kv *ck;
                if (sc_get(s, case_sec, full, &ck)) continue;
            }
        }
        /* remove an earlier sweep of the same key (base overridden) */
        for (int k = 0; k < nsw; k++)
            if (sw[k].d == d && d != &TR_PDEF) {
                free(sw[k].buf);
                free(sw[k].items);
                sw[k] = sw[--nsw];
                break;
            }
        if (strchr(kv->value, ',')) {
            if (nsw >= 16) { rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: more than 16 swept keys",
                                            kv->file, kv->line); goto out_rc; }
            swept *w = &sw[nsw++];
            w->d = d;
            w->kv = kv;
            w->buf = sl_strdup(kv->value);
            w->n = split_list(w->buf, &w->items);
            for (int k = 0; k < w->n; k++) {
                sc_params tmp = P;
                if (d != &TR_PDEF && set_value(d, &tmp, w->items[k], why, sizeof why) != 0) {
                    rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: %s", kv->file, kv->line,
                                       d->section, d->key, why);
                    goto out_rc;
                }
            }
        } else {
            if (d != &TR_PDEF && set_value(d, &P, kv->value, why, sizeof why) != 0) {
                rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: %s", kv->file, kv->line,
                                 d->section, d->key, why);
                goto out_rc;
            }
            if (in_group && nov >= SC_MAX_OVER) {
                rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: more than %d keys in one case "
                               "section", kv->file, kv->line, kv->section, kv->key, SC_MAX_OVER);
                goto out_rc;
            }
            if (in_group) {
                ok[nov] = kv->key;
                ov[nov] = kv->value;
                nov++;
            }
        }
    }
    P.gb.G_GPa = P.gb.E_GPa / (2 * (1 + P.gb.nu));
    double total = 1; /* exact up to 2^53, and it cannot overflow */
    for (int k = 0; k < nsw; k++) total *= sw[k].n;
    if (nov + nsw > SC_MAX_OVER) {
        const sc_kv *kv = nsw ? sw[nsw - 1].kv : NULL;
        rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: [case.%s]: more than %d keys in one case "
                       "section", kv ? kv->file : s->path, kv ? kv->line : 1, group,
                       SC_MAX_OVER);
        goto out_rc;
    }
    int cap = P.sim.max_cases;
    if (total + s->ncases > cap) {
        const sc_kv *kv = nsw ? sw[0].kv : NULL;
        const sc_kv *ck = NULL;
        if (!kv) sc_get(s, "sim", "max_cases", &ck);
        char what[300];
        if (kv) snprintf(what, sizeof what, "%s.%s", kv->section, kv->key);
        else snprintf(what, sizeof what, "[case.%s]", group);
        rc = sl_seterr(e, SL_EXIT_INPUT,
                           "%s:%d: %s: the scenario expands to %.0f cases, above sim.max_cases = "
                           "%d (raise sim.max_cases)",
                           kv ? kv->file : (ck ? ck->file : s->path), kv ? kv->line : (ck ? ck->line : 1),
                           what, total + s->ncases, cap);
        goto out_rc;
    }
    int idx[16] = {0};
    for (long c = 0; c < total; c++) {
        s->cases = sl_reallocarray(s->cases, (size_t)s->ncases + 1, sizeof(sc_case));
        sc_case *cs = &s->cases[s->ncases++];
        memset(cs, 0, sizeof *cs);
        cs->P = P;
        snprintf(cs->group, sizeof cs->group, "%s", group);
        size_t len = (size_t)snprintf(cs->id, sizeof cs->id, "%s", group);
        for (int k = 0; k < nov; k++) {
            cs->over_key[cs->nover] = sl_strdup(ok[k]);
            cs->over_val[cs->nover] = sl_strdup(ov[k]);
            cs->nover++;
        }
        for (int k = 0; k < nsw; k++) {
            if (sw[k].d != &TR_PDEF)
                set_value(sw[k].d, &cs->P, sw[k].items[idx[k]], why, sizeof why);
            if (len < sizeof cs->id)
                len += (size_t)snprintf(cs->id + len, sizeof cs->id - len, "_%s",
                                        sw[k].items[idx[k]]);
            if (len >= sizeof cs->id || len > SC_MAX_CASE_ID) {
                /* never cut a name: two cut names would collide */
                rc = sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: case name '%s_...' would be "
                               "longer than %d characters; shorten the case name or the values",
                               sw[k].kv->file, sw[k].kv->line, sw[k].kv->section, sw[k].kv->key,
                               group, SC_MAX_CASE_ID);
                s->ncases--;
                for (int q = 0; q < cs->nover; q++) {
                    free(cs->over_key[q]);
                    free(cs->over_val[q]);
                }
                goto out_rc;
            }
            cs->over_key[cs->nover] = sw[k].d == &TR_PDEF
                                          ? sl_strdup(sw[k].kv->key)
                                          : sl_aprintf("%s.%s", sw[k].d->section, sw[k].d->key);
            cs->over_val[cs->nover] = sl_strdup(sw[k].items[idx[k]]);
            cs->nover++;
        }
        cs->P.gb.G_GPa = cs->P.gb.E_GPa / (2 * (1 + cs->P.gb.nu));
        for (int k = 0; k < nsw; k++) {
            if (++idx[k] < sw[k].n) break;
            idx[k] = 0;
        }
    }
out_rc:
    for (int q = 0; q < nsw; q++) {
        free(sw[q].buf);
        free(sw[q].items);
    }
    return rc;
}

/* "file:line: " of the first key of case c's section (of its first swept key
** when it has one), or "file:1: " for the implicit baseline. */
static void case_where(const scenario *s, const sc_case *c, char *buf, size_t n)
{
    char sec[128];
    snprintf(sec, sizeof sec, "case.%s", c->group);
    for (int i = 0; i < s->nkv; i++)
        if (strcmp(s->kv[i].section, sec) == 0) {
            snprintf(buf, n, "%s:%d: ", s->kv[i].file, s->kv[i].line);
            return;
        }
    snprintf(buf, n, "%s:1: ", s->path);
}

/* Cross-key checks of one case; messages point at the key's line. */
static int check_case(const scenario *s, const sc_case *c, sl_err *e)
{
    const sc_params *P = &c->P;
    char w[256];
    if (s->trans) {
        /* a transmission: its drive replaces the study's shift keys; the
        ** case's transmission keys are parsed (and checked) here */
        int own = 0;
        struct tr_desc *t = tr_for_case(s, c, &own, e);
        if (!t) return -1;
        double last = 0;
        for (int k = 0; k < t->nshifts; k++)
            last = t->shift[k].start + 1.2 * t->shift[k].duration;
        if (own) tr_free(&t);
        if (last >= P->sim.end) {
            sc_where(s, "drive", "shifts", w, sizeof w);
            return sl_seterr(e, SL_EXIT_INPUT, "%sdrive.shifts: case %s: the last shift (with its "
                             "20 %% settling margin) ends at %.3g s, not before sim.end = %.3g s",
                             w, c->id, last, P->sim.end);
        }
    }
    const char *nlv = sc_get(s, "model", "netlist", NULL);
    if (nlv || s->trans) {
        /* a netlist model or a transmission: only the simulation settings apply */
        size_t nl = nlv ? strlen(nlv) : 0;
        if (nlv && (nl < 4 || strcmp(nlv + nl - 3, ".bg") != 0)) {
            sc_where(s, "model", "netlist", w, sizeof w);
            return sl_seterr(e, SL_EXIT_INPUT, "%smodel.netlist: a netlist is a .bg file "
                             "(scenarios/models/README.md)", w);
        }
        double nsamp = P->sim.end / P->sim.output_dt + 1;
        if (nsamp > (double)P->sim.max_samples) {
            sc_where(s, "sim", "output_dt", w, sizeof w);
            return sl_seterr(e, SL_EXIT_INPUT, "%ssim.output_dt: case %s: %.0f samples exceed "
                             "sim.max_samples = %ld", w, c->id, nsamp, P->sim.max_samples);
        }
        return 0;
    }
    if (P->gb.t_shift + P->gb.d_shift * (1 + P->gb.hold_margin) >= P->sim.end) {
        sc_where(s, "shift", "start", w, sizeof w);
        return sl_seterr(e, SL_EXIT_INPUT,
                         "%sshift.start: case %s: the shift (%.3g s + %.3g s) does not end "
                         "before sim.end = %.3g s",
                         w, c->id, P->gb.t_shift, P->gb.d_shift, P->sim.end);
    }
    if (P->gb.t_launch >= P->gb.t_shift) {
        sc_where(s, "input", "launch_s", w, sizeof w);
        return sl_seterr(e, SL_EXIT_INPUT, "%sinput.launch_s: case %s: launch (%.3g s) must end "
                         "before shift.start (%.3g s)", w, c->id, P->gb.t_launch, P->gb.t_shift);
    }
    if (P->gb.scheme == 'B' && P->gb.t_shift - P->gb.b_pre <= P->gb.t_launch) {
        sc_where(s, "input", "b_pre_s", w, sizeof w);
        return sl_seterr(e, SL_EXIT_INPUT, "%sinput.b_pre_s: case %s: the torque reduction would "
                         "start during the launch", w, c->id);
    }
    double nsamp = P->sim.end / P->sim.output_dt + 1;
    if (nsamp > (double)P->sim.max_samples) {
        sc_where(s, "sim", "output_dt", w, sizeof w);
        return sl_seterr(e, SL_EXIT_INPUT, "%ssim.output_dt: case %s: %.0f samples exceed "
                         "sim.max_samples = %ld (raise sim.max_samples)", w, c->id, nsamp,
                         P->sim.max_samples);
    }
    if (nsamp * GB_NCOLS > (double)SL_TABLE_MAX_CELLS) {
        sc_where(s, "sim", "output_dt", w, sizeof w);
        return sl_seterr(e, SL_EXIT_INPUT, "%ssim.output_dt: case %s: %.0f samples of %d columns "
                         "exceed the %u values per trajectory that compare, plot and animate "
                         "read", w, c->id, nsamp, (int)GB_NCOLS, SL_TABLE_MAX_CELLS);
    }
    gb_derived D;
    sl_err ge = {0};
    if (gb_derive(&P->gb, &D, &ge) != 0) {
        /* message starts with "section.key: " */
        char sec[64] = "", key[64] = "";
        const char *colon = strchr(ge.msg, ':'), *dot = strchr(ge.msg, '.');
        if (colon && dot && dot < colon && dot - ge.msg < 60 && colon - dot < 60) {
            snprintf(sec, sizeof sec, "%.*s", (int)(dot - ge.msg), ge.msg);
            snprintf(key, sizeof key, "%.*s", (int)(colon - dot - 1), dot + 1);
        }
        sc_where(s, sec, key, w, sizeof w);
        if (!w[0]) snprintf(w, sizeof w, "%s:0: ", s->path);
        return sl_seterr(e, SL_EXIT_INPUT, "%scase %s: %s", w, c->id, ge.msg);
    }
    return 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static scenario *finish(scenario *s, const char *path, const char *const *sets, int nsets,
                        sl_err *e);

scenario *sc_load(const char *path, const char *const *sets, int nsets, sl_err *e)
{
    scenario *s = sl_calloc(1, sizeof *s);
    s->path = sl_strdup(path);
    if (parse_file(s, path, 0, e) != 0) {
        sc_free(&s);
        return NULL;
    }
    return finish(s, path, sets, nsets, e);
}

scenario *sc_load_mem(const char *name, const char *text, size_t len, sl_err *e)
{
    scenario *s = sl_calloc(1, sizeof *s);
    s->path = sl_strdup(name);
    char *copy = sl_malloc(len + 1);
    memcpy(copy, text, len);
    copy[len] = 0;
    if (parse_text(s, name, copy, len, 0, 0, e) != 0) {
        sc_free(&s);
        return NULL;
    }
    return finish(s, name, NULL, 0, e);
}

static scenario *finish(scenario *s, const char *path, const char *const *sets, int nsets,
                        sl_err *e)
{
    /* --set overrides */
    for (int i = 0; i < nsets; i++) {
        const char *eq = strchr(sets[i], '=');
        if (!eq) {
            sl_seterr(e, SL_EXIT_INPUT, "--set %s: expected section.key=value", sets[i]);
            goto fail;
        }
        char sk[256];
        snprintf(sk, sizeof sk, "%.*s", (int)(eq - sets[i]), sets[i]);
        char *k = trim(sk);
        char *dot = strrchr(k, '.');
        if (!dot || dot == k) {
            sl_seterr(e, SL_EXIT_INPUT, "--set %s: expected section.key=value", sets[i]);
            goto fail;
        }
        *dot = 0;
        int from = s->nkv;
        char vbuf[1024];
        snprintf(vbuf, sizeof vbuf, "%s", eq + 1);
        add_kv(s, k, dot + 1, trim(vbuf), "--set", 0);
        drop_overridden(s, from);
    }
    /* validate sections and keys */
    for (int i = 0; i < s->nkv; i++) {
        const sc_kv *kv = &s->kv[i];
        const char *sec = kv->section;
        if (sec[0] == 0) {
            if (strcmp(kv->key, "base") == 0) continue;
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s: key outside any section (only 'base' may be)",
                      kv->file, kv->line, kv->key);
            goto fail;
        }
        if (strncmp(sec, "case.", 5) == 0) {
            if (!sl_safe_name(sec + 5)) {
                sl_seterr(e, SL_EXIT_INPUT, "%s:%d: [%s]: case names use letters, digits, _ - . "
                          "only", kv->file, kv->line, sec);
                goto fail;
            }
            continue;
        }
        if (is_pass_section(sec)) {
            if (check_pass_key(kv, e) != 0) goto fail;
            if (strncmp(sec, "figure.", 7) == 0 && !sl_safe_name(sec + 7)) {
                sl_seterr(e, SL_EXIT_INPUT, "%s:%d: [%s]: figure names use letters, digits, _ - "
                          ". only", kv->file, kv->line, sec);
                goto fail;
            }
            continue;
        }
        if (strcmp(sec, "scenario") == 0) {
            if (strcmp(kv->key, "name") && strcmp(kv->key, "description")) {
                sl_seterr(e, SL_EXIT_INPUT, "%s:%d: scenario.%s: unknown key (scenario has name, "
                          "description)", kv->file, kv->line, kv->key);
                goto fail;
            }
            continue;
        }
        if (!is_known_section(sec)) {
            char h[128];
            section_hint(sec, h, sizeof h);
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: [%s]: unknown section%s", kv->file, kv->line, sec,
                      h);
            goto fail;
        }
        if (strcmp(sec, "sim") == 0 && strcmp(kv->key, "formats") == 0) {
            if (sc_parse_formats(kv->value, NULL) < 0) {
                sl_seterr(e, SL_EXIT_INPUT, "%s:%d: sim.formats: expected a list of csv, mat; "
                          "got '%s'", kv->file, kv->line, kv->value);
                goto fail;
            }
            continue;
        }
        if (!find_param(sec, kv->key)) {
            char h[128];
            hint(sec, kv->key, h, sizeof h);
            sl_seterr(e, SL_EXIT_INPUT, "%s:%d: %s.%s: unknown key%s", kv->file, kv->line, sec,
                      kv->key, h);
            goto fail;
        }
    }
    const char *nm = sc_get(s, "scenario", "name", NULL);
    if (!nm) {
        const char *b = strrchr(path, '/');
        b = b ? b + 1 : path;
        snprintf(s->name, sizeof s->name, "%.*s", (int)strcspn(b, "."), b);
    } else {
        snprintf(s->name, sizeof s->name, "%s", nm);
    }
    /* hash of the resolved key/value text: sorted lines, so the same
    ** resolved parameters give the same hash whatever the file layout */
    {
        char **lines = sl_calloc((size_t)s->nkv + 1, sizeof(char *));
        int nl = 0;
        for (int i = 0; i < s->nkv; i++) {
            if (s->kv[i].section[0] == 0) continue; /* base = ... */
            lines[nl++] = sl_aprintf("[%s] %s = %s\n", s->kv[i].section, s->kv[i].key,
                                     s->kv[i].value);
        }
        qsort(lines, (size_t)nl, sizeof(char *), cmp_str);
        sl_buf hb = {0};
        for (int i = 0; i < nl; i++) {
            sl_buf_puts(&hb, lines[i]);
            free(lines[i]);
        }
        free(lines);
        sl_sha256_hex(hb.data ? hb.data : "", hb.len, s->hash);
        sl_buf_free(&hb);
    }
    /* a transmission description (trans.c) */
    if (tr_present(s)) {
        s->trans = tr_parse(s, e);
        if (!s->trans) goto fail;
    }
    /* base parameters (single values only; sweeps are expanded per group) */
    sc_params base;
    sc_defaults(&base);
    int ngroups = 0;
    for (int i = 0; i < s->nkv; i++) {
        const char *sec = s->kv[i].section;
        if (strncmp(sec, "case.", 5) != 0) continue;
        int seen = 0;
        for (int j = 0; j < i; j++)
            if (strcmp(s->kv[j].section, sec) == 0) seen = 1;
        if (seen) continue;
        ngroups++;
        if (expand_group(s, sec + 5, sec, &base, e) != 0) goto fail;
    }
    if (ngroups == 0 && expand_group(s, "baseline", NULL, &base, e) != 0) goto fail;
    for (int i = 0; i < s->ncases; i++) {
        if (!sl_safe_name(s->cases[i].id)) {
            char wi[320] = "";
            case_where(s, &s->cases[i], wi, sizeof wi);
            sl_seterr(e, SL_EXIT_INPUT, "%s[case.%s]: case id '%s' is not a safe file name "
                      "(letters, digits, _ - . and at most 64 characters)", wi,
                      s->cases[i].group, s->cases[i].id);
            goto fail;
        }
        for (int j = 0; j < i; j++)
            if (strcmp(s->cases[i].id, s->cases[j].id) == 0) {
                char wi[320] = "", wj[320] = "";
                case_where(s, &s->cases[i], wi, sizeof wi);
                case_where(s, &s->cases[j], wj, sizeof wj);
                sl_seterr(e, SL_EXIT_INPUT, "%s[case.%s]: two cases are both named '%s' (the "
                          "other from %s[case.%s])", wi[0] ? wi : "", s->cases[i].group,
                          s->cases[i].id, wj, s->cases[j].group);
                goto fail;
            }
        if (check_case(s, &s->cases[i], e) != 0) goto fail;
    }
    return s;
fail:
    if (e && strncmp(e->msg, "--set:0: ", 9) == 0) {
        /* keys from the command line have no line: "--set key: message" */
        memmove(e->msg + 6, e->msg + 9, strlen(e->msg + 9) + 1);
        e->msg[5] = ' ';
    }
    sc_free(&s);
    return NULL;
}

int sc_parse_formats(const char *list, const char **bad)
{
    int mask = 0;
    const char *p = list ? list : "";
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == ',') p++;
        size_t n = strcspn(p, ", \t");
        if (n == 0) break;
        if (n == 3 && strncmp(p, "csv", 3) == 0) mask |= SC_FMT_CSV;
        else if (n == 3 && strncmp(p, "mat", 3) == 0) mask |= SC_FMT_MAT;
        else {
            if (bad) *bad = p;
            return -1;
        }
        p += n;
    }
    return mask | SC_FMT_CSV; /* trajectory.csv is always written: plot, compare read it */
}

int sc_formats(const scenario *s)
{
    const char *v = sc_get(s, "sim", "formats", NULL);
    int m = sc_parse_formats(v, NULL);
    return m < 0 ? SC_FMT_CSV : m;
}

void sc_free(scenario **sp)
{
    if (!sp || !*sp) return;
    scenario *s = *sp;
    for (int i = 0; i < s->nkv; i++) {
        free(s->kv[i].section);
        free(s->kv[i].key);
        free(s->kv[i].value);
        free(s->kv[i].file);
    }
    free(s->kv);
    for (int i = 0; i < s->ncases; i++)
        for (int k = 0; k < s->cases[i].nover; k++) {
            free(s->cases[i].over_key[k]);
            free(s->cases[i].over_val[k]);
        }
    free(s->cases);
    free(s->path);
    tr_free(&s->trans);
    free(s);
    *sp = NULL;
}

static void fmt_param(const pdef *d, const sc_params *P, char *buf, size_t n)
{
    const char *f = (const char *)P + d->off;
    switch (d->type) {
    case T_NUM: snprintf(buf, n, "%.10g", *(const double *)f); break;
    case T_INT: snprintf(buf, n, "%d", *(const int *)f); break;
    case T_LONG: snprintf(buf, n, "%ld", *(const long *)f); break;
    case T_SCHEME: snprintf(buf, n, "%c", (char)*(const int *)f); break;
    }
}

void sc_case_ini(const sc_case *c, sl_buf *out)
{
    sl_buf_printf(out, "; resolved parameters of case %s\n", c->id);
    const char *sec = "";
    for (int i = 0; i < NPARAMS; i++) {
        const pdef *d = &PARAMS[i];
        if (strcmp(sec, d->section) != 0) {
            sl_buf_printf(out, "\n[%s]\n", d->section);
            sec = d->section;
        }
        char v[64];
        fmt_param(d, &c->P, v, sizeof v);
        sl_buf_printf(out, "%s = %s%s%s\n", d->key, v, d->unit[0] ? "    ; " : "", d->unit);
    }
}

void sc_doc(sl_buf *out)
{
    sc_params P;
    sc_defaults(&P);
    for (int i = 0; i < NPARAMS; i++) {
        const pdef *d = &PARAMS[i];
        char v[64];
        fmt_param(d, &P, v, sizeof v);
        sl_buf_printf(out, "%-8s %-28s %-12s %-14s %s\n", d->section, d->key, v,
                      d->unit[0] ? d->unit : "-", d->doc);
    }
    sl_buf_printf(out, "%-8s %-28s %-12s %-14s %s\n", "sim", "formats", "csv", "-",
                  "output formats, a list of csv, mat (csv always; mat adds trajectory.mat)");
    tr_doc(out);
}

void sc_resolved_ini(const scenario *s, sl_buf *out)
{
    sl_buf_printf(out, "; resolved scenario %s (from %s), hash %s\n", s->name, s->path, s->hash);
    /* group by section in first-appearance order */
    for (int i = 0; i < s->nkv; i++) {
        int first = 1;
        for (int j = 0; j < i; j++)
            if (strcmp(s->kv[j].section, s->kv[i].section) == 0) first = 0;
        if (!first || strcmp(s->kv[i].key, "base") == 0) continue;
        sl_buf_printf(out, "\n[%s]\n", s->kv[i].section);
        for (int j = i; j < s->nkv; j++)
            if (strcmp(s->kv[j].section, s->kv[i].section) == 0)
                sl_buf_printf(out, "%s = %s\n", s->kv[j].key, s->kv[j].value);
    }
}
