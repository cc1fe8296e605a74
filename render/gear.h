/*
** gear.h -- pure gear geometry for the renderer (no GL, no I/O).
**
** Involute spur gears in 2D: external teeth (sun, planets) and internal teeth
** (ring), with true involute flanks, tip and root circles, profile shift and
** CIRCULAR-ARC root fillets (a circle of radius rho*m tangent to the flank and to
** the root circle; not the generated trochoid -- see gear.c for why it clears).
** Below the base circle the flank continues as a radial line down to the fillet.
**
** Angles are radians, lengths in the caller's unit (metres in shiftlab). A gear's
** local frame has tooth 0 centred on the +x axis; for an internal gear "tooth"
** means the ring's material tooth (the tooth spaces sit at odd multiples of pi/z).
**
** The double-pinion layout (physics.md section 1.3): the sun S meshes with the
** inner planet P1, P1 with the outer planet P2, P2 with the ring R. The centre
** distances a1 (S-P1), a2 (P1-P2), a3 (R-P2) form a triangle; the angle at the
** axis between the P1 and P2 centres is acos((a1^2+a3^2-a2^2)/(2 a1 a3)).
**
** Ownership: gear_outline() fills a caller-owned gear_poly; free it with
** gear_poly_free(). Everything else works on caller-owned structs.
*/
#ifndef GEAR_H
#define GEAR_H

#include <stddef.h>

#include "util.h"

enum { GEAR_OK = 0, GEAR_ERR_ARG = -1, GEAR_ERR_GEOMETRY = -2 };
#define GEAR_MAX_PLANETS 8

/* One gear. Zero coefficients ha/hf/rho mean the ISO 53 basic rack defaults
** 1.0, 1.25, 0.38. `thin` is a backlash allowance: the circular tooth thickness
** at the pitch circle is reduced by thin*m (for an internal gear the tooth
** space is widened by thin*m), so meshing outlines do not touch. */
typedef struct gear_spec {
    int z;          /* number of teeth, >= 6 */
    int internal;   /* nonzero: internal teeth (ring gear) */
    double m;       /* module */
    double alpha;   /* reference pressure angle */
    double x;       /* profile shift coefficient (internal: positive widens the space) */
    double ha, hf;  /* addendum and dedendum coefficients */
    double rho;     /* root fillet radius coefficient */
    double thin;    /* backlash allowance coefficient (x m), >= 0 */
} gear_spec;

/* Polyline: n points (x,y interleaved in xy[2n]), closed (last joins first). */
typedef struct gear_poly {
    size_t n;
    double *xy;
} gear_poly;

/* ---- elementary involute geometry ---- */

/* inv(a) = tan a - a. */
double gear_inv(double a);
/* Inverse of gear_inv on [0, pi/2) (Newton); returns the angle. */
double gear_inv_inverse(double v);
/* Point at radius r (>= rb) on the involute of the base circle rb whose start
** point is at polar angle 0; the involute unwinds towards positive angles, so
** the point's polar angle is inv(acos(rb/r)). */
void gear_involute_point(double rb, double r, double *x, double *y);

double gear_pitch_radius(const gear_spec *g);  /* m z / 2 */
double gear_base_radius(const gear_spec *g);   /* pitch radius * cos(alpha) */
/* Tip radius: external r + (ha+x)m (the outer circle); internal r - (ha-x)m
** (the inner circle, where the ring's teeth end). */
double gear_tip_radius(const gear_spec *g);
/* Root radius: external r - (hf-x)m; internal r + (hf+x)m. */
double gear_root_radius(const gear_spec *g);
/* Circular tooth thickness at the pitch circle, without the backlash allowance:
** external pi m/2 + 2 x m tan(alpha); internal pi m/2 - 2 x m tan(alpha). */
double gear_pitch_thickness(const gear_spec *g);
/* Half the angular tooth thickness (polar angle of the flank from the tooth
** centre line) at radius r, including the backlash allowance. r must be >= the
** base radius; for an internal gear this is the ring tooth's half angle. */
double gear_flank_half_angle(const gear_spec *g, double r);
/* Circular tooth thickness at radius r (r >= base radius), with allowance. */
double gear_thickness_at(const gear_spec *g, double r);

/* Fills `out` with the closed tooth outline of the whole gear in its local frame
** (external: the outer boundary, counter-clockwise; internal: the inner toothed
** boundary of the ring, counter-clockwise). `res` is the number of segments per
** flank (>= 2; about 10 looks smooth at 720p). Returns GEAR_OK, or
** GEAR_ERR_ARG / GEAR_ERR_GEOMETRY with e filled (e.g. pointed teeth). */
int gear_outline(const gear_spec *g, int res, gear_poly *out, sl_err *e);
/* The same outline with a coarser sampling for rendering: `arc_seg` (>= 1)
** segments for each half tip land, each root fillet and each half root arc
** (gear_outline uses 3 or more, and 1-2 degree steps on the root arcs); 0 gives
** gear_outline's sampling. At 720p a tooth spans about 15 pixels, and res = 3,
** arc_seg = 1 (13-15 points per tooth instead of 28-30) is indistinguishable
** while halving the triangles. */
int gear_outline_lod(const gear_spec *g, int res, int arc_seg, gear_poly *out, sl_err *e);
void gear_poly_free(gear_poly *p);

/* Working centre distance of a mesh (external pair, or internal: gear 2 is the
** ring), from the working pressure angle inv(aw) = inv(a) + 2 tan(a) xsum/zsum
** with xsum = x1+x2, zsum = z1+z2 (internal: x2-x1, z2-z1). Equals m(z1+z2)/2
** (internal m(z2-z1)/2) without profile shift. */
double gear_center_distance(const gear_spec *g1, const gear_spec *g2);

/* ---- double-pinion planetary layout ---- */

typedef struct gear_set_spec {
    int zs, zp1, zp2, zr;  /* tooth counts: sun, inner planet, outer planet, ring */
    int nplanets;          /* planet pairs, equally spaced, 1..GEAR_MAX_PLANETS */
    double m, alpha;       /* module, pressure angle */
    double x_s, x_p1, x_p2, x_r; /* profile shift coefficients */
    double thin;           /* backlash allowance coefficient for every gear */
} gear_set_spec;

typedef struct gear_layout {
    gear_spec sun, p1, p2, ring;
    int n;
    double a1, a2, a3;   /* centre distances S-P1, P1-P2, R-P2 */
    double delta;        /* angle from the P1 centre to its P2 centre seen from the axis (> 0) */
    /* Polar angles of the planet centres at carrier angle 0 (P1 at radius a1, P2 at a3). */
    double p1_ang[GEAR_MAX_PLANETS], p2_ang[GEAR_MAX_PLANETS];
    /* Rest tooth phases: rotation of each gear's local frame when every member
    ** angle is zero, chosen so each mesh has a tooth facing a space on the line
    ** of centres (symmetric, no interpenetration). */
    double sun_phase, ring_phase;
    double p1_phase[GEAR_MAX_PLANETS], p2_phase[GEAR_MAX_PLANETS];
    double assembly_error; /* largest ring-phase mismatch between pairs (rad) */
} gear_layout;

/* Computes the layout; fails (GEAR_ERR_GEOMETRY) if the centre distances do
** not form a triangle, if (zr - zs)/n is not an integer (pairs cannot be
** assembled equally spaced) or if neighbouring planets collide. */
int gear_layout_compute(const gear_set_spec *s, gear_layout *L, sl_err *e);

/* Member angles (rad): sun, carrier and ring absolute; planet spins relative to
** the carrier (world spin of a planet = carrier + relative). */
typedef struct gear_angles {
    double sun, carrier, ring, p1_rel, p2_rel;
} gear_angles;

/* World placement: centre (cx, cy) and rotation `rot` of a gear's local frame. */
typedef struct gear_place {
    double cx, cy, rot;
} gear_place;

typedef struct gear_world {
    gear_place sun, ring, carrier;
    gear_place p1[GEAR_MAX_PLANETS], p2[GEAR_MAX_PLANETS];
} gear_world;

/* Pose: planet centres orbit with the carrier angle; a planet's rotation is
** its rest phase + carrier angle + its relative spin. */
void gear_world_pose(const gear_layout *L, const gear_angles *a, gear_world *w);

/* Kinematically consistent angles from the sun and carrier angles (rigid
** meshes): p1_rel = -(zs/zp1)(sun-carrier), p2_rel = +(zs/zp2)(sun-carrier),
** ring = carrier + (zs/zr)(sun-carrier). */
void gear_angles_rigid(const gear_layout *L, double sun, double carrier, gear_angles *a);

/* Transforms a local polyline by a placement into `out` (out->xy sized by caller
** or NULL: then allocated; free with gear_poly_free). */
void gear_poly_place(const gear_poly *in, const gear_place *p, gear_poly *out);

/* Do two closed simple polygons overlap (any edge crossing, or one containing a
** vertex of the other)? `inner_b` nonzero treats b as the boundary of a HOLE in
** material (the ring): overlap then means a's material leaves the hole, i.e. an
** edge crossing or a vertex of a outside b. Returns 1 or 0. */
int gear_poly_overlap(const gear_poly *a, const gear_poly *b, int inner_b);

/* Smallest distance between the two polylines' vertices and edges (for tests:
** how close the meshing flanks come). */
double gear_poly_distance(const gear_poly *a, const gear_poly *b);

#endif
