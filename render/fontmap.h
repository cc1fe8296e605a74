/*
** fontmap.h -- a Pango font map over a private fontconfig configuration that
** holds only the given DejaVu files (FONT_DIR, default
** /usr/share/fonts/truetype/dejavu), so no system font can change a figure's
** or a report's pixels. Used by plot.c (figures) and rlayout.c (reports).
*/
#ifndef SHIFTLAB_FONTMAP_H
#define SHIFTLAB_FONTMAP_H

#include <stddef.h>

#include <pango/pango.h>

#include "util.h"

/* A new font map over files[0..n-1] (names in FONT_DIR). A file whose bit is
** set in `required` must load, else NULL with e naming the file, `what` (the
** "figure" or "report" font) and the package; the others are optional. The
** caller owns the map (g_object_unref). */
PangoFontMap *font_map_new(const char *const *files, size_t n, unsigned required,
                           const char *what, sl_err *e);

#endif
