/*
** bg.c -- bond-graph storage, sequential causality assignment, derivative-
** causality elimination and compilation into a flat evaluation program.
**
** Each bond b carries two variables, v[2b] = effort and v[2b+1] = flow. After
** causality assignment every variable has exactly one producing equation:
** the effort of bond b is produced by the node that does not receive effort
** (the end opposite the causal stroke), the flow by the node that does. The
** equations are sorted topologically into ops; a cycle is an algebraic loop.
*/
#include "bg.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct node {
    char *name;
    int kind;
    double value;
    double x0;       /* initial speed (I) or displacement (C) */
    int hint;
    const char *unit;  /* displacement unit of a C (NULL = rad) */
    bg_law *law;
    bg_signal sig;
    int has_sig;
    int nb;          /* bonds attached */
    int *bonds;
} node;

typedef struct bond {
    int from, to;
} bond;

struct bg_graph {
    node *nodes;
    int nn, capn;
    bond *bonds;
    int nbd, capb;
};

/* Op types of the evaluation program. */
enum {
    OP_LIN,      /* v[dst] = sum c[k] * v[src[k]] */
    OP_IFLOW,    /* v[dst] = s * flow of inertia slot a (from state) */
    OP_CEFF,     /* v[dst] = s * k * x[a] */
    OP_CLAW,     /* v[dst] = s * law(x[a]) */
    OP_SRC,      /* v[dst] = const or signal */
    OP_RLIN_E,   /* v[dst] = s * r * s*v[a]  (effort from flow) */
    OP_RLIN_F,   /* v[dst] = (v[a]) / r */
    OP_RLAW,     /* v[dst] = s * law(s*v[a]) */
    OP_TFMOD,    /* v[dst] = mod(t,x)^pw * v[a] */
    OP_DSLOT,    /* v[dst] = effort of eliminated inertia slot a */
    OP_COPY,     /* OP_LIN with one term of coefficient 1: v[dst] = v[a] */
    OP_SCALE,    /* OP_LIN with one term: v[dst] = c * v[a] */
};

typedef struct op {
    int type;
    int dst;
    int a;          /* source var or state index */
    int n, off;     /* OP_LIN terms */
    double c;       /* coefficient / constant */
    int sgn;
    int pw;         /* TF modulus power: +1 or -1 */
    int node;
    int li;         /* law index for OP_RLAW / OP_CLAW */
} op;

struct bg_prog {
    bg_graph *g;
    int nb;
    int *erecv;       /* per bond: node receiving effort */
    double *v;        /* 2*nb variables */
    op *ops;
    int nops;
    int *lsrc;
    double *lc;
    int nl;
    /* states */
    int nx;
    int nI, nC, nZ;   /* momenta, displacements, law states */
    int *xnode;       /* node owning each state */
    char **xname;
    const char **xunit;
    double *x0;
    /* inertia data */
    int *inode;       /* inertia nodes in integral causality */
    int *ibond;
    int *isgn;
    double *minv;     /* nI x nI inverse mass matrix (NULL if diagonal) */
    double *mass;     /* nI x nI mass matrix */
    double *ifl;      /* current inertia flows */
    /* eliminated inertias */
    int nD;
    int *dnode, *dbond, *dsgn;
    double *G;        /* nD x nI: f_d = G f */
    double *dval;     /* efforts of eliminated inertias (slot values) */
    /* storage derivative sources */
    int *cbond, *csgn;     /* per C state */
    /* laws */
    int nlaw;
    int *lawnode, *lawin, *lawsgn, *lawz, *lawroot, *lawkind;  /* lawkind: 0 R, 1 C */
    int nroots;
    /* derivative ops: xdot[i] = s * v[var] */
    int *dvar;
    int *dsg;
    double *invI;     /* 1/I for the diagonal case */
    double *lawval;   /* last input of each law */
    double *xd;       /* scratch state derivative */
    double *fdot;     /* scratch inertia accelerations */
    double zscratch[64];
    /* last evaluation: CVODE evaluates the roots, the quadratures and the
    ** output at the same (t, x) as a step's final RHS; reuse it */
    int cache_ok;
    double cache_t;
    double *cache_x, *cache_xd;
    /* the specialised program (see "Specialised evaluation" below) */
    double *vs;       /* value slots */
    int nvs, XS, IS, DS, ZS;
    int *vroot;       /* per bond variable: the slot holding it ... */
    double *vsg;      /* ... and its sign: v[i] = vsg[i] * vs[vroot[i]] */
    struct fop *fops;
    int nfops;
    struct fblock *blk;
    int nblk;
    struct rprog *run;   /* the program as it runs (rounds of typed loops) */
    /* output probes (bg_set_probes): the ops they depend on, and where
    ** each one reads: out[i] = pr_sg[i] * vs[pr_slot[i]] */
    struct rprog *prun;
    double *pvb, *pxdb;  /* bg_probe_eval's slots and law-state derivatives of
                         ** BG_BATCH points: slot s of point r at pvb[s * BG_BATCH + r] */
    /* bg_roots_lean: the ops the root laws' inputs depend on, and where each
    ** root law reads its input: lawval[rt_law[i]] = rt_sg[i] * vs[rt_slot[i]] */
    struct rprog *proot;
    int nrt, *rt_law, *rt_slot;
    double *rt_sg, *rt_xd;
    int npr;
    int *pr_kind, *pr_id, *pr_slot;
    double *pr_sg;
    int *fsrc;        /* F_LIN terms: slots and coefficients */
    double *fc;
    int *xd_slot;     /* xdot[i] = xd_sg[i] * vs[xd_slot[i]] for momenta, displacements */
    double *xd_sg;
    int *nf_slot, *ne_slot;  /* per node: its first bond's flow and effort, into it */
    double *nf_sg, *ne_sg, *nfr_sg;  /* nfr_sg: the flow's own sign (for powers) */
};

/* ------------------------------------------------------------------------ */

bg_graph *bg_new(void)
{
    return sl_calloc(1, sizeof(bg_graph));
}

void bg_free(bg_graph **gp)
{
    if (!gp || !*gp) return;
    bg_graph *g = *gp;
    for (int i = 0; i < g->nn; i++) {
        free(g->nodes[i].name);
        free(g->nodes[i].bonds);
    }
    free(g->nodes);
    free(g->bonds);
    free(g);
    *gp = NULL;
}

static const char *KIND_NAMES[BG_NKINDS] = {"I", "C", "R", "Se", "Sf", "TF", "GY", "0", "1"};

const char *bg_kind_name(int kind)
{
    return (kind >= 0 && kind < BG_NKINDS) ? KIND_NAMES[kind] : "?";
}

int bg_find(const bg_graph *g, const char *name)
{
    for (int i = 0; i < g->nn; i++)
        if (strcmp(g->nodes[i].name, name) == 0) return i;
    return -1;
}

int bg_add(bg_graph *g, int kind, const char *name, double value, sl_err *e)
{
    if (kind < 0 || kind >= BG_NKINDS) return sl_seterr(e, SL_EXIT_INPUT, "%s: bad element kind", name);
    if (bg_find(g, name) >= 0)
        return sl_seterr(e, SL_EXIT_INPUT, "duplicate element name '%s'", name);
    int needpos = kind == BG_I || kind == BG_C || kind == BG_TF || kind == BG_GY;
    if (!isfinite(value) && kind != BG_J0 && kind != BG_J1)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: value is not finite", name);
    if (needpos && !(value > 0) && kind != BG_TF && kind != BG_GY)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: %s value must be > 0 (got %g)", name,
                         bg_kind_name(kind), value);
    if ((kind == BG_TF || kind == BG_GY) && value == 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: %s modulus must be non-zero", name,
                         bg_kind_name(kind));
    if (kind == BG_R && value < 0)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: resistance must be >= 0 (got %g)", name, value);
    if (g->nn == g->capn) {
        g->capn = g->capn ? 2 * g->capn : 16;
        g->nodes = sl_reallocarray(g->nodes, (size_t)g->capn, sizeof(node));
    }
    node *n = &g->nodes[g->nn];
    memset(n, 0, sizeof *n);
    n->name = sl_strdup(name);
    n->kind = kind;
    n->value = value;
    return g->nn++;
}

static int max_bonds(int kind)
{
    switch (kind) {
    case BG_TF:
    case BG_GY: return 2;
    case BG_J0:
    case BG_J1: return 1 << 20;
    default: return 1;
    }
}

int bg_bond(bg_graph *g, int from, int to, sl_err *e)
{
    if (from < 0 || from >= g->nn || to < 0 || to >= g->nn)
        return sl_seterr(e, SL_EXIT_INPUT, "bond to an unknown node");
    if (from == to)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: bond to itself", g->nodes[from].name);
    int ends[2] = {from, to};
    for (int k = 0; k < 2; k++) {
        node *n = &g->nodes[ends[k]];
        if (n->nb >= max_bonds(n->kind))
            return sl_seterr(e, SL_EXIT_INPUT, "%s: %s element has too many bonds", n->name,
                             bg_kind_name(n->kind));
    }
    if (g->nbd == g->capb) {
        g->capb = g->capb ? 2 * g->capb : 16;
        g->bonds = sl_reallocarray(g->bonds, (size_t)g->capb, sizeof(bond));
    }
    int b = g->nbd++;
    g->bonds[b].from = from;
    g->bonds[b].to = to;
    for (int k = 0; k < 2; k++) {
        node *n = &g->nodes[ends[k]];
        n->bonds = sl_reallocarray(n->bonds, (size_t)n->nb + 1, sizeof(int));
        n->bonds[n->nb++] = b;
    }
    return b;
}

int bg_set_law(bg_graph *g, int id, bg_law *law, sl_err *e)
{
    if (id < 0 || id >= g->nn) return sl_seterr(e, SL_EXIT_INPUT, "law on unknown node");
    node *n = &g->nodes[id];
    if (n->kind != BG_R && n->kind != BG_C)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: laws attach to R or C elements only", n->name);
    n->law = law;
    return 0;
}

int bg_set_signal(bg_graph *g, int id, bg_signal sig, sl_err *e)
{
    if (id < 0 || id >= g->nn) return sl_seterr(e, SL_EXIT_INPUT, "signal on unknown node");
    node *n = &g->nodes[id];
    if (n->kind != BG_SE && n->kind != BG_SF && n->kind != BG_TF && n->kind != BG_GY)
        return sl_seterr(e, SL_EXIT_INPUT, "%s: signals modulate Se, Sf, TF or GY only",
                         n->name);
    n->sig = sig;
    n->has_sig = 1;
    return 0;
}

int bg_set_initial(bg_graph *g, int id, double value, sl_err *e)
{
    if (id < 0 || id >= g->nn) return sl_seterr(e, SL_EXIT_INPUT, "initial value on unknown node");
    if (!isfinite(value)) return sl_seterr(e, SL_EXIT_INPUT, "%s: initial value not finite",
                                           g->nodes[id].name);
    g->nodes[id].x0 = value;
    return 0;
}

int bg_set_unit(bg_graph *g, int id, const char *unit, sl_err *e)
{
    if (id < 0 || id >= g->nn) return sl_seterr(e, SL_EXIT_INPUT, "unit on unknown node");
    g->nodes[id].unit = unit;
    return 0;
}

int bg_set_hint(bg_graph *g, int id, int hint, sl_err *e)
{
    if (id < 0 || id >= g->nn) return sl_seterr(e, SL_EXIT_INPUT, "hint on unknown node");
    g->nodes[id].hint = hint;
    return 0;
}

int bg_node_count(const bg_graph *g) { return g->nn; }
int bg_bond_count(const bg_graph *g) { return g->nbd; }
const char *bg_node_name(const bg_graph *g, int id) { return g->nodes[id].name; }
int bg_node_kind(const bg_graph *g, int id) { return g->nodes[id].kind; }
double bg_node_value(const bg_graph *g, int id) { return g->nodes[id].value; }
int bg_bond_from(const bg_graph *g, int b) { return g->bonds[b].from; }
int bg_bond_to(const bg_graph *g, int b) { return g->bonds[b].to; }

/* ------------------------------------------------------------------------
** Causality assignment.
*/


static int other_end(const bg_graph *g, int b, int n)
{
    return g->bonds[b].from == n ? g->bonds[b].to : g->bonds[b].from;
}

/* The junction a bond touches (for messages), else its `to` node. */
static const char *bond_junction_name(const bg_graph *g, int b)
{
    int f = g->bonds[b].from, t = g->bonds[b].to;
    if (g->nodes[t].kind == BG_J0 || g->nodes[t].kind == BG_J1) return g->nodes[t].name;
    if (g->nodes[f].kind == BG_J0 || g->nodes[f].kind == BG_J1) return g->nodes[f].name;
    return g->nodes[t].name;
}

typedef struct cstate {
    bg_graph *g;
    int *erecv;
    int *work;
    int nwork;
    sl_err *e;
} cstate;

static int assign(cstate *cs, int b, int recv)
{
    const bg_graph *g = cs->g;
    if (cs->erecv[b] == recv) return 0;
    if (cs->erecv[b] >= 0) {
        int f = g->bonds[b].from, t = g->bonds[b].to;
        /* name who already fixes this junction's effort or flow */
        int jn = (g->nodes[t].kind == BG_J0 || g->nodes[t].kind == BG_J1) ? t : f;
        const char *other = NULL;
        if (g->nodes[jn].kind == BG_J0 || g->nodes[jn].kind == BG_J1) {
            const node *J = &g->nodes[jn];
            for (int k = 0; k < J->nb; k++) {
                int bb = J->bonds[k];
                if (bb == b || cs->erecv[bb] < 0) continue;
                int strong = J->kind == BG_J0 ? cs->erecv[bb] == jn : cs->erecv[bb] != jn;
                if (strong) other = g->nodes[other_end(g, bb, jn)].name;
            }
        }
        int me = (jn == t) ? f : t;
        return sl_seterr(cs->e, SL_EXIT_INPUT,
                         "causal conflict at junction %s: %s and %s both impose its %s",
                         g->nodes[jn].name, g->nodes[me].name, other ? other : "the graph",
                         g->nodes[jn].kind == BG_J1 ? "flow" : "effort");
    }
    cs->erecv[b] = recv;
    cs->work[cs->nwork++] = g->bonds[b].from;
    cs->work[cs->nwork++] = g->bonds[b].to;
    return 0;
}

/* Propagates forced causality through junctions, TFs and GYs. */
static int propagate(cstate *cs)
{
    bg_graph *g = cs->g;
    while (cs->nwork > 0) {
        int n = cs->work[--cs->nwork];
        node *nd = &g->nodes[n];
        if (nd->kind == BG_J0 || nd->kind == BG_J1) {
            int strong = 0, unas = 0, last = -1, s1 = -1, s2 = -1;
            for (int k = 0; k < nd->nb; k++) {
                int b = nd->bonds[k];
                int r = cs->erecv[b];
                if (r < 0) {
                    unas++;
                    last = b;
                    continue;
                }
                /* strong bond: effort into a 0-junction, flow into a 1-junction */
                int is_strong = nd->kind == BG_J0 ? (r == n) : (r != n);
                if (is_strong) {
                    strong++;
                    if (s1 < 0) s1 = b; else s2 = b;
                }
            }
            if (strong > 1) {
                return sl_seterr(cs->e, SL_EXIT_INPUT,
                                 "causal conflict at %s-junction %s: %s and %s both impose its "
                                 "%s",
                                 bg_kind_name(nd->kind), nd->name,
                                 g->nodes[other_end(g, s1, n)].name,
                                 g->nodes[other_end(g, s2, n)].name,
                                 nd->kind == BG_J0 ? "effort" : "flow");
            }
            if (strong == 1) {
                for (int k = 0; k < nd->nb; k++) {
                    int b = nd->bonds[k];
                    if (cs->erecv[b] >= 0) continue;
                    if (assign(cs, b, nd->kind == BG_J0 ? other_end(g, b, n) : n) != 0) return -1;
                }
            } else if (unas == 1) {
                if (assign(cs, last, nd->kind == BG_J0 ? n : other_end(g, last, n)) != 0)
                    return -1;
            } else if (unas == 0 && nd->nb > 0) {
                return sl_seterr(cs->e, SL_EXIT_INPUT,
                                 "causal conflict at %s-junction %s: nothing imposes its %s",
                                 bg_kind_name(nd->kind), nd->name,
                                 nd->kind == BG_J0 ? "effort" : "flow");
            }
        } else if ((nd->kind == BG_TF || nd->kind == BG_GY) && nd->nb == 2) {
            int b1 = nd->bonds[0], b2 = nd->bonds[1];
            int a1 = cs->erecv[b1] >= 0, a2 = cs->erecv[b2] >= 0;
            if (a1 == a2) {
                if (a1) {
                    int in1 = cs->erecv[b1] == n, in2 = cs->erecv[b2] == n;
                    int ok = nd->kind == BG_TF ? (in1 != in2) : (in1 == in2);
                    if (!ok)
                        return sl_seterr(cs->e, SL_EXIT_INPUT,
                                         "causal conflict at %s %s: both ports %s effort",
                                         bg_kind_name(nd->kind), nd->name,
                                         in1 ? "receive" : "impose");
                }
                continue;
            }
            int bs = a1 ? b1 : b2, bo = a1 ? b2 : b1;
            int in = cs->erecv[bs] == n;
            int want_in = nd->kind == BG_TF ? !in : in;
            if (assign(cs, bo, want_in ? n : other_end(g, bo, n)) != 0) return -1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------
** Equations and ordering.
*/

typedef struct eq {
    int type;
    int dst;
    int node;
    int ndep;
    int dep[2];        /* OP_LIN deps come from terms */
    int n, off;        /* OP_LIN terms into tsrc/tc */
    double c;
    int sgn, pw, a, li;
} eq;

typedef struct eqset {
    eq *q;
    int nq, cap;
    int *tsrc;
    double *tc;
    int nt, tcap;
} eqset;

static eq *eq_new(eqset *s, int type, int dst, int nodeid)
{
    if (s->nq == s->cap) {
        s->cap = s->cap ? 2 * s->cap : 64;
        s->q = sl_reallocarray(s->q, (size_t)s->cap, sizeof(eq));
    }
    eq *q = &s->q[s->nq++];
    memset(q, 0, sizeof *q);
    q->type = type;
    q->dst = dst;
    q->node = nodeid;
    q->sgn = 1;
    q->pw = 1;
    return q;
}

static void eq_term(eqset *s, eq *q, int src, double c)
{
    if (s->nt == s->tcap) {
        s->tcap = s->tcap ? 2 * s->tcap : 128;
        s->tsrc = sl_reallocarray(s->tsrc, (size_t)s->tcap, sizeof(int));
        s->tc = sl_reallocarray(s->tc, (size_t)s->tcap, sizeof(double));
    }
    if (q->n == 0) q->off = s->nt;
    s->tsrc[s->nt] = src;
    s->tc[s->nt] = c;
    s->nt++;
    q->n++;
}

#define EV(b) (2 * (b))
#define FV(b) (2 * (b) + 1)

static int sgn_at(const bg_graph *g, int b, int n)
{
    return g->bonds[b].to == n ? 1 : -1;
}

/* Gauss-Jordan inverse of an n x n matrix (row-major). Returns -1 if singular. */
static int mat_inverse(int n, const double *a, double *inv)
{
    double *m = sl_malloc(sizeof(double) * (size_t)(n * 2 * n));
    for (int i = 0; i < n; i++)
        for (int j = 0; j < 2 * n; j++)
            m[i * 2 * n + j] = j < n ? a[i * n + j] : (j - n == i);
    int rc = 0;
    for (int c = 0; c < n && rc == 0; c++) {
        int piv = c;
        for (int r = c + 1; r < n; r++)
            if (fabs(m[r * 2 * n + c]) > fabs(m[piv * 2 * n + c])) piv = r;
        if (fabs(m[piv * 2 * n + c]) < 1e-300) {
            rc = -1;
            break;
        }
        if (piv != c)
            for (int j = 0; j < 2 * n; j++) {
                double t = m[c * 2 * n + j];
                m[c * 2 * n + j] = m[piv * 2 * n + j];
                m[piv * 2 * n + j] = t;
            }
        double d = m[c * 2 * n + c];
        for (int j = 0; j < 2 * n; j++) m[c * 2 * n + j] /= d;
        for (int r = 0; r < n; r++) {
            if (r == c) continue;
            double f = m[r * 2 * n + c];
            if (f == 0) continue;
            for (int j = 0; j < 2 * n; j++) m[r * 2 * n + j] -= f * m[c * 2 * n + j];
        }
    }
    if (rc == 0)
        for (int i = 0; i < n; i++)
            for (int j = 0; j < n; j++) inv[i * n + j] = m[i * 2 * n + n + j];
    free(m);
    return rc;
}

struct rprog;
static void rprog_free(struct rprog **rp);

void bg_prog_free(bg_prog **pp)
{
    if (!pp || !*pp) return;
    bg_prog *p = *pp;
    free(p->erecv);
    free(p->v);
    free(p->ops);
    free(p->lsrc);
    free(p->lc);
    free(p->xnode);
    if (p->xname)
        for (int i = 0; i < p->nx; i++) free(p->xname[i]);
    free(p->xname);
    free(p->xunit);
    free(p->x0);
    free(p->inode);
    free(p->ibond);
    free(p->isgn);
    free(p->minv);
    free(p->mass);
    free(p->ifl);
    free(p->dnode);
    free(p->dbond);
    free(p->dsgn);
    free(p->G);
    free(p->dval);
    free(p->cbond);
    free(p->csgn);
    free(p->lawnode);
    free(p->lawin);
    free(p->lawsgn);
    free(p->lawz);
    free(p->lawroot);
    free(p->lawkind);
    free(p->dvar);
    free(p->dsg);
    free(p->invI);
    free(p->lawval);
    free(p->xd);
    free(p->fdot);
    free(p->cache_x);
    free(p->cache_xd);
    free(p->vs);
    free(p->vroot);
    free(p->vsg);
    free(p->fops);
    free(p->blk);
    rprog_free(&p->run);
    rprog_free(&p->prun);
    free(p->pvb);
    rprog_free(&p->proot);
    free(p->rt_law);
    free(p->rt_sg);
    free(p->pr_kind);
    free(p->pr_sg);
    free(p->fsrc);
    free(p->fc);
    free(p->xd_slot);
    free(p->xd_sg);
    free(p->nf_slot);
    free(p->nf_sg);
    free(p);
    *pp = NULL;
}

/* Probes the op list's linear junction/TF/GY network (for the mass matrix):
** inertia flows and eliminated efforts come from the probe vectors, every
** other producer gives 0 and taints what depends on it. */
static void probe_ops(bg_prog *p, const double *pifl, const double *pd, unsigned char *taint);
static void build_fast(bg_prog *p);

/* Sorts equations into ops (Kahn). Returns -1 with e on an algebraic loop. */
static int order_eqs(bg_prog *p, eqset *s, sl_err *e)
{
    const bg_graph *g = p->g;
    int nv = 2 * p->nb;
    int *prod = sl_malloc(sizeof(int) * (size_t)nv);
    for (int i = 0; i < nv; i++) prod[i] = -1;
    for (int i = 0; i < s->nq; i++) {
        if (prod[s->q[i].dst] >= 0) {
            free(prod);
            return sl_seterr(e, SL_EXIT_INPUT, "internal: variable produced twice at %s",
                             g->nodes[s->q[i].node].name);
        }
        prod[s->q[i].dst] = i;
    }
    for (int v = 0; v < nv; v++)
        if (prod[v] < 0) {
            int b = v / 2;
            free(prod);
            return sl_seterr(e, SL_EXIT_INPUT,
                             "causality left the %s of bond %s -> %s undetermined (junction %s)",
                             v % 2 ? "flow" : "effort", g->nodes[g->bonds[b].from].name,
                             g->nodes[g->bonds[b].to].name, bond_junction_name(g, b));
        }
    unsigned char *done = sl_calloc((size_t)s->nq, 1);
    p->ops = sl_malloc(sizeof(op) * (size_t)s->nq);
    p->lsrc = sl_malloc(sizeof(int) * (size_t)(s->nt + 1));
    p->lc = sl_malloc(sizeof(double) * (size_t)(s->nt + 1));
    p->nops = 0;
    p->nl = 0;
    int progress = 1;
    while (progress) {
        progress = 0;
        for (int i = 0; i < s->nq; i++) {
            if (done[i]) continue;
            eq *q = &s->q[i];
            int ready = 1;
            if (q->type == OP_LIN) {
                for (int k = 0; k < q->n && ready; k++)
                    if (!done[prod[s->tsrc[q->off + k]]]) ready = 0;
            } else {
                for (int k = 0; k < q->ndep && ready; k++)
                    if (!done[prod[q->dep[k]]]) ready = 0;
            }
            if (!ready) continue;
            op *o = &p->ops[p->nops++];
            o->type = q->type;
            o->dst = q->dst;
            o->a = q->a;
            o->c = q->c;
            o->sgn = q->sgn;
            o->pw = q->pw;
            o->node = q->node;
            o->li = q->li;
            o->n = q->n;
            o->off = p->nl;
            for (int k = 0; k < q->n; k++) {
                p->lsrc[p->nl] = s->tsrc[q->off + k];
                p->lc[p->nl] = s->tc[q->off + k];
                p->nl++;
            }
            /* junction copies and constant TFs are most of the program:
            ** give them loop-free ops (the terms stay for introspection) */
            if (q->type == OP_LIN && q->n == 1) {
                o->a = s->tsrc[q->off];
                o->c = s->tc[q->off];
                o->type = o->c == 1.0 ? OP_COPY : OP_SCALE;
            }
            done[i] = 1;
            progress = 1;
        }
    }
    int rc = 0;
    if (p->nops < s->nq) {
        /* name an element and a junction on the loop */
        const char *elem = NULL, *junc = NULL;
        for (int i = 0; i < s->nq; i++) {
            if (done[i]) continue;
            int k = g->nodes[s->q[i].node].kind;
            if (!elem && (k == BG_R || k == BG_C || k == BG_I || k == BG_TF || k == BG_GY))
                elem = g->nodes[s->q[i].node].name;
            if (!junc && (k == BG_J0 || k == BG_J1)) junc = g->nodes[s->q[i].node].name;
        }
        rc = sl_seterr(e, SL_EXIT_INPUT,
                       "algebraic loop through element %s at junction %s: the causal graph "
                       "has a zero-order loop (give one R a causality hint or add storage)",
                       elem ? elem : "?", junc ? junc : "?");
    }
    free(done);
    free(prod);
    return rc;
}

/* Phase 0 of bg_compile: every element has the bonds its kind needs, and a
** two-port has one bond in and one out. */
static int check_ports(const bg_graph *g, sl_err *e)
{
    for (int i = 0; i < g->nn; i++) {
        const node *n = &g->nodes[i];
        int need = (n->kind == BG_TF || n->kind == BG_GY) ? 2 : (n->kind <= BG_SF ? 1 : 0);
        if ((need && n->nb != need) || (!need && n->nb < 2 &&
                                        (n->kind == BG_J0 || n->kind == BG_J1) && n->nb == 0))
            return sl_seterr(e, SL_EXIT_INPUT, "%s: %s element has %d bond(s), needs %d (dangling?)",
                             n->name, bg_kind_name(n->kind), n->nb, need ? need : 1);
        if (n->kind == BG_TF || n->kind == BG_GY) {
            int b0 = n->bonds[0], b1 = n->bonds[1];
            int in0 = g->bonds[b0].to == i, in1 = g->bonds[b1].to == i;
            if (in0 == in1)
                return sl_seterr(e, SL_EXIT_INPUT,
                                 "%s: a %s needs one bond pointing in and one pointing out",
                                 n->name, bg_kind_name(n->kind));
        }
    }
    return 0;
}

/* Phase 1 (SCAP): fills p->erecv, the effort receiver of every bond --
** sources, then storage (integral causality preferred), then R with a law or
** hint (fixed causality) and free R, then whatever is left. */
static int assign_causality(bg_graph *g, bg_prog *p, sl_err *e)
{
    cstate cs = {g, p->erecv, sl_malloc(sizeof(int) * (size_t)(2 * g->nbd + 2)), 0, e};
    int rc = 0;
    for (int i = 0; i < g->nn && rc == 0; i++) { /* 1. sources */
        node *n = &g->nodes[i];
        if (n->kind != BG_SE && n->kind != BG_SF) continue;
        int b = n->bonds[0];
        int recv = n->kind == BG_SE ? other_end(g, b, i) : i;
        if (assign(&cs, b, recv) != 0 || propagate(&cs) != 0) rc = -1;
    }
    for (int i = 0; i < g->nn && rc == 0; i++) { /* 2. storage */
        node *n = &g->nodes[i];
        if (n->kind != BG_I && n->kind != BG_C) continue;
        int b = n->bonds[0];
        if (p->erecv[b] >= 0) continue;
        int recv = n->kind == BG_I ? i : other_end(g, b, i);
        if (assign(&cs, b, recv) != 0 || propagate(&cs) != 0) rc = -1;
    }
    for (int pass = 0; pass < 2 && rc == 0; pass++) /* 3. fixed R, then free R */
        for (int i = 0; i < g->nn && rc == 0; i++) {
            node *n = &g->nodes[i];
            if (n->kind != BG_R) continue;
            int fixed = n->law != NULL || n->hint != 0;
            if ((pass == 0) != fixed) continue;
            int b = n->bonds[0];
            int want = (n->hint == 2) ? i : other_end(g, b, i);
            if (p->erecv[b] >= 0) {
                if (n->law && p->erecv[b] != want)
                    rc = sl_seterr(e, SL_EXIT_INPUT,
                                   "%s at junction %s: its law needs the flow as input "
                                   "(resistance causality) but the graph imposes its effort",
                                   n->name, bond_junction_name(g, b));
                continue;
            }
            if (assign(&cs, b, want) != 0 || propagate(&cs) != 0) rc = -1;
        }
    for (int b = 0; b < g->nbd && rc == 0; b++) { /* 4. zero-order structure */
        if (p->erecv[b] >= 0) continue;
        if (assign(&cs, b, g->bonds[b].to) != 0 || propagate(&cs) != 0) rc = -1;
    }
    free(cs.work);
    return rc;
}

/* Phase 2: counts the states (integral I, C, law states), the eliminated
** inertias (derivative I), laws and roots, and allocates the program's
** per-state and per-element tables. A C in derivative causality is refused. */
static int count_states(bg_graph *g, bg_prog *p, sl_err *e)
{
    int nI = 0, nC = 0, nD = 0, nZ = 0, nlaw = 0, nroots = 0;
    for (int i = 0; i < g->nn; i++) {
        node *n = &g->nodes[i];
        int b = n->nb ? n->bonds[0] : -1;
        if (n->kind == BG_I) {
            if (p->erecv[b] == i) nI++; else nD++;
        } else if (n->kind == BG_C) {
            if (p->erecv[b] == i)
                return sl_seterr(e, SL_EXIT_INPUT,
                                 "%s at junction %s is forced into derivative causality (its "
                                 "displacement is fixed by other compliances); merge the "
                                 "springs or add a damper",
                                 n->name, bond_junction_name(g, b));
            nC++;
        }
        if (n->law) {
            nlaw++;
            nZ += n->law->cls->nstates;
            nroots += n->law->cls->nroots;
        }
    }
    p->nI = nI;
    p->nC = nC;
    p->nZ = nZ;
    p->nD = nD;
    p->nx = nI + nC + nZ;
    p->nlaw = nlaw;
    p->nroots = nroots;
    p->v = sl_calloc((size_t)(2 * g->nbd + 2), sizeof(double));
    p->xnode = sl_calloc((size_t)p->nx + 1, sizeof(int));
    p->xname = sl_calloc((size_t)p->nx + 1, sizeof(char *));
    p->xunit = sl_calloc((size_t)p->nx + 1, sizeof(char *));
    p->x0 = sl_calloc((size_t)p->nx + 1, sizeof(double));
    p->inode = sl_calloc((size_t)nI + 1, sizeof(int));
    p->ibond = sl_calloc((size_t)nI + 1, sizeof(int));
    p->isgn = sl_calloc((size_t)nI + 1, sizeof(int));
    p->ifl = sl_calloc((size_t)nI + 1, sizeof(double));
    p->dnode = sl_calloc((size_t)nD + 1, sizeof(int));
    p->dbond = sl_calloc((size_t)nD + 1, sizeof(int));
    p->dsgn = sl_calloc((size_t)nD + 1, sizeof(int));
    p->dval = sl_calloc((size_t)nD + 1, sizeof(double));
    p->cbond = sl_calloc((size_t)nC + 1, sizeof(int));
    p->csgn = sl_calloc((size_t)nC + 1, sizeof(int));
    p->lawnode = sl_calloc((size_t)nlaw + 1, sizeof(int));
    p->lawin = sl_calloc((size_t)nlaw + 1, sizeof(int));
    p->lawsgn = sl_calloc((size_t)nlaw + 1, sizeof(int));
    p->lawz = sl_calloc((size_t)nlaw + 1, sizeof(int));
    p->lawroot = sl_calloc((size_t)nlaw + 1, sizeof(int));
    p->lawkind = sl_calloc((size_t)nlaw + 1, sizeof(int));
    p->dvar = sl_calloc((size_t)p->nx + 1, sizeof(int));
    p->dsg = sl_calloc((size_t)p->nx + 1, sizeof(int));
    return 0;
}

/* Where phase 3 is in the program's tables while it walks the elements. */
typedef struct eqctx {
    bg_graph *g;
    bg_prog *p;
    eqset *s;
    int iI, iD, iC, il, iz, ir;
} eqctx;

/* An inertia: integral causality makes it a momentum state, derivative
** causality an eliminated slot filled through the mass matrix. */
static void eq_inertia(eqctx *c, int i, int b, int sg)
{
    bg_prog *p = c->p;
    node *n = &c->g->nodes[i];
    eq *q;
    if (p->erecv[b] == i) {
        int k = c->iI++;
        q = eq_new(c->s, OP_IFLOW, FV(b), i);
        q->a = k;
        q->sgn = sg;
        p->inode[k] = i;
        p->ibond[k] = b;
        p->isgn[k] = sg;
        p->xnode[k] = i;
        p->xname[k] = sl_aprintf("p.%s", n->name);
        p->xunit[k] = "N*m*s";
        p->dvar[k] = EV(b);
        p->dsg[k] = sg;
    } else {
        int k = c->iD++;
        q = eq_new(c->s, OP_DSLOT, EV(b), i);
        q->a = k;
        q->sgn = sg;
        p->dnode[k] = i;
        p->dbond[k] = b;
        p->dsgn[k] = sg;
    }
}

/* A compliance: a displacement state, linear or through its law. */
static void eq_compliance(eqctx *c, int i, int b, int sg)
{
    bg_prog *p = c->p;
    node *n = &c->g->nodes[i];
    int xi = p->nI + c->iC;
    p->cbond[c->iC] = b;
    p->csgn[c->iC] = sg;
    p->xnode[xi] = i;
    p->xname[xi] = sl_aprintf("q.%s", n->name);
    p->xunit[xi] = n->unit ? n->unit : "rad";
    p->x0[xi] = n->x0;
    p->dvar[xi] = FV(b);
    p->dsg[xi] = sg;
    eq *q;
    if (n->law) {
        q = eq_new(c->s, OP_CLAW, EV(b), i);
        q->a = xi;
        q->li = c->il;
    } else {
        q = eq_new(c->s, OP_CEFF, EV(b), i);
        q->a = xi;
        q->c = n->value;
    }
    q->sgn = sg;
    c->iC++;
}

/* A resistor: effort from flow (linear or a law), or flow from effort. */
static int eq_resistor(eqctx *c, int i, int b, int sg, sl_err *e)
{
    node *n = &c->g->nodes[i];
    eq *q;
    if (c->p->erecv[b] != i) {
        if (n->law) {
            q = eq_new(c->s, OP_RLAW, EV(b), i);
            q->li = c->il;
        } else {
            q = eq_new(c->s, OP_RLIN_E, EV(b), i);
            q->c = n->value;
        }
        q->ndep = 1;
        q->dep[0] = FV(b);
        q->a = FV(b);
        q->sgn = sg;
        return 0;
    }
    if (n->value <= 0)
        return sl_seterr(e, SL_EXIT_INPUT,
                         "%s at junction %s: zero resistance in conductance causality", n->name,
                         bond_junction_name(c->g, b));
    q = eq_new(c->s, OP_RLIN_F, FV(b), i);
    q->c = n->value;
    q->ndep = 1;
    q->dep[0] = EV(b);
    q->a = EV(b);
    return 0;
}

/* A transformer or gyrator: two equations, constant or modulated modulus. */
static void eq_twoport(eqctx *c, int i)
{
    bg_graph *g = c->g;
    node *n = &g->nodes[i];
    int b0 = n->bonds[0], b1 = n->bonds[1];
    int bin = g->bonds[b0].to == i ? b0 : b1;
    int bout = bin == b0 ? b1 : b0;
    double m = n->value;
    int recv_in = c->p->erecv[bin] == i;
    int dst[2], src[2], pw[2];
    if (n->kind == BG_TF) {
        if (recv_in) { /* e_out = e_in/m, f_in = f_out/m */
            dst[0] = EV(bout); src[0] = EV(bin); pw[0] = -1;
            dst[1] = FV(bin); src[1] = FV(bout); pw[1] = -1;
        } else {       /* e_in = m e_out, f_out = m f_in */
            dst[0] = EV(bin); src[0] = EV(bout); pw[0] = 1;
            dst[1] = FV(bout); src[1] = FV(bin); pw[1] = 1;
        }
    } else {
        if (recv_in) { /* f_out = e_in/r, f_in = e_out/r */
            dst[0] = FV(bout); src[0] = EV(bin); pw[0] = -1;
            dst[1] = FV(bin); src[1] = EV(bout); pw[1] = -1;
        } else {       /* e_in = r f_out, e_out = r f_in */
            dst[0] = EV(bin); src[0] = FV(bout); pw[0] = 1;
            dst[1] = EV(bout); src[1] = FV(bin); pw[1] = 1;
        }
    }
    for (int k = 0; k < 2; k++) {
        if (n->has_sig) {
            eq *q = eq_new(c->s, OP_TFMOD, dst[k], i);
            q->a = src[k];
            q->ndep = 1;
            q->dep[0] = src[k];
            q->pw = pw[k];
        } else {
            eq *q = eq_new(c->s, OP_LIN, dst[k], i);
            eq_term(c->s, q, src[k], pw[k] > 0 ? m : 1.0 / m);
        }
    }
}

/* The bond that sets a junction's common variable (the one effort into a
** 0-junction, the one flow into a 1-junction). */
static int strong_bond(const bg_prog *p, const node *n, int i)
{
    int strong = -1;
    for (int k = 0; k < n->nb; k++) {
        int bb = n->bonds[k];
        int is = n->kind == BG_J0 ? p->erecv[bb] == i : p->erecv[bb] != i;
        if (is) strong = bb;
    }
    return strong;
}

/* A junction's copies of its common variable to the other bonds. */
static void eq_junction_copies(eqctx *c, int i)
{
    node *n = &c->g->nodes[i];
    int strong = strong_bond(c->p, n, i);
    int common = n->kind == BG_J0 ? EV(strong) : FV(strong);
    for (int k = 0; k < n->nb; k++) {
        int bb = n->bonds[k];
        if (bb == strong) continue;
        eq *q = eq_new(c->s, OP_LIN, n->kind == BG_J0 ? EV(bb) : FV(bb), i);
        eq_term(c->s, q, common, 1.0);
    }
}

/* A law's slots: its input, its states (named z.ELEMENT.STATE) and roots. */
static void law_slots(eqctx *c, int i, int b, int sg)
{
    bg_prog *p = c->p;
    node *n = &c->g->nodes[i];
    int il = c->il++;
    p->lawnode[il] = i;
    p->lawin[il] = n->kind == BG_R ? FV(b) : -1;
    p->lawsgn[il] = sg;
    p->lawz[il] = c->iz;
    p->lawroot[il] = c->ir;
    p->lawkind[il] = n->kind == BG_R ? 0 : 1;
    for (int k = 0; k < n->law->cls->nstates; k++) {
        int x = c->iz + k;
        p->xnode[x] = i;
        const char *sn = n->law->state_names[k < 4 ? k : 3];
        p->xname[x] = sl_aprintf("z.%s.%s", n->name, sn ? sn : "z");
        p->xunit[x] = "";
        p->dvar[x] = -1;
    }
    c->iz += n->law->cls->nstates;
    c->ir += n->law->cls->nroots;
}

/* Phase 3: one equation per bond variable, element by element, then the
** junction balances (a separate pass so eq pointers stay valid). */
static int build_equations(bg_graph *g, bg_prog *p, eqset *s, sl_err *e)
{
    eqctx c = {g, p, s, 0, 0, 0, 0, p->nI + p->nC, 0};
    for (int i = 0; i < g->nn; i++) {
        node *n = &g->nodes[i];
        int b = n->nb ? n->bonds[0] : -1;
        int sg = b >= 0 ? sgn_at(g, b, i) : 1;
        switch (n->kind) {
        case BG_SE:
        case BG_SF:
            eq_new(s, OP_SRC, n->kind == BG_SE ? EV(b) : FV(b), i)->c = n->value;
            break;
        case BG_I: eq_inertia(&c, i, b, sg); break;
        case BG_C: eq_compliance(&c, i, b, sg); break;
        case BG_R:
            if (eq_resistor(&c, i, b, sg, e) != 0) return -1;
            break;
        case BG_TF:
        case BG_GY: eq_twoport(&c, i); break;
        case BG_J0:
        case BG_J1: eq_junction_copies(&c, i); break;
        default: break;
        }
        if (n->law) law_slots(&c, i, b, sg);
    }
    for (int i = 0; i < g->nn; i++) {
        node *n = &g->nodes[i];
        if (n->kind != BG_J0 && n->kind != BG_J1) continue;
        int strong = strong_bond(p, n, i);
        int ss = sgn_at(g, strong, i);
        eq *q = eq_new(s, OP_LIN, n->kind == BG_J0 ? FV(strong) : EV(strong), i);
        for (int k = 0; k < n->nb; k++) {
            int bb = n->bonds[k];
            if (bb == strong) continue;
            eq_term(s, q, n->kind == BG_J0 ? FV(bb) : EV(bb), -(double)ss * sgn_at(g, bb, i));
        }
    }
    return 0;
}

/* Phase 5: the mass matrix M = diag(I) - H diag(I_d) G of the eliminated
** inertias, by probing the linear network with unit flows and unit slots,
** and its inverse. A derivative inertia whose speed the junctions and
** constant TFs alone do not fix (taint) is refused. */
static int mass_matrix(bg_graph *g, bg_prog *p, sl_err *e)
{
    int nI = p->nI, nD = p->nD;
    p->mass = sl_calloc((size_t)(nI * nI) + 1, sizeof(double));
    for (int k = 0; k < nI; k++) p->mass[k * nI + k] = g->nodes[p->inode[k]].value;
    if (nD == 0) return 0;
    p->G = sl_calloc((size_t)(nD * nI) + 1, sizeof(double));
    double *H = sl_calloc((size_t)(nI * nD) + 1, sizeof(double));
    double *pf = sl_calloc((size_t)nI + 1, sizeof(double));
    double *pd = sl_calloc((size_t)nD + 1, sizeof(double));
    unsigned char *taint = sl_calloc((size_t)(2 * g->nbd + 2), 1);
    int rc = 0;
    for (int k = 0; k < nI; k++) {
        memset(pf, 0, sizeof(double) * (size_t)nI);
        pf[k] = 1;
        probe_ops(p, pf, pd, taint);
        for (int d = 0; d < nD; d++) p->G[d * nI + k] = p->dsgn[d] * p->v[FV(p->dbond[d])];
    }
    for (int d = 0; d < nD && rc == 0; d++)
        if (taint[FV(p->dbond[d])])
            rc = sl_seterr(e, SL_EXIT_INPUT,
                           "%s at junction %s is in derivative causality but its speed is not "
                           "fixed by other inertias through junctions and constant TFs alone "
                           "(a flow source, a resistor or a modulated TF is on the path); add "
                           "a compliance",
                           g->nodes[p->dnode[d]].name, bond_junction_name(g, p->dbond[d]));
    if (rc == 0) {
        memset(pf, 0, sizeof(double) * (size_t)nI);
        for (int d = 0; d < nD; d++) {
            memset(pd, 0, sizeof(double) * (size_t)nD);
            pd[d] = 1;
            probe_ops(p, pf, pd, taint);
            for (int k = 0; k < nI; k++) H[k * nD + d] = p->isgn[k] * p->v[EV(p->ibond[k])];
        }
        for (int k = 0; k < nI; k++)
            for (int j = 0; j < nI; j++) {
                double acc = 0;
                for (int d = 0; d < nD; d++)
                    acc += H[k * nD + d] * g->nodes[p->dnode[d]].value * p->G[d * nI + j];
                p->mass[k * nI + j] -= acc;
            }
        p->minv = sl_malloc(sizeof(double) * (size_t)(nI * nI) + 1);
        if (mat_inverse(nI, p->mass, p->minv) != 0)
            rc = sl_seterr(e, SL_EXIT_INPUT, "singular mass matrix after eliminating %s",
                           g->nodes[p->dnode[0]].name);
        memset(p->v, 0, sizeof(double) * (size_t)(2 * g->nbd));
    }
    free(H);
    free(pf);
    free(pd);
    free(taint);
    return rc;
}

/* Phase 6: the evaluation buffers and the initial state (momenta from the
** initial speeds through the mass matrix, law states from their init). */
static void initial_state(bg_graph *g, bg_prog *p)
{
    int nI = p->nI;
    p->invI = sl_calloc((size_t)nI + 1, sizeof(double));
    for (int k = 0; k < nI; k++) p->invI[k] = 1.0 / p->mass[k * nI + k];
    p->lawval = sl_calloc((size_t)p->nlaw + 1, sizeof(double));
    p->xd = sl_calloc((size_t)p->nx + 1, sizeof(double));
    p->fdot = sl_calloc((size_t)nI + 1, sizeof(double));
    p->cache_x = sl_calloc((size_t)p->nx + 1, sizeof(double));
    p->cache_xd = sl_calloc((size_t)p->nx + 1, sizeof(double));
    for (int k = 0; k < nI; k++) {
        double acc = 0;
        for (int j = 0; j < nI; j++) acc += p->mass[k * nI + j] * g->nodes[p->inode[j]].x0;
        p->x0[k] = acc;
    }
    for (int l = 0; l < p->nlaw; l++) {
        bg_law *L = g->nodes[p->lawnode[l]].law;
        if (L->cls->init) L->cls->init(L, p->x0 + p->lawz[l]);
    }
}

bg_prog *bg_compile(bg_graph *g, sl_err *e)
{
    if (check_ports(g, e) != 0) return NULL;
    bg_prog *p = sl_calloc(1, sizeof(bg_prog));
    p->g = g;
    p->nb = g->nbd;
    p->erecv = sl_malloc(sizeof(int) * (size_t)(g->nbd + 1));
    for (int b = 0; b < g->nbd; b++) p->erecv[b] = -1;
    eqset s = {0};
    int rc = assign_causality(g, p, e);
    if (rc == 0) rc = count_states(g, p, e);
    if (rc == 0) rc = build_equations(g, p, &s, e);
    if (rc == 0) rc = order_eqs(p, &s, e); /* phase 4 */
    free(s.q);
    free(s.tsrc);
    free(s.tc);
    if (rc == 0) rc = mass_matrix(g, p, e);
    if (rc != 0) {
        bg_prog_free(&p);
        return NULL;
    }
    initial_state(g, p);
    build_fast(p);
    return p;
}

/* ------------------------------------------------------------------------
** Evaluation.
*/

static void probe_ops(bg_prog *p, const double *pifl, const double *pd, unsigned char *taint)
{
    double *v = p->v;
    for (int i = 0; i < p->nops; i++) {
        const op *o = &p->ops[i];
        double val = 0;
        unsigned char tn = 0;
        switch (o->type) {
        case OP_LIN:
        case OP_COPY:
        case OP_SCALE:
            for (int k = 0; k < o->n; k++) {
                val += p->lc[o->off + k] * v[p->lsrc[o->off + k]];
                tn |= taint[p->lsrc[o->off + k]];
            }
            break;
        case OP_IFLOW: val = o->sgn * pifl[o->a]; break;
        case OP_DSLOT: val = o->sgn * pd[o->a]; break;
        default: tn = 1; break;
        }
        v[o->dst] = val;
        taint[o->dst] = tn;
    }
}

/* ------------------------------------------------------------------------
** Specialised evaluation.
**
** About half of the op list is copies: a junction's common variable to its
** other bonds, unit TFs, the signed copy of an inertia flow. bg_compile
** turns the list into a program over one array of value slots (vs):
**   [0, 2nb)      the bond variables an op computes
**   [XS, XS+nx)   the state vector, copied in
**   [IS, IS+nI)   the inertia flows (M^-1 x, or x/I)
**   [DS, DS+nD)   the efforts of the eliminated inertias (0 inside the RHS)
**   ZS            a zero (the variables of a node without bonds)
** A copied variable is not stored: it reads as vsg * vs[vroot] (vsg = +-1).
** A scale used only as +-1 terms of linear combinations (a spring's or a
** damper's effort into a junction balance, a TF's output) is computed
** inside those terms ((+-c) * v is exactly (+-1) * (c * v)); its variables
** read as vsg * vs[vroot] with vsg = +-c.
** The remaining ops are typed (constant, scale, divide, linear combination,
** source, law, modulated TF) and grouped into blocks of one type, each run
** by a loop without dispatch per op, in an order that respects the data
** dependencies. Every op does the floating-point operations of the op it replaces,
** in the same order, with the sign flips folded into its coefficient (exact
** in IEEE arithmetic): every value is bit-identical to the op list's, and so
** to the exported C's straight-line code.
*/
enum { F_CONST, F_SCALE, F_DIV, F_LIN, F_SRC, F_LAW, F_TFMOD, F_NTYPES };

typedef struct fop {
    int type, dst, a;  /* dst and a are slots */
    int n, off;        /* F_LIN: terms in fsrc/fc */
    double c;          /* coefficient, divisor or constant */
    double sg;         /* F_LAW, F_TFMOD: sign of the input */
    double osg;        /* F_LAW: sign of the output */
    int pw;            /* F_TFMOD: modulus power */
    int node, li;      /* F_SRC, F_LAW, F_TFMOD: node; F_LAW: law index */
} fop;

typedef struct fblock {
    int type, start, n;
} fblock;

/* The program as it runs: the typed ops in rounds. A round runs one loop
** per op type, in the fixed order of the RT_* enum (a type's ops are
** contiguous, so no op is dispatched: each loop is a direct loop over ops of
** one shape, and the loops' branches repeat from one evaluation to the next);
** linear combinations of up to four terms have a loop per term count. An op
** sits in the first round where its operands' producers came before it (in an
** earlier round, an earlier loop of the round, or earlier in its own loop).
** A baseline gearbox RHS is 2 rounds. */
enum { RT_CONST, RT_SRC, RT_SCALE, RT_DIV, RT_LIN1, RT_LIN2, RT_LIN3, RT_LIN4, RT_LINN, RT_TFMOD,
       RT_LAW, RT_N };

typedef struct rop {
    int dst;
    int s[4];     /* operand slots: LIN terms; s[0] the input of SCALE, DIV, LAW, TFMOD;
                  ** RT_LAW s[1]: the law's first state */
    int n, aux;   /* RT_LINN: n terms at fsrc/fc + aux; RT_LAW: law index; RT_SRC,
                  ** RT_TFMOD: node (n: TFMOD power) */
    double c[4];  /* LIN coefficients; c[0] constant, scale, divisor; LAW c[0], c[1]
                  ** the signs of input and output; TFMOD c[0] the input's sign */
    const bg_law *L; /* RT_LAW */
} rop;

typedef struct rprog {
    rop *ops;
    int nops, nr;
    int *end;     /* end[r * RT_N + k]: end of round r's loop of type k in ops */
    unsigned *mask; /* per round: bit k set when its loop of type k has ops */
} rprog;

static void rprog_free(rprog **rp)
{
    if (!*rp) return;
    free((*rp)->ops);
    free((*rp)->end);
    free((*rp)->mask);
    free(*rp);
    *rp = NULL;
}

static int rop_type(const fop *o)
{
    switch (o->type) {
    case F_CONST: return RT_CONST;
    case F_SCALE: return RT_SCALE;
    case F_DIV: return RT_DIV;
    case F_LIN: return o->n <= 4 ? RT_LIN1 + o->n - 1 : RT_LINN;
    case F_SRC: return RT_SRC;
    case F_LAW: return RT_LAW;
    default: return RT_TFMOD;
    }
}

static int fast_operands(const bg_prog *p, const fop *o, const int **src, int *one);

/* The ops f[j] with keep[j] (all when keep is NULL), f in an order that
** respects the data dependencies, as rounds (see above). */
static rprog *rprog_build(const bg_prog *p, const fop *f, int nf, const unsigned char *keep)
{
    int *pos = sl_malloc(sizeof(int) * (size_t)(nf + 1));
    int *prod = sl_malloc(sizeof(int) * (size_t)p->nvs);
    for (int sl = 0; sl < p->nvs; sl++) prod[sl] = -1;
    int nr = 0, nk = 0;
    for (int j = 0; j < nf; j++) {
        pos[j] = -1;
        if (keep && !keep[j]) continue;
        int ty = rop_type(&f[j]), lo = ty; /* the smallest position of type ty allowed */
        const int *src;
        int one, ns = fast_operands(p, &f[j], &src, &one);
        for (int k = 0; k < ns; k++) {
            int q = prod[src[k]];
            if (q < 0) continue;
            int need = rop_type(&f[q]) == ty ? pos[q] : pos[q] + 1;
            while (lo < need) lo += RT_N;
        }
        pos[j] = lo;
        prod[f[j].dst] = j;
        if (lo / RT_N + 1 > nr) nr = lo / RT_N + 1;
        nk++;
    }
    rprog *P = sl_calloc(1, sizeof *P);
    P->nr = nr;
    P->nops = nk;
    P->ops = sl_calloc((size_t)nk + 1, sizeof(rop));
    P->end = sl_calloc((size_t)(nr * RT_N) + 1, sizeof(int));
    P->mask = sl_calloc((size_t)nr + 1, sizeof(unsigned));
    int m = 0;
    for (int at = 0; at < nr * RT_N; at++) { /* position by position, in f's order */
        for (int j = 0; j < nf; j++) {
            if (pos[j] != at) continue;
            const fop *o = &f[j];
            rop *r = &P->ops[m++];
            r->dst = o->dst;
            switch (rop_type(o)) {
            case RT_CONST: r->c[0] = o->c; break;
            case RT_SRC:
                r->aux = o->node;
                r->c[0] = o->c;
                break;
            case RT_SCALE:
            case RT_DIV:
                r->s[0] = o->a;
                r->c[0] = o->c;
                break;
            case RT_LAW:
                r->s[0] = o->a;
                r->s[1] = p->lawz[o->li];
                r->L = p->g->nodes[o->node].law;
                r->aux = o->li;
                r->c[0] = o->sg;
                r->c[1] = o->osg;
                break;
            case RT_TFMOD:
                r->s[0] = o->a;
                r->aux = o->node;
                r->n = o->pw;
                r->c[0] = o->sg;
                break;
            case RT_LINN:
                r->n = o->n;
                r->aux = o->off;
                break;
            default: /* RT_LIN1..4 */
                r->n = o->n;
                for (int k = 0; k < o->n; k++) {
                    r->s[k] = p->fsrc[o->off + k];
                    r->c[k] = p->fc[o->off + k];
                }
                break;
            }
        }
        P->end[at] = m;
        if (m > (at ? P->end[at - 1] : 0))
            P->mask[at / RT_N] |= 1u << (at % RT_N);
    }
    free(pos);
    free(prod);
    return P;
}

/* Runs P at (t, x); law states' derivatives go to xdot. Every linear
** combination sums its terms in order from 0 (as the op list does). */
static void run_prog(bg_prog *p, const rprog *P, double t, const double *x, double *xdot)
{
    double *vs = p->vs;
    const bg_graph *g = p->g;
    memcpy(vs + p->XS, x, sizeof(double) * (size_t)p->nx);
    const rop *o = P->ops, *E;
    for (int r = 0; r < P->nr; r++) {
        const int *e = P->end + r * RT_N;
        unsigned has = P->mask[r];
#define HAS(k) (has & (1u << (k)))
        if (HAS(RT_CONST))
            for (E = P->ops + e[RT_CONST]; o < E; o++) vs[o->dst] = o->c[0];
        if (HAS(RT_SRC))
            for (E = P->ops + e[RT_SRC]; o < E; o++) {
                const node *n = &g->nodes[o->aux];
                vs[o->dst] = n->has_sig ? n->sig.fn(n->sig.ctx, t, x) : o->c[0];
            }
        if (HAS(RT_SCALE))
            for (E = P->ops + e[RT_SCALE]; o < E; o++) vs[o->dst] = o->c[0] * vs[o->s[0]];
        if (HAS(RT_DIV))
            for (E = P->ops + e[RT_DIV]; o < E; o++) vs[o->dst] = vs[o->s[0]] / o->c[0];
        if (HAS(RT_LIN1))
            for (E = P->ops + e[RT_LIN1]; o < E; o++) vs[o->dst] = 0.0 + o->c[0] * vs[o->s[0]];
        if (HAS(RT_LIN2))
            for (E = P->ops + e[RT_LIN2]; o < E; o++)
                vs[o->dst] = 0.0 + o->c[0] * vs[o->s[0]] + o->c[1] * vs[o->s[1]];
        if (HAS(RT_LIN3))
            for (E = P->ops + e[RT_LIN3]; o < E; o++)
                vs[o->dst] = 0.0 + o->c[0] * vs[o->s[0]] + o->c[1] * vs[o->s[1]] +
                             o->c[2] * vs[o->s[2]];
        if (HAS(RT_LIN4))
            for (E = P->ops + e[RT_LIN4]; o < E; o++)
                vs[o->dst] = 0.0 + o->c[0] * vs[o->s[0]] + o->c[1] * vs[o->s[1]] +
                             o->c[2] * vs[o->s[2]] + o->c[3] * vs[o->s[3]];
        if (HAS(RT_LINN))
            for (E = P->ops + e[RT_LINN]; o < E; o++) {
                const int *s = p->fsrc + o->aux;
                const double *c = p->fc + o->aux;
                double val = 0;
                for (int k = 0; k < o->n; k++) val += c[k] * vs[s[k]];
                vs[o->dst] = val;
            }
        if (HAS(RT_TFMOD))
            for (E = P->ops + e[RT_TFMOD]; o < E; o++) {
                const node *n = &g->nodes[o->aux];
                double m = n->sig.fn(n->sig.ctx, t, x);
                vs[o->dst] = (o->n > 0 ? m : 1.0 / m) * (o->c[0] * vs[o->s[0]]);
            }
        if (HAS(RT_LAW))
            for (E = P->ops + e[RT_LAW]; o < E; o++) {
                int zi = o->s[1];
                double in = o->c[0] * vs[o->s[0]];
                p->lawval[o->aux] = in;
                vs[o->dst] = o->c[1] * o->L->cls->eval(o->L, t, in, x + zi, xdot + zi);
            }
#undef HAS
    }
}

static void run_fast(bg_prog *p, double t, const double *x, double *xdot)
{
    run_prog(p, p->run, t, x, xdot);
}

/* The typed op of op q with its operands resolved to slots, or 0 when q
** is a copy (then only vroot/vsg of its destination are set). */
static int fast_op(bg_prog *p, const op *q, fop *o, int *nt)
{
    int d = q->dst, a = q->a;
    int *vroot = p->vroot;
    double *vsg = p->vsg;
    memset(o, 0, sizeof *o);
    o->dst = d;
    o->node = q->node;
    o->li = q->li;
    switch (q->type) {
    case OP_COPY:
        vroot[d] = vroot[a];
        vsg[d] = vsg[a];
        return 0;
    case OP_SCALE:
        if (q->c == -1.0) {
            vroot[d] = vroot[a];
            vsg[d] = -vsg[a];
            return 0;
        }
        o->type = F_SCALE;
        o->a = vroot[a];
        o->c = q->c * vsg[a];
        break;
    case OP_IFLOW:
        vroot[d] = p->IS + a;
        vsg[d] = q->sgn;
        return 0;
    case OP_DSLOT:
        vroot[d] = p->DS + a;
        vsg[d] = q->sgn;
        return 0;
    case OP_LIN:
        o->type = q->n ? F_LIN : F_CONST;
        o->off = *nt;
        o->n = q->n;
        for (int k = 0; k < q->n; k++) {
            int s = p->lsrc[q->off + k];
            p->fsrc[*nt] = vroot[s];
            p->fc[*nt] = p->lc[q->off + k] * vsg[s];
            (*nt)++;
        }
        break;
    case OP_CEFF:
        o->type = F_SCALE;
        o->a = p->XS + a;
        o->c = q->sgn * q->c;
        break;
    case OP_SRC:
        o->type = F_SRC;
        o->c = q->c;
        break;
    case OP_RLIN_E:
    case OP_RLIN_F:
        o->type = q->type == OP_RLIN_E ? F_SCALE : F_DIV;
        o->a = vroot[a];
        o->c = q->c * vsg[a];
        break;
    case OP_RLAW:
    case OP_CLAW:
        o->type = F_LAW;
        o->a = q->type == OP_RLAW ? vroot[a] : p->XS + a;
        o->sg = q->type == OP_RLAW ? q->sgn * vsg[a] : 1.0;
        o->osg = q->sgn;
        break;
    case OP_TFMOD:
        o->type = F_TFMOD;
        o->a = vroot[a];
        o->sg = vsg[a];
        o->pw = q->pw;
        break;
    default:
        o->type = F_CONST;
        break;
    }
    vroot[d] = d;
    vsg[d] = 1;
    return 1;
}

/* The operand slots of a typed op; returns their number (terms of a F_LIN). */
static int fast_operands(const bg_prog *p, const fop *o, const int **src, int *one)
{
    switch (o->type) {
    case F_LIN: *src = p->fsrc + o->off; return o->n;
    case F_SCALE:
    case F_DIV:
    case F_LAW:
    case F_TFMOD: *one = o->a; *src = one; return 1;
    default: return 0;
    }
}

/* Fuses the scales whose every use is a +-1 term of a linear combination
** (and that no state derivative reads): the term computes (+-c) * v, which
** is exactly (+-1) * (c * v). The scale is dropped from the program and its
** variables read as c * vs[a] (vroot/vsg point there). Returns the number
** of ops left in f. */
static int fuse_scales(bg_prog *p, fop *f, int nf)
{
    int nvs = p->nvs, ns = p->nI + p->nC;
    unsigned char *keep = sl_calloc((size_t)nvs, 1);
    int *lz_a = sl_malloc(sizeof(int) * (size_t)nvs);
    double *lz_c = sl_malloc(sizeof(double) * (size_t)nvs);
    for (int i = 0; i < ns; i++) keep[p->vroot[p->dvar[i]]] = 1;
    for (int j = 0; j < nf; j++) {
        const fop *o = &f[j];
        if (o->type == F_LIN) {
            for (int k = 0; k < o->n; k++)
                if (p->fc[o->off + k] != 1.0 && p->fc[o->off + k] != -1.0) keep[p->fsrc[o->off + k]] = 1;
        } else if (o->type == F_SCALE || o->type == F_DIV || o->type == F_LAW ||
                   o->type == F_TFMOD) {
            keep[o->a] = 1;
        }
    }
    for (int sl = 0; sl < nvs; sl++) lz_a[sl] = -1;
    int m = 0;
    for (int j = 0; j < nf; j++) {
        if (f[j].type == F_SCALE && !keep[f[j].dst]) {
            lz_a[f[j].dst] = f[j].a;
            lz_c[f[j].dst] = f[j].c;
        } else {
            f[m++] = f[j];
        }
    }
    for (int j = 0; j < m; j++) {
        if (f[j].type != F_LIN) continue;
        for (int k = 0; k < f[j].n; k++) {
            int sl = p->fsrc[f[j].off + k];
            if (lz_a[sl] < 0) continue;
            p->fc[f[j].off + k] *= lz_c[sl];
            p->fsrc[f[j].off + k] = lz_a[sl];
        }
    }
    for (int i = 0; i < 2 * p->nb; i++) {
        int r = p->vroot[i];
        if (lz_a[r] < 0) continue;
        p->vroot[i] = lz_a[r];
        p->vsg[i] *= lz_c[r];
    }
    free(keep);
    free(lz_a);
    free(lz_c);
    return m;
}

/* Phase 7 of bg_compile: the specialised program (see above). Blocks are
** formed greedily: of the ops whose operands are ready, those of the type
** with the most ready ops start the next block, which takes the ops of the
** same type they make ready in turn. */
static void build_fast(bg_prog *p)
{
    const bg_graph *g = p->g;
    int nv = 2 * p->nb, nI = p->nI;
    p->XS = nv;
    p->IS = p->XS + p->nx;
    p->DS = p->IS + nI;
    p->ZS = p->DS + p->nD;
    p->nvs = p->ZS + 1;
    p->vs = sl_calloc((size_t)p->nvs, sizeof(double));
    p->vroot = sl_malloc(sizeof(int) * (size_t)(nv + 1));
    p->vsg = sl_calloc((size_t)nv + 1, sizeof(double));
    for (int i = 0; i < nv; i++) p->vroot[i] = p->ZS;
    int nmax = p->nops + nI;
    fop *f = sl_calloc((size_t)nmax + 1, sizeof(fop));
    p->fsrc = sl_malloc(sizeof(int) * (size_t)(p->nl + nI * nI + 1));
    p->fc = sl_malloc(sizeof(double) * (size_t)(p->nl + nI * nI + 1));
    int nf = 0, nt = 0;
    for (int k = 0; k < nI; k++) { /* the inertia flows, as bg_rhs computed them */
        fop *o = &f[nf++];
        o->dst = p->IS + k;
        if (p->minv) {
            o->type = F_LIN;
            o->off = nt;
            o->n = nI;
            for (int j = 0; j < nI; j++) {
                p->fsrc[nt] = p->XS + j;
                p->fc[nt++] = p->minv[k * nI + j];
            }
        } else {
            o->type = F_SCALE;
            o->a = p->XS + k;
            o->c = p->invI[k];
        }
    }
    for (int i = 0; i < p->nops; i++)
        if (fast_op(p, &p->ops[i], &f[nf], &nt)) nf++;
    nf = fuse_scales(p, f, nf);

    /* dependencies: the producers of the operands (sources, laws and
    ** modulated TFs are pure: their calls may be reordered) */
    int *prod = sl_malloc(sizeof(int) * (size_t)p->nvs);
    for (int s = 0; s < p->nvs; s++) prod[s] = -1;
    for (int j = 0; j < nf; j++) prod[f[j].dst] = j;
    int *indeg = sl_calloc((size_t)nf + 1, sizeof(int));
    int *efrom = sl_malloc(sizeof(int) * (size_t)(nt + nf + 1));
    int *eto = sl_malloc(sizeof(int) * (size_t)(nt + nf + 1));
    int ne = 0;
    for (int j = 0; j < nf; j++) {
        const int *src;
        int one, ns = fast_operands(p, &f[j], &src, &one);
        for (int k = 0; k < ns; k++)
            if (prod[src[k]] >= 0) {
                efrom[ne] = prod[src[k]];
                eto[ne++] = j;
                indeg[j]++;
            }
    }
    p->fops = sl_calloc((size_t)nf + 1, sizeof(fop));
    p->blk = sl_calloc((size_t)nf + 1, sizeof(fblock));
    unsigned char *done = sl_calloc((size_t)nf + 1, 1);
    int *batch = sl_malloc(sizeof(int) * (size_t)(nf + 1));
    int nout = 0;
    while (nout < nf) {
        int cnt[F_NTYPES] = {0}, best = -1;
        for (int j = 0; j < nf; j++)
            if (!done[j] && indeg[j] == 0) cnt[f[j].type]++;
        for (int ty = 0; ty < F_NTYPES; ty++)
            if (cnt[ty] && (best < 0 || cnt[ty] > cnt[best])) best = ty;
        if (best < 0) break; /* cannot happen: the op list is ordered */
        fblock *B = &p->blk[p->nblk++];
        B->type = best;
        B->start = nout;
        for (;;) { /* the ready ops of this type, then those they made ready */
            int nb = 0;
            for (int j = 0; j < nf; j++)
                if (!done[j] && indeg[j] == 0 && f[j].type == best) batch[nb++] = j;
            if (nb == 0) break;
            /* a batch's ops are independent: linear combinations in order of
            ** their term count, so the jump into their terms repeats */
            for (int k = 1; k < nb; k++)
                for (int m = k; m > 0 && f[batch[m - 1]].n > f[batch[m]].n; m--) {
                    int tmp = batch[m];
                    batch[m] = batch[m - 1];
                    batch[m - 1] = tmp;
                }
            for (int k = 0; k < nb; k++) {
                done[batch[k]] = 1;
                p->fops[nout++] = f[batch[k]];
            }
            for (int k = 0; k < nb; k++)
                for (int m = 0; m < ne; m++)
                    if (efrom[m] == batch[k]) indeg[eto[m]]--;
        }
        B->n = nout - B->start;
    }
    p->nfops = nout;
    p->run = rprog_build(p, p->fops, p->nfops, NULL);
    free(batch);
    free(done);
    free(efrom);
    free(eto);
    free(indeg);
    free(prod);
    free(f);

    int ns = p->nI + p->nC;
    p->xd_slot = sl_calloc((size_t)ns + 1, sizeof(int));
    p->xd_sg = sl_calloc((size_t)ns + 1, sizeof(double));
    for (int i = 0; i < ns; i++) {
        p->xd_slot[i] = p->vroot[p->dvar[i]];
        p->xd_sg[i] = p->dsg[i] * p->vsg[p->dvar[i]];
    }
    int nn = g->nn;
    p->nf_slot = sl_malloc(sizeof(int) * (size_t)(2 * nn + 1));
    p->ne_slot = p->nf_slot + nn;
    p->nf_sg = sl_calloc((size_t)(3 * nn) + 1, sizeof(double));
    p->ne_sg = p->nf_sg + nn;
    p->nfr_sg = p->nf_sg + 2 * nn;
    for (int id = 0; id < nn; id++) {
        const node *n = &g->nodes[id];
        p->nf_slot[id] = p->ne_slot[id] = p->ZS;
        if (!n->nb) continue; /* signs stay 0 */
        int b = n->bonds[0], s = sgn_at(g, b, id);
        p->nf_slot[id] = p->vroot[FV(b)];
        p->ne_slot[id] = p->vroot[EV(b)];
        p->nf_sg[id] = s * p->vsg[FV(b)];
        p->ne_sg[id] = s * p->vsg[EV(b)];
        p->nfr_sg[id] = p->vsg[FV(b)];
    }
}

/* The program and the state derivatives at (t, x), efforts of eliminated
** inertias 0. */
static void eval_xdot(bg_prog *p, double t, const double *x, double *xdot)
{
    for (int d = 0; d < p->nD; d++) p->vs[p->DS + d] = 0;
    run_fast(p, t, x, xdot);
    int ns = p->nI + p->nC;
    const double *vs = p->vs;
    for (int i = 0; i < ns; i++) xdot[i] = p->xd_sg[i] * vs[p->xd_slot[i]];
    /* law states: laws without states leave their slots untouched */
}

static int cache_hit(const bg_prog *p, double t, const double *x)
{
    return p->cache_ok && t == p->cache_t &&
           memcmp(x, p->cache_x, sizeof(double) * (size_t)p->nx) == 0;
}

void bg_rhs(bg_prog *p, double t, const double *x, double *xdot)
{
    size_t nb = sizeof(double) * (size_t)p->nx;
    if (cache_hit(p, t, x)) {
        if (xdot != p->cache_xd) memcpy(xdot, p->cache_xd, nb);
        return;
    }
    eval_xdot(p, t, x, xdot);
    p->cache_ok = p->nD == 0;
    p->cache_t = t;
    memcpy(p->cache_x, x, nb);
    memcpy(p->cache_xd, xdot, nb);
}

/* An output point is a new (t, x) (interpolated): it is evaluated without
** entering the cache, which it only invalidates. */
void bg_eval_all(bg_prog *p, double t, const double *x)
{
    if (cache_hit(p, t, x)) {
        memcpy(p->xd, p->cache_xd, sizeof(double) * (size_t)p->nx);
    } else {
        eval_xdot(p, t, x, p->xd);
        p->cache_ok = 0;
    }
    if (p->nD > 0) {
        int nI = p->nI;
        for (int k = 0; k < nI; k++) {
            double acc = 0;
            for (int j = 0; j < nI; j++) acc += p->minv[k * nI + j] * p->xd[j];
            p->fdot[k] = acc;
        }
        for (int d = 0; d < p->nD; d++) {
            double acc = 0;
            for (int j = 0; j < nI; j++) acc += p->G[d * nI + j] * p->fdot[j];
            p->vs[p->DS + d] = p->g->nodes[p->dnode[d]].value * acc;
        }
        run_fast(p, t, x, p->xd);
    }
}

/* ---- output probes -------------------------------------------------------
** An output row reads a few flows, efforts and state derivatives at an
** interpolated point. bg_set_probes keeps the ops those depend on (walking the
** program backwards from the slots the probes read) in the program's order,
** regrouped into blocks of one type: every kept op computes what it computes
** in the whole program from the same operands, so each probe is bit-identical
** to the accessor after bg_eval_all. With eliminated inertias (their efforts
** need the accelerations: bg_eval_all's second pass) the whole program runs. */
static rprog *subset_prog(bg_prog *p, unsigned char *need);

void bg_set_probes(bg_prog *p, int n, const int *kind, const int *id)
{
    free(p->pr_kind);
    free(p->pr_sg);
    p->npr = n;
    p->pr_kind = sl_malloc(sizeof(int) * (size_t)(3 * n + 1));
    p->pr_id = p->pr_kind + n;
    p->pr_slot = p->pr_id + n;
    p->pr_sg = sl_calloc((size_t)n + 1, sizeof(double));
    unsigned char *need = sl_calloc((size_t)p->nvs, 1);
    for (int i = 0; i < n; i++) {
        int k = kind[i], d = id[i], slot = p->ZS;
        double sg = 0;
        if (k == BG_PROBE_FLOW) {
            slot = p->nf_slot[d];
            sg = p->nf_sg[d];
        } else if (k == BG_PROBE_EFFORT) {
            slot = p->ne_slot[d];
            sg = p->ne_sg[d];
        } else if (d >= 0 && d < p->nI + p->nC) {
            slot = p->xd_slot[d];
            sg = p->xd_sg[d];
        }
        p->pr_kind[i] = k;
        p->pr_id[i] = d;
        p->pr_slot[i] = slot;
        p->pr_sg[i] = sg;
        need[slot] = 1;
    }
    rprog_free(&p->prun);
    p->prun = subset_prog(p, need);
    free(need);
    if (!p->pvb) {
        p->pvb = sl_calloc((size_t)(p->nvs + p->nx) * BG_BATCH + 1, sizeof(double));
        p->pxdb = p->pvb + (size_t)p->nvs * BG_BATCH;
    }
}

/* The ops the slots marked in need depend on (walking the program backwards
** from them; need is extended on the way), in the program's order: the
** same ops on the same operands, so every needed slot is bit-identical to
** the whole program's. */
static rprog *subset_prog(bg_prog *p, unsigned char *need)
{
    unsigned char *keep = sl_calloc((size_t)p->nfops + 1, 1);
    for (int j = p->nfops - 1; j >= 0; j--) {
        const fop *o = &p->fops[j];
        if (!need[o->dst]) continue;
        keep[j] = 1;
        const int *src;
        int one, ns = fast_operands(p, o, &src, &one);
        for (int k = 0; k < ns; k++) need[src[k]] = 1;
    }
    rprog *r = rprog_build(p, p->fops, p->nfops, keep);
    free(keep);
    return r;
}

/* run_prog_n's kernels over the BG_BATCH lanes of a slot: restrict
** parameters (distinct slots never overlap) and a fixed count, so the
** compiler vectorises them; each lane is run_prog's expression. */
static inline void k_scale(double *restrict d, const double *restrict a, double c)
{
    for (int r = 0; r < BG_BATCH; r++) d[r] = c * a[r];
}

static inline void k_div(double *restrict d, const double *restrict a, double c)
{
    for (int r = 0; r < BG_BATCH; r++) d[r] = a[r] / c;
}

static inline void k_lin1(double *restrict d, const double *restrict a, double c)
{
    for (int r = 0; r < BG_BATCH; r++) d[r] = 0.0 + c * a[r];
}

static inline void k_lin2(double *restrict d, const double *restrict a0,
                          const double *restrict a1, double c0, double c1)
{
    for (int r = 0; r < BG_BATCH; r++) d[r] = 0.0 + c0 * a0[r] + c1 * a1[r];
}

static inline void k_lin3(double *restrict d, const double *restrict a0,
                          const double *restrict a1, const double *restrict a2, double c0,
                          double c1, double c2)
{
    for (int r = 0; r < BG_BATCH; r++) d[r] = 0.0 + c0 * a0[r] + c1 * a1[r] + c2 * a2[r];
}

static inline void k_lin4(double *restrict d, const double *restrict a0,
                          const double *restrict a1, const double *restrict a2,
                          const double *restrict a3, const double *c)
{
    for (int r = 0; r < BG_BATCH; r++)
        d[r] = 0.0 + c[0] * a0[r] + c[1] * a1[r] + c[2] * a2[r] + c[3] * a3[r];
}

/* d = sum_k c[k] * slot k, summed from 0 in order */
static inline void k_linn(double *restrict d, const double *vb, const int *sl,
                          const double *c, int nt)
{
    double val[BG_BATCH];
    for (int r = 0; r < BG_BATCH; r++) val[r] = 0;
    for (int k = 0; k < nt; k++) {
        const double *restrict a = vb + sl[k] * BG_BATCH;
        const double ck = c[k];
        for (int r = 0; r < BG_BATCH; r++) val[r] += ck * a[r];
    }
    for (int r = 0; r < BG_BATCH; r++) d[r] = val[r];
}

/* run_prog over n <= BG_BATCH points (t[r], x + r * nx): each op runs over the
** points in turn, so the program is decoded once for all of them; point r's
** slot s is vb[s * BG_BATCH + r] and its law-state derivatives xdot + r * nx.
** Every point's value is run_prog's expression on the same operands. The
** linear ops run over all BG_BATCH lanes (a fixed count the compiler
** vectorises; the lanes past n hold an earlier batch's values, finite and
** unread); sources, modulated transformers and laws over the n points. */
static void run_prog_n(bg_prog *p, const rprog *P, int n, const double *t, const double *x,
                       double *xdot, double *vb)
{
    enum { B = BG_BATCH };
    const bg_graph *g = p->g;
    const int nx = p->nx;
    double *xs = vb + p->XS * B;
    for (int r = 0; r < n; r++)
        for (int i = 0; i < nx; i++) xs[i * B + r] = x[r * nx + i];
    const rop *o = P->ops, *E;
    for (int rd = 0; rd < P->nr; rd++) {
        const int *e = P->end + rd * RT_N;
        unsigned has = P->mask[rd];
#define HAS(k) (has & (1u << (k)))
#define DST double *d = vb + o->dst * B
#define SL(k) (vb + o->s[k] * B)
        if (HAS(RT_CONST))
            for (E = P->ops + e[RT_CONST]; o < E; o++) {
                DST;
                double c0 = o->c[0];
                for (int r = 0; r < B; r++) d[r] = c0;
            }
        if (HAS(RT_SRC))
            for (E = P->ops + e[RT_SRC]; o < E; o++) {
                const node *nd = &g->nodes[o->aux];
                DST;
                double c0 = o->c[0];
                for (int r = 0; r < n; r++)
                    d[r] = nd->has_sig ? nd->sig.fn(nd->sig.ctx, t[r], x + r * nx) : c0;
            }
        if (HAS(RT_SCALE))
            for (E = P->ops + e[RT_SCALE]; o < E; o++) {
                k_scale(vb + o->dst * B, SL(0), o->c[0]);
            }
        if (HAS(RT_DIV))
            for (E = P->ops + e[RT_DIV]; o < E; o++) {
                k_div(vb + o->dst * B, SL(0), o->c[0]);
            }
        if (HAS(RT_LIN1))
            for (E = P->ops + e[RT_LIN1]; o < E; o++) {
                k_lin1(vb + o->dst * B, SL(0), o->c[0]);
            }
        if (HAS(RT_LIN2))
            for (E = P->ops + e[RT_LIN2]; o < E; o++) {
                k_lin2(vb + o->dst * B, SL(0), SL(1), o->c[0], o->c[1]);
            }
        if (HAS(RT_LIN3))
            for (E = P->ops + e[RT_LIN3]; o < E; o++) {
                k_lin3(vb + o->dst * B, SL(0), SL(1), SL(2), o->c[0], o->c[1], o->c[2]);
            }
        if (HAS(RT_LIN4))
            for (E = P->ops + e[RT_LIN4]; o < E; o++) {
                k_lin4(vb + o->dst * B, SL(0), SL(1), SL(2), SL(3), o->c);
            }
        if (HAS(RT_LINN))
            for (E = P->ops + e[RT_LINN]; o < E; o++) {
                k_linn(vb + o->dst * B, vb, p->fsrc + o->aux, p->fc + o->aux, o->n);
            }
        if (HAS(RT_TFMOD))
            for (E = P->ops + e[RT_TFMOD]; o < E; o++) {
                const node *nd = &g->nodes[o->aux];
                DST;
                double c0 = o->c[0];
                const double *restrict a0 = SL(0);
                const int pw = o->n;
                for (int r = 0; r < n; r++) {
                    double m = nd->sig.fn(nd->sig.ctx, t[r], x + r * nx);
                    d[r] = (pw > 0 ? m : 1.0 / m) * (c0 * a0[r]);
                }
            }
        if (HAS(RT_LAW))
            for (E = P->ops + e[RT_LAW]; o < E; o++) {
                const int zi = o->s[1];
                const bg_law *L = o->L;
                double (*eval)(const bg_law *, double, double, const double *, double *) =
                    L->cls->eval;
                DST;
                double c0 = o->c[0], c1 = o->c[1];
                const double *restrict a0 = SL(0);
                for (int r = 0; r < n; r++)
                    d[r] = c1 * eval(L, t[r], c0 * a0[r], x + r * nx + zi, xdot + r * nx + zi);
            }
#undef SL
#undef DST
#undef HAS
    }
}

void bg_probe_eval(bg_prog *p, int n, const double *t, const double *x, double *out)
{
    const int nx = p->nx, npr = p->npr;
    if (p->nD > 0) {
        /* the eliminated inertias' efforts need the whole evaluation */
        for (int r = 0; r < n; r++) {
            bg_eval_all(p, t[r], x + r * nx);
            const double *vs = p->vs;
            for (int i = 0; i < npr; i++)
                out[i * BG_BATCH + r] =
                    p->pr_kind[i] == BG_PROBE_XDOT
                        ? (p->pr_id[i] >= 0 && p->pr_id[i] < nx ? p->xd[p->pr_id[i]] : 0)
                        : p->pr_sg[i] * vs[p->pr_slot[i]];
        }
        return;
    }
    run_prog_n(p, p->prun, n, t, x, p->pxdb, p->pvb);
    /* probe i's lanes: its sign times its slot's (lanes past n unread) */
    for (int i = 0; i < npr; i++) k_scale(out + i * BG_BATCH, p->pvb + p->pr_slot[i] * BG_BATCH, p->pr_sg[i]);
}

void bg_invalidate(bg_prog *p) { p->cache_ok = 0; }

int bg_nroots(const bg_prog *p) { return p->nroots; }

void bg_roots(bg_prog *p, double t, const double *x, double *gout)
{
    bg_rhs(p, t, x, p->xd);
    for (int l = 0; l < p->nlaw; l++) {
        const bg_law *L = p->g->nodes[p->lawnode[l]].law;
        if (L->cls->nroots && L->cls->roots)
            L->cls->roots(L, t, p->lawval[l], x + p->lawz[l], gout + p->lawroot[l]);
    }
}

/* The root laws' input slots (from their law ops) and the program of the
** ops those depend on. */
static void roots_prog(bg_prog *p)
{
    unsigned char *need = sl_calloc((size_t)p->nvs, 1);
    p->rt_law = sl_malloc(sizeof(int) * (size_t)(2 * p->nlaw + 1));
    p->rt_slot = p->rt_law + p->nlaw;
    p->rt_sg = sl_calloc((size_t)(p->nlaw + p->nx) + 1, sizeof(double));
    p->rt_xd = p->rt_sg + p->nlaw;
    p->nrt = 0;
    for (int j = 0; j < p->nfops; j++) {
        const fop *o = &p->fops[j];
        const bg_law *L = p->g->nodes[o->node].law;
        if (o->type != F_LAW || !L->cls->nroots || !L->cls->roots) continue;
        p->rt_law[p->nrt] = o->li;
        p->rt_slot[p->nrt] = o->a;
        p->rt_sg[p->nrt++] = o->sg;
        need[o->a] = 1;
    }
    int nroot_laws = 0;
    for (int l = 0; l < p->nlaw; l++) {
        const bg_law *L = p->g->nodes[p->lawnode[l]].law;
        nroot_laws += L->cls->nroots && L->cls->roots;
    }
    if (nroot_laws != p->nrt) p->nrt = -1; /* a root law without its op: bg_roots */
    p->proot = subset_prog(p, need);
    free(need);
}

void bg_roots_lean(bg_prog *p, double t, const double *x, double *gout)
{
    if (p->nD > 0 || cache_hit(p, t, x)) {
        bg_roots(p, t, x, gout);
        return;
    }
    if (!p->proot) roots_prog(p);
    if (p->nrt < 0) {
        bg_roots(p, t, x, gout);
        return;
    }
    run_prog(p, p->proot, t, x, p->rt_xd);
    p->cache_ok = 0; /* the slots are partly this point's now */
    const double *vs = p->vs;
    for (int i = 0; i < p->nrt; i++) p->lawval[p->rt_law[i]] = p->rt_sg[i] * vs[p->rt_slot[i]];
    for (int i = 0; i < p->nrt; i++) {
        int l = p->rt_law[i];
        const bg_law *L = p->g->nodes[p->lawnode[l]].law;
        L->cls->roots(L, t, p->lawval[l], x + p->lawz[l], gout + p->lawroot[l]);
    }
}

int bg_events(bg_prog *p, double t, const double *x)
{
    p->cache_ok = 0;
    bg_rhs(p, t, x, p->xd);
    int changed = 0;
    for (int l = 0; l < p->nlaw; l++) {
        bg_law *L = p->g->nodes[p->lawnode[l]].law;
        if (L->cls->event) changed += L->cls->event(L, t, p->lawval[l], x + p->lawz[l]);
    }
    p->cache_ok = 0; /* modes may have changed */
    return changed;
}

int bg_nstates(const bg_prog *p) { return p->nx; }
const char *bg_state_name(const bg_prog *p, int i) { return p->xname[i]; }
const char *bg_state_unit(const bg_prog *p, int i) { return p->xunit[i]; }
int bg_state_node(const bg_prog *p, int i) { return p->xnode[i]; }
int bg_n_inertia(const bg_prog *p) { return p->nI; }
int bg_eliminated(const bg_prog *p) { return p->nD; }
int bg_bond_effort_receiver(const bg_prog *p, int b) { return p->erecv[b]; }

void bg_initial_state(const bg_prog *p, double *x0)
{
    memcpy(x0, p->x0, sizeof(double) * (size_t)p->nx);
}

const double *bg_last_xdot(const bg_prog *p) { return p->xd; }
double bg_effort(const bg_prog *p, int b) { return p->vsg[EV(b)] * p->vs[p->vroot[EV(b)]]; }
double bg_flow(const bg_prog *p, int b) { return p->vsg[FV(b)] * p->vs[p->vroot[FV(b)]]; }

double bg_node_flow(const bg_prog *p, int id) { return p->nf_sg[id] * p->vs[p->nf_slot[id]]; }

double bg_node_effort(const bg_prog *p, int id) { return p->ne_sg[id] * p->vs[p->ne_slot[id]]; }

/* (sgn * e) * f, as the bond variables give it */
double bg_node_power(const bg_prog *p, int id)
{
    return p->ne_sg[id] * p->vs[p->ne_slot[id]] * (p->nfr_sg[id] * p->vs[p->nf_slot[id]]);
}

double bg_stored_energy(bg_prog *p, const double *x)
{
    const bg_graph *g = p->g;
    double E = 0;
    int nI = p->nI;
    for (int k = 0; k < nI; k++) {
        double f;
        if (p->minv) {
            f = 0;
            for (int j = 0; j < nI; j++) f += p->minv[k * nI + j] * x[j];
        } else {
            f = x[k] * p->invI[k];
        }
        E += 0.5 * f * x[k];
    }
    for (int c = 0; c < p->nC; c++) {
        int xi = nI + c;
        const node *n = &g->nodes[p->xnode[xi]];
        if (n->law) {
            if (n->law->cls->stored) E += n->law->cls->stored(n->law, x[xi], NULL);
        } else {
            E += 0.5 * n->value * x[xi] * x[xi];
        }
    }
    return E;
}

void bg_describe(const bg_prog *p, sl_buf *out)
{
    const bg_graph *g = p->g;
    sl_buf_printf(out, "causality: %d bonds, %d states (%d momenta, %d displacements, %d law "
                  "states), %d eliminated inertia(s)\n",
                  g->nbd, p->nx, p->nI, p->nC, p->nZ, p->nD);
    for (int i = 0; i < g->nn; i++) {
        const node *n = &g->nodes[i];
        if (n->kind != BG_I && n->kind != BG_C && n->kind != BG_R) continue;
        int b = n->bonds[0];
        const char *j = bond_junction_name(g, b);
        if (n->kind == BG_I) {
            if (p->erecv[b] == i) {
                sl_buf_printf(out, "  I  %-14s integral causality at %s\n", n->name, j);
            } else {
                int d = 0;
                while (d < p->nD && p->dnode[d] != i) d++;
                sl_buf_printf(out, "  I  %-14s DERIVATIVE causality at %s: eliminated, folded "
                              "into",
                              n->name, j);
                for (int k = 0; k < p->nI; k++) {
                    double gk = p->G[d * p->nI + k];
                    if (fabs(gk) > 1e-12)
                        sl_buf_printf(out, " %s (x%.6g^2 = %.6g kg*m^2)",
                                      g->nodes[p->inode[k]].name, gk, n->value * gk * gk);
                }
                sl_buf_puts(out, "\n");
            }
        } else if (n->kind == BG_C) {
            sl_buf_printf(out, "  C  %-14s integral causality at %s%s\n", n->name, j,
                          n->law ? " (law)" : "");
        } else {
            sl_buf_printf(out, "  R  %-14s %s causality at %s%s%s\n", n->name,
                          p->erecv[b] != i ? "resistance (flow in, effort out)"
                                           : "conductance (effort in, flow out)",
                          j, n->law ? ", law " : "", n->law ? n->law->cls->name : "");
        }
    }
}

void bg_state_atol(const bg_prog *p, double atol_flow, double atol_effort, double *atol)
{
    const bg_graph *g = p->g;
    for (int k = 0; k < p->nI; k++) atol[k] = atol_flow * p->mass[k * p->nI + k];
    for (int c = 0; c < p->nC; c++) {
        const node *n = &g->nodes[p->xnode[p->nI + c]];
        atol[p->nI + c] = atol_effort / (n->law ? (n->law->p[0] > 0 ? n->law->p[0] : 1) : n->value);
    }
    for (int l = 0; l < p->nlaw; l++) {
        const bg_law *L = g->nodes[p->lawnode[l]].law;
        for (int k = 0; k < L->cls->nstates; k++) {
            double zs = L->zscale[k < 4 ? k : 3];
            atol[p->lawz[l] + k] = atol_effort * (zs > 0 ? zs : 1e-3);
        }
    }
}

/* ---- introspection ------------------------------------------------------ */

int bg_nops(const bg_prog *p) { return p->nops; }

void bg_op(const bg_prog *p, int i, bg_opinfo *o)
{
    const op *x = &p->ops[i];
    static const int map[] = {BG_OP_LIN,    BG_OP_IFLOW,  BG_OP_CEFF,  BG_OP_CLAW,  BG_OP_SRC,
                              BG_OP_RLIN_E, BG_OP_RLIN_F, BG_OP_RLAW,  BG_OP_TFMOD, BG_OP_DSLOT,
                              BG_OP_LIN,    BG_OP_LIN};
    memset(o, 0, sizeof *o);
    o->kind = map[x->type];
    o->dst = x->dst;
    o->a = x->type == OP_COPY || x->type == OP_SCALE ? 0 : x->a;
    o->n = x->n;
    o->sgn = x->sgn;
    o->pw = x->pw;
    o->node = x->node;
    o->c = x->c;
    o->src = p->lsrc + x->off;
    o->coef = p->lc + x->off;
    if (x->type == OP_RLAW || x->type == OP_CLAW) {
        o->law_index = x->li;
        o->law_state = p->lawz[x->li];
    }
}

void bg_deriv(const bg_prog *p, int i, int *var, int *sgn)
{
    *var = p->dvar[i];
    *sgn = p->dsg[i];
}

const double *bg_mass_inverse(const bg_prog *p) { return p->minv; }
const double *bg_inv_inertia(const bg_prog *p) { return p->invI; }
int bg_ncompliances(const bg_prog *p) { return p->nC; }
int bg_nlaws(const bg_prog *p) { return p->nlaw; }

const bg_law *bg_law_at(const bg_prog *p, int li, int *nodeid, int *zi)
{
    if (nodeid) *nodeid = p->lawnode[li];
    if (zi) *zi = p->lawz[li];
    return p->g->nodes[p->lawnode[li]].law;
}

int bg_node_signal(const bg_graph *g, int id, bg_signal *out)
{
    const node *n = &g->nodes[id];
    if (!n->has_sig) return 0;
    *out = n->sig;
    return 1;
}

