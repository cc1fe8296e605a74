/*
** trans.h -- any planetary automatic transmission, described at the gearset
** level in a scenario: gearsets (simple, double-pinion, Ravigneaux) with
** their tooth data, shafts (rigid connections of members), shift elements
** (clutch, brake, one-way clutch), the gear table, a drive (launch gear and
** a sequence of shifts) and an optional vehicle. See
** scenarios/transmissions/README.md for the INI layout and every key.
**
** tr_parse() reads and validates the description (names, geometry per
** ISO 6336 with the assembly, coaxiality, clearance and interference checks,
** shift sequence); tr_kinematics() solves the speed constraints of every
** gear (Willis equations, shafts, engaged elements) for the ratio, the
** open-element slips and the planet spins per unit input speed. Both fail
** with exit code 2 and "file:line: section.key: message".
**
** Members are named GEARSET.sun|ring|carrier (Ravigneaux: sun_small,
** sun_large, ring, carrier); speeds are signed, positive in the input's
** direction; planet spins are relative to the carrier.
*/
#ifndef SL_TRANS_H
#define SL_TRANS_H

#include "gearbox.h"
#include "util.h"

#define TR_NAME 32
#define TR_MAX_SETS 8
#define TR_MAX_SHAFTS 32
#define TR_MAX_ELEMS 16
#define TR_MAX_GEARS 16
#define TR_MAX_SHIFTS 32
#define TR_MAX_MEMBERS (4 * TR_MAX_SETS)

enum { TR_SIMPLE, TR_DOUBLE_PINION, TR_RAVIGNEAUX };
enum { TR_CLUTCH, TR_BRAKE, TR_OWC };
/* Gear wheels of a set (index into z[], x[]): sun (Ravigneaux: small sun),
** ring, first planet (simple: the planet; double-pinion: inner; Ravigneaux:
** short pinion), second planet (outer / long pinion), large sun. */
enum { TR_G_SUN, TR_G_RING, TR_G_P1, TR_G_P2, TR_G_SUNL, TR_NG };

typedef struct tr_where {
    char file[256];
    int line;
} tr_where;

typedef struct tr_gearset {
    char name[TR_NAME];
    int type;
    int z[TR_NG];             /* teeth; 0 where the type has no such wheel */
    double x[TR_NG];          /* profile shift coefficients */
    int planets;
    double module_mm, alpha_deg, face_mm;
    double J_given[TR_NG + 1];/* wheel inertias (one planet) and [TR_NG] the carrier; 0 = geometry */
    tr_where at;
    /* derived */
    int nmem;                 /* 3, Ravigneaux 4 */
    int member[4];            /* global member ids */
    int nmesh;
    int mesh_a[4], mesh_b[4]; /* wheels of each mesh (b = ring for the internal mesh) */
    iso_mesh mesh[4];
    double rb[TR_NG];         /* base radii, m */
    double orbit[2];          /* planet axis radii of P1, P2, m */
    double J[TR_NG + 1];      /* inertias used (planets: one planet), kg*m^2 */
    double mass_p[2];         /* one planet's mass, kg */
    double m_given[2];        /* m_planet, m_planet2 keys (0 = geometry) */
    double c_planet;          /* drag of the N planets relative to the carrier, N*m*s/rad */
    /* given model values (0 = derived): per mesh the lumped (N planets) stiffness N/m and
    ** damping N*s/m, the N planets' total inertia per planet kind; the damping ratio of
    ** the derived mesh damping */
    double k_mesh[4], c_mesh[4], J_lumped[2], mesh_zeta;
} tr_gearset;

typedef struct tr_shaft {
    char name[TR_NAME];
    int nmem;
    int mem[TR_MAX_MEMBERS];
    double J_extra;           /* drum/hub inertia added to the shaft, kg*m^2 */
    int grounded;             /* [shaft.housing]: members fixed to the case */
    double drag;              /* bearing/churning drag, N*m*s/rad */
    double J_total;           /* the shaft's whole inertia, given (0 = members + J_extra) */
    tr_where at;
} tr_shaft;

typedef struct tr_element {
    char name[TR_NAME];
    int type;
    int a, b;                 /* shafts; b = -1 for the housing */
    double capacity, kf, peak, fill_s, tau_s, ko, co;
    double mu_factor;         /* friction_factor: actual / design friction coefficient */
    int has_schedule;         /* capacity_schedule (tr_desc.schedule[k]) replaces the scheduler */
    tr_where at;
} tr_element;

typedef struct tr_gear {
    char name[8];             /* "R", "1".."n" */
    int neng;
    int eng[TR_MAX_ELEMS];
    tr_where at;
    /* kinematics (per unit input speed) */
    double ratio;             /* input speed / output speed */
    double shaft_w[TR_MAX_SHAFTS];
    double slip[TR_MAX_ELEMS];/* w_a - w_b of every element (0 for engaged ones) */
    double spin[TR_MAX_SETS][2]; /* planet spins relative to the carrier */
} tr_gear;

/* Phase order of a shift (tr_shift.order). Power-on upshifts and power-off
** downshifts hand the torque over first (TR_TORQUE_FIRST); power-on
** downshifts (kickdown) and power-off upshifts let the offgoing element slip
** first so the input speed changes, then hand the torque over at the new
** synchronous speed (TR_INERTIA_FIRST). */
enum { TR_ORDER_AUTO = 0, TR_TORQUE_FIRST = 1, TR_INERTIA_FIRST = 2 };

typedef struct tr_shift {
    int from, to;             /* gear indices */
    double start, duration;
    int off, on;              /* offgoing and oncoming elements */
    int upshift;              /* |ratio| falls */
    int power_on;             /* engine torque >= 0 at the start */
    int order;                /* TR_TORQUE_FIRST or TR_INERTIA_FIRST (resolved) */
    int order_given;          /* the item named its order (:torque_first / :inertia_first) */
    tr_where at;
} tr_shift;

typedef struct tr_vehicle {
    int present;
    double mass, wheel_r, final_drive, crr, cd_a, rho_air, grade_pct, k_half, c_half, J_wheels;
} tr_vehicle;

typedef struct tr_drive {
    int launch;               /* gear index */
    double torque, launch_s, J_engine, c_engine, torque_reduction;
    double J_output, load_torque, load_c1, load_c2, k_output, c_output;
    double torque_fraction;   /* torque phase as a fraction of each shift */
    double torque_blip;       /* N*m added in the inertia phase of power-off downshifts */
    int has_profile;          /* torque_profile (tr_desc.profile) replaces torque and launch_s */
    int speed_input;          /* input = speed: a speed source through an input shaft */
    int motor_input;          /* input = motor: a PI speed-controlled motor through an input shaft */
    double w_in, k_in, c_in, c_load_drag;
    double motor_kp, motor_ki, motor_tmax, J_motor;
} tr_drive;

/* Sized for the largest transmission, and mostly unused by a small one: the
** scalars come first, then the arrays by item size (the used first items of
** the small ones share pages), the signal tables (4 KiB each) last, so a
** model build touches few pages of it (a first touch is a page fault). */
typedef struct tr_desc {
    char name[128];
    int input, output;        /* shafts */
    int nsets, nshafts, nelems, ngears, nshifts, nmembers;
    tr_drive drive;
    tr_vehicle veh;
    double slip_limit;        /* [limits] open_slip_rad_s per unit input (warning), 0 = none */
    double spin_limit;        /* [limits] planet_spin per unit input (warning), 0 = none */
    double s_damp, s_stiff, s_inertia;  /* scale_damping/_stiffness/_inertia (0 reads as 1) */
    int mem_set[TR_MAX_MEMBERS], mem_local[TR_MAX_MEMBERS], mem_shaft[TR_MAX_MEMBERS];
    char mem_name[TR_MAX_MEMBERS][TR_NAME + 12];
    tr_gearset set[TR_MAX_SETS];
    tr_element elem[TR_MAX_ELEMS];
    tr_shift shift[TR_MAX_SHIFTS];
    tr_shaft shaft[TR_MAX_SHAFTS];
    tr_gear gear[TR_MAX_GEARS];
    sl_sig profile;           /* drive.torque_profile: engine torque over time (has_profile) */
    sl_sig motor_ff;          /* drive.motor_feedforward (input = motor): feed-forward torque */
    sl_sig schedule[TR_MAX_ELEMS]; /* elem[k].capacity_schedule (when has_schedule) */
} tr_desc;

struct scenario;

/* Does the scenario describe a transmission (has a [transmission] section)? */
int tr_present(const struct scenario *s);

/* Parses and validates the description of s, including the kinematics of
** every gear and the derived shift elements of every shift. Returns a heap
** object (free with tr_free) or NULL with e (SL_EXIT_INPUT, message
** "file:line: section.key: message"). */
tr_desc *tr_parse(const struct scenario *s, sl_err *e);
void tr_free(tr_desc **t);

/* Solves the speed constraints of gear g (per unit input speed) into
** t->gear[g]. Returns 0 or -1 with e naming the gear and its elements when
** the gear is not fully determined, over-determined or locks the
** transmission. */
int tr_kinematics(tr_desc *t, int g, sl_err *e);

/* LAPACKE_dgesvd (jobu 'N', jobvt 'A', row-major m x n), loaded on first
** use; returns its info, or -1000 when LAPACKE cannot be loaded. */
int tr_dgesvd(int m, int n, double *a, double *s, double *vt, double *superb);

/* The member names of a gearset type, local index i (NULL past the end). */
const char *tr_member_name(int type, int i);
const char *tr_type_name(int type);
const char *tr_elem_type_name(int type);
/* "torque_first" / "inertia_first"; the shift's class "power-on upshift" etc. */
const char *tr_order_name(int order);
void tr_shift_class(const tr_shift *S, char *buf, size_t n);
/* Local member index of a wheel's carrier etc.: TR_G_* of local member i. */

/* ---- cases and studies (trans_case.c) -------------------------------------
** A [case.*] section, a --set of a case key or a study's [vary] may change
** the numbers of a transmission: a key of an existing [gearset.NAME],
** [element.NAME] or [shaft.NAME], of [drive] or of [vehicle] (when present),
** and shift.N.start_s / shift.N.duration_s for shift N (1-based) of
** drive.shifts. Keys that change the structure (type, members, between,
** capacity_schedule, the gear table, drive.shifts, launch_gear, input,
** torque_profile, [transmission]) cannot be varied. */

/* 1: sectkey is such a key of t; 0: not a transmission key (h gets a
** " (did you mean X?)" hint or ""); -1: a transmission key that cannot be
** varied (h gets ": reason"). */
int tr_key_check(const tr_desc *t, const char *sectkey, char *h, size_t n);

/* The description of s with n overrides keys[i] = vals[i] applied, parsed and
** checked as tr_parse does; where[i] (or NULL) gives the file:line of each
** override for messages. NULL with e. Free with tr_free. */
tr_desc *tr_parse_over(const struct scenario *s, int n, const char *const *keys,
                       const char *const *vals, const char *const *wfile, const int *wline,
                       sl_err *e);

struct sc_case;
/* The description of case c: s->trans when none of c's overrides is a
** transmission key (*own = 0), else a new one (*own = 1; free with
** tr_free). NULL with e (file:line of the case key). */
tr_desc *tr_for_case(const struct scenario *s, const struct sc_case *c, int *own, sl_err *e);

/* `shiftlab check SCENARIO --json`: one JSON object (see issue 14 item 3). */
void tr_json(const tr_desc *t, sl_buf *out);
/* The design-review text: ratio table, steps, spread, open-element slip and
** planet spin tables, geometry; warnings beyond [limits] are marked. */
void tr_report_text(const tr_desc *t, sl_buf *out);
/* Every transmission key with its meaning (for `shiftlab check --keys`). */
void tr_doc(sl_buf *out);

#endif
