/*
** scene.c -- meshes, camera and Blinn-Phong drawing of the gear set.
**
** Meshes are flat triangle lists (position + normal, float) built on the CPU
** from gear.c outlines: side walls with smooth normals along the curved flanks
** and hard edges at the tip and root corners, and annular caps triangulated
** between the outline and a concentric circle (every outline is star-shaped
** with a monotone polar angle, so matching each outline vertex with the circle
** point at the same angle gives valid quads). Lighting is two-sided (the
** normal is flipped towards the viewer in the fragment shader), so winding
** order does not matter.
*/
#include "scene.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "glr.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* {====================================================================
** CPU meshes
** ===================================================================== */

typedef struct mesh {
    size_t n, cap; /* vertices; 6 floats each */
    float *v;
} mesh;

static void mesh_vert(mesh *m, double x, double y, double z, double nx, double ny, double nz)
{
    if (m->n == m->cap) {
        m->cap = m->cap ? 2 * m->cap : 1024;
        m->v = sl_reallocarray(m->v, m->cap, 6 * sizeof(float));
    }
    float *p = m->v + 6 * m->n++;
    p[0] = (float)x; p[1] = (float)y; p[2] = (float)z;
    p[3] = (float)nx; p[4] = (float)ny; p[5] = (float)nz;
}

/* One triangle with per-vertex normals; the vertex order is fixed so that the
** triangle is counter-clockwise seen from the side its normals point to (so
** back-face culling works without tracking winding by hand). */
static void tri(mesh *m, const double a[6], const double b[6], const double c[6])
{
    double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    double gx = uy * vz - uz * vy, gy = uz * vx - ux * vz, gz = ux * vy - uy * vx;
    double nx = a[3] + b[3] + c[3], ny = a[4] + b[4] + c[4], nz = a[5] + b[5] + c[5];
    if (gx * gx + gy * gy + gz * gz == 0) return; /* degenerate */
    if (gx * nx + gy * ny + gz * nz < 0) { const double *t = b; b = c; c = t; }
    mesh_vert(m, a[0], a[1], a[2], a[3], a[4], a[5]);
    mesh_vert(m, b[0], b[1], b[2], b[3], b[4], b[5]);
    mesh_vert(m, c[0], c[1], c[2], c[3], c[4], c[5]);
}

/* Quad a-b-c-d as two triangles. */
static void quad(mesh *m, const double a[6], const double b[6], const double c[6],
                 const double d[6])
{
    tri(m, a, b, c);
    tri(m, a, c, d);
}

/* Side wall of a closed outline from z0 to z1; `outward` is the sign that makes
** the right-hand normal of a counter-clockwise outline point away from the
** material (+1 for an external boundary, -1 for a hole or the ring's teeth). */
static void wall(mesh *m, const double *xy, size_t n, double z0, double z1, double outward)
{
    double *nrm = sl_malloc(n * 2 * sizeof(double));
    for (size_t i = 0; i < n; i++) {
        size_t j = (i + 1) % n;
        double dx = xy[2 * j] - xy[2 * i], dy = xy[2 * j + 1] - xy[2 * i + 1];
        double l = hypot(dx, dy);
        if (l == 0) l = 1;
        nrm[2 * i] = outward * dy / l;
        nrm[2 * i + 1] = -outward * dx / l;
    }
    const double smooth = cos(35.0 * M_PI / 180.0);
    for (size_t i = 0; i < n; i++) {
        size_t j = (i + 1) % n, ip = (i + n - 1) % n, jn = (j + 1) % n;
        double nx = nrm[2 * i], ny = nrm[2 * i + 1];
        double ax = nx, ay = ny, bx = nx, by = ny; /* normals at the two ends */
        if (nrm[2 * ip] * nx + nrm[2 * ip + 1] * ny > smooth) {
            ax = nx + nrm[2 * ip]; ay = ny + nrm[2 * ip + 1];
            double l = hypot(ax, ay); ax /= l; ay /= l;
        }
        if (nrm[2 * j] * nx + nrm[2 * j + 1] * ny > smooth) {
            bx = nx + nrm[2 * j]; by = ny + nrm[2 * j + 1];
            double l = hypot(bx, by); bx /= l; by /= l;
        }
        (void)jn;
        double x0 = xy[2 * i], y0 = xy[2 * i + 1], x1 = xy[2 * j], y1 = xy[2 * j + 1];
        double A[6] = {x0, y0, z0, ax, ay, 0}, B[6] = {x1, y1, z0, bx, by, 0};
        double C[6] = {x1, y1, z1, bx, by, 0}, D[6] = {x0, y0, z1, ax, ay, 0};
        quad(m, A, B, C, D);
    }
    free(nrm);
}

/* Annular cap at height z between the outline and the circle of radius rc,
** normal (0,0,nz). */
static void cap(mesh *m, const double *xy, size_t n, double rc, double z, double nz)
{
    for (size_t i = 0; i < n; i++) {
        size_t j = (i + 1) % n;
        double x0 = xy[2 * i], y0 = xy[2 * i + 1], x1 = xy[2 * j], y1 = xy[2 * j + 1];
        double t0 = atan2(y0, x0), t1 = atan2(y1, x1);
        double c0x = rc * cos(t0), c0y = rc * sin(t0), c1x = rc * cos(t1), c1y = rc * sin(t1);
        double A[6] = {x0, y0, z, 0, 0, nz}, B[6] = {x1, y1, z, 0, 0, nz};
        double C[6] = {c1x, c1y, z, 0, 0, nz}, D[6] = {c0x, c0y, z, 0, 0, nz};
        quad(m, A, B, C, D);
    }
}

static double *circle(double cx, double cy, double r, size_t n)
{
    double *xy = sl_malloc(n * 2 * sizeof(double));
    for (size_t i = 0; i < n; i++) {
        double t = 2 * M_PI * i / n;
        xy[2 * i] = cx + r * cos(t);
        xy[2 * i + 1] = cy + r * sin(t);
    }
    return xy;
}

/* Cylinder (wall plus the +z end disc; the -z end never faces the camera) of
** radius r from z0 to z1. */
static void cylinder(mesh *m, double cx, double cy, double r, double z0, double z1, size_t n)
{
    double *xy = circle(cx, cy, r, n);
    wall(m, xy, n, z0, z1, 1);
    for (size_t i = 0; i < n; i++) {
        size_t j = (i + 1) % n;
        double A[6] = {cx, cy, z1, 0, 0, 1}, B[6] = {xy[2 * i], xy[2 * i + 1], z1, 0, 0, 1};
        double C[6] = {xy[2 * j], xy[2 * j + 1], z1, 0, 0, 1};
        tri(m, A, B, C);
    }
    free(xy);
}

/* Annulus plate between radii r0 < r1 from z0 to z1. */
static void annulus(mesh *m, double r0, double r1, double z0, double z1, size_t n)
{
    double *in = circle(0, 0, r0, n), *out = circle(0, 0, r1, n);
    wall(m, out, n, z0, z1, 1);
    wall(m, in, n, z0, z1, -1);
    cap(m, out, n, r0, z1, 1);
    free(in);
    free(out);
}

/* External gear body with a bore: toothed wall, bore wall and the +z face (the
** -z faces of all parts look away from the fixed camera and are not built). */
static void gear_body(mesh *m, const gear_poly *p, double rbore, double z0, double z1)
{
    wall(m, p->xy, p->n, z0, z1, 1);
    cap(m, p->xy, p->n, rbore, z1, 1);
    double *b = circle(0, 0, rbore, 96);
    wall(m, b, 96, z0, z1, -1);
    free(b);
}

/* Ring body: internal toothed wall, outer rim, +z face. */
static void ring_body(mesh *m, const gear_poly *p, double rout, double z0, double z1)
{
    wall(m, p->xy, p->n, z0, z1, -1);
    cap(m, p->xy, p->n, rout, z1, 1);
    double *o = circle(0, 0, rout, 360);
    wall(m, o, 360, z0, z1, 1);
    free(o);
}

/* }==================================================================== */

/* {====================================================================
** Matrices
** ===================================================================== */

static void mat_mul(const double a[16], const double b[16], double out[16])
{
    double r[16];
    for (int c = 0; c < 4; c++)
        for (int rr = 0; rr < 4; rr++) {
            double s = 0;
            for (int k = 0; k < 4; k++) s += a[k * 4 + rr] * b[c * 4 + k];
            r[c * 4 + rr] = s;
        }
    memcpy(out, r, sizeof r);
}

static void vnorm(double v[3])
{
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0) { v[0] /= l; v[1] /= l; v[2] /= l; }
}

static void cross(const double a[3], const double b[3], double o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

void scene_camera_matrices(const scene_camera *cam, int w, int h, double view[16],
                           double proj[16])
{
    double f[3] = {cam->target[0] - cam->eye[0], cam->target[1] - cam->eye[1],
                   cam->target[2] - cam->eye[2]};
    vnorm(f);
    double s[3], u[3];
    cross(f, cam->up, s);
    vnorm(s);
    cross(s, f, u);
    memset(view, 0, 16 * sizeof(double));
    view[0] = s[0]; view[4] = s[1]; view[8] = s[2];
    view[1] = u[0]; view[5] = u[1]; view[9] = u[2];
    view[2] = -f[0]; view[6] = -f[1]; view[10] = -f[2];
    view[12] = -(s[0] * cam->eye[0] + s[1] * cam->eye[1] + s[2] * cam->eye[2]);
    view[13] = -(u[0] * cam->eye[0] + u[1] * cam->eye[1] + u[2] * cam->eye[2]);
    view[14] = f[0] * cam->eye[0] + f[1] * cam->eye[1] + f[2] * cam->eye[2];
    view[15] = 1;
    double aspect = (double)w / h, t = 1.0 / tan(cam->fovy / 2);
    double n = cam->znear, fa = cam->zfar;
    memset(proj, 0, 16 * sizeof(double));
    proj[0] = t / aspect;
    proj[5] = t;
    proj[10] = (fa + n) / (n - fa);
    proj[11] = -1;
    proj[14] = 2 * fa * n / (n - fa);
    /* NDC shift: x' = x + shift_x * w_clip */
    proj[8] = -cam->shift_x;
    proj[9] = -cam->shift_y;
}

int scene_project(const scene_camera *cam, int w, int h, const double p[3], double *px,
                  double *py)
{
    double V[16], P[16], M[16];
    scene_camera_matrices(cam, w, h, V, P);
    mat_mul(P, V, M);
    double c[4];
    for (int r = 0; r < 4; r++)
        c[r] = M[r] * p[0] + M[4 + r] * p[1] + M[8 + r] * p[2] + M[12 + r];
    if (c[3] <= 0) return -1;
    double nx = c[0] / c[3], ny = c[1] / c[3];
    *px = (nx + 1) * 0.5 * w;
    *py = (1 - ny) * 0.5 * h;
    return 0;
}

void scene_model_matrix(const gear_place *p, double m[16])
{
    double c = cos(p->rot), s = sin(p->rot);
    memset(m, 0, 16 * sizeof(double));
    m[0] = c; m[1] = s; m[4] = -s; m[5] = c; m[10] = 1; m[15] = 1;
    m[12] = p->cx; m[13] = p->cy;
}

void scene_default_camera(const gear_layout *L, double face, int w, int h, scene_camera *cam)
{
    double rim = gear_root_radius(&L->ring) + 0.12 * gear_pitch_radius(&L->ring);
    const double tilt = 38.0 * M_PI / 180.0, az = -28.0 * M_PI / 180.0;
    cam->fovy = 28.0 * M_PI / 180.0;
    double dist = rim / 0.82 / tan(cam->fovy / 2) * 1.05;
    cam->target[0] = 0; cam->target[1] = 0; cam->target[2] = 0;
    cam->eye[0] = dist * sin(tilt) * sin(az);
    cam->eye[1] = -dist * sin(tilt) * cos(az);
    cam->eye[2] = dist * cos(tilt);
    cam->up[0] = 0; cam->up[1] = 1; cam->up[2] = 0;
    cam->znear = dist * 0.3;
    cam->zfar = dist * 2.0 + 10 * face;
    cam->shift_x = (double)w / h > 1.4 ? 0.26 : 0.0;
    cam->shift_y = 0.0;
}

/* }==================================================================== */

/* {====================================================================
** GL objects and drawing
** ===================================================================== */

enum { M_SUN, M_SHAFT, M_P1, M_P2, M_RING, M_BACK, M_PINS, M_FRONT, M_COUNT };

typedef struct gpu_mesh {
    GLuint vao, vbo;
    GLsizei n;
} gpu_mesh;

struct scene {
    gear_layout L;
    GLuint prog;
    GLint u_mvp, u_model, u_color, u_eye, u_alpha, u_spec;
    gpu_mesh mesh[M_COUNT];
    size_t tris;
};

static const char *VS =
    "#version 330 core\n"
    "layout(location=0) in vec3 aPos;\n"
    "layout(location=1) in vec3 aNrm;\n"
    "uniform mat4 uMVP; uniform mat4 uModel;\n"
    "out vec3 vPos; out vec3 vNrm;\n"
    "void main(){ vec4 w = uModel*vec4(aPos,1.0); vPos = w.xyz;\n"
    "  vNrm = mat3(uModel)*aNrm; gl_Position = uMVP*vec4(aPos,1.0); }\n";

static const char *FS =
    "#version 330 core\n"
    "in vec3 vPos; in vec3 vNrm; out vec4 frag;\n"
    "uniform vec3 uColor; uniform vec3 uEye; uniform float uAlpha; uniform float uSpec;\n"
    "void main(){\n"
    "  vec3 N = normalize(vNrm); vec3 V = normalize(uEye - vPos);\n"
    "  if (dot(N,V) < 0.0) N = -N;\n"
    "  vec3 L1 = normalize(vec3(-0.45, 0.55, 0.70)); vec3 L2 = normalize(vec3(0.7, -0.3, 0.35));\n"
    "  vec3 H1 = normalize(L1+V); vec3 H2 = normalize(L2+V);\n"
    "  float d = 0.78*max(dot(N,L1),0.0) + 0.30*max(dot(N,L2),0.0);\n"
    "  float s = uSpec*(pow(max(dot(N,H1),0.0), 48.0) + 0.3*pow(max(dot(N,H2),0.0), 24.0));\n"
    "  vec3 c = uColor*(0.20 + d) + vec3(s);\n"
    "  frag = vec4(min(c, vec3(1.0)), uAlpha); }\n";

static void upload(gpu_mesh *g, mesh *m)
{
    glGenVertexArrays(1, &g->vao);
    glGenBuffers(1, &g->vbo);
    glBindVertexArray(g->vao);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(m->n * 6 * sizeof(float)), m->v, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), (void *)0);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          (void *)(3 * sizeof(float)));
    glBindVertexArray(0);
    g->n = (GLsizei)m->n;
    free(m->v);
    m->v = NULL;
    m->n = m->cap = 0;
}

scene *scene_create(const gear_layout *L, double face, int res, sl_err *e)
{
    if (!L || !(face > 0)) {
        sl_seterr(e, SL_EXIT_INPUT, "scene: invalid layout or face width");
        return NULL;
    }
    scene *s = sl_calloc(1, sizeof *s);
    s->L = *L;
    s->prog = glr_program(VS, FS, e);
    if (!s->prog) { free(s); return NULL; }
    s->u_mvp = glGetUniformLocation(s->prog, "uMVP");
    s->u_model = glGetUniformLocation(s->prog, "uModel");
    s->u_color = glGetUniformLocation(s->prog, "uColor");
    s->u_eye = glGetUniformLocation(s->prog, "uEye");
    s->u_alpha = glGetUniformLocation(s->prog, "uAlpha");
    s->u_spec = glGetUniformLocation(s->prog, "uSpec");

    gear_poly ps = {0}, p1 = {0}, p2 = {0}, pr = {0};
    if (gear_outline(&L->sun, res, &ps, e) || gear_outline(&L->p1, res, &p1, e) ||
        gear_outline(&L->p2, res, &p2, e) || gear_outline(&L->ring, res, &pr, e)) {
        gear_poly_free(&ps); gear_poly_free(&p1); gear_poly_free(&p2); gear_poly_free(&pr);
        scene_free(&s);
        return NULL;
    }
    double z0 = -face / 2, z1 = face / 2, m = L->sun.m;
    double gap = 0.6 * m, tp = 0.16 * face + 0.8 * m; /* plate gap and thickness */
    double shaft_r = 0.42 * gear_root_radius(&L->sun);
    double pin1 = 0.36 * gear_root_radius(&L->p1), pin2 = 0.36 * gear_root_radius(&L->p2);
    double rim = gear_root_radius(&L->ring) + 0.12 * gear_pitch_radius(&L->ring);
    double plate_r = fmin(L->a3 + 0.55 * gear_pitch_radius(&L->p2),
                          gear_tip_radius(&L->ring) - 0.8 * m);
    double plate_in = shaft_r + 1.5 * m;
    double front_in = gear_tip_radius(&L->sun) + 1.0 * m; /* the sun stays unobscured */
    mesh mm = {0};

    gear_body(&mm, &ps, shaft_r, z0, z1);
    upload(&s->mesh[M_SUN], &mm);
    cylinder(&mm, 0, 0, shaft_r, z0 - 3 * face, z1 + 0.25 * face, 96);
    upload(&s->mesh[M_SHAFT], &mm);
    gear_body(&mm, &p1, pin1 * 1.02, z0, z1);
    upload(&s->mesh[M_P1], &mm);
    gear_body(&mm, &p2, pin2 * 1.02, z0, z1);
    upload(&s->mesh[M_P2], &mm);
    ring_body(&mm, &pr, rim, z0, z1);
    upload(&s->mesh[M_RING], &mm);
    annulus(&mm, plate_in, plate_r, z0 - gap - tp, z0 - gap, 180);
    upload(&s->mesh[M_BACK], &mm);
    for (int i = 0; i < L->n; i++) { /* pins in the carrier frame */
        double f1 = L->p1_ang[i], f2 = L->p2_ang[i];
        cylinder(&mm, L->a1 * cos(f1), L->a1 * sin(f1), pin1, z0 - gap, z1 + gap + tp * 0.999,
                 40);
        cylinder(&mm, L->a3 * cos(f2), L->a3 * sin(f2), pin2, z0 - gap, z1 + gap + tp * 0.999,
                 40);
    }
    upload(&s->mesh[M_PINS], &mm);
    annulus(&mm, front_in, plate_r, z1 + gap, z1 + gap + tp, 180);
    upload(&s->mesh[M_FRONT], &mm);
    gear_poly_free(&ps); gear_poly_free(&p1); gear_poly_free(&p2); gear_poly_free(&pr);

    for (int i = 0; i < M_COUNT; i++) {
        size_t t = (size_t)s->mesh[i].n / 3;
        if (i == M_P1 || i == M_P2) t *= (size_t)L->n;
        s->tris += t;
    }
    GLenum err = glGetError();
    if (err != GL_NO_ERROR) {
        sl_seterr(e, SL_EXIT_INPUT, "scene: GL error 0x%x uploading meshes", err);
        scene_free(&s);
        return NULL;
    }
    return s;
}

void scene_free(scene **ps)
{
    if (!ps || !*ps) return;
    scene *s = *ps;
    for (int i = 0; i < M_COUNT; i++) {
        if (s->mesh[i].vbo) glDeleteBuffers(1, &s->mesh[i].vbo);
        if (s->mesh[i].vao) glDeleteVertexArrays(1, &s->mesh[i].vao);
    }
    if (s->prog) glDeleteProgram(s->prog);
    free(s);
    *ps = NULL;
}

size_t scene_triangles(const scene *s) { return s->tris; }

static void draw_mesh(scene *s, const gpu_mesh *g, const double VP[16], const gear_place *pl,
                      const float col[3], float alpha, float spec)
{
    double M[16], MVP[16];
    scene_model_matrix(pl, M);
    mat_mul(VP, M, MVP);
    float fm[16], fmvp[16];
    for (int i = 0; i < 16; i++) { fm[i] = (float)M[i]; fmvp[i] = (float)MVP[i]; }
    glUniformMatrix4fv(s->u_mvp, 1, GL_FALSE, fmvp);
    glUniformMatrix4fv(s->u_model, 1, GL_FALSE, fm);
    glUniform3fv(s->u_color, 1, col);
    glUniform1f(s->u_alpha, alpha);
    glUniform1f(s->u_spec, spec);
    glBindVertexArray(g->vao);
    glDrawArrays(GL_TRIANGLES, 0, g->n);
}

int scene_draw(scene *s, const scene_camera *cam, const gear_angles *a, int w, int h,
               sl_err *e)
{
    static const float C_SUN[3] = {0.93f, 0.68f, 0.18f}, C_SHAFT[3] = {0.55f, 0.45f, 0.30f};
    static const float C_P1[3] = {0.20f, 0.45f, 0.90f}, C_P2[3] = {0.25f, 0.75f, 0.35f};
    static const float C_RING[3] = {0.62f, 0.64f, 0.68f}, C_CAR[3] = {0.62f, 0.42f, 0.82f};
    static const float C_BACK[3] = {0.36f, 0.28f, 0.44f};
    double V[16], P[16], VP[16];
    scene_camera_matrices(cam, w, h, V, P);
    mat_mul(P, V, VP);
    gear_world W;
    gear_world_pose(&s->L, a, &W);

    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(GL_CCW);
    glClearColor(0.11f, 0.12f, 0.15f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glUseProgram(s->prog);
    glUniform3f(s->u_eye, (float)cam->eye[0], (float)cam->eye[1], (float)cam->eye[2]);

    /* opaque parts front to back (early depth rejection saves shading) */
    for (int i = 0; i < s->L.n; i++) {
        draw_mesh(s, &s->mesh[M_P1], VP, &W.p1[i], C_P1, 1, 0.45f);
        draw_mesh(s, &s->mesh[M_P2], VP, &W.p2[i], C_P2, 1, 0.45f);
    }
    draw_mesh(s, &s->mesh[M_PINS], VP, &W.carrier, C_CAR, 1, 0.4f);
    draw_mesh(s, &s->mesh[M_SUN], VP, &W.sun, C_SUN, 1, 0.45f);
    draw_mesh(s, &s->mesh[M_SHAFT], VP, &W.sun, C_SHAFT, 1, 0.3f);
    draw_mesh(s, &s->mesh[M_RING], VP, &W.ring, C_RING, 1, 0.5f);
    draw_mesh(s, &s->mesh[M_BACK], VP, &W.carrier, C_BACK, 1, 0.15f);
    /* translucent front plate last, without depth writes */
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    draw_mesh(s, &s->mesh[M_FRONT], VP, &W.carrier, C_CAR, 0.25f, 0.25f);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glBindVertexArray(0);
    /* keep alpha opaque everywhere so read-back pixels are not premultiplied oddly */
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    GLenum err = glGetError();
    if (err != GL_NO_ERROR)
        return sl_seterr(e, SL_EXIT_INPUT, "scene: GL error 0x%x while drawing", err),
               SCENE_ERR_GL;
    return SCENE_OK;
}

/* }==================================================================== */
