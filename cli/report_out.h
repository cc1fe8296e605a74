/*
** report_out.h -- the outputs of `shiftlab report` beyond index.html, all
** laid out from the one content tree of report_data(): JUnit XML
** (--junit FILE), the one-page PNG summary DIR/report.png (always; --page
** a4|letter|16:9) and the multi-page PDF DIR/report.pdf (--pdf).
*/
#ifndef SL_REPORT_OUT_H
#define SL_REPORT_OUT_H

#include "cli.h"
#include "report.h"

/* Writes what a asks for from in and data (report_data's tree). Prints the verdict summary ("cases: ...;
** limits: ...; study: N rows, F failed, S informational") to stderr unless
** quiet; report.png unless png_done. Returns 0, or the exit code of the first failure (2 when an output
** cannot be written); *study_fail gets the failing study rows. */
int report_outputs(const cli_args *a, const report_in *in, const tmpl_val *data, int png_done,
                   int *study_fail);

/* DIR/report.png alone (report_outputs does it unless png_done): the report
** draws it while its animation process runs, since the summary page shows
** nothing of the animation. 0 or the exit code, with a message on stderr. */
int report_png_out(const cli_args *a, const report_in *in, const tmpl_val *data);

#endif
