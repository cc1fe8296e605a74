/*
** fontmap.c -- the private DejaVu font map of figures and reports (fontmap.h).
*/
#include "fontmap.h"

#include <stdlib.h>

#include <fontconfig/fontconfig.h>
#include <pango/pangocairo.h>
#include <pango/pangofc-fontmap.h>

#ifndef FONT_DIR
#define FONT_DIR "/usr/share/fonts/truetype/dejavu"
#endif

PangoFontMap *font_map_new(const char *const *files, size_t n, unsigned required,
                           const char *what, sl_err *e)
{
    FcConfig *cfg = FcConfigCreate();
    if (!cfg) {
        sl_seterr(e, SL_EXIT_INPUT, "fontconfig: cannot create a configuration");
        return NULL;
    }
    for (size_t i = 0; i < n; i++) {
        char *path = sl_aprintf("%s/%s", FONT_DIR, files[i]);
        FcBool ok = FcConfigAppFontAddFile(cfg, (const FcChar8 *)path);
        if (!ok && i < 32 && (required >> i & 1u)) {
            sl_seterr(e, SL_EXIT_INPUT, "%s: cannot load the %s font (install fonts-dejavu-core)",
                      path, what);
            free(path);
            FcConfigDestroy(cfg);
            return NULL;
        }
        free(path);
    }
    PangoFontMap *fm = pango_cairo_font_map_new_for_font_type(CAIRO_FONT_TYPE_FT);
    if (!fm || !PANGO_IS_FC_FONT_MAP(fm)) {
        if (fm) g_object_unref(fm);
        FcConfigDestroy(cfg);
        sl_seterr(e, SL_EXIT_INPUT, "pango: no FreeType/fontconfig font map available");
        return NULL;
    }
    pango_fc_font_map_set_config(PANGO_FC_FONT_MAP(fm), cfg);
    FcConfigDestroy(cfg); /* the font map holds its own reference */
    return fm;
}
