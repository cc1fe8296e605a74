/*
** rsvg_lazy.c -- librsvg loaded by the first SVG picture drawn into report.pdf
** or report.png (render/rlayout.c) instead of with the drawing module.
**
** librsvg and what it brings (libxml2, ICU, gdk-pixbuf, libstdc++, ...) cost
** ~14 ms of CPU to load, ~3 % of `shiftlab plot`, which never reads an SVG.
** shiftlab-render.so is linked without it (Makefile: LAZY_RENDER_PKGS) and
** these three functions, with the installed header's prototypes, forward to
** the library's own, looked up once (pthread_once). If it cannot be loaded,
** one line says so and rsvg_handle_new_from_file returns NULL with a GError,
** which rlayout.c reports as an unreadable picture. Same pattern as
** render/av_lazy.c.
*/
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>

#include <librsvg/rsvg.h>

static const char RSVG_SONAME[] = "librsvg-2.so.2";

static struct {
    RsvgHandle *(*new_from_file)(const gchar *filename, GError **error);
    gboolean (*intrinsic_px)(RsvgHandle *handle, gdouble *w, gdouble *h);
    gboolean (*render_document)(RsvgHandle *handle, cairo_t *cr, const RsvgRectangle *viewport,
                                GError **error);
} rsv;

static pthread_once_t rsv_once = PTHREAD_ONCE_INIT;

static void rsv_load(void)
{
    void *h = dlopen(RSVG_SONAME, RTLD_NOW | RTLD_LOCAL); /* stays open */
    if (!h) {
        fprintf(stderr, "shiftlab: cannot load %s: %s\n", RSVG_SONAME, dlerror());
        return;
    }
    *(void **)&rsv.new_from_file = dlsym(h, "rsvg_handle_new_from_file");
    *(void **)&rsv.intrinsic_px = dlsym(h, "rsvg_handle_get_intrinsic_size_in_pixels");
    *(void **)&rsv.render_document = dlsym(h, "rsvg_handle_render_document");
}

RsvgHandle *rsvg_handle_new_from_file(const gchar *filename, GError **error)
{
    pthread_once(&rsv_once, rsv_load);
    if (!rsv.new_from_file) {
        g_set_error(error, G_FILE_ERROR, G_FILE_ERROR_NOSYS, "%s is not loaded", RSVG_SONAME);
        return NULL;
    }
    return rsv.new_from_file(filename, error);
}

gboolean rsvg_handle_get_intrinsic_size_in_pixels(RsvgHandle *handle, gdouble *out_width,
                                                  gdouble *out_height)
{
    pthread_once(&rsv_once, rsv_load);
    return rsv.intrinsic_px ? rsv.intrinsic_px(handle, out_width, out_height) : FALSE;
}

gboolean rsvg_handle_render_document(RsvgHandle *handle, cairo_t *cr,
                                     const RsvgRectangle *viewport, GError **error)
{
    pthread_once(&rsv_once, rsv_load);
    if (!rsv.render_document) {
        g_set_error(error, G_FILE_ERROR, G_FILE_ERROR_NOSYS, "%s is not loaded", RSVG_SONAME);
        return FALSE;
    }
    return rsv.render_document(handle, cr, viewport, error);
}
