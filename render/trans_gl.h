/*
** trans_gl.h -- the 3D scene of a whole transmission (any tr_desc), drawn
** with GL 3.3 core into one image: every gearset side by side in its own
** cell (the order of the description, which is the order along the shaft in
** the shipped examples), all cells seen through the same three-quarter
** camera at one common scale, so set sizes compare truly.
**
** Why side by side and not in section: coaxial sets stacked on one axis hide
** each other's planets and suns in any view a camera can take, and a
** half-section shows only two planets per set edge-on; side by side every
** mesh of every set turns in full view, and the shaft colours tie together
** the members the housing would hide.
**
** Content per cell (meshes from gear.c outlines through scene.h's builders,
** the same shading as the study's scene): the sun with its shaft, the
** planets on the pins of their carrier (back plate opaque, front plate
** translucent), the ring with its rim. A Ravigneaux set takes two cells:
** its front plane (small sun, short pinions, the long pinions' front part,
** ring) and its rear plane (large sun and the long pinions' rear part, on
** the same carrier). A double-pinion set shows inner and outer planets.
**
** Colours: every member (sun, ring, carrier) takes the colour of the shaft
** it belongs to (trgl_shaft_rgb; the housing is dark grey); planets belong
** to no shaft and are neutral steel (inner / short light, outer / long
** darker).
**
** A trgl holds GL objects: create, draw and free it on the thread whose GL
** context is current (see glr.h; trgl_create makes the context).
*/
#ifndef SL_TRANS_GL_H
#define SL_TRANS_GL_H

#include "trans.h"
#include "util.h"

typedef struct trgl trgl;

/* The pose: absolute angle of every member (index = global member id, rad,
** positive in the input's direction about the common axis) and the planet
** spins relative to their carrier ([set][0] simple planet / inner / short,
** [set][1] outer / long). */
typedef struct trgl_pose {
    double member[TR_MAX_MEMBERS];
    double planet_rel[TR_MAX_SETS][2];
} trgl_pose;

/* Builds the meshes of every gearset of t for an image of w x h pixels and
** a GL context of that size with `msaa` samples (1, 2, 4). Returns NULL with
** e (SL_ERR_UNAVAILABLE without GL, SL_EXIT_INPUT for geometry the layout
** cannot place). */
trgl *trgl_create(const tr_desc *t, int w, int h, int msaa, sl_err *e);
void trgl_free(trgl **g);

/* Renders pose P into px (w x h BGRA, rows top-down). ANIM-style 0 / -1 with e. */
int trgl_draw(trgl *g, const trgl_pose *P, unsigned char *px, sl_err *e);

/* Cells: how many, and cell i's pixel rectangle {x, y, w, h} (y down) with
** its caption ("PS2 front: small sun, short/long pinions"). */
int trgl_ncells(const trgl *g);
void trgl_cell(const trgl *g, int i, int rect[4], char *caption, size_t n);

/* Pixel (x right, y down, in the w x h image) of a point on the front face
** of `member` (global id) at the rest pose: the sun's and the ring's faces
** half-way across, the carrier's front plate between two planets. The first
** cell showing the member is used. Returns 0, or -1 for an unknown member. */
int trgl_member_pixel(const trgl *g, int member, double *px, double *py);

/* Colour (linear 0..1 RGB as drawn before lighting) of shaft i of t. */
void trgl_shaft_rgb(const tr_desc *t, int shaft, double rgb[3]);

/* Triangles drawn per frame. */
size_t trgl_triangles(const trgl *g);

#endif
