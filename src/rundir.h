/*
** rundir.h -- the one reader of a run directory, beside its writer
** (src/run.c). The layout run.c writes:
**
**   DIR/manifest.json              tool, version, scenario, columns, and per
**                                  case: id, group, status "ok" | "failed",
**                                  error and exit_code when failed
**   DIR/scenario.ini               the resolved scenario (bases and --set)
**   DIR/cases/ID/trajectory.csv    uniform output grid, GB_COLUMNS; a report
**                                  writes trajectory.csv.gz instead (the
**                                  same text, gzip), and a case whose
**                                  resolved parameters equal an earlier
**                                  case's has none: its manifest entry's
**                                  "trajectory" names that case's file
**   DIR/cases/ID/metrics.json      shift metrics, energy ledger, solver stats
**   DIR/cases/ID/scenario.ini      the case's resolved parameters
**
** Figures, animation, compare and the report read through here, so they
** agree on what a run directory holds: a case without a "status" is a
** malformed manifest, not an ok (or a failed) case.
*/
#ifndef SL_RUNDIR_H
#define SL_RUNDIR_H

#include "csv.h"
#include "json.h"
#include "scenario.h"

typedef struct rd_case {
    char *id;            /* safe name (sl_safe_name) */
    char *group;         /* "" when absent */
    int ok;              /* status "ok"; else "failed" */
    char *error;         /* failed: the run's message ("" when absent) */
    int exit_code;       /* failed: SL_EXIT_* the case gave (0 when absent) */
} rd_case;

typedef struct rundir {
    char *dir;
    char *manifest;      /* DIR/manifest.json */
    char *scenario;      /* the "scenario" path the run was given, or NULL */
    char *scenario_name; /* or NULL */
    char *command;       /* the command line, or NULL */
    rd_case *cases;      /* in manifest order */
    int ncases;
} rundir;

/* Reads DIR/manifest.json. Returns 0, or -1 with e (SL_EXIT_INPUT):
** DIR is not a directory, the manifest is missing or malformed, a case has
** a missing or unsafe id, no status (or one that is neither "ok" nor
** "failed"), or is listed twice. Messages name manifest.json:LINE. On
** failure *r is empty; rd_close is safe either way. */
int rd_open(const char *dir, rundir *r, sl_err *e);
void rd_close(rundir *r);

/* Index of case id, or -1. */
int rd_find(const rundir *r, const char *id);
/* Index of the first case with status ok, or -1. */
int rd_first_ok(const rundir *r);

/* DIR/FILE (rd_dir_file) and DIR/cases/ID/FILE (rd_case_file); caller frees. */
char *rd_dir_file(const char *dir, const char *file);
char *rd_case_file(const char *dir, const char *id, const char *file);

/* DIR/scenario.ini, loaded (no overrides). NULL with e when absent or bad. */
scenario *rd_scenario(const char *dir, sl_err *e);
/* The file holding case id's trajectory (caller frees): DIR/cases/ID/
** trajectory.csv when it exists, else the manifest entry's "trajectory"
** (cases/OTHER/trajectory.csv[.gz], nothing else is accepted), else
** DIR/cases/ID/trajectory.csv.gz when it exists, else the .csv path (so a
** reader's error names the file a run writes). NULL for an unsafe id. */
char *rd_trajectory_path(const char *dir, const char *id);
/* Reads a trajectory file as text: a name ending in .gz is inflated
** (gz.h), anything else read as it is (sl_read_file's contract; max_bytes
** caps the text). */
char *rd_read_text(const char *path, size_t max_bytes, size_t *len, sl_err *e);
/* rd_read_text + sl_table_parse (sl_table_read's contract, either format). */
int rd_table_read(const char *path, sl_table *t, sl_err *e);
/* The case's trajectory (rd_trajectory_path) into *t (rd_table_read). */
int rd_trajectory(const char *dir, const char *id, sl_table *t, sl_err *e);
/* DIR/cases/ID/metrics.json, parsed (must be an object). NULL with e. */
json *rd_metrics(const char *dir, const char *id, sl_err *e);

#endif
