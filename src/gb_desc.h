/*
** gb_desc.h -- the study's gearbox ([gearbox]/paper keys, gb_params) as one
** instance of the transmission description (trans.h), built by the one
** bond-graph builder (trb_build, trans_build.h), with the study's columns
** (GB_COLUMNS) mapped from the built model.
**
** gb_desc() is the translator: gb_derive (ISO 6336 geometry, inertias,
** stiffness, damping, the scalings s_damp/s_stiff/s_inertia and the clutch
** schedule's held torque) is its derivation step, and every derived value is
** handed to the description as a given value, so the description carries no
** study special case:
**   gearset DP   double_pinion, the gear data; given lumped mesh stiffness and
**                damping (gb_derived k_mesh, c_mesh), planet inertias (N J),
**                planet bearing drag
**   shafts       sun (input), carrier, ring (output), each with its given
**                inertia (J_total) and bearing drag
**   elements     CL clutch ring-carrier with the derived capacity_schedule,
**                its torque lag tau and friction_factor; OWC carrier-housing
**   gears        1 = OWC, 2 = CL; drive: 1>2 at shift.start over shift.duration
**   drive        Scheme A: input = speed (ramp to input.speed over
**                input.launch) through the input shaft; Scheme B: input =
**                motor (PI on its rotor, feed-forward torque table derived
**                from the held torque and the load law); the output shaft
**                with the driveline to the load inertia (drag), load law
**                T0 + c1 w + c2 w|w| switched on over the launch.
** The description's own scale factors stay 1 (gb_derive applies the
** study's). trb_build then emits exactly the graph the study's own builder did (same
** nodes, names, bonds and order, hence the same 12/13/14 states in the same
** order: p.J_sun p.J_p1 p.J_p2 p.J_carrier p.J_ring p.J_out, q.K_shaft_in
** q.K_m1..3 q.K_drive, the law states), so the trajectories are unchanged.
*/
#ifndef SL_GB_DESC_H
#define SL_GB_DESC_H

#include "gearbox.h"
#include "trans_build.h"

/* Fills t (which must be zeroed) from P and its derivation D. Returns 0 or -1 with e. */
int gb_desc(const gb_params *P, const gb_derived *D, tr_desc *t, sl_err *e);

/* A study case built by trb_build, with the node ids and signals its
** columns, ledger, exports and modal analysis read. */
typedef struct gb_model {
    gb_params P;
    gb_derived D;
    tr_desc *t;               /* the description (heap) */
    bg_graph *g;              /* = tm.g */
    bg_prog *prog;            /* = tm.prog */
    sl_sig *s_in, *s_cap, *s_load, *s_tff;  /* input speed, clutch capacity, load ramp,
                                             ** motor feed-forward (NULL in Scheme A) */
    const bg_law *clutch, *owc;
    /* node ids */
    int n_src, n_sun, n_p1, n_p2, n_car, n_ring, n_out;
    int n_clutch, n_owc, n_load, n_kin, n_kout, n_rout, n_m[3], n_rm[3], x_out;
    const int *n_Rs;          /* dissipative elements for the ledger (tm.n_R) */
    int nR;
    const double *breaks;     /* schedule breakpoints (tm.breaks) */
    int nbreaks;
    int probes_set;           /* gb_model_sample's probes are set (bg_set_probes) */
    tr_model tm;              /* the one builder's model of t (last: its tables are large) */
} gb_model;

/* gb_derive, gb_desc, trb_build. m must be zeroed; not movable afterwards. */
int gb_model_build(const gb_params *P, gb_model *m, sl_err *e);
void gb_model_free(gb_model *m);

/* The output rows (GB_NCOLS values each, GB_COLUMNS order) at n points
** (t[r], x + r * nstates) into rows + r * GB_NCOLS. */
void gb_model_sample(gb_model *m, int n, const double *t, const double *x, double *rows);

#endif
