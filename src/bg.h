/*
** bg.h -- a generic 1-D bond-graph engine.
**
** A graph holds elements (I, C, R, Se, Sf, TF, GY) and junctions (0, 1)
** connected by bonds with a power direction (from -> to). bg_compile() assigns
** causality with the sequential causality assignment procedure (sources, then
** storage in integral causality, then R), eliminates inertias forced into
** derivative causality by rigid couplings (folding them into a constant mass
** matrix of the coupled integral inertias), orders the constitutive and
** junction equations into a flat evaluation program, and reports algebraic
** loops or causal conflicts naming the element and the junction.
**
** The compiled program evaluates the state derivatives without allocation or
** string lookups: states are the generalised momenta of the integral-causality
** I elements, the displacements of the C elements, then the extra states of the
** nonlinear laws, in that order.
**
** Sign conventions: a bond's effort e and flow f are positive in the bond's
** power direction. Into an element at the `to` end of its bond flows power e*f.
** Element values: I = inertia, C = stiffness k (e = k*q; "C" in the textbook
** sense is 1/k), R = resistance r (e = r*f), TF modulus m with e_in = m*e_out
** and f_out = m*f_in (port "in" is the bond pointing at the TF), GY modulus r
** with e_in = r*f_out and e_out = r*f_in.
** Sources give the value of their bond's variable, whatever its direction.
**
** Ownership: the graph owns its names and copies; laws and signals passed in
** are borrowed and must outlive the graph.
*/
#ifndef SL_BG_H
#define SL_BG_H

#include "util.h"

enum bg_kind { BG_I, BG_C, BG_R, BG_SE, BG_SF, BG_TF, BG_GY, BG_J0, BG_J1, BG_NKINDS };

/* Time/state-dependent value: a source's value or a TF modulus. x is the full
** state vector (may be NULL during compilation probes: return a finite value). */
typedef struct bg_signal {
    double (*fn)(void *ctx, double t, const double *x);
    void *ctx;
} bg_signal;

typedef struct bg_law bg_law;

/* A nonlinear constitutive law attached to an R element (input: flow into the
** element, output: effort) or to a C element (input: displacement q). A law may
** have continuous states (integrated with the graph's states), root functions
** (zero crossings that the simulator locates) and a discrete mode updated at
** events. Callbacks must be pure functions of their arguments and L's fields. */
typedef struct bg_law_class {
    const char *name;
    int nstates;
    int nroots;
    /* Returns the effort; fills zdot[0..nstates-1] when nstates > 0. */
    double (*eval)(const bg_law *L, double t, double in, const double *z, double *zdot);
    /* Fills g[0..nroots-1]; may be NULL when nroots == 0. */
    void (*roots)(const bg_law *L, double t, double in, const double *z, double *g);
    /* Called after a root or at a restart; updates L->mode from the current
    ** values. Returns 1 when the mode changed. May be NULL. */
    int (*event)(bg_law *L, double t, double in, const double *z);
    /* Initial state values; may be NULL (zeros). */
    void (*init)(const bg_law *L, double *z0);
    /* Energy stored in the law's springs (for the energy ledger); may be NULL. */
    double (*stored)(const bg_law *L, double in, const double *z);
} bg_law_class;

struct bg_law {
    const bg_law_class *cls;
    double p[16];          /* parameters, meaning given by the class */
    int mode;              /* discrete mode, owned by the class callbacks */
    bg_signal sig;         /* optional time schedule (e.g. clutch capacity) */
    bg_signal sig2;        /* optional second schedule (e.g. a speed reference) */
    const char *state_names[4];  /* names of the law's states for output */
    double zscale[4];      /* absolute tolerance of each state per unit effort tolerance */
};

typedef struct bg_graph bg_graph;

/* Creates an empty graph. Never NULL (allocation failure aborts). */
bg_graph *bg_new(void);
void bg_free(bg_graph **g);

/* Adds a node; returns its id (>= 0) or -1 with e filled (duplicate name,
** non-finite or non-positive value where one is needed). value: I inertia,
** C stiffness, R resistance, TF/GY modulus, Se/Sf constant value; ignored
** for junctions. */
int bg_add(bg_graph *g, int kind, const char *name, double value, sl_err *e);
/* Adds a bond from node `from` to node `to` (power direction). Returns the
** bond id or -1 (bond to itself, unknown node, a 1-port with two bonds...). */
int bg_bond(bg_graph *g, int from, int to, sl_err *e);
/* Attaches a law (R or C), a signal (Se, Sf, TF, GY modulus). Borrowed. */
int bg_set_law(bg_graph *g, int node, bg_law *law, sl_err *e);
int bg_set_signal(bg_graph *g, int node, bg_signal sig, sl_err *e);
/* Initial state of an I (flow, i.e. speed) or a C (displacement). */
int bg_set_initial(bg_graph *g, int node, double value, sl_err *e);
/* Unit of a C element's displacement state (default "rad"; e.g. "m" for a
** gear mesh deflection). The string is borrowed. */
int bg_set_unit(bg_graph *g, int node, const char *unit, sl_err *e);
/* Causality hint for an R without a law: 1 = prefer effort out (resistance),
** 2 = prefer flow out (conductance). */
int bg_set_hint(bg_graph *g, int node, int hint, sl_err *e);

int bg_find(const bg_graph *g, const char *name);
int bg_node_count(const bg_graph *g);
int bg_bond_count(const bg_graph *g);
const char *bg_node_name(const bg_graph *g, int node);
int bg_node_kind(const bg_graph *g, int node);
double bg_node_value(const bg_graph *g, int node);
const char *bg_kind_name(int kind);

/* --- compiled program --------------------------------------------------- */

typedef struct bg_prog bg_prog;

/* Assigns causality and compiles. Returns NULL with e (code SL_EXIT_INPUT)
** naming the element and junction on a causal conflict or algebraic loop.
** The program refers to the graph, which must outlive it. */
bg_prog *bg_compile(bg_graph *g, sl_err *e);
void bg_prog_free(bg_prog **p);

/* Number of states; their names ("p.J_sun", "q.K_mesh1", "z.owc.theta") and
** units; the initial state vector. */
int bg_nstates(const bg_prog *p);
const char *bg_state_name(const bg_prog *p, int i);
const char *bg_state_unit(const bg_prog *p, int i);
void bg_initial_state(const bg_prog *p, double *x0);

/* State derivatives. Thread-compatible: each thread uses its own bg_prog. */
void bg_rhs(bg_prog *p, double t, const double *x, double *xdot);

/* Forgets the cached last evaluation; call after changing a law's mode,
** parameters or a signal outside bg_events. */
void bg_invalidate(bg_prog *p);

/* Root functions of all laws; count and evaluation. */
int bg_nroots(const bg_prog *p);
void bg_roots(bg_prog *p, double t, const double *x, double *g);
/* bg_roots, bit for bit, running only the ops the root laws' inputs depend
** on: for a caller that reads nothing else of this point's evaluation (bg_roots
** leaves the whole evaluation cached for the quadratures that follow it;
** this one leaves the cache invalid). */
void bg_roots_lean(bg_prog *p, double t, const double *x, double *g);
/* Calls every law's event callback at (t, x); returns how many modes changed. */
int bg_events(bg_prog *p, double t, const double *x);

/* After bg_rhs at (t,x): evaluate every bond's effort and flow consistently
** (including the efforts of eliminated inertias). Then query them. */
void bg_eval_all(bg_prog *p, double t, const double *x);
/* The state derivative computed by the last bg_eval_all. */
const double *bg_last_xdot(const bg_prog *p);
double bg_effort(const bg_prog *p, int bond);
double bg_flow(const bg_prog *p, int bond);
/* Flow of a node's (first) bond, in the direction into the node; effort
** likewise (for a 1-port that is its own effort). Valid after bg_eval_all. */
double bg_node_flow(const bg_prog *p, int node);
double bg_node_effort(const bg_prog *p, int node);
/* Power into an element (e*f into it); valid after bg_eval_all. */
double bg_node_power(const bg_prog *p, int node);
/* Stored energy of the I and C elements (kinetic 1/2 f'Mf, springs 1/2 k q^2
** or a C law's `stored`). Springs inside R laws (e.g. a one-way clutch) are
** not included: their power shows in their element's power. */
double bg_stored_energy(bg_prog *p, const double *x);

/* Output probes: the flows and efforts of nodes (as bg_node_flow and
** bg_node_effort give them) and state derivatives (bg_last_xdot, for the
** momenta and displacements) that an output row reads. bg_set_probes sets
** them (kind[i] one of BG_PROBE_*, id[i] a node or a state index; replaces
** earlier probes); bg_probe_eval fills out[i * BG_BATCH + r], probe i at
** each of n <= BG_BATCH points (t[r], x + r * nstates), with the values
** bg_eval_all would give, bit for bit, running only the part of the program
** they depend on, each op over the points at once (the program is decoded
** once per batch; out holds nprobes * BG_BATCH values). It
** leaves the evaluation the other accessors read as it was, except in a
** graph with eliminated inertias (bg_eliminated), where it runs bg_eval_all
** at each point. */
enum { BG_PROBE_FLOW, BG_PROBE_EFFORT, BG_PROBE_XDOT };
#define BG_BATCH 4
void bg_set_probes(bg_prog *p, int n, const int *kind, const int *id);
void bg_probe_eval(bg_prog *p, int n, const double *t, const double *x, double *out);

/* Causality report: for each storage, "integral", "derivative (folded into X)".
** Appends human-readable text to out. */
void bg_describe(const bg_prog *p, sl_buf *out);
/* Number of inertias eliminated by derivative causality. */
int bg_eliminated(const bg_prog *p);
/* Which node received effort on bond b (the causal stroke end). */
int bg_bond_from(const bg_graph *g, int b);
int bg_bond_to(const bg_graph *g, int b);
int bg_bond_effort_receiver(const bg_prog *p, int b);
/* Node id that owns state i (I or C or R/C with law). */
int bg_state_node(const bg_prog *p, int i);
/* Effective mass matrix (n_inertia x n_inertia, row-major) and which states
** are momenta; used by modal analysis and the ledger. */
int bg_n_inertia(const bg_prog *p);
/* Per-state absolute tolerances: speeds to atol_flow (momenta scaled by the
** inertia), efforts to atol_effort (displacements scaled by 1/stiffness), law
** states by their zscale. */
void bg_state_atol(const bg_prog *p, double atol_flow, double atol_effort, double *atol);


/* --- introspection, for code generation (export to Octave/Python) --------
** The program is a flat list of ops over the bond variables v[2b] (effort)
** and v[2b+1] (flow), evaluated in order; then xdot[i] = sgn*v[var] for the
** momenta and displacements (bg_deriv), while law states get their
** derivatives from the law's eval. */
enum {
    BG_OP_LIN,     /* v[dst] = sum coef[k]*v[src[k]] */
    BG_OP_IFLOW,   /* v[dst] = sgn * f_a, f = Minv*x[0..nI) (or x/I when Minv is NULL) */
    BG_OP_CEFF,    /* v[dst] = sgn * c * x[a] */
    BG_OP_CLAW,    /* v[dst] = sgn * law(x[a]) (C law) */
    BG_OP_SRC,     /* v[dst] = signal(t) if the node has one, else c */
    BG_OP_RLIN_E,  /* v[dst] = c * v[a] */
    BG_OP_RLIN_F,  /* v[dst] = v[a] / c */
    BG_OP_RLAW,    /* v[dst] = sgn * law(t, sgn*v[a], z) (R law; z = x[law_state..]) */
    BG_OP_TFMOD,   /* v[dst] = m(t)^pw * v[a] */
    BG_OP_DSLOT,   /* v[dst] = sgn * effort of an eliminated inertia (0 inside the RHS) */
};
typedef struct bg_opinfo {
    int kind, dst, a, n, sgn, pw, node;
    const int *src;
    const double *coef;
    double c;
    int law_index, law_state;   /* for law ops */
} bg_opinfo;
int bg_nops(const bg_prog *p);
void bg_op(const bg_prog *p, int i, bg_opinfo *out);
/* For state i < nI + nC: xdot[i] = *sgn * v[*var]. */
void bg_deriv(const bg_prog *p, int i, int *var, int *sgn);
/* Inverse mass matrix (nI x nI, row-major) or NULL when diagonal; 1/I. */
const double *bg_mass_inverse(const bg_prog *p);
const double *bg_inv_inertia(const bg_prog *p);
int bg_ncompliances(const bg_prog *p);
int bg_nlaws(const bg_prog *p);
/* Law li: its object, node and first state index. */
const bg_law *bg_law_at(const bg_prog *p, int li, int *node, int *zi);
/* A node's signal (Se, Sf, TF, GY); returns 0 when it has none. */
int bg_node_signal(const bg_graph *g, int node, bg_signal *out);

#endif
