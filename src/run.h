/*
** run.h -- runs the cases of a scenario: builds each gearbox model,
** integrates it, streams DIR/cases/CASE/trajectory.csv, computes the metrics,
** the shift phases and the energy ledger, writes metrics.json, scenario.ini,
** and DIR/manifest.json. Cases run in parallel threads (-j N); a failed case
** is recorded in the manifest and does not stop the others.
*/
#ifndef SL_RUN_H
#define SL_RUN_H

#include "scenario.h"
#include "sim.h"

#define SL_VERSION "0.1.0"

typedef struct run_metrics {
    double steady_low[6], steady_high[6];   /* sun, planet1, planet2, carrier, ring, output */
    double overshoot_pct, peak_output, shift_start, lockup_time, shift_duration;
    double settling_time, peak_accel, peak_jerk, clutch_energy;
    double torque_phase_end, inertia_phase_s, torque_phase_s;
    /* energy ledger, J */
    double W_motor, W_load, dE_stored, residual, residual_pct;
    double diss[24];
    char diss_name[24][24];
    int ndiss;
    sim_stats st;
    int nstates;
} run_metrics;

typedef struct run_case_result {
    int ok;
    int netlist;            /* a netlist model: m holds no gearbox metrics */
    int code;               /* SL_EXIT_* on failure */
    char error[1200];
    run_metrics m;
    int dup_of;             /* compact: 1 + the index of the earlier case with the same
                               resolved parameters whose results this one shares; 0 none */
} run_case_result;

typedef struct run_opts {
    const char *outdir;
    int jobs;
    int quiet;
    const char *cmdline;
    int compact;            /* a report: trajectories as trajectory.csv.gz, and a gearbox
                               case whose resolved parameters equal an earlier case's is
                               not run again (its manifest entry names that trajectory) */
} run_opts;

/* Runs every case; results[] has s->ncases entries (caller allocates).
** Returns 0 if every case succeeded and every file was written, else the
** worst exit code (SL_EXIT_SOLVER for a solver failure, SL_EXIT_INPUT for a
** case's bad input or an output that cannot be written), with e->code the
** same and e->msg the first failed case's message (or the write error).
** Output files are atomic. */
int run_scenario(const scenario *s, const run_opts *o, run_case_result *results, sl_err *e);

/* The solver settings of a case (sim.*) as CVODE options over [0, t_end]
** with the per-state tolerances atol (owned by the caller); the caller adds
** breakpoints and quadratures. Shared by the gearbox, netlist and
** transmission runners. */
sim_opts run_sim_opts(const sc_sim *S, double t_end, const double *atol);

/* Runs one case in memory only (no files): for tests and benchmarks. The
** callback, if given, receives each output row (GB_NCOLS values). */
int run_case_mem(const sc_case *c, run_metrics *m,
                 void (*row_cb)(void *ctx, const double *row), void *ctx, sl_err *e);

/* The exported C program's work (export --format c, run with --no-output),
** in process: the model built, integrated, and every output row sampled and
** passed to row_cb (GB_NCOLS values) -- no metrics, no energy ledger, no
** files. The benchmarks compare it with that program's solve (same work on
** both sides); st gets the solver's statistics. */
int run_case_rows(const sc_case *c, void (*row_cb)(void *ctx, const double *row), void *ctx,
                  sim_stats *st, sl_err *e);

/* The text of CASE/metrics.json for a gearbox case (for the study layer). */
void run_metrics_json(sl_buf *b, const sc_case *c, const run_metrics *m);

/* Names of the metrics' steady-state members. */
extern const char *const RUN_MEMBERS[6];

#endif
