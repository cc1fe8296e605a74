/*
** trans_gl.c -- GL scene of a transmission: one cell per gearset plane,
** meshes from gear.c outlines and scene.h's builders, one shading program
** (scene.c's), a viewport per cell. See trans_gl.h for what is drawn and why.
**
** Layout of a cell (in the set's own frame, metres): the tooth phases are
** chosen as gear.c does for the study's set -- every mesh has a tooth facing
** a space on its line of centres at the rest pose -- from the planet orbit
** radii of the description (tr_desc, which holds the working centre
** distances with profile shift); the ring's and the large sun's phases follow
** from the first planet. Equally spaced planets are consistent because the
** description passed the assembly condition.
*/
#include "trans_gl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gear.h"
#include "glr.h"
#include "scene.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define FLANK_RES 2   /* as the study's animation (anim.c ANIM_FLANK_RES) */
#define NBORE 40
#define NRIM 128
#define NPLATE 96
#define NCELLS (2 * TR_MAX_SETS)

typedef scene_gpu gpu;

typedef struct cell {
    int set, rear;
    int sun_mem, ring_mem, car_mem;  /* global member ids; ring_mem -1 in a rear plane */
    int npl;                         /* planet kinds drawn: 1 (P1 or P2 alone) or 2 */
    int kind[2];                     /* 0 = P1, 1 = P2 for each drawn kind */
    int n;                           /* planets per kind */
    double orbit[2], ang[2][GEAR_MAX_PLANETS], phase[2][GEAR_MAX_PLANETS];
    double sun_phase, ring_phase;
    double rim, zlo, zhi, shaft_r, shaft_top, pitch_px;
    double probe[3][3];              /* sun, ring, carrier face points (local, rest pose) */
    gpu sun, shaft, pl[2], ring, back, pins, front;
    scene_camera cam;
    int vp[4];                       /* viewport x, y (from the bottom), w, h */
    char caption[96];
} cell;

struct trgl {
    glr_ctx *gl;
    GLuint prog;
    GLint u_mvp, u_model, u_color, u_eye, u_alpha, u_spec;
    int w, h, ncell;
    cell c[NCELLS];
    float mem_col[TR_MAX_MEMBERS][3];
    size_t tris;
};

/* {====================================================================
** Colours
** ===================================================================== */

static const double PAL[10][3] = {
    {0.93, 0.68, 0.18}, {0.20, 0.45, 0.90}, {0.86, 0.30, 0.16}, {0.22, 0.70, 0.32},
    {0.70, 0.36, 0.86}, {0.22, 0.78, 0.86}, {0.94, 0.44, 0.66}, {0.62, 0.38, 0.20},
    {0.75, 0.85, 0.30}, {0.52, 0.60, 1.00}};
static const float C_P1[3] = {0.80f, 0.81f, 0.84f}, C_P2[3] = {0.52f, 0.54f, 0.58f};

void trgl_shaft_rgb(const tr_desc *t, int shaft, double rgb[3])
{
    if (shaft < 0 || shaft >= t->nshafts || t->shaft[shaft].grounded) {
        rgb[0] = rgb[1] = 0.30;
        rgb[2] = 0.33;
        return;
    }
    int k = 0; /* index among the shafts that turn */
    for (int i = 0; i < shaft; i++)
        if (!t->shaft[i].grounded) k++;
    for (int j = 0; j < 3; j++) rgb[j] = PAL[k % 10][j];
    if (k >= 10) /* a second round of the palette, darker */
        for (int j = 0; j < 3; j++) rgb[j] *= 0.65;
}

/* }==================================================================== */

/* {====================================================================
** Layout
** ===================================================================== */

static void wheel_spec(const tr_gearset *G, int w, gear_spec *g)
{
    memset(g, 0, sizeof *g);
    g->z = G->z[w];
    g->internal = w == TR_G_RING;
    g->m = G->module_mm * 1e-3;
    g->alpha = G->alpha_deg * M_PI / 180;
    g->x = G->x[w];
    g->thin = 0.04;
}

/* Below this tooth pitch on screen (pixels) a wheel is drawn with straight
** flanks: four points per tooth (root and tip corners on the true involute's
** angles) instead of gear_outline_lod's 10-12. At 8-9 px per tooth (every
** wheel of the 8HP at 1280x720) the involute's curvature spans a fraction of
** a pixel, and llvmpipe's multisampled rasteriser pays per triangle edge:
** the straight teeth take 44 % fewer triangles (measured: README,
** "Transmission runs"). */
#define LOD_PITCH_PX 11.0

/* Straight-flank outline of g (the layout of gear_outline: tooth 0 on +x,
** counter-clockwise; internal: the ring's toothed boundary). */
static void outline_coarse(const gear_spec *g, gear_poly *out)
{
    double ra = gear_tip_radius(g), rf = gear_root_radius(g), rb = gear_base_radius(g);
    double ht = gear_flank_half_angle(g, fmax(ra, rb * 1.0000001));
    double hr = gear_flank_half_angle(g, fmax(rf, rb * 1.0000001));
    out->n = 4 * (size_t)g->z;
    out->xy = sl_malloc(out->n * 2 * sizeof(double));
    for (int k = 0; k < g->z; k++) {
        double a = 2 * M_PI * k / g->z;
        /* external: root, tip, tip, root; internal (tips inside): the same order
        ** of angles, the tooth wider at the root (outside) */
        const double ang[4] = {a - hr, a - ht, a + ht, a + hr};
        const double rad[4] = {rf, ra, ra, rf};
        for (int i = 0; i < 4; i++) {
            out->xy[2 * (4 * k + i)] = rad[i] * cos(ang[i]);
            out->xy[2 * (4 * k + i) + 1] = rad[i] * sin(ang[i]);
        }
    }
}

/* gear_outline_lod, or the straight-flank outline when the teeth are small on
** screen (pitch_px pixels per tooth). */
static int outline(const gear_spec *g, double pitch_px, gear_poly *out, sl_err *e)
{
    if (pitch_px < LOD_PITCH_PX) {
        outline_coarse(g, out);
        return GEAR_OK;
    }
    return gear_outline_lod(g, FLANK_RES, 1, out, e);
}

/* Rotation of gear 2 meshing (external) with gear 1 at rotation th1, centre
** direction phi from 1 to 2: z1(phi - th1) + z2(phi + pi - th2) = pi (gear.c). */
static double mesh_ext(int z1, int z2, double phi, double th1)
{
    return phi + M_PI - (M_PI - z1 * (phi - th1)) / z2;
}

/* Planets, phases and sizes of cell c (set G, front or rear plane). */
static void cell_layout(cell *c, const tr_gearset *G)
{
    int n = G->planets < GEAR_MAX_PLANETS ? G->planets : GEAR_MAX_PLANETS;
    c->n = n;
    int two = G->type != TR_SIMPLE;
    double a1 = G->orbit[0], a3 = two ? G->orbit[1] : 0, delta = 0;
    if (two) {
        double a2 = 1e-3 * G->mesh[1].aw_mm;
        double cs = (a1 * a1 + a3 * a3 - a2 * a2) / (2 * a1 * a3);
        delta = acos(fmax(-1, fmin(1, cs)));
    }
    int zs = G->z[TR_G_SUN], z1 = G->z[TR_G_P1], z2 = G->z[TR_G_P2], zr = G->z[TR_G_RING];
    double ph1[GEAR_MAX_PLANETS], ph2[GEAR_MAX_PLANETS], f1[GEAR_MAX_PLANETS],
        f2[GEAR_MAX_PLANETS];
    for (int i = 0; i < n; i++) {
        f1[i] = 2 * M_PI * i / n;
        ph1[i] = mesh_ext(zs, z1, f1[i], 0);
        f2[i] = f1[i] + delta;
        ph2[i] = 0;
        if (two) {
            double x1 = a1 * cos(f1[i]), y1 = a1 * sin(f1[i]);
            double x2 = a3 * cos(f2[i]), y2 = a3 * sin(f2[i]);
            ph2[i] = mesh_ext(z1, z2, atan2(y2 - y1, x2 - x1), ph1[i]);
        }
    }
    c->sun_phase = 0;
    /* the ring meshes with the outer planet (simple: the planet) */
    double fo = two ? f2[0] : f1[0], po = two ? ph2[0] : ph1[0];
    int zo = two ? z2 : z1;
    c->ring_phase = fo - (M_PI + zo * (fo - po)) / zr;
    if (!c->rear) {
        c->npl = two ? 2 : 1;
        c->kind[0] = 0;
        c->kind[1] = 1;
        c->orbit[0] = a1;
        c->orbit[1] = a3;
        memcpy(c->ang[0], f1, sizeof f1);
        memcpy(c->ang[1], f2, sizeof f2);
        memcpy(c->phase[0], ph1, sizeof ph1);
        memcpy(c->phase[1], ph2, sizeof ph2);
    } else { /* Ravigneaux rear plane: the large sun and the long pinions */
        c->npl = 1;
        c->kind[0] = 1;
        c->orbit[0] = a3;
        memcpy(c->ang[0], f2, sizeof f2);
        memcpy(c->phase[0], ph2, sizeof ph2);
        /* large sun (gear 1 at the axis) against long pinion 0 (gear 2) */
        int zl = G->z[TR_G_SUNL];
        c->sun_phase = f2[0] - (M_PI - z2 * (f2[0] + M_PI - ph2[0])) / zl;
        c->ring_phase = 0;
    }
}

/* }==================================================================== */

/* {====================================================================
** Meshes
** ===================================================================== */

/* scene.c's upload, counting the triangles drawn (copies instances). */
static void upload(gpu *g, scene_mesh *m, size_t *tris, int copies)
{
    *tris += m->ni / 3 * (size_t)copies;
    scene_gpu_upload(g, m);
}

/* The outer sizes of cell c (for the camera fit, before any mesh): the rim,
** the depth range, the shaft. The same formulas as cell_meshes. */
static void cell_dims(cell *c, const tr_gearset *G)
{
    double m = G->module_mm * 1e-3, b = G->face_mm * 1e-3;
    double gap = 0.6 * m, tp = 0.16 * b + 0.8 * m;
    gear_spec sun, ring, po;
    wheel_spec(G, c->rear ? TR_G_SUNL : TR_G_SUN, &sun);
    wheel_spec(G, TR_G_RING, &ring);
    wheel_spec(G, c->kind[c->npl - 1] ? TR_G_P2 : TR_G_P1, &po);
    c->shaft_r = 0.42 * gear_root_radius(&sun);
    c->shaft_top = b / 2 + 0.25 * b;
    c->rim = !c->rear ? gear_root_radius(&ring) + 0.12 * gear_pitch_radius(&ring)
                      : c->orbit[c->npl - 1] + gear_tip_radius(&po) + 2 * m;
    c->zlo = -b / 2 - gap - tp;
    c->zhi = c->shaft_top;
}

/* Builds and uploads the meshes of cell c (its camera set). */
static int cell_meshes(trgl *T, cell *c, const tr_gearset *G, sl_err *e)
{
    double m = G->module_mm * 1e-3, b = G->face_mm * 1e-3;
    double z0 = -b / 2, z1 = b / 2, gap = 0.6 * m, tp = 0.16 * b + 0.8 * m;
    gear_spec sun, pl[2], ring;
    wheel_spec(G, c->rear ? TR_G_SUNL : TR_G_SUN, &sun);
    wheel_spec(G, TR_G_P1, &pl[0]);
    if (G->type != TR_SIMPLE) wheel_spec(G, TR_G_P2, &pl[1]);
    wheel_spec(G, TR_G_RING, &ring);
    /* pixels per tooth pitch: the projected length of one module x pi at the
    ** set's centre (the scale of every wheel of the cell) */
    double pa[3] = {0, 0, z1}, pb[3] = {M_PI * m, 0, z1}, xa, ya, xb, yb, pitch_px = 1e9;
    if (scene_project(&c->cam, c->vp[2], c->vp[3], pa, &xa, &ya) == 0 &&
        scene_project(&c->cam, c->vp[2], c->vp[3], pb, &xb, &yb) == 0)
        pitch_px = hypot(xb - xa, yb - ya);
    c->pitch_px = pitch_px;
    gear_poly ps = {0}, pp[2] = {{0}}, pr = {0};
    int rc = outline(&sun, pitch_px, &ps, e);
    for (int k = 0; k < c->npl && rc == GEAR_OK; k++)
        rc = outline(&pl[c->kind[k]], pitch_px, &pp[k], e);
    if (rc == GEAR_OK && !c->rear) rc = outline(&ring, pitch_px, &pr, e);
    if (rc != GEAR_OK) {
        gear_poly_free(&ps);
        gear_poly_free(&pp[0]);
        gear_poly_free(&pp[1]);
        gear_poly_free(&pr);
        return -1;
    }
    scene_mesh mm = {0};
    double sroot = gear_root_radius(&sun);
    c->shaft_r = 0.42 * sroot;
    double shaft_z0 = z1 - m;
    c->shaft_top = z1 + 0.25 * b;
    scene_mesh_gear(&mm, &ps, sun.z, sroot, c->shaft_r, z0, z1);
    upload(&c->sun, &mm, &T->tris, 1);
    scene_mesh_cylinder(&mm, 0, 0, c->shaft_r, shaft_z0, c->shaft_top, NBORE);
    upload(&c->shaft, &mm, &T->tris, 1);
    double pin[2];
    for (int k = 0; k < c->npl; k++) {
        const gear_spec *g = &pl[c->kind[k]];
        pin[k] = 0.36 * gear_root_radius(g);
        scene_mesh_gear(&mm, &pp[k], g->z, gear_root_radius(g), pin[k] * 1.02, z0, z1);
        upload(&c->pl[k], &mm, &T->tris, c->n);
    }
    /* the outer planets bound the carrier plates */
    const gear_spec *go = &pl[c->kind[c->npl - 1]];
    double orb_o = c->orbit[c->npl - 1];
    double plate_r = orb_o + 0.55 * gear_pitch_radius(go);
    if (!c->rear) {
        double rroot = gear_root_radius(&ring);
        c->rim = rroot + 0.12 * gear_pitch_radius(&ring);
        plate_r = fmin(plate_r, gear_tip_radius(&ring) - 0.8 * m);
        scene_mesh_ring(&mm, &pr, ring.z, rroot, c->rim, z0, z1);
        upload(&c->ring, &mm, &T->tris, 1);
    } else {
        c->rim = orb_o + gear_tip_radius(go) + 2 * m;
    }
    double plate_in = fmax(c->shaft_r + 1.5 * m, sroot - 4 * m);
    double front_in = gear_tip_radius(&sun) + 1.0 * m;
    scene_mesh_annulus(&mm, plate_in, plate_r, z0 - gap - tp, z0 - gap, NPLATE);
    upload(&c->back, &mm, &T->tris, 1);
    for (int k = 0; k < c->npl; k++)
        for (int i = 0; i < c->n; i++) {
            double f = c->ang[k][i];
            scene_mesh_cylinder(&mm, c->orbit[k] * cos(f), c->orbit[k] * sin(f), pin[k], shaft_z0,
                                z1 + gap + tp * 0.999, 24);
        }
    upload(&c->pins, &mm, &T->tris, 1);
    scene_mesh_annulus(&mm, front_in, plate_r, z1 + gap, z1 + gap + tp, NPLATE);
    upload(&c->front, &mm, &T->tris, 1);
    c->zlo = z0 - gap - tp;
    c->zhi = c->shaft_top;
    /* probe points at the rest pose: the sun's face near the top, the ring's
    ** face at the bottom (towards the camera), the carrier's front plate
    ** half-way between the first two planets (outer planets in a double set) */
    double ra = M_PI / 2;
    c->probe[0][0] = 0.72 * sroot * cos(ra);
    c->probe[0][1] = 0.72 * sroot * sin(ra);
    c->probe[0][2] = z1;
    double rr = !c->rear ? 0.5 * (gear_root_radius(&ring) + c->rim) : 0;
    c->probe[1][0] = 0;
    c->probe[1][1] = -rr;
    c->probe[1][2] = z1;
    double fc = c->ang[c->npl - 1][0] + M_PI / c->n;
    double rc_ = 0.5 * (front_in + plate_r);
    c->probe[2][0] = rc_ * cos(fc);
    c->probe[2][1] = rc_ * sin(fc);
    c->probe[2][2] = z1 + gap + tp;
    gear_poly_free(&ps);
    gear_poly_free(&pp[0]);
    gear_poly_free(&pp[1]);
    gear_poly_free(&pr);
    return 0;
}

/* }==================================================================== */

/* {====================================================================
** Cameras
** ===================================================================== */

static void cam_at(double dist, double face, scene_camera *cam)
{
    const double tilt = 34.0 * M_PI / 180.0, az = -24.0 * M_PI / 180.0;
    memset(cam, 0, sizeof *cam);
    cam->fovy = 24.0 * M_PI / 180.0;
    cam->eye[0] = dist * sin(tilt) * sin(az);
    cam->eye[1] = -dist * sin(tilt) * cos(az);
    cam->eye[2] = dist * cos(tilt);
    cam->up[1] = 1;
    cam->znear = dist * 0.3;
    cam->zfar = dist * 2.0 + 10 * face;
}

/* Projected bounding box {x0, y0, x1, y1} in a cw x ch viewport of the
** cell's outer cylinder (rim) and shaft end. -1 if behind the camera. */
static int cell_bbox(const cell *c, const scene_camera *cam, int cw, int ch, double bb[4])
{
    bb[0] = bb[1] = INFINITY;
    bb[2] = bb[3] = -INFINITY;
    const double cyl[2][3] = {{c->rim, c->zlo, c->zhi - 0.0}, {c->shaft_r, c->zhi, c->zhi}};
    for (int q = 0; q < 2; q++)
        for (int k = 0; k < 2; k++)
            for (int i = 0; i < 96; i++) {
                double a = 2 * M_PI * i / 96, r = cyl[q][0] / cos(M_PI / 96);
                double p[3] = {r * cos(a), r * sin(a), cyl[q][1 + k]}, px, py;
                if (scene_project(cam, cw, ch, p, &px, &py) != 0) return -1;
                bb[0] = fmin(bb[0], px);
                bb[1] = fmin(bb[1], py);
                bb[2] = fmax(bb[2], px);
                bb[3] = fmax(bb[3], py);
            }
    return 0;
}

/* One distance for every cell (common scale): the smallest at which every
** cell's rim fits 94 % of its viewport; then each camera is shifted so its
** set sits in the middle of its cell. */
static void cameras(trgl *T, const tr_desc *t)
{
    double dist = 0;
    for (int i = 0; i < T->ncell; i++) {
        cell *c = &T->c[i];
        double face = t->set[c->set].face_mm * 1e-3;
        double d = c->rim / tan(12.0 * M_PI / 180.0) * 1.2;
        for (int it = 0; it < 6; it++) {
            scene_camera cam;
            cam_at(d, face, &cam);
            double bb[4];
            if (cell_bbox(c, &cam, c->vp[2], c->vp[3], bb) != 0) { d *= 1.5; continue; }
            double f = fmax((bb[2] - bb[0]) / (0.94 * c->vp[2]),
                            (bb[3] - bb[1]) / (0.94 * c->vp[3]));
            d *= fmax(0.5, f);
            if (fabs(f - 1) < 0.01) break;
        }
        dist = fmax(dist, d);
    }
    for (int i = 0; i < T->ncell; i++) {
        cell *c = &T->c[i];
        cam_at(dist, t->set[c->set].face_mm * 1e-3, &c->cam);
        double bb[4];
        if (cell_bbox(c, &c->cam, c->vp[2], c->vp[3], bb) == 0) {
            double nx = (bb[0] + bb[2]) / c->vp[2] - 1, ny = 1 - (bb[1] + bb[3]) / c->vp[3];
            c->cam.shift_x = -nx;
            c->cam.shift_y = -ny;
        }
    }
}

/* }==================================================================== */

/* {====================================================================
** Public
** ===================================================================== */

static const char *WHEEL_WORDS[3][3] = {
    {"sun, planets, ring", "", ""},
    {"sun, inner/outer planets, ring", "", ""},
    {"front: small sun, short/long pinions, ring", "rear: large sun, long pinions", ""}};

trgl *trgl_create(const tr_desc *t, int w, int h, int msaa, sl_err *e)
{
    if (!t || t->nsets < 1 || w < 16 || h < 16) {
        sl_seterr(e, SL_EXIT_INPUT, "transmission scene: no gearsets or a bad size");
        return NULL;
    }
    trgl *T = sl_calloc(1, sizeof *T);
    T->w = w;
    T->h = h;
    for (int s = 0; s < t->nsets; s++) {
        const tr_gearset *G = &t->set[s];
        for (int r = 0; r < (G->type == TR_RAVIGNEAUX ? 2 : 1); r++) {
            cell *c = &T->c[T->ncell++];
            c->set = s;
            c->rear = r;
            int car = G->member[G->nmem - 1];
            c->car_mem = car;
            c->sun_mem = G->member[r ? 1 : 0];
            c->ring_mem = r ? -1 : G->member[G->type == TR_RAVIGNEAUX ? 2 : 1];
            snprintf(c->caption, sizeof c->caption, "%s %s", G->name, WHEEL_WORDS[G->type][r]);
            cell_layout(c, G);
        }
    }
    /* cells of equal width across the image */
    for (int i = 0; i < T->ncell; i++) {
        cell *c = &T->c[i];
        int x0 = (int)lround((double)w * i / T->ncell), x1 = (int)lround((double)w * (i + 1) / T->ncell);
        c->vp[0] = x0;
        c->vp[1] = 0;
        c->vp[2] = x1 - x0;
        c->vp[3] = h;
    }
    for (int m = 0; m < t->nmembers && m < TR_MAX_MEMBERS; m++) {
        double rgb[3];
        trgl_shaft_rgb(t, t->mem_shaft[m], rgb);
        for (int j = 0; j < 3; j++) T->mem_col[m][j] = (float)rgb[j];
    }
    T->gl = glr_create(GLR_BACKEND_AUTO, w, h, msaa, e);
    if (!T->gl) {
        free(T);
        return NULL;
    }
    const char *vs, *fs;
    scene_shaders(&vs, &fs);
    T->prog = glr_program(vs, fs, e);
    if (!T->prog) {
        trgl_free(&T);
        return NULL;
    }
    T->u_mvp = glGetUniformLocation(T->prog, "uMVP");
    T->u_model = glGetUniformLocation(T->prog, "uModel");
    T->u_color = glGetUniformLocation(T->prog, "uColor");
    T->u_eye = glGetUniformLocation(T->prog, "uEye");
    T->u_alpha = glGetUniformLocation(T->prog, "uAlpha");
    T->u_spec = glGetUniformLocation(T->prog, "uSpec");
    for (int i = 0; i < T->ncell; i++) cell_dims(&T->c[i], &t->set[T->c[i].set]);
    cameras(T, t);
    for (int i = 0; i < T->ncell; i++)
        if (cell_meshes(T, &T->c[i], &t->set[T->c[i].set], e) != 0) {
            trgl_free(&T);
            return NULL;
        }
    GLenum err = glGetError();
    if (err != GL_NO_ERROR) {
        sl_seterr(e, SL_ERR_UNAVAILABLE, "transmission scene: GL error 0x%x uploading meshes",
                  err);
        trgl_free(&T);
        return NULL;
    }
    return T;
}

void trgl_free(trgl **pg)
{
    if (!pg || !*pg) return;
    trgl *T = *pg;
    if (T->gl) {
        for (int i = 0; i < T->ncell; i++) {
            cell *c = &T->c[i];
            gpu *all[] = {&c->sun, &c->shaft, &c->pl[0], &c->pl[1], &c->ring, &c->back,
                          &c->pins, &c->front};
            for (size_t k = 0; k < sizeof all / sizeof all[0]; k++) scene_gpu_free(all[k]);
        }
        if (T->prog) glDeleteProgram(T->prog);
        glr_free(&T->gl);
    }
    free(T);
    *pg = NULL;
}

int trgl_ncells(const trgl *g) { return g->ncell; }

void trgl_cell(const trgl *g, int i, int rect[4], char *caption, size_t n)
{
    const cell *c = &g->c[i];
    rect[0] = c->vp[0];
    rect[1] = g->h - c->vp[1] - c->vp[3];
    rect[2] = c->vp[2];
    rect[3] = c->vp[3];
    if (caption) snprintf(caption, n, "%s", c->caption);
}

size_t trgl_triangles(const trgl *g) { return g->tris; }

int trgl_member_pixel(const trgl *g, int member, double *px, double *py)
{
    for (int i = 0; i < g->ncell; i++) {
        const cell *c = &g->c[i];
        int k = member == c->sun_mem ? 0 : member == c->ring_mem ? 1 : member == c->car_mem ? 2
                                                                                           : -1;
        if (k < 0) continue;
        double x, y;
        /* at the rest pose every probe lies on a face that is round (sun, ring
        ** band, carrier plate), so the local point is the world point */
        double p[3] = {c->probe[k][0], c->probe[k][1], c->probe[k][2]};
        if (scene_project(&c->cam, c->vp[2], c->vp[3], p, &x, &y) != 0) return -1;
        *px = c->vp[0] + x;
        *py = (g->h - c->vp[1] - c->vp[3]) + y;
        return 0;
    }
    return -1;
}

static void mul4(const double a[16], const double b[16], double o[16])
{
    double r[16];
    for (int c = 0; c < 4; c++)
        for (int rr = 0; rr < 4; rr++) {
            double s = 0;
            for (int k = 0; k < 4; k++) s += a[k * 4 + rr] * b[c * 4 + k];
            r[c * 4 + rr] = s;
        }
    memcpy(o, r, sizeof r);
}

static void draw(trgl *T, const gpu *g, const double VP[16], double cx, double cy, double rot,
                 const float col[3], float alpha, float spec)
{
    gear_place pl = {cx, cy, rot};
    double M[16], MVP[16];
    scene_model_matrix(&pl, M);
    mul4(VP, M, MVP);
    float fm[16], fmvp[16];
    for (int i = 0; i < 16; i++) {
        fm[i] = (float)M[i];
        fmvp[i] = (float)MVP[i];
    }
    glUniformMatrix4fv(T->u_mvp, 1, GL_FALSE, fmvp);
    glUniformMatrix4fv(T->u_model, 1, GL_FALSE, fm);
    glUniform3fv(T->u_color, 1, col);
    glUniform1f(T->u_alpha, alpha);
    glUniform1f(T->u_spec, spec);
    glBindVertexArray(g->vao);
    glDrawElements(GL_TRIANGLES, g->n, GL_UNSIGNED_INT, (void *)0);
}

/* Cell c's viewport, view-projection matrix VP and eye position. */
static void cell_view(const trgl *T, const cell *c, double VP[16])
{
    glViewport(c->vp[0], c->vp[1], c->vp[2], c->vp[3]);
    double V[16], Pm[16];
    scene_camera_matrices(&c->cam, c->vp[2], c->vp[3], V, Pm);
    mul4(Pm, V, VP);
    glUniform3f(T->u_eye, (float)c->cam.eye[0], (float)c->cam.eye[1], (float)c->cam.eye[2]);
}

int trgl_draw(trgl *T, const trgl_pose *P, unsigned char *px, sl_err *e)
{
    glr_begin(T->gl);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(GL_CCW);
    glClearColor(SCENE_BG_R / 255.0f, SCENE_BG_G / 255.0f, SCENE_BG_B / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glUseProgram(T->prog);
    for (int i = 0; i < T->ncell; i++) {
        cell *c = &T->c[i];
        double VP[16];
        cell_view(T, c, VP);
        const float *cs = T->mem_col[c->sun_mem], *cc = T->mem_col[c->car_mem];
        float shaft_col[3], back_col[3];
        for (int j = 0; j < 3; j++) {
            shaft_col[j] = 0.72f * cs[j];
            back_col[j] = 0.62f * cc[j];
        }
        double ac = P->member[c->car_mem];
        for (int k = 0; k < c->npl; k++) {
            double rel = P->planet_rel[c->set][c->kind[k]];
            const float *col = c->kind[k] ? C_P2 : C_P1;
            for (int q = 0; q < c->n; q++) {
                double f = c->ang[k][q] + ac;
                draw(T, &c->pl[k], VP, c->orbit[k] * cos(f), c->orbit[k] * sin(f),
                     c->phase[k][q] + ac + rel, col, 1, 0.45f);
            }
        }
        draw(T, &c->pins, VP, 0, 0, ac, cc, 1, 0.4f);
        double as = c->sun_phase + P->member[c->sun_mem];
        draw(T, &c->sun, VP, 0, 0, as, cs, 1, 0.45f);
        draw(T, &c->shaft, VP, 0, 0, as, shaft_col, 1, 0.3f);
        if (c->ring_mem >= 0)
            draw(T, &c->ring, VP, 0, 0, c->ring_phase + P->member[c->ring_mem],
                 T->mem_col[c->ring_mem], 1, 0.5f);
        draw(T, &c->back, VP, 0, 0, ac, back_col, 1, 0.15f);
    }
    /* translucent front plates last, without depth writes */
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    for (int i = 0; i < T->ncell; i++) {
        cell *c = &T->c[i];
        double VP[16];
        cell_view(T, c, VP);
        draw(T, &c->front, VP, 0, 0, P->member[c->car_mem], T->mem_col[c->car_mem], 0.25f,
             0.25f);
    }
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glDisable(GL_CULL_FACE);
    glBindVertexArray(0);
    glViewport(0, 0, T->w, T->h);
    /* the translucent plates leave alpha below 1: glr_read's resolve writes
    ** opaque pixels (the colour-masked clear that was here was a full pass
    ** over every sample, as scene.c found) */
    GLenum err = glGetError();
    if (err != GL_NO_ERROR)
        return sl_seterr(e, SL_ERR_UNAVAILABLE, "transmission scene: GL error 0x%x", err);
    if (glr_read(T->gl, GLR_BGRA, px, (size_t)T->w * 4, e) != GLR_OK) return -1;
    return 0;
}

/* }==================================================================== */
