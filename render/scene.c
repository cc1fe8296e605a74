/*
** scene.c -- meshes, camera and Blinn-Phong drawing of the gear set.
**
** Meshes are indexed triangle lists (position + normal, float) built on the
** CPU from gear.c outlines (coarse sampling, gear_outline_lod) and uploaded
** once into static buffers; a frame only changes uniforms. Side walls have
** smooth normals along the curved flanks and hard edges at the tip and root
** corners; faces are bands zipped by polar angle between the outline and a
** circle just inside the root (every outline is star-shaped with a monotone
** polar angle), then a coarse band to the bore or rim. Surfaces that the fixed
** camera can never see (the -z faces, bore walls, the shaft and pins inside
** the gears, the back plate under the sun) are not built.
**
** Cost model (llvmpipe, 4x multisampling, measured): the rasteriser pays per
** sample for every 4x4 block a triangle edge crosses, and the fragment stage
** runs per sample; so long thin triangles and per-pixel lighting were the two
** big costs. Lighting is Blinn-Phong evaluated per vertex, two-sided (the
** normal is flipped towards the viewer), so winding order does not matter.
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

/* Segments of the plain circles: bores and shaft, the ring's rim, the carrier
** plates. Silhouette error at 720p stays below 0.2 px; llvmpipe's 4x rasterizer
** pays per 4x4 block that each triangle edge crosses, so fewer long thin
** triangles matter more than the triangle count. */
#define NBORE 48
#define NRIM 144
#define NPLATE 120

/* Indexed triangle mesh: vertices of 6 floats (position, normal) shared
** between the triangles of smooth surfaces, 32-bit indices. */
typedef struct mesh {
    size_t nv, capv, ni, capi;
    float *v;
    unsigned *idx;
} mesh;

static unsigned mesh_vert(mesh *m, double x, double y, double z, double nx, double ny,
                          double nz)
{
    if (m->nv == m->capv) {
        m->capv = m->capv ? 2 * m->capv : 1024;
        m->v = sl_reallocarray(m->v, m->capv, 6 * sizeof(float));
    }
    float *p = m->v + 6 * m->nv;
    p[0] = (float)x; p[1] = (float)y; p[2] = (float)z;
    p[3] = (float)nx; p[4] = (float)ny; p[5] = (float)nz;
    return (unsigned)m->nv++;
}

/* One triangle of existing vertices; the order is fixed so that the triangle
** is counter-clockwise seen from the side its normals point to (so back-face
** culling works without tracking winding by hand). Degenerate ones are dropped. */
static void tri(mesh *m, unsigned a, unsigned b, unsigned c)
{
    const float *A = m->v + 6 * (size_t)a, *B = m->v + 6 * (size_t)b, *C = m->v + 6 * (size_t)c;
    double ux = B[0] - A[0], uy = B[1] - A[1], uz = B[2] - A[2];
    double vx = C[0] - A[0], vy = C[1] - A[1], vz = C[2] - A[2];
    double gx = uy * vz - uz * vy, gy = uz * vx - ux * vz, gz = ux * vy - uy * vx;
    double nx = A[3] + B[3] + C[3], ny = A[4] + B[4] + C[4], nz = A[5] + B[5] + C[5];
    if (gx * gx + gy * gy + gz * gz == 0) return;
    if (gx * nx + gy * ny + gz * nz < 0) { unsigned t = b; b = c; c = t; }
    if (m->ni + 3 > m->capi) {
        m->capi = m->capi ? 2 * m->capi : 3072;
        m->idx = sl_reallocarray(m->idx, m->capi, sizeof(unsigned));
    }
    m->idx[m->ni++] = a;
    m->idx[m->ni++] = b;
    m->idx[m->ni++] = c;
}

/* Side wall of a closed outline from z0 to z1; `outward` is the sign that makes
** the right-hand normal of a counter-clockwise outline point away from the
** material (+1 for an external boundary, -1 for a hole or the ring's teeth).
** Neighbouring segments within 35 degrees share averaged normals (smooth
** flanks); sharper corners (tip, root) get separate vertices (hard edges). */
static void wall(mesh *m, const double *xy, size_t n, double z0, double z1, double outward)
{
    double *nrm = sl_malloc(n * 2 * sizeof(double));
    unsigned *sa = sl_malloc(n * 2 * sizeof(unsigned)); /* start of segment i: z0, z1 */
    unsigned *eb = sl_malloc(n * 2 * sizeof(unsigned)); /* end of segment i-1 */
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
        size_t ip = (i + n - 1) % n;
        double x = xy[2 * i], y = xy[2 * i + 1];
        double nx = nrm[2 * i], ny = nrm[2 * i + 1], px = nrm[2 * ip], py = nrm[2 * ip + 1];
        if (px * nx + py * ny > smooth) {
            double ax = nx + px, ay = ny + py, l = hypot(ax, ay);
            ax /= l; ay /= l;
            sa[2 * i] = eb[2 * i] = mesh_vert(m, x, y, z0, ax, ay, 0);
            sa[2 * i + 1] = eb[2 * i + 1] = mesh_vert(m, x, y, z1, ax, ay, 0);
        } else {
            sa[2 * i] = mesh_vert(m, x, y, z0, nx, ny, 0);
            sa[2 * i + 1] = mesh_vert(m, x, y, z1, nx, ny, 0);
            eb[2 * i] = mesh_vert(m, x, y, z0, px, py, 0);
            eb[2 * i + 1] = mesh_vert(m, x, y, z1, px, py, 0);
        }
    }
    for (size_t i = 0; i < n; i++) {
        size_t j = (i + 1) % n;
        tri(m, sa[2 * i], eb[2 * j], eb[2 * j + 1]);
        tri(m, sa[2 * i], eb[2 * j + 1], sa[2 * i + 1]);
    }
    free(nrm);
    free(sa);
    free(eb);
}

/* Polar angle of (x, y) relative to a0, in [0, 2 pi). */
static double rel_angle(double x, double y, double a0)
{
    double a = atan2(y, x) - a0;
    while (a < 0) a += 2 * M_PI;
    while (a >= 2 * M_PI) a -= 2 * M_PI;
    return a;
}

/* Flat band at height z (normal (0,0,nz)) between two closed counter-clockwise
** chains a (na points) and b (nb points), both star-shaped about the origin
** with monotone polar angles and radially separated (one wholly inside the
** other). The chains are zipped by polar angle: each step joins the current
** pair and advances the chain whose next point comes first, so every triangle
** spans only the band's width -- no long slivers from a tooth to the bore,
** which cost llvmpipe far more than their area (every 4x4 block they touch). */
static void band(mesh *m, const double *a, size_t na, const double *b, size_t nb, double z,
                 double nz)
{
    unsigned *ia = sl_malloc(na * sizeof(unsigned)), *ib = sl_malloc(nb * sizeof(unsigned));
    double *ta = sl_malloc(na * sizeof(double)), *tb = sl_malloc(nb * sizeof(double));
    double a0 = atan2(a[1], a[0]);
    size_t b0 = 0; /* the b point with the smallest angle relative to a[0] */
    for (size_t i = 0; i < nb; i++) {
        tb[i] = rel_angle(b[2 * i], b[2 * i + 1], a0);
        if (tb[i] < tb[b0]) b0 = i;
    }
    for (size_t i = 0; i < na; i++) {
        ta[i] = i == 0 ? 0 : rel_angle(a[2 * i], a[2 * i + 1], a0);
        ia[i] = mesh_vert(m, a[2 * i], a[2 * i + 1], z, 0, 0, nz);
    }
    for (size_t i = 0; i < nb; i++) ib[i] = mesh_vert(m, b[2 * i], b[2 * i + 1], z, 0, 0, nz);
    size_t i = 0, j = 0;
    while (i < na || j < nb) {
        size_t ci = i % na, cj = (b0 + j) % nb;
        double nta = i + 1 < na ? ta[i + 1] : 2 * M_PI;
        double ntb = j + 1 < nb ? tb[(b0 + j + 1) % nb] : 2 * M_PI + tb[b0];
        if (j >= nb || (i < na && nta <= ntb)) {
            tri(m, ia[ci], ib[cj], ia[(i + 1) % na]);
            i++;
        } else {
            tri(m, ia[ci], ib[cj], ib[(b0 + j + 1) % nb]);
            j++;
        }
    }
    free(ia); free(ib); free(ta); free(tb);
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
    unsigned c = mesh_vert(m, cx, cy, z1, 0, 0, 1), first = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned v = mesh_vert(m, xy[2 * i], xy[2 * i + 1], z1, 0, 0, 1);
        if (i == 0) first = v;
        else tri(m, c, v - 1, v);
    }
    tri(m, c, first + (unsigned)n - 1, first);
    free(xy);
}

/* Annulus plate between radii r0 < r1 from z0 to z1 (walls and the +z face). */
static void annulus(mesh *m, double r0, double r1, double z0, double z1, size_t n)
{
    double *in = circle(0, 0, r0, n), *out = circle(0, 0, r1, n);
    wall(m, out, n, z0, z1, 1);
    wall(m, in, n, z0, z1, -1);
    band(m, out, n, in, n, z1, 1);
    free(in);
    free(out);
}

/* External gear body with a bore: toothed wall and the +z face (the -z faces
** of all parts look away from the fixed camera and are not built; nor is the
** bore wall, which the shaft or pin filling the bore always hides). The face
** is a band from the teeth to a circle just inside the root circle (2 points
** per tooth) and a coarse band from there to the bore. */
static void gear_body(mesh *m, const gear_poly *p, int z, double rroot, double rbore,
                      double z0, double z1)
{
    wall(m, p->xy, p->n, z0, z1, 1);
    size_t nc = 2 * (size_t)z;
    double rc = rbore + 0.97 * (rroot - rbore);
    double *c = circle(0, 0, rc, nc), *b = circle(0, 0, rbore, NBORE);
    band(m, p->xy, p->n, c, nc, z1, 1);
    band(m, c, nc, b, NBORE, z1, 1);
    free(c);
    free(b);
}

/* Ring body: internal toothed wall, outer rim, +z face (teeth band to a circle
** just outside the root circle, then a band to the rim). */
static void ring_body(mesh *m, const gear_poly *p, int z, double rroot, double rout, double z0,
                      double z1)
{
    wall(m, p->xy, p->n, z0, z1, -1);
    size_t nc = 2 * (size_t)z;
    double rc = rroot + 0.03 * (rout - rroot);
    double *c = circle(0, 0, rc, nc), *o = circle(0, 0, rout, NRIM);
    band(m, p->xy, p->n, c, nc, z1, 1);
    band(m, c, nc, o, NRIM, z1, 1);
    wall(m, o, NRIM, z0, z1, 1);
    free(c);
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

/* Sizes of every part, shared by the mesh builder and the bounds. */
typedef struct dims {
    double z0, z1, gap, tp, shaft_r, shaft_z0, shaft_z1, pin1, pin2, rim, plate_r, plate_in,
        front_in;
} dims;

static void get_dims(const gear_layout *L, double face, dims *d)
{
    double m = L->sun.m;
    d->z0 = -face / 2;
    d->z1 = face / 2;
    d->gap = 0.6 * m;              /* plate gap */
    d->tp = 0.16 * face + 0.8 * m; /* plate thickness */
    d->shaft_r = 0.42 * gear_root_radius(&L->sun);
    /* the shaft and the pins start just below the gears' faces: deeper, they
    ** are always hidden inside the sun, the planets or behind the back plate
    ** (parallax at the 38 degree view is under 1 mm per mm of depth) */
    d->shaft_z0 = d->z1 - m;
    d->shaft_z1 = d->z1 + 0.25 * face;
    d->pin1 = 0.36 * gear_root_radius(&L->p1);
    d->pin2 = 0.36 * gear_root_radius(&L->p2);
    d->rim = gear_root_radius(&L->ring) + 0.12 * gear_pitch_radius(&L->ring);
    d->plate_r = fmin(L->a3 + 0.55 * gear_pitch_radius(&L->p2),
                      gear_tip_radius(&L->ring) - 0.8 * m);
    /* the back plate under the sun is hidden by it: start 4 m inside its root */
    d->plate_in = fmax(d->shaft_r + 1.5 * m, gear_root_radius(&L->sun) - 4 * m);
    d->front_in = gear_tip_radius(&L->sun) + 1.0 * m; /* the sun stays unobscured */
}

int scene_bounds(const gear_layout *L, double face, const scene_camera *cam, int w, int h,
                 int box[4])
{
    dims d;
    get_dims(L, face, &d);
    /* every part lies inside the rim cylinder between the plates' outer faces,
    ** or in the shaft cylinder */
    const double cyl[2][3] = {{d.rim, d.z0 - d.gap - d.tp, d.z1 + d.gap + d.tp},
                              {d.shaft_r, d.shaft_z0, d.shaft_z1}};
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    for (int c = 0; c < 2; c++)
        for (int k = 0; k < 2; k++)
            for (int i = 0; i < 256; i++) {
                double t = 2 * M_PI * i / 256, r = cyl[c][0] / cos(M_PI / 256);
                double p[3] = {r * cos(t), r * sin(t), cyl[c][1 + k]}, px, py;
                if (scene_project(cam, w, h, p, &px, &py) != 0) return -1;
                x0 = fmin(x0, px); x1 = fmax(x1, px);
                y0 = fmin(y0, py); y1 = fmax(y1, py);
            }
    /* two pixels of margin for antialiasing, clamped to the image */
    int bx0 = (int)floor(x0) - 2, by0 = (int)floor(y0) - 2;
    int bx1 = (int)ceil(x1) + 2, by1 = (int)ceil(y1) + 2;
    box[0] = bx0 < 0 ? 0 : bx0;
    box[1] = by0 < 0 ? 0 : by0;
    box[2] = (bx1 > w ? w : bx1) - box[0];
    box[3] = (by1 > h ? h : by1) - box[1];
    return box[2] > 0 && box[3] > 0 ? 0 : -1;
}

void scene_camera_crop(const scene_camera *cam, int w, int h, const int box[4],
                       scene_camera *out)
{
    *out = *cam;
    double ax = (double)w / box[2], ay = (double)h / box[3];
    out->fovy = 2 * atan(tan(cam->fovy / 2) / ay);
    out->shift_x = ax * cam->shift_x + (double)(w - 2 * box[0] - box[2]) / box[2];
    out->shift_y = ay * cam->shift_y + (double)(box[3] - h + 2 * box[1]) / box[3];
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

typedef scene_gpu gpu_mesh;

struct scene {
    gear_layout L;
    GLuint prog;
    GLint u_mvp, u_model, u_color, u_eye, u_alpha, u_spec;
    gpu_mesh mesh[M_COUNT];
    size_t tris;
};

/* Blinn-Phong evaluated per vertex (Gouraud): llvmpipe runs the fragment
** stage once per SAMPLE under 4x multisampling, so per-pixel lighting cost four
** times its weight; the meshes are fine where the normals curve (flanks, rims)
** and flat faces have a constant normal, so per-vertex lighting looks the same. */
static const char *VS =
    "#version 330 core\n"
    "layout(location=0) in vec3 aPos;\n"
    "layout(location=1) in vec3 aNrm;\n"
    "uniform mat4 uMVP; uniform mat4 uModel;\n"
    "uniform vec3 uColor; uniform vec3 uEye; uniform float uSpec;\n"
    "out vec3 vCol;\n"
    "void main(){\n"
    "  vec3 P = (uModel*vec4(aPos,1.0)).xyz;\n"
    "  vec3 N = normalize(mat3(uModel)*aNrm); vec3 V = normalize(uEye - P);\n"
    "  if (dot(N,V) < 0.0) N = -N;\n"
    "  vec3 L1 = normalize(vec3(-0.45, 0.55, 0.70)); vec3 L2 = normalize(vec3(0.7, -0.3, 0.35));\n"
    "  vec3 H1 = normalize(L1+V); vec3 H2 = normalize(L2+V);\n"
    "  float d = 0.78*max(dot(N,L1),0.0) + 0.30*max(dot(N,L2),0.0);\n"
    "  float s = uSpec*(pow(max(dot(N,H1),0.0), 48.0) + 0.3*pow(max(dot(N,H2),0.0), 24.0));\n"
    "  vCol = min(uColor*(0.20 + d) + vec3(s), vec3(1.0));\n"
    "  gl_Position = uMVP*vec4(aPos,1.0); }\n";

static const char *FS =
    "#version 330 core\n"
    "in vec3 vCol; out vec4 frag; uniform float uAlpha;\n"
    "void main(){ frag = vec4(vCol, uAlpha); }\n";

static void to_pub(const mesh *m, scene_mesh *p);

/* Uploads m into static buffers and empties m (scene_gpu_upload). */
static void upload(gpu_mesh *g, mesh *m)
{
    scene_mesh pm;
    to_pub(m, &pm);
    scene_gpu_upload(g, &pm);
    memset(m, 0, sizeof *m);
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
    if (gear_outline_lod(&L->sun, res, 1, &ps, e) || gear_outline_lod(&L->p1, res, 1, &p1, e) ||
        gear_outline_lod(&L->p2, res, 1, &p2, e) || gear_outline_lod(&L->ring, res, 1, &pr, e)) {
        gear_poly_free(&ps); gear_poly_free(&p1); gear_poly_free(&p2); gear_poly_free(&pr);
        scene_free(&s);
        return NULL;
    }
    dims D;
    get_dims(L, face, &D);
    double z0 = D.z0, z1 = D.z1, gap = D.gap, tp = D.tp, shaft_r = D.shaft_r;
    double pin1 = D.pin1, pin2 = D.pin2, rim = D.rim, plate_r = D.plate_r;
    double plate_in = D.plate_in, front_in = D.front_in;
    mesh mm = {0};

    gear_body(&mm, &ps, L->sun.z, gear_root_radius(&L->sun), shaft_r, z0, z1);
    upload(&s->mesh[M_SUN], &mm);
    cylinder(&mm, 0, 0, shaft_r, D.shaft_z0, D.shaft_z1, NBORE);
    upload(&s->mesh[M_SHAFT], &mm);
    gear_body(&mm, &p1, L->p1.z, gear_root_radius(&L->p1), pin1 * 1.02, z0, z1);
    upload(&s->mesh[M_P1], &mm);
    gear_body(&mm, &p2, L->p2.z, gear_root_radius(&L->p2), pin2 * 1.02, z0, z1);
    upload(&s->mesh[M_P2], &mm);
    ring_body(&mm, &pr, L->ring.z, gear_root_radius(&L->ring), rim, z0, z1);
    upload(&s->mesh[M_RING], &mm);
    annulus(&mm, plate_in, plate_r, z0 - gap - tp, z0 - gap, NPLATE);
    upload(&s->mesh[M_BACK], &mm);
    for (int i = 0; i < L->n; i++) { /* pins in the carrier frame */
        double f1 = L->p1_ang[i], f2 = L->p2_ang[i];
        cylinder(&mm, L->a1 * cos(f1), L->a1 * sin(f1), pin1, D.shaft_z0, z1 + gap + tp * 0.999,
                 32);
        cylinder(&mm, L->a3 * cos(f2), L->a3 * sin(f2), pin2, D.shaft_z0, z1 + gap + tp * 0.999,
                 32);
    }
    upload(&s->mesh[M_PINS], &mm);
    annulus(&mm, front_in, plate_r, z1 + gap, z1 + gap + tp, NPLATE);
    upload(&s->mesh[M_FRONT], &mm);
    gear_poly_free(&ps); gear_poly_free(&p1); gear_poly_free(&p2); gear_poly_free(&pr);

    for (int i = 0; i < M_COUNT; i++) {
        size_t t = (size_t)s->mesh[i].n / 3;
        if (i == M_P1 || i == M_P2) t *= (size_t)L->n;
        s->tris += t;
    }
    GLenum err = glGetError();
    if (err != GL_NO_ERROR) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "scene: GL error 0x%x uploading meshes", err);
        scene_free(&s);
        return NULL;
    }
    return s;
}

void scene_free(scene **ps)
{
    if (!ps || !*ps) return;
    scene *s = *ps;
    for (int i = 0; i < M_COUNT; i++) scene_gpu_free(&s->mesh[i]);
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
    glDrawElements(GL_TRIANGLES, g->n, GL_UNSIGNED_INT, (void *)0);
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
    glClearColor(SCENE_BG_R / 255.0f, SCENE_BG_G / 255.0f, SCENE_BG_B / 255.0f, 1.0f);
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
    /* the translucent plate leaves alpha below 1 in the samples: glr_read's
    ** resolve writes opaque pixels (a colour-masked clear here was a full
    ** pass over every sample, ~2 ms of a 1280x720 frame on llvmpipe) */
    GLenum err = glGetError();
    if (err != GL_NO_ERROR)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "scene: GL error 0x%x while drawing", err),
               SCENE_ERR_GL;
    return SCENE_OK;
}

/* }==================================================================== */

/* {====================================================================
** The mesh builders for other scenes (render/trans_gl.c)
** ===================================================================== */

static mesh from_pub(const scene_mesh *p)
{
    mesh m = {p->nv, p->capv, p->ni, p->capi, p->v, p->idx};
    return m;
}

static void to_pub(const mesh *m, scene_mesh *p)
{
    p->nv = m->nv; p->capv = m->capv; p->ni = m->ni; p->capi = m->capi;
    p->v = m->v; p->idx = m->idx;
}

void scene_mesh_gear(scene_mesh *pm, const gear_poly *p, int z, double rroot, double rbore,
                     double z0, double z1)
{
    mesh m = from_pub(pm);
    gear_body(&m, p, z, rroot, rbore, z0, z1);
    to_pub(&m, pm);
}

void scene_mesh_ring(scene_mesh *pm, const gear_poly *p, int z, double rroot, double rout,
                     double z0, double z1)
{
    mesh m = from_pub(pm);
    ring_body(&m, p, z, rroot, rout, z0, z1);
    to_pub(&m, pm);
}

void scene_mesh_cylinder(scene_mesh *pm, double cx, double cy, double r, double z0, double z1,
                         int n)
{
    mesh m = from_pub(pm);
    cylinder(&m, cx, cy, r, z0, z1, (size_t)n);
    to_pub(&m, pm);
}

void scene_mesh_annulus(scene_mesh *pm, double r0, double r1, double z0, double z1, int n)
{
    mesh m = from_pub(pm);
    annulus(&m, r0, r1, z0, z1, (size_t)n);
    to_pub(&m, pm);
}

void scene_mesh_free(scene_mesh *pm)
{
    free(pm->v);
    free(pm->idx);
    memset(pm, 0, sizeof *pm);
}

void scene_gpu_upload(scene_gpu *g, scene_mesh *m)
{
    glGenVertexArrays(1, &g->vao);
    glGenBuffers(1, &g->vbo);
    glGenBuffers(1, &g->ibo);
    glBindVertexArray(g->vao);
    glBindBuffer(GL_ARRAY_BUFFER, g->vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(m->nv * 6 * sizeof(float)), m->v, GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g->ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)(m->ni * sizeof(unsigned)), m->idx,
                 GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), (void *)0);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          (void *)(3 * sizeof(float)));
    glBindVertexArray(0);
    g->n = (int)m->ni;
    scene_mesh_free(m);
}

void scene_gpu_free(scene_gpu *g)
{
    if (g->vbo) glDeleteBuffers(1, &g->vbo);
    if (g->ibo) glDeleteBuffers(1, &g->ibo);
    if (g->vao) glDeleteVertexArrays(1, &g->vao);
    memset(g, 0, sizeof *g);
}

void scene_shaders(const char **vs, const char **fs)
{
    *vs = VS;
    *fs = FS;
}

/* }==================================================================== */
