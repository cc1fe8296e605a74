/*
** scene.h -- 3D scene of the double-pinion gear set, drawn with GL 3.3 core.
**
** Meshes come from gear.c outlines extruded over the face width: sun (with a
** shaft through its bore), three P1 and three P2 planets on pins, the ring with
** internal teeth and an outer rim, and the carrier as two plates joined by the
** planet pins: the back plate is opaque, the front plate translucent (alpha
** 0.25) so the planets show through it. The gear axis is world +z; the face of
** the set looks towards +z. Lighting is Blinn-Phong (per vertex) with a key and a fill light;
** colours: sun gold, P1 blue, P2 green, ring steel grey, carrier violet.
**
** The camera is fixed: a three-quarter view from the +z side, the set shifted
** right in the frame on wide images so the left part stays free for the
** overlay text (scene_default_camera).
**
** A scene holds GL objects: create, draw and free it with the same GL context
** current (see glr.h).
*/
#ifndef SCENE_H
#define SCENE_H

#include "gear.h"
#include "util.h"

/* Return values; each error also fills the sl_err (util.h): SCENE_ERR_ARG
** with SL_EXIT_INPUT, SCENE_ERR_GL with SL_ERR_UNAVAILABLE. */
enum { SCENE_OK = 0, SCENE_ERR_ARG = -1, SCENE_ERR_GL = -2 };

/* Background colour of every frame (sRGB bytes), so callers can compose a
** cropped render onto a background of exactly the same colour. */
#define SCENE_BG_R 28
#define SCENE_BG_G 31
#define SCENE_BG_B 38

typedef struct scene scene;

/* Camera: look-at, vertical field of view, clip planes, and a shift of the
** projected image in normalised device coordinates (x right, y up, -1..1). */
typedef struct scene_camera {
    double eye[3], target[3], up[3];
    double fovy;          /* radians */
    double znear, zfar;
    double shift_x, shift_y;
} scene_camera;

/* Builds the meshes for the layout with face width `face` (same unit as the
** module) and uploads them; `res` is gear_outline's segments per flank.
** Returns NULL with e filled on failure. */
scene *scene_create(const gear_layout *L, double face, int res, sl_err *e);
void scene_free(scene **s);

/* Number of triangles drawn per frame (for statistics). */
size_t scene_triangles(const scene *s);

/* The fixed three-quarter camera for an image of w x h pixels: looks at the
** middle of the set from 38 degrees off the axis, fits the ring's rim into
** 82 % of the image height and, when w/h > 1.4, shifts the set right so its
** centre sits at 63 % of the width. */
void scene_default_camera(const gear_layout *L, double face, int w, int h, scene_camera *cam);

/* Pixel rectangle box = {x, y, width, height} (y down from the top) that holds
** every part of the set at any pose, seen through cam in a w x h image (with
** two pixels of margin, clamped to the image). Returns 0, or -1 if the set is
** partly behind the camera or outside the image. */
int scene_bounds(const gear_layout *L, double face, const scene_camera *cam, int w, int h,
                 int box[4]);

/* Camera for rendering only the sub-rectangle box of cam's w x h image into a
** box[2] x box[3] image: the same projection, narrowed and shifted, so the
** crop shows exactly those pixels of the full frame (up to rounding). */
void scene_camera_crop(const scene_camera *cam, int w, int h, const int box[4],
                       scene_camera *out);

/* Column-major 4x4 view and projection matrices (OpenGL convention; the
** projection includes the NDC shift). */
void scene_camera_matrices(const scene_camera *cam, int w, int h, double view[16],
                           double proj[16]);

/* Projects a world point to pixel coordinates (x right, y DOWN from the top
** left corner, pixel centres at .5). Returns 0, or -1 if the point is behind
** the camera. */
int scene_project(const scene_camera *cam, int w, int h, const double p[3], double *px,
                  double *py);

/* Model matrix of a placed member: translate (cx, cy, 0), rotate by rot about z. */
void scene_model_matrix(const gear_place *p, double m[16]);

/* Draws one frame with the member angles `a` into the currently bound
** framebuffer of w x h pixels (glr_begin first). Returns SCENE_OK or
** SCENE_ERR_GL with e filled. */
int scene_draw(scene *s, const scene_camera *cam, const gear_angles *a, int w, int h,
               sl_err *e);

/* ---- mesh builders for other scenes (render/trans_gl.c) ----
** The same CPU meshes scene_create builds: vertices of 6 floats (position,
** normal), 32-bit triangle indices; each call appends to m (start from a
** zeroed scene_mesh; free with scene_mesh_free). Only the +z faces are built
** (the camera looks from +z). */
typedef struct scene_mesh {
    size_t nv, capv, ni, capi;
    float *v;
    unsigned *idx;
} scene_mesh;
/* External gear: toothed wall of outline p (z teeth, root radius rroot)
** from z0 to z1 and the +z face down to the bore rbore. */
void scene_mesh_gear(scene_mesh *m, const gear_poly *p, int z, double rroot, double rbore,
                     double z0, double z1);
/* Ring: internal toothed wall, the +z face out to the rim rout, the rim wall. */
void scene_mesh_ring(scene_mesh *m, const gear_poly *p, int z, double rroot, double rout,
                     double z0, double z1);
/* Cylinder at (cx, cy) of radius r from z0 to z1 with its +z end, n segments. */
void scene_mesh_cylinder(scene_mesh *m, double cx, double cy, double r, double z0, double z1,
                         int n);
/* Annulus plate r0 < r1 from z0 to z1 (walls and the +z face), n segments. */
void scene_mesh_annulus(scene_mesh *m, double r0, double r1, double z0, double z1, int n);
void scene_mesh_free(scene_mesh *m);
/* A mesh in GL buffers (names are GLuint, the count a GLsizei): vertex array,
** vertex and index buffers, number of indices. scene_gpu_upload puts m into
** static buffers and empties m; scene_gpu_free deletes them (zeroed g: no-op). */
typedef struct scene_gpu {
    unsigned vao, vbo, ibo;
    int n;
} scene_gpu;
void scene_gpu_upload(scene_gpu *g, scene_mesh *m);
void scene_gpu_free(scene_gpu *g);
/* The GLSL 3.30 sources of scene_draw's per-vertex Blinn-Phong program
** (uniforms uMVP, uModel, uColor, uEye, uSpec, uAlpha; static strings). */
void scene_shaders(const char **vs, const char **fs);

#endif
