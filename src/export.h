/*
** export.h -- `shiftlab export`: writes a case's model as a standalone Python
** (SciPy) or Octave/MATLAB script, generated from the compiled bond graph.
**
** The script holds the case's resolved parameters (as comments) and element
** values, the state equations as the engine evaluates them (one statement per
** op of the compiled program, bond efforts e<b> and flows f<b>, named states
** with units), the nonlinear laws with their discrete modes (friction clutch:
** stuck / forward / backward slip; one-way clutch: engaged / free; load;
** motor PI), the input schedule tables, and a driver that integrates like
** sim.c: BDF (SciPy solve_ivp with method BDF, or Octave ode15s) with the same
** rtol, per-state atol, max step and BDF order limit; segments split at the
** schedule breakpoints; the laws' root functions as terminal events, the
** modes updated at the first point past each crossing and the integrator
** restarted. It writes a CSV with the columns of trajectory.csv (GB_COLUMNS)
** on the same uniform grid (sim.output_dt).
**
** Running the script:
**   python3 CASE.py [-o trajectory.csv] [--stats] [--max-order N]
**   octave --no-gui -q CASE.m [-o trajectory.csv] [--stats]
** --stats prints one JSON line on stdout: solve CPU/wall seconds (integration
** plus output sampling, without interpreter start-up and CSV writing),
** steps, right-hand-side evaluations, events.
*/
#ifndef SL_EXPORT_H
#define SL_EXPORT_H

#include "scenario.h"
#include "util.h"

enum { EXPORT_PYTHON = 1, EXPORT_OCTAVE = 2, EXPORT_C = 3 };

/* Builds the case's model (gb_model_build: gb_desc + trb_build) and appends the script in language lang
** (EXPORT_PYTHON, EXPORT_OCTAVE or EXPORT_C) to out. Returns 0, or -1 with e filled
** (SL_EXIT_INPUT: the model does not build, an unknown language, or a law or
** signal the exporter cannot express). out is owned by the caller; on failure
** it may hold a partial script. */
int export_case(const sc_case *c, int lang, sl_buf *out, sl_err *e);

/* Language from its name: "python" / "py" -> EXPORT_PYTHON, "octave" /
** "matlab" / "m" -> EXPORT_OCTAVE, "c" -> EXPORT_C; 0 when unknown. */
int export_lang(const char *name);

#endif
