/*
** glr.c -- headless GL context: OSMesa backend, multisample FBO, top-down
** read-back. The backend-specific part is the `backend` section (create,
** destroy); everything after it is plain GL 3.3 and shared by any backend.
**
** OSMesa facts used (render-notes.md (a)): OSMesaCreateContextAttribs with a
** CORE profile 3.3 request gives 4.5 Core on llvmpipe; the OSMesa visual has no
** multisampling, so we render into our own 4x FBO and resolve into a
** single-sample FBO; OSMesa copies its own colour buffer into the user buffer on
** glFinish, so that buffer is kept tiny (we never draw into FBO 0).
**
** Resolve and read-back: the colour samples live in a multisample TEXTURE, and
** glr_read resolves them with its own small shader pass (average of the
** samples, rows flipped to top-down, channels swizzled to the requested byte
** order) into a single-sample renderbuffer that glReadPixels copies as RGBA --
** a plain copy. On llvmpipe this costs a third of glBlitFramebuffer's resolve
** (which goes through the generic blitter), and no CPU flip or swizzle remains.
*/
#include "glr.h"

#include <GL/osmesa.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define OSM_BUF 16 /* side of OSMesa's (unused) window-system buffer */

struct glr_ctx {
    glr_backend backend;
    int w, h, samples;
    OSMesaContext osm;
    unsigned char *osm_buf;
    GLuint fbo_ms, tex_ms, rb_depth_ms; /* (multisample) draw target */
    GLuint fbo_rs, rb_color_rs;         /* resolved single-sample target */
    GLuint prog_resolve, vao_empty;     /* resolve pass */
    GLint u_swizzle;
};

static void set_env_defaults(void)
{
    if (!getenv("GALLIUM_DRIVER")) setenv("GALLIUM_DRIVER", "llvmpipe", 0);
    if (!getenv("LP_NUM_THREADS")) {
        long n = sysconf(_SC_NPROCESSORS_ONLN);
        if (n < 1) n = 1;
        if (n > 8) n = 8;
        char buf[16];
        snprintf(buf, sizeof buf, "%ld", n);
        setenv("LP_NUM_THREADS", buf, 0);
    }
}

/* {====================================================================
** The OSMesa calls (libOSMesa is loaded by glr_gl.c with the first context)
** ===================================================================== */

static struct {
    __typeof__(&OSMesaCreateContextAttribs) create;
    __typeof__(&OSMesaMakeCurrent) make_current;
    __typeof__(&OSMesaDestroyContext) destroy;
    __typeof__(&OSMesaPixelStore) pixel_store;
} osm_fn;

/* The OSMesa calls of the backend, from the library glr_gl_load opened. */
static int osm_load(sl_err *e)
{
    if (glr_gl_load(e) != 0) return -1;
    void *f[4];
    static const char *const NAMES[4] = {"OSMesaCreateContextAttribs", "OSMesaMakeCurrent",
                                         "OSMesaDestroyContext", "OSMesaPixelStore"};
    for (int i = 0; i < 4; i++)
        if (!(f[i] = glr_gl_sym(NAMES[i], e))) return -1;
    memcpy(&osm_fn.create, &f[0], sizeof osm_fn.create);
    memcpy(&osm_fn.make_current, &f[1], sizeof osm_fn.make_current);
    memcpy(&osm_fn.destroy, &f[2], sizeof osm_fn.destroy);
    memcpy(&osm_fn.pixel_store, &f[3], sizeof osm_fn.pixel_store);
    return 0;
}

/* }==================================================================== */

/* {====================================================================
** Backend: OSMesa
** ===================================================================== */

static int osmesa_create(glr_ctx *c, sl_err *e)
{
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0,
                           OSMESA_STENCIL_BITS, 0, OSMESA_ACCUM_BITS, 0,
                           OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    if (osm_load(e) != 0) return -1;
    c->osm = osm_fn.create(attribs, NULL);
    if (!c->osm)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "glr: OSMesaCreateContextAttribs failed (need a GL "
                         "3.3 core profile; GALLIUM_DRIVER=%s)", getenv("GALLIUM_DRIVER"));
    c->osm_buf = sl_calloc(OSM_BUF * OSM_BUF, 4);
    if (!osm_fn.make_current(c->osm, c->osm_buf, GL_UNSIGNED_BYTE, OSM_BUF, OSM_BUF))
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "glr: OSMesaMakeCurrent failed");
    osm_fn.pixel_store(OSMESA_Y_UP, 0);
    return 0;
}

static void osmesa_destroy(glr_ctx *c)
{
    if (c->osm) osm_fn.destroy(c->osm);
    c->osm = NULL;
    free(c->osm_buf);
    c->osm_buf = NULL;
}

/* }==================================================================== */

/* Resolve pass: one triangle covering the viewport; each pixel averages its
** samples (texelFetch, fixed order, so the result is deterministic), reads
** the source row upside down and writes .rgba or .bgra. */
static const char *RESOLVE_VS =
    "#version 330 core\n"
    "void main(){ vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));\n"
    "  gl_Position = vec4(p, 0.0, 1.0); }\n";

static const char *RESOLVE_FS_MS = /* after "#version" and "#define NSAMPLES n" */
    "uniform sampler2DMS uTex; uniform int uSwizzle; out vec4 frag;\n"
    "void main(){ ivec2 sz = textureSize(uTex);\n"
    "  ivec2 q = ivec2(int(gl_FragCoord.x), sz.y - 1 - int(gl_FragCoord.y));\n"
    "  vec4 c = vec4(0.0);\n"
    "  for (int i = 0; i < NSAMPLES; i++) c += texelFetch(uTex, q, i);\n"
    "  c *= 1.0 / float(NSAMPLES); c.a = 1.0;\n"
    "  frag = uSwizzle != 0 ? c.bgra : c; }\n";

static const char *RESOLVE_FS_1 =
    "#version 330 core\n"
    "uniform sampler2D uTex; uniform int uSwizzle; out vec4 frag;\n"
    "void main(){ ivec2 sz = textureSize(uTex, 0);\n"
    "  ivec2 q = ivec2(int(gl_FragCoord.x), sz.y - 1 - int(gl_FragCoord.y));\n"
    "  vec4 c = texelFetch(uTex, q, 0); c.a = 1.0;\n"
    "  frag = uSwizzle != 0 ? c.bgra : c; }\n";

static int make_fbos(glr_ctx *c, sl_err *e)
{
    GLint maxs = 1;
    glGetIntegerv(GL_MAX_SAMPLES, &maxs);
    if (c->samples > maxs) c->samples = maxs;
    if (c->samples < 1) c->samples = 1;
    int ms = c->samples > 1;
    GLenum tgt = ms ? GL_TEXTURE_2D_MULTISAMPLE : GL_TEXTURE_2D;

    glGenFramebuffers(1, &c->fbo_ms);
    glGenTextures(1, &c->tex_ms);
    glGenRenderbuffers(1, &c->rb_depth_ms);
    glBindFramebuffer(GL_FRAMEBUFFER, c->fbo_ms);
    glBindTexture(tgt, c->tex_ms);
    if (ms) {
        glTexImage2DMultisample(tgt, c->samples, GL_RGBA8, c->w, c->h, GL_TRUE);
    } else {
        glTexImage2D(tgt, 0, GL_RGBA8, c->w, c->h, 0, GL_RGBA, GL_UNSIGNED_BYTE, NULL);
        glTexParameteri(tgt, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTexParameteri(tgt, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    }
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, tgt, c->tex_ms, 0);
    glBindRenderbuffer(GL_RENDERBUFFER, c->rb_depth_ms);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, ms ? c->samples : 0, GL_DEPTH_COMPONENT24,
                                     c->w, c->h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                              c->rb_depth_ms);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "glr: multisample framebuffer incomplete");

    glGenFramebuffers(1, &c->fbo_rs);
    glGenRenderbuffers(1, &c->rb_color_rs);
    glBindFramebuffer(GL_FRAMEBUFFER, c->fbo_rs);
    glBindRenderbuffer(GL_RENDERBUFFER, c->rb_color_rs);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, c->w, c->h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                              c->rb_color_rs);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "glr: resolve framebuffer incomplete");

    char fs[1024];
    if (ms)
        snprintf(fs, sizeof fs, "#version 330 core\n#define NSAMPLES %d\n%s", c->samples,
                 RESOLVE_FS_MS);
    else
        snprintf(fs, sizeof fs, "%s", RESOLVE_FS_1);
    c->prog_resolve = glr_program(RESOLVE_VS, fs, e);
    if (!c->prog_resolve) return -1;
    c->u_swizzle = glGetUniformLocation(c->prog_resolve, "uSwizzle");
    glUseProgram(c->prog_resolve);
    glUniform1i(glGetUniformLocation(c->prog_resolve, "uTex"), 0);
    glUseProgram(0);
    glGenVertexArrays(1, &c->vao_empty);

    glBindFramebuffer(GL_FRAMEBUFFER, c->fbo_ms);
    GLenum err = glGetError();
    if (err != GL_NO_ERROR)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "glr: GL error 0x%x creating framebuffers", err);
    return 0;
}

glr_ctx *glr_create(glr_backend backend, int w, int h, int samples, sl_err *e)
{
    if (w < 1 || h < 1 || w > 8192 || h > 8192) {
        sl_seterr(e, SL_EXIT_INPUT, "glr: invalid size %dx%d (1..8192)", w, h);
        return NULL;
    }
    if (backend == GLR_BACKEND_AUTO) backend = GLR_BACKEND_OSMESA;
    if (backend != GLR_BACKEND_OSMESA) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "glr: backend %d not available", (int)backend);
        return NULL;
    }
    set_env_defaults();
    glr_ctx *c = sl_calloc(1, sizeof *c);
    c->backend = backend;
    c->w = w;
    c->h = h;
    c->samples = samples;
    if (osmesa_create(c, e) != 0 || make_fbos(c, e) != 0) {
        glr_free(&c);
        return NULL;
    }
    return c;
}

void glr_free(glr_ctx **pc)
{
    if (!pc || !*pc) return;
    glr_ctx *c = *pc;
    if (c->osm) {
        if (c->fbo_ms) glDeleteFramebuffers(1, &c->fbo_ms);
        if (c->fbo_rs) glDeleteFramebuffers(1, &c->fbo_rs);
        if (c->tex_ms) glDeleteTextures(1, &c->tex_ms);
        GLuint rbs[2] = {c->rb_depth_ms, c->rb_color_rs};
        glDeleteRenderbuffers(2, rbs);
        if (c->prog_resolve) glDeleteProgram(c->prog_resolve);
        if (c->vao_empty) glDeleteVertexArrays(1, &c->vao_empty);
    }
    osmesa_destroy(c);
    free(c);
    *pc = NULL;
}

int glr_width(const glr_ctx *c) { return c->w; }
int glr_height(const glr_ctx *c) { return c->h; }
int glr_samples(const glr_ctx *c) { return c->samples; }
const char *glr_renderer(const glr_ctx *c)
{
    (void)c;
    const GLubyte *s = glGetString(GL_RENDERER);
    return s ? (const char *)s : "?";
}

int glr_begin(glr_ctx *c)
{
    glBindFramebuffer(GL_FRAMEBUFFER, c->fbo_ms);
    glViewport(0, 0, c->w, c->h);
    return GLR_OK;
}

int glr_read(glr_ctx *c, glr_format fmt, unsigned char *dst, size_t stride, sl_err *e)
{
    if (stride < (size_t)c->w * 4 || stride % 4)
        return sl_seterr(e, SL_EXIT_INPUT, "glr: stride too small or not a multiple of 4"),
               GLR_ERR_ARG;
    /* resolve + flip + swizzle in one pass into the single-sample target */
    glBindFramebuffer(GL_FRAMEBUFFER, c->fbo_rs);
    glViewport(0, 0, c->w, c->h);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glDepthMask(GL_FALSE);
    glUseProgram(c->prog_resolve);
    glUniform1i(c->u_swizzle, fmt == GLR_BGRA);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(c->samples > 1 ? GL_TEXTURE_2D_MULTISAMPLE : GL_TEXTURE_2D, c->tex_ms);
    glBindVertexArray(c->vao_empty);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glDepthMask(GL_TRUE);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glPixelStorei(GL_PACK_ROW_LENGTH, (GLint)(stride / 4));
    glReadPixels(0, 0, c->w, c->h, GL_RGBA, GL_UNSIGNED_BYTE, dst);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, c->fbo_ms);
    GLenum err = glGetError();
    if (err != GL_NO_ERROR)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "glr: GL error 0x%x in read-back", err), GLR_ERR_GL;
    return GLR_OK;
}

static GLuint compile(GLenum type, const char *src, sl_err *e)
{
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[800];
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        sl_seterr(e, SL_ERR_UNAVAILABLE, "glr: %s shader: %s",
                  type == GL_VERTEX_SHADER ? "vertex" : "fragment", log);
        glDeleteShader(s);
        return 0;
    }
    return s;
}

GLuint glr_program(const char *vs, const char *fs, sl_err *e)
{
    GLuint v = compile(GL_VERTEX_SHADER, vs, e);
    if (!v) return 0;
    GLuint f = compile(GL_FRAGMENT_SHADER, fs, e);
    if (!f) { glDeleteShader(v); return 0; }
    GLuint p = glCreateProgram();
    glAttachShader(p, v);
    glAttachShader(p, f);
    glLinkProgram(p);
    glDeleteShader(v);
    glDeleteShader(f);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[800];
        glGetProgramInfoLog(p, sizeof log, NULL, log);
        sl_seterr(e, SL_ERR_UNAVAILABLE, "glr: link: %s", log);
        glDeleteProgram(p);
        return 0;
    }
    return p;
}
