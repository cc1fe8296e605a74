/*
** trans_report.h -- the report section of a transmission scenario: a
** schematic of the transmission drawn with Cairo/Pango (gearsets with their
** member ports, shafts as coloured buses, clutches, brakes and one-way
** clutches between them), the engagement chart (gear x element), the ratio
** table with steps and spread, the open-element slip and planet spin tables
** per unit input speed, and per case the steady ratios between shifts and a
** per-shift scorecard read from cases/CASE/metrics.json.
*/
#ifndef SL_TRANS_REPORT_H
#define SL_TRANS_REPORT_H

#include "rlayout.h"
#include "run.h"
#include "scenario.h"
#include "trans.h"

/* Draws t's schematic as a PNG at path (atomically). Returns 0 or -1 with e. */
int trrep_schematic(const tr_desc *t, const char *path, sl_err *e);

/* Writes outdir/transmission/schematic.png and appends the section's HTML
** (text escaped) to html; img is the schematic's src (relative path or data
** URI, from the caller). Returns 0 or -1 with e. */
int trrep_html(const scenario *s, const run_case_result *res, const char *outdir,
               const char *img, sl_buf *html, sl_err *e);

/* The per-shift scorecard of one case for the PDF and PNG reports: a table
** at L's cursor, one row per shift (from -> to, offgoing -> oncoming
** element, phase order, lock-up, duration, torque and inertia phase,
** overshoot, torque hole, peak jerk, friction energy of all elements) read
** from metrics_path (cases/CASE/metrics.json); a row is marked failed when
** the shift locked up 5 % or more away from its duration. Returns the rows
** drawn, or -1 with e when the file cannot be read. */
int trrep_scorecard_rl(rl *L, const tr_desc *t, const char *metrics_path, double size,
                       sl_err *e);

#endif
