/*
** trans_run.h -- runs a case of a transmission scenario: builds the graph
** (trans_build.h), integrates it with the case's [sim] settings and writes
**   CASE_DIR/trajectory.csv  time_s, gear, SHAFT_rad_s..., GEARSET.MEMBER_rad_s...,
**                            GEARSET.PLANET_rad_s... (relative to the carrier),
**                            ELEMENT.torque_Nm, ELEMENT.slip_rad_s, ELEMENT.mode
**                            (0 open, 1 slipping, 2 locked) per element,
**                            input_torque_Nm, output_torque_Nm, output_accel_rad_s2,
**                            [vehicle_speed_m_s, vehicle_accel_m_s2]
**   CASE_DIR/metrics.json    {"case", "model": "transmission", "gears": [steady
**                            ratios between the shifts], "shifts": [... with "class"
**                            and "order" of each], "energy",
**                            "solver"}
** All files are written atomically.
*/
#ifndef SL_TRANS_RUN_H
#define SL_TRANS_RUN_H

#include "scenario.h"
#include "sim.h"
#include "trans.h"

/* One shift's measured metrics. */
typedef struct trun_shift {
    int from, to;
    int order;                /* TR_TORQUE_FIRST or TR_INERTIA_FIRST (the schedule's) */
    double start, lockup, duration, designed, torque_phase, inertia_phase;
    double overshoot_pct, torque_hole_pct, peak_jerk;
    double friction_J[TR_MAX_ELEMS];
} trun_shift;

/* A steady interval between shifts. */
typedef struct trun_gear {
    int gear;
    double t0, t1, ratio, table, err_pct;
} trun_gear;

typedef struct trun_result {
    int nshifts, nsteady;
    trun_shift sh[TR_MAX_SHIFTS];
    trun_gear st[TR_MAX_SHIFTS + 1];
    double W_motor, W_load, dE, diss, residual, residual_pct;
    int nstates;
    sim_stats st_solver;
    int ncols;
} trun_result;

/* Runs case c of transmission scenario s. case_dir NULL: in memory only.
** row_cb (may be NULL) gets every output row (*ncols values, names in
** trun_columns). Returns 0 or -1 with e. */
int trun_case(const scenario *s, const sc_case *c, const char *case_dir, trun_result *r,
              void (*row_cb)(void *ctx, const double *row, int ncols), void *ctx, sl_err *e);

/* The same with the description t (the case's transmission: tr_for_case,
** or a study sample's tr_parse_over), which must outlive the call. */
int trun_case_desc(const scenario *s, const tr_desc *t, const sc_case *c, const char *case_dir,
                   trun_result *r, void (*row_cb)(void *ctx, const double *row, int ncols),
                   void *ctx, sl_err *e);

/* The trajectory column names of a transmission (heap array of heap
** strings; free with trun_columns_free, which accepts an empty list). */
void trun_columns(const tr_desc *t, char ***names, int *n);
void trun_columns_free(char ***names, int *n);

#endif
