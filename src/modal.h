/*
** modal.h -- linearisation and modal analysis of a compiled bond graph.
**
** A = df/dx by central differences on bg_rhs at an operating point (t, x),
** with the laws' modes frozen as they are (a stuck penalty clutch linearises
** to its slope kf, a slipping one to its constant kinetic torque, a one-way
** clutch to ko/co when engaged and to nothing when free). B = df/du for the
** model's sources (Se/Sf), perturbing each source's value. Eigenvalues and
** right eigenvectors with LAPACKE_dgeev: natural frequency |lambda|/2pi,
** damping ratio -Re(lambda)/|lambda| and the dominant members of each mode by
** their share of the mode's energy (momenta p^2/m, displacements k q^2).
**
** The gearbox helpers simulate the built-in gearbox to each gear state
** (low gear: one-way clutch engaged and clutch open, at shift.start - 0.01 s;
** slipping: mid inertia phase; high gear: clutch locked, at sim.end) and
** analyse there.
**
** Ownership: modal_result owns its arrays; free with modal_result_free.
*/
#ifndef SL_MODAL_H
#define SL_MODAL_H

#include "bg.h"
#include "scenario.h"

#define MODAL_NDOM 3

/* One eigenvalue (oscillatory modes: the one with Im > 0 of the pair). */
typedef struct modal_mode {
    double re, im;            /* eigenvalue, 1/s */
    double freq_hz;           /* undamped natural frequency |lambda|/(2 pi); 0 if real */
    double damped_hz;         /* Im(lambda)/(2 pi) */
    double zeta;              /* damping ratio -Re/|lambda| (1 for a real decay) */
    double tau_s;             /* time constant -1/Re for real eigenvalues, else 0 */
    int oscillatory;
    int ndom;
    int dom_state[MODAL_NDOM];    /* dominant states, by energy share */
    double dom_share[MODAL_NDOM];
    char members[192];        /* "J_sun 61%, J_p1 22%, K_m1 9%" */
} modal_mode;

/* Model input perturbed for B: a source node and its current signal
** (sig.fn may be NULL for a constant source, whose B column is then left 0). */
typedef struct modal_input {
    int node;
    bg_signal sig;
    const char *name;
} modal_input;

typedef struct modal_result {
    char label[64];           /* "low gear (OWC engaged, clutch open)" */
    double t_op;
    int n, nu;
    double *x;                /* operating point, n */
    double *A;                /* n x n, row-major */
    double *B;                /* n x nu, row-major (NULL when nu == 0) */
    char **state;             /* state names (copies) */
    char **input;             /* input names (copies) */
    modal_mode *modes;        /* oscillatory modes by frequency, then real ones */
    int nmodes, nosc;
} modal_result;

/* A = df/dx at (t, x) into A (n x n row-major). */
void modal_linearise(bg_prog *p, double t, const double *x, double *A);

/* Linearises, builds B for the inputs, and computes the modes. label is
** copied. Returns 0 or -1 with e (LAPACK failure). */
int modal_analyse(bg_prog *p, bg_graph *g, const modal_input *in, int nu, double t,
                  const double *x, const char *label, modal_result *r, sl_err *e);
void modal_result_free(modal_result *r);

/* Eigen-analysis of an n x n matrix alone (used by the above and by tests):
** fills the modes of r (r->n = n must be set, r->A is read). */
int modal_eigen(modal_result *r, bg_prog *p, sl_err *e);

/* The built-in gearbox of case c: simulates it and analyses the low-gear,
** slipping and high-gear states into out[0..2] (out must hold 3). Returns
** the number of results (3) or -1 with e. D (may be NULL) receives the
** derived parameters (closed-form shuffle_hz for comparison). */
int modal_gearbox(const sc_case *c, modal_result *out, gb_derived *D, sl_err *e);

/* Formatting: the modal table of n results (text, HTML <table>, LaTeX
** tabular) and the A/B matrices of one result (text or LaTeX). Appends to
** out. max_modes limits rows per result (0 = all). */
void modal_table_text(const modal_result *r, int n, int max_modes, sl_buf *out);
void modal_table_html(const modal_result *r, int n, int max_modes, sl_buf *out);
void modal_table_latex(const modal_result *r, int n, int max_modes, sl_buf *out);
void modal_matrices_text(const modal_result *r, sl_buf *out);
void modal_matrices_latex(const modal_result *r, sl_buf *out);

/* The mode of r nearest target_hz among oscillatory modes (or NULL). */
const modal_mode *modal_nearest(const modal_result *r, double target_hz);

#endif
