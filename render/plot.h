/*
** plot.h -- publication figures drawn with Cairo (geometry) and Pango (text).
**
** A figure is a rows x cols grid of panels. Each panel has axes with "nice"
** ticks (extended Wilkinson), minor ticks, an optional grid, a title, axis
** labels (Pango markup: "ω<sub>out</sub> (rad/s)"), a panel letter, series
** (lines), bands (translucent area between two curves), vertical markers, a
** legend placed where it covers the least data, and an optional inset that
** magnifies a window. One drawing routine feeds PNG, SVG and PDF.
**
** Units. width/height are PNG pixels; `scale` is the dpi-style factor: at 1.0
** a pixel is 1/100 inch, so a 12 pt label is 12*100/72 = 16.7 px, and fonts and
** line widths grow with scale. SVG and PDF have the same layout, with a page of
** width_px*72/(100*scale) points (16 x 10 in for the default 1600 x 1000).
**
** Reproducibility. The module loads DejaVu Sans itself (fontmap.h: FONT_DIR, default
** /usr/share/fonts/truetype/dejavu, into a private fontconfig configuration that
** holds nothing else), with hint metrics off, hint style none and grey
** antialiasing, so the same input gives the same PNG pixels on the same machine.
** PDFs carry a fixed creation date.
**
** Ownership. The figure owns its panels and copies every string and array
** given to it; callers keep ownership of what they pass. Panels are borrowed
** pointers, valid until plot_fig_free.
**
** Errors. Functions that can fail return 0 or -1 and fill the sl_err (code
** SL_EXIT_INPUT for bad arguments, files or fonts); constructors return NULL.
** Data problems that are not errors (a series with no finite point) are
** warnings: the series is drawn as a "no data" note and counted.
**
** Threads. The font map is shared process-wide and created on first use; do
** not render figures from several threads at once.
*/
#ifndef SL_PLOT_H
#define SL_PLOT_H

#include <stddef.h>

#include "util.h"

typedef struct plot_fig plot_fig;
typedef struct plot_panel plot_panel;

enum {
    PLOT_DEFAULT_WIDTH = 1600, /* px at scale 1 */
    PLOT_DEFAULT_HEIGHT = 1000,
    PLOT_MAX_GRID = 8,         /* rows and cols are each 1..PLOT_MAX_GRID */
    PLOT_NSTYLES = 42          /* 7 colours x 6 dash patterns, all distinct */
};

/* Where a legend or an inset goes inside the axes. AUTO picks the corner with
** the least data ink under the box (a legend may then move outside on the
** right when every corner is crowded). OUTSIDE_RIGHT is for legends only;
** NONE hides the legend. */
typedef enum plot_loc {
    PLOT_LOC_AUTO = 0,
    PLOT_LOC_UPPER_RIGHT,
    PLOT_LOC_UPPER_LEFT,
    PLOT_LOC_LOWER_LEFT,
    PLOT_LOC_LOWER_RIGHT,
    PLOT_LOC_OUTSIDE_RIGHT,
    PLOT_LOC_NONE
} plot_loc;

/* {============================ axes algorithms ============================ */

/* Tick labelling result. Ticks are start + i*step for i in [0, count).
** Labels print value / 10^exp10 with `precision` decimals; exp10 is 0 unless
** the values are very large or very small, in which case the axis shows a
** "×10^exp10" multiplier once. `minor` is the number of minor intervals per
** major step (ticks at step/minor). */
typedef struct plot_ticks {
    double start;
    double step;
    int count;
    int precision;
    int exp10;
    int minor;
} plot_ticks;

/* Nice ticks for the data range [lo, hi] with about `target` labels (>= 2),
** by the extended Wilkinson algorithm (Talbot, Lin and Hanrahan, 2010:
** simplicity, coverage, density, Q = 1, 5, 2, 2.5, 4, 3). lo > hi is swapped;
** a degenerate range (lo == hi, or a span below 1e-12 relative) is widened
** around the value first. Returns 0, or -1 if lo or hi is not finite, target <
** 2 or out is NULL (then *out is untouched). */
int plot_nice_ticks(double lo, double hi, int target, plot_ticks *out);

/* Formats the label of value v (normally start + i*step) the way the axis
** shows it: fixed notation with t->precision decimals after dividing by
** 10^t->exp10, a true minus sign (U+2212), and "0" for values within a tiny
** fraction of a step of zero. Always NUL-terminates buf (n > 0). */
void plot_tick_label(const plot_ticks *t, double v, char *buf, size_t n);

/* M4 decimation: splits [x0, x1] into ncols equal columns and, per column,
** keeps the first, minimum-y, maximum-y and last point, in their original
** order, dropping duplicates; so every peak survives and the polyline through
** the output is a subsequence of the input. Non-finite points are skipped
** (callers split lines at NaNs before calling). x should be non-decreasing:
** points outside [x0, x1] fall into the first or last column and a point that
** goes backwards joins the current column, so the output never exceeds
** 4*ncols points. ox and oy must hold 4*ncols doubles each. Returns the number
** of output points (0 for n == 0, ncols < 1, x1 <= x0 or non-finite x0/x1). */
size_t plot_m4(const double *x, const double *y, size_t n, double x0, double x1, int ncols,
               double *ox, double *oy);

/* Colour of a style as 0..1 RGB (Okabe-Ito palette: blue, vermillion, bluish
** green, reddish purple, orange, sky blue, black). Style s uses colour s % 7
** and dash pattern s % 6 (solid, dashed, dotted, dash-dot, long dash,
** dash-dot-dot); negative styles are taken modulo as well. */
void plot_style_rgb(int style, double rgb[3]);

/* }========================================================================= */

/* {=============================== figures ================================= */

/* Creates a figure of rows x cols panels. width_px/height_px <= 0 mean the
** default 1600 x 1000 multiplied by scale; scale <= 0 means 1. Limits: 1..8
** rows and cols, 64..16384 px each way, scale 0.1..20. Returns NULL with e
** filled on bad arguments or when the font cannot be loaded. Free with
** plot_fig_free. */
plot_fig *plot_fig_new(int rows, int cols, int width_px, int height_px, double scale, sl_err *e);

/* Frees the figure, its panels and all copied data, and sets *f to NULL.
** Accepts f == NULL and *f == NULL. */
void plot_fig_free(plot_fig **f);

int plot_fig_width(const plot_fig *f);
int plot_fig_height(const plot_fig *f);

/* Panel at (row, col), 0-based, row 0 at the top; NULL when out of range.
** Owned by the figure. */
plot_panel *plot_fig_panel(plot_fig *f, int row, int col);

/* Warnings collected while adding data (series or bands without a finite
** point). plot_fig_warning returns message i (0-based; only the first 16 are
** kept, the count keeps counting) or NULL. */
int plot_fig_warning_count(const plot_fig *f);
const char *plot_fig_warning(const plot_fig *f, int i);

/* }========================================================================= */

/* {=============================== panels ================================== */

/* Texts are Pango markup (<sub>, <sup>, <i>, <b>, entities); NULL or "" clears.
** Invalid markup returns -1 with the parser's message in e and leaves the old
** text. The letter ("(a)") is drawn bold at the panel's top left. */
int plot_panel_set_title(plot_panel *p, const char *markup, sl_err *e);
int plot_panel_set_xlabel(plot_panel *p, const char *markup, sl_err *e);
int plot_panel_set_ylabel(plot_panel *p, const char *markup, sl_err *e);
int plot_panel_set_letter(plot_panel *p, const char *markup, sl_err *e);

/* Axis limits. NAN means automatic: the finite data range (series, bands and,
** for x, markers) plus 3 % (x) or 5 % (y) padding. If both are given, lo < hi
** is required (-1 otherwise); infinities are rejected. */
int plot_panel_set_xlim(plot_panel *p, double lo, double hi, sl_err *e);
int plot_panel_set_ylim(plot_panel *p, double lo, double hi, sl_err *e);

/* Light grid lines at the major ticks (off by default). */
void plot_panel_set_grid(plot_panel *p, int on);

/* Legend position (default PLOT_LOC_AUTO). */
void plot_panel_set_legend(plot_panel *p, plot_loc loc);

/* Adds a line through (x[i], y[i]), copied. A non-finite x or y breaks the
** line. label (markup, may be NULL for no legend entry) and style as in
** plot_style_rgb. A series with no finite point is accepted: it is not drawn,
** its legend entry reads "<label> (no data)" (a centred "no data: <label>"
** note is drawn instead when the panel has nothing else to show or no
** legend), and a figure warning is recorded. Returns -1 for n > 0 with NULL
** arrays or for invalid markup (nothing is added then). */
int plot_panel_add_series(plot_panel *p, const double *x, const double *y, size_t n,
                          const char *label, int style, sl_err *e);

/* Adds a translucent filled band between ylo and yhi over x (all copied),
** in the colour of `style`, with thin edges; a non-finite value breaks the
** band. Drawn under the series. Same contract as plot_panel_add_series. */
int plot_panel_add_band(plot_panel *p, const double *x, const double *ylo, const double *yhi,
                        size_t n, const char *label, int style, sl_err *e);

/* Adds a vertical dashed marker line at x with a small label (markup, may be
** NULL) at the top of the axes, e.g. "shift start". x must be finite. */
int plot_panel_add_vline(plot_panel *p, double x, const char *label, sl_err *e);

/* Adds an inset that magnifies the window wx0..wx1, wy0..wy1 (wy0/wy1 NAN: from
** the data inside the x window, with padding) in corner `where` (AUTO: the
** corner with the least data that does not cover the window itself; NONE or
** OUTSIDE_RIGHT are rejected). The window is marked in the main axes with a
** thin rectangle. Requires finite wx0 < wx1 and, if both y are given, wy0 < wy1.
** A second call replaces the first. */
int plot_panel_set_inset(plot_panel *p, double wx0, double wx1, double wy0, double wy1,
                         plot_loc where, sl_err *e);

/* Number of series/bands of this panel that had no finite data. */
int plot_panel_no_data(const plot_panel *p);

/* Geometry of the last render, in PNG pixel coordinates (x, y, w, h with y
** down), for tests and for callers that annotate images: the plot area, the
** legend box (and the location chosen), the inset box (and its corner). Each
** returns -1 before the first render or when the item is not shown. */
int plot_panel_area(const plot_panel *p, double r[4]);
int plot_panel_legend_box(const plot_panel *p, double r[4], plot_loc *where);
int plot_panel_inset_box(const plot_panel *p, double r[4], plot_loc *where);

/* }========================================================================= */

/* {=============================== output ================================== */

/* Write callback: receives the file in pieces; returns 0, or non-zero to
** abort the write (the plot_fig_write_*_to call then returns -1). */
typedef int (*plot_write_fn)(void *ctx, const unsigned char *data, size_t n);

/* Render and write to a file, atomically (temporary name in the same
** directory, renamed on success; on failure nothing new is left at path and
** e->msg starts with the path). PNG is 8-bit RGB (Up filter, zlib RLE: fast,
** lossless). SVG is cairo's output plus an invisible text layer (see below).
** PDF has a fixed creation date. Vector outputs always draw dense series
** through plot_m4 at the plot width in px; PNG does so above 4 points per
** pixel column and strokes in chunks of 1000 points otherwise. Every write
** renders the figure again (so a figure can be changed and re-written).
** Return 0 or -1 with e filled. */
int plot_fig_write_png(plot_fig *f, const char *path, sl_err *e);
int plot_fig_write_svg(plot_fig *f, const char *path, sl_err *e);
int plot_fig_write_pdf(plot_fig *f, const char *path, sl_err *e);

/* The same output streamed to fn(ctx, ...). SVG text layer: cairo 1.16 draws
** glyphs as <symbol>/<use> shapes, so the SVG would contain no words. Just
** before </svg> the module adds <g id="plot-text" fill-opacity="0"> with one
** <text> per drawn string (titles, labels, ticks, legend entries, notes) in its
** plain form at its position and size: invisible, but searchable, selectable
** and readable by screen readers and tests. */
int plot_fig_write_png_to(plot_fig *f, plot_write_fn fn, void *ctx, sl_err *e);
int plot_fig_write_svg_to(plot_fig *f, plot_write_fn fn, void *ctx, sl_err *e);
int plot_fig_write_pdf_to(plot_fig *f, plot_write_fn fn, void *ctx, sl_err *e);

/* Releases the process-wide font map (optional, for leak checkers at exit);
** the next figure loads it again. */
void plot_release_fonts(void);

/* }========================================================================= */

#endif
