/*
** trans_build.h -- the bond graph of any transmission description
** (trans.h), and its shift scheduler.
**
** Graph: one 1-junction with an I element per shaft (the members' inertias,
** planet orbit masses on the carriers, drums, the engine on the input; or
** the shaft's given inertia_total), one per planet type (N planets lumped,
** absolute speed); every mesh a 0-junction of its deflection rate in the
** carrier frame (physics.md 1.1) with a spring (ISO 6336 c_gamma_alpha, N
** meshes in parallel, or given) and a damper (a damping ratio on the two
** wheels' reduced mass, or given); grounded shafts are zero-flow sources;
** clutches are law-driven R elements on the relative speed of their shafts,
** brakes on their shaft's speed, one-way clutches the ratchet law of
** physics.md 3; the input is an effort source (engine torque schedule), or a
** speed source / a PI speed-governed motor on its rotor (feed-forward table)
** through an input shaft ("shaft_in"); the output drives a load inertia
** ("J_out", with its drag "R_out") through the output shaft ("drive"), or with
** a vehicle the wheels through the final drive and the half-shafts, with
** rolling, grade and drag loads. Drags are R elements only when positive.
**
** The node order is fixed, and with it the state order (bg.h): per gearset
** its sun shaft(s), its planets, its carrier shaft, its ring shaft (each
** shaft once, with its drag); the shafts no set reaches; the load inertia;
** the input; per gearset its meshes and planet bearings; the elements in
** description order; the output. A one-set transmission names its planets
** p1/p2, meshes m1.. and bearings pb1/pb2 (more sets: PS1.p1, m_PS1_1,
** PS1.pb1). For the study's gearbox translated by gb_desc.c this is the
** graph, names and state order its own builder had (gb_desc.h).
**
** Scheduler: for each shift of the drive, from the gear table (offgoing and
** oncoming elements) and a rigid reduced model of the transmission:
** fill (the oncoming element's fill delay), torque phase (oncoming
** capacity ramps to the level the inertia phase needs while the offgoing
** capacity ramps from 1.3 x its static torque to zero; a one-way clutch
** overruns by itself), inertia phase (held level plus a slip-tracking term
** that brings the oncoming slip linearly to zero at start + duration),
** then full capacity; optional input torque reduction in the inertia phase.
** That is the order of power-on upshifts and power-off downshifts (a
** power-off downshift may add drive.torque_blip_Nm in its inertia phase).
** Power-on downshifts (kickdown) and power-off upshifts run the inertia
** phase first: the offgoing element drops to the level the reduced model
** asks for so the engine torque (or drag) moves the input to the new
** synchronous speed over (1 - torque_phase_fraction) x duration, its slip
** tracking a reference that rises linearly to the estimated slip at sync;
** then, in the torque phase, the oncoming element takes the torque at zero
** slip while the offgoing one ramps to zero at start + duration (power-on:
** the input torque reduction applies in this handover instead).
** The rigid pre-simulation (explicit Euler, 1 ms) that estimates the speeds
** at the shifts runs only as far as the last shift whose schedule reads them
** (none when every oncoming element is a one-way clutch or has its own
** capacity_schedule, as in the study's gearbox), and takes the input torque
** once per span where it is provably constant: the same values, fewer steps'
** work.
*/
#ifndef SL_TRANS_BUILD_H
#define SL_TRANS_BUILD_H

#include "bg.h"
#include "laws.h"
#include "trans.h"

#define TRB_MAXWIN 32

/* A shift element's law: the friction clutch of laws.h with a capacity
** that may add K*(|w| - ref(t)) inside slip-tracking windows. */
typedef struct trb_claw {
    bg_law base;              /* first: the engine sees a bg_law */
    int nwin;
    double t0[TRB_MAXWIN], t1[TRB_MAXWIN], K[TRB_MAXWIN];
    double r1[TRB_MAXWIN];    /* reference at t1 (0: the oncoming's slip falls to zero;
                              ** an offgoing element's slip rises to r1) */
    double cap_max;
    double mu;                /* friction_factor: scales the commanded torque (0 = 1) */
} trb_claw;

typedef struct trb_phase {
    double start, fill_end, torque_end, lock_design, t_ff, k_gain, s0_est;
    int order;                /* TR_TORQUE_FIRST or TR_INERTIA_FIRST */
    double sync_design;       /* inertia phase first: designed end of the inertia phase */
    double t_off, s1_est;     /* inertia phase first: offgoing level and its slip at sync */
} trb_phase;

typedef struct tr_model {
    /* the small fields a build and a solve use first, then the laws and the
    ** arrays whose first items are used, the signal tables (4 KiB each)
    ** after them: a build touches few pages (a first touch is a fault) */
    const tr_desc *t;
    bg_graph *g;
    bg_prog *prog;
    int j_shaft[TR_MAX_SHAFTS], n_shaft_I[TR_MAX_SHAFTS];
    int n_planet_I[TR_MAX_SETS][2];
    int j_planet[TR_MAX_SETS][2], j_load;  /* planet and load 1-junctions (j_load -1: vehicle) */
    int n_elem[TR_MAX_ELEMS];
    int n_src, n_load, n_kout, n_rout, n_load_I;
    int n_kin, n_rin, n_motor_I;  /* input shaft spring/damper, motor rotor (-1 if none) */
    int n_mesh_K[TR_MAX_SETS][4], n_mesh_R[TR_MAX_SETS][4];  /* every mesh's spring, damper */
    int n_R[96], nR;
    int x_load;               /* state index of the load (wheel) momentum */
    unsigned win_mask;        /* bit k: claw[k] has slip-tracking windows */
    int has_torque;           /* torque and blip are built (else nothing reads them) */
    double J_shaft[TR_MAX_SHAFTS], J_planet[TR_MAX_SETS][2], J_load;  /* scaled */
    double sd, sk, si;        /* the description's damping, stiffness, inertia scale factors */
    int nbreaks;
    bg_law load;
    bg_law law[TR_MAX_ELEMS];     /* a one-way clutch's law, or the laws.h clutch of an element
                                  ** with a capacity_schedule (the others: claw[k]) */
    double breaks[256];
    trb_phase ph[TR_MAX_SHIFTS];
    sl_sig cap[TR_MAX_ELEMS];     /* every element's capacity (a few points each) */
    sl_sig torque, blip;          /* torque: the cut factor of the inertia phases; blip: N*m
                                  ** added to the engine torque (power-off downshifts) */
    sl_sig load_ramp;
    sl_sig speed;                 /* drive.input = speed | motor: the source's (set) speed */
    bg_law motor;                 /* drive.input = motor: its law and feed-forward torque */
    sl_sig motor_ff;
    trb_claw claw[TR_MAX_ELEMS];  /* the scheduled elements' laws */
} tr_model;

/* Builds and compiles the graph and the schedule of t (which must outlive
** m); m must be zeroed and is not movable afterwards. Returns 0 or -1 with e
** (SL_EXIT_INPUT: a shift needing more than its element's capacity, ...). */
int trb_build(const tr_desc *t, tr_model *m, sl_err *e);
void trb_free(tr_model *m);

/* Engine torque at time t: the drive's profile (or ramp) times the cut of
** the shifts, plus the blips of power-off downshifts (a model with an engine
** input, or has_torque). */
double trb_input_torque(const tr_model *m, double t);

/* Capacity of element k at time t for slip w and hold state z (for tests). */
double trb_capacity(const trb_claw *c, double t, double w, double z);

#endif
