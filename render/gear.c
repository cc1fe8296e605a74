/*
** gear.c -- involute tooth outlines and the double-pinion planetary layout.
**
** Tooth profile (external gear, tooth centred on +x): the flank at radius R sits
** at polar angle +-beta(R), beta(R) = s/(2r) + inv(alpha) - inv(acos(rb/R)), the
** classic involute thickness relation. Below the base circle the flank is
** continued radially. The root fillet is a circular arc of radius rho*m
** tangent to the flank and to the root circle (found by bisection along the
** flank). We use the circular arc rather than the generated trochoid because it
** is simple and robust for every tooth count; with the basic-rack radius 0.38 m
** the arc stays below the lowest contact point of all meshes in the 54/21/19/108
** set (tests/test_gear.c checks that sampled meshing outlines never overlap).
**
** Internal gear: the tooth SPACE of a ring has exactly the shape of an external
** tooth with space width e = pi m/2 + 2 x m tan(alpha), reaching from the tip
** (inner) circle out to the root (outer) circle, so the same relations are used
** with the roles of tooth and space exchanged; its fillet is tangent to the
** root circle from inside.
*/
#include "gear.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* {====================================================================
** Elementary relations
** ===================================================================== */

double gear_inv(double a) { return tan(a) - a; }

double gear_inv_inverse(double v)
{
    if (v <= 0) return 0;
    double a = cbrt(3.0 * v); /* inv(a) ~ a^3/3 for small a */
    if (a > 1.5) a = 1.5;
    for (int i = 0; i < 60; i++) {
        double t = tan(a), f = t - a - v, d = t * t;
        if (d <= 0) break;
        double na = a - f / d;
        if (na <= 0) na = a / 2;
        if (na >= M_PI / 2) na = (a + M_PI / 2) / 2;
        if (fabs(na - a) < 1e-15) { a = na; break; }
        a = na;
    }
    return a;
}

void gear_involute_point(double rb, double r, double *x, double *y)
{
    double th = r > rb ? gear_inv(acos(rb / r)) : 0.0;
    *x = r * cos(th);
    *y = r * sin(th);
}

static double coef(double v, double dflt) { return v > 0 ? v : dflt; }

double gear_pitch_radius(const gear_spec *g) { return g->m * g->z / 2.0; }
double gear_base_radius(const gear_spec *g) { return gear_pitch_radius(g) * cos(g->alpha); }

double gear_tip_radius(const gear_spec *g)
{
    double r = gear_pitch_radius(g), ha = coef(g->ha, 1.0);
    return g->internal ? r - (ha - g->x) * g->m : r + (ha + g->x) * g->m;
}

double gear_root_radius(const gear_spec *g)
{
    double r = gear_pitch_radius(g), hf = coef(g->hf, 1.25);
    return g->internal ? r + (hf + g->x) * g->m : r - (hf - g->x) * g->m;
}

double gear_pitch_thickness(const gear_spec *g)
{
    double d = 2.0 * g->x * g->m * tan(g->alpha);
    return M_PI * g->m / 2.0 + (g->internal ? -d : d);
}

/* Half angle of the involute "bump" (external tooth, or internal tooth space)
** at radius R, clamped to the base circle below it. */
static double bump_half_angle(const gear_spec *g, double R)
{
    double r = gear_pitch_radius(g), rb = gear_base_radius(g);
    double w; /* bump width at the pitch circle, with the backlash allowance */
    if (g->internal)
        w = M_PI * g->m / 2.0 + 2.0 * g->x * g->m * tan(g->alpha) + g->thin * g->m;
    else
        w = gear_pitch_thickness(g) - g->thin * g->m;
    double aR = R > rb ? acos(rb / R) : 0.0;
    return w / (2.0 * r) + gear_inv(g->alpha) - gear_inv(aR);
}

double gear_flank_half_angle(const gear_spec *g, double r)
{
    double b = bump_half_angle(g, r);
    return g->internal ? M_PI / g->z - b : b;
}

double gear_thickness_at(const gear_spec *g, double r)
{
    return 2.0 * r * gear_flank_half_angle(g, r);
}

double gear_center_distance(const gear_spec *g1, const gear_spec *g2)
{
    int internal = g2->internal;
    double zsum = internal ? g2->z - g1->z : g2->z + g1->z;
    double xsum = internal ? g2->x - g1->x : g2->x + g1->x;
    double a0 = g1->m * zsum / 2.0;
    if (fabs(xsum) < 1e-12) return a0;
    double iw = gear_inv(g1->alpha) + 2.0 * tan(g1->alpha) * xsum / zsum;
    double aw = gear_inv_inverse(iw);
    return a0 * cos(g1->alpha) / cos(aw);
}

/* }==================================================================== */

/* {====================================================================
** Outline construction
** ===================================================================== */

typedef struct pts {
    size_t n, cap;
    double *xy;
} pts;

static void pts_add(pts *p, double x, double y)
{
    if (p->n > 0) { /* drop coincident points */
        double dx = x - p->xy[2 * p->n - 2], dy = y - p->xy[2 * p->n - 1];
        if (dx * dx + dy * dy < 1e-24) return;
    }
    if (p->n == p->cap) {
        p->cap = p->cap ? 2 * p->cap : 64;
        p->xy = sl_reallocarray(p->xy, p->cap, 2 * sizeof(double));
    }
    p->xy[2 * p->n] = x;
    p->xy[2 * p->n + 1] = y;
    p->n++;
}

static void add_polar(pts *p, double R, double th) { pts_add(p, R * cos(th), R * sin(th)); }

/* Left (positive-angle) flank point of the bump at radius R and its normal
** pointing away from the bump (into the external gear's tooth space, or into
** the ring's tooth material side... i.e. towards increasing angle). */
static void flank_point(const gear_spec *g, double R, double *px, double *py, double *nx,
                        double *ny)
{
    double th = bump_half_angle(g, R);
    *px = R * cos(th);
    *py = R * sin(th);
    double h = 1e-7 * R;
    double th2 = bump_half_angle(g, R + h);
    double tx = (R + h) * cos(th2) - *px, ty = (R + h) * sin(th2) - *py;
    double tl = hypot(tx, ty);
    tx /= tl;
    ty /= tl;
    *nx = -ty; /* tangent rotated +90 degrees: towards increasing angle */
    *ny = tx;
}

/* Fillet centre for the bump's left flank. External (`outside` = 0): the circle
** lies outside the bump (in the tooth space), tangent to the root circle rf
** from outside: |C| = rf + rho. Internal (`outside` = 1, the bump is the ring's
** space): the circle lies inside the bump, tangent to the root circle from
** inside: |C| = rf - rho. Returns the flank radius of the tangent point. */
static int fillet_solve(const gear_spec *g, double rf, double rtip, double rho, int internal,
                        double *Rstar, double *cx, double *cy)
{
    double lo = internal ? rtip : rf, hi = internal ? rf : rtip;
    double px, py, nx, ny;
    /* f(R) < 0 near the root, > 0 away from it */
    for (int it = 0; it < 100; it++) {
        double mid = 0.5 * (lo + hi);
        flank_point(g, mid, &px, &py, &nx, &ny);
        double f;
        if (internal) {
            double Cx = px - rho * nx, Cy = py - rho * ny;
            f = (rf - rho) - hypot(Cx, Cy); /* > 0 far from the root (small R) */
            if (f > 0) lo = mid; else hi = mid;
        } else {
            double Cx = px + rho * nx, Cy = py + rho * ny;
            f = hypot(Cx, Cy) - (rf + rho);
            if (f > 0) hi = mid; else lo = mid;
        }
    }
    double R = 0.5 * (lo + hi);
    flank_point(g, R, &px, &py, &nx, &ny);
    double s = internal ? -rho : rho;
    *cx = px + s * nx;
    *cy = py + s * ny;
    *Rstar = R;
    if (R <= fmin(rf, rtip) + 1e-9 * rf || R >= fmax(rf, rtip) - 1e-9 * rf) return -1;
    return 0;
}

/* Arc around (cx,cy) from point a to point b (shorter way), n segments, end
** points included. */
static void add_arc(pts *p, double cx, double cy, double ax, double ay, double bx, double by,
                    int n)
{
    double a0 = atan2(ay - cy, ax - cx), a1 = atan2(by - cy, bx - cx);
    double d = a1 - a0;
    while (d > M_PI) d -= 2 * M_PI;
    while (d < -M_PI) d += 2 * M_PI;
    double r = hypot(ax - cx, ay - cy);
    for (int i = 0; i <= n; i++) {
        double t = a0 + d * i / n;
        pts_add(p, cx + r * cos(t), cy + r * sin(t));
    }
}

/* Half profile of one bump, from the bump centre at its "top" to the centre of
** the neighbouring gap. External: top = tip circle (tooth centre, angle 0) to
** the space centre at pi/z on the root circle. Internal (bump = ring space,
** centred at angle 0 in the space frame): top = root circle to the ring tooth
** centre at pi/z on the tip circle. */
static int half_profile(const gear_spec *g, int res, int arc_seg, pts *h, sl_err *e)
{
    double ra = gear_tip_radius(g), rf = gear_root_radius(g), rb = gear_base_radius(g);
    double rho = coef(g->rho, 0.38) * g->m;
    double half_gap = M_PI / g->z;
    double Rs = 0, cx = 0, cy = 0;
    int internal = g->internal != 0;

    /* the bump must not be pointed at its top, nor the gap closed at its bottom */
    if (!internal && bump_half_angle(g, ra) <= 0.01 * half_gap)
        return sl_seterr(e, SL_EXIT_INPUT, "gear z=%d: pointed teeth (tip too high)", g->z),
               GEAR_ERR_GEOMETRY;
    if (internal && bump_half_angle(g, ra) >= 0.99 * half_gap)
        return sl_seterr(e, SL_EXIT_INPUT, "ring z=%d: pointed teeth at the tip circle", g->z),
               GEAR_ERR_GEOMETRY;

    /* fillet; shrink rho until it fits between the flank and the gap centre */
    double phic = 0;
    for (int tries = 0;; tries++) {
        int bad = fillet_solve(g, rf, ra, rho, internal, &Rs, &cx, &cy) != 0;
        phic = atan2(cy, cx);
        if (!internal && phic >= half_gap) bad = 1;
        if (internal && phic <= 0) bad = 1;
        if (!bad) break;
        rho *= 0.8;
        if (tries > 40)
            return sl_seterr(e, SL_EXIT_INPUT, "gear z=%d: no room for a root fillet", g->z),
                   GEAR_ERR_GEOMETRY;
    }
    double flx, fly, nx, ny;
    flank_point(g, Rs, &flx, &fly, &nx, &ny);
    double Cl = hypot(cx, cy);
    double tx = cx / Cl * rf, ty = cy / Cl * rf; /* fillet tangent point on the root circle */
    int nfil = arc_seg > 0 ? arc_seg : res / 2 > 3 ? res / 2 : 3;

    if (!internal) {
        double bt = bump_half_angle(g, ra);
        int ntip = arc_seg > 0 ? arc_seg : 3;
        for (int i = 0; i <= ntip; i++) add_polar(h, ra, bt * i / ntip);
        /* flank ra -> Rs, with the base circle as an exact break point */
        for (int i = 1; i <= res; i++) {
            double R = ra + (Rs - ra) * i / res;
            double Rp = ra + (Rs - ra) * (i - 1) / res;
            if (rb < Rp && rb > R) add_polar(h, rb, bump_half_angle(g, rb));
            add_polar(h, R, bump_half_angle(g, R));
        }
        add_arc(h, cx, cy, flx, fly, tx, ty, nfil);
        double a0 = phic, a1 = half_gap;
        int nr = arc_seg > 0 ? arc_seg : (int)ceil((a1 - a0) / (M_PI / 90)) + 1;
        for (int i = 1; i <= nr; i++) add_polar(h, rf, a0 + (a1 - a0) * i / nr);
    } else {
        int nr = arc_seg > 0 ? arc_seg : (int)ceil(phic / (M_PI / 180)) + 1;
        for (int i = 0; i <= nr; i++) add_polar(h, rf, phic * i / nr);
        add_arc(h, cx, cy, tx, ty, flx, fly, nfil);
        for (int i = 1; i <= res; i++) {
            double R = Rs + (ra - Rs) * i / res;
            double Rp = Rs + (ra - Rs) * (i - 1) / res;
            if (rb < Rp && rb > R) add_polar(h, rb, bump_half_angle(g, rb));
            add_polar(h, R, bump_half_angle(g, R));
        }
        double a0 = bump_half_angle(g, ra), a1 = half_gap;
        int nt = arc_seg > 0 ? arc_seg : 3;
        for (int i = 1; i <= nt; i++) add_polar(h, ra, a0 + (a1 - a0) * i / nt);
    }
    return GEAR_OK;
}

int gear_outline(const gear_spec *g, int res, gear_poly *out, sl_err *e)
{
    return gear_outline_lod(g, res, 0, out, e);
}

int gear_outline_lod(const gear_spec *g, int res, int arc_seg, gear_poly *out, sl_err *e)
{
    out->n = 0;
    out->xy = NULL;
    if (!g || g->z < 6 || !(g->m > 0) || !(g->alpha > 0.1) || !(g->alpha < 0.7) || g->thin < 0)
        return sl_seterr(e, SL_EXIT_INPUT, "gear: invalid spec (z >= 6, m > 0, "
                         "alpha in (0.1, 0.7) rad, thin >= 0)"), GEAR_ERR_ARG;
    if (res < 2) res = 2;
    pts h = {0};
    int rc = half_profile(g, res, arc_seg, &h, e);
    if (rc != GEAR_OK) { free(h.xy); return rc; }
    /* one bump = mirrored reversed half + half; the last point (gap centre) is
    ** dropped, as it is the next bump's first point */
    pts one = {0};
    for (size_t i = h.n; i-- > 1;) pts_add(&one, h.xy[2 * i], -h.xy[2 * i + 1]);
    for (size_t i = 0; i + 1 < h.n; i++) pts_add(&one, h.xy[2 * i], h.xy[2 * i + 1]);
    free(h.xy);
    pts all = {0};
    double off = g->internal ? M_PI / g->z : 0.0; /* ring: put a tooth (not a space) on +x */
    for (int k = 0; k < g->z; k++) {
        double a = 2.0 * M_PI * k / g->z + off, c = cos(a), s = sin(a);
        for (size_t i = 0; i < one.n; i++) {
            double x = one.xy[2 * i], y = one.xy[2 * i + 1];
            pts_add(&all, c * x - s * y, s * x + c * y);
        }
    }
    free(one.xy);
    out->n = all.n;
    out->xy = all.xy;
    return GEAR_OK;
}

void gear_poly_free(gear_poly *p)
{
    if (!p) return;
    free(p->xy);
    p->xy = NULL;
    p->n = 0;
}

/* }==================================================================== */

/* {====================================================================
** Layout and pose
** ===================================================================== */

static void fill_spec(gear_spec *g, int z, int internal, const gear_set_spec *s, double x)
{
    memset(g, 0, sizeof *g);
    g->z = z;
    g->internal = internal;
    g->m = s->m;
    g->alpha = s->alpha;
    g->x = x;
    g->thin = s->thin;
}

/* Rotation of gear 2 so that it meshes (external pair) with gear 1 at rotation
** th1, centre direction phi from 1 to 2: z1(phi-th1) + z2(phi+pi-th2) = pi. */
static double mesh_ext(int z1, int z2, double phi, double th1)
{
    return phi + M_PI - (M_PI - z1 * (phi - th1)) / z2;
}

static double wrap_pitch(double d, int z)
{
    double p = 2.0 * M_PI / z;
    d = fmod(d, p);
    if (d > p / 2) d -= p;
    if (d < -p / 2) d += p;
    return d;
}

int gear_layout_compute(const gear_set_spec *s, gear_layout *L, sl_err *e)
{
    memset(L, 0, sizeof *L);
    if (!s || s->zs < 6 || s->zp1 < 6 || s->zp2 < 6 || s->zr <= s->zs || s->nplanets < 1 ||
        s->nplanets > GEAR_MAX_PLANETS || !(s->m > 0) || !(s->alpha > 0.1) ||
        !(s->alpha < 0.7))
        return sl_seterr(e, SL_EXIT_INPUT, "gear set: invalid tooth counts, planet count "
                         "(1..%d), module or pressure angle", GEAR_MAX_PLANETS), GEAR_ERR_ARG;
    fill_spec(&L->sun, s->zs, 0, s, s->x_s);
    fill_spec(&L->p1, s->zp1, 0, s, s->x_p1);
    fill_spec(&L->p2, s->zp2, 0, s, s->x_p2);
    fill_spec(&L->ring, s->zr, 1, s, s->x_r);
    L->n = s->nplanets;
    L->a1 = gear_center_distance(&L->sun, &L->p1);
    L->a2 = gear_center_distance(&L->p1, &L->p2);
    L->a3 = gear_center_distance(&L->p2, &L->ring);
    double c = (L->a1 * L->a1 + L->a3 * L->a3 - L->a2 * L->a2) / (2 * L->a1 * L->a3);
    if (!(c >= -1 && c <= 1))
        return sl_seterr(e, SL_EXIT_INPUT, "gear set %d/%d/%d/%d: centre distances %g, %g, %g "
                         "do not form a triangle", s->zs, s->zp1, s->zp2, s->zr, L->a1, L->a2,
                         L->a3), GEAR_ERR_GEOMETRY;
    L->delta = acos(c);
    L->sun_phase = 0;
    double maxerr = 0;
    for (int i = 0; i < L->n; i++) {
        double f1 = 2.0 * M_PI * i / L->n, f2 = f1 + L->delta;
        L->p1_ang[i] = f1;
        L->p2_ang[i] = f2;
        double x1 = L->a1 * cos(f1), y1 = L->a1 * sin(f1);
        double x2 = L->a3 * cos(f2), y2 = L->a3 * sin(f2);
        L->p1_phase[i] = mesh_ext(s->zs, s->zp1, f1, L->sun_phase);
        double f12 = atan2(y2 - y1, x2 - x1);
        L->p2_phase[i] = mesh_ext(s->zp1, s->zp2, f12, L->p1_phase[i]);
        /* ring: zr(f2-thr) - zp2(f2-thp2) = pi */
        double thr = f2 - (M_PI + s->zp2 * (f2 - L->p2_phase[i])) / s->zr;
        if (i == 0) L->ring_phase = thr;
        else {
            double d = fabs(wrap_pitch(thr - L->ring_phase, s->zr));
            if (d > maxerr) maxerr = d;
        }
    }
    L->assembly_error = maxerr;
    if (maxerr > 1e-6)
        return sl_seterr(e, SL_EXIT_INPUT, "gear set %d/%d/%d/%d: %d planet pairs cannot be "
                         "assembled equally spaced ((zr-zs)/n must be an integer)", s->zs, s->zp1,
                         s->zp2, s->zr, L->n), GEAR_ERR_GEOMETRY;
    if (L->n > 1) {
        /* P2 of pair i against P1 of pair i+1, and the P1s and P2s among themselves */
        double step = 2.0 * M_PI / L->n;
        double ra1 = gear_tip_radius(&L->p1), ra2 = gear_tip_radius(&L->p2);
        double d21 = sqrt(L->a1 * L->a1 + L->a3 * L->a3 -
                          2 * L->a1 * L->a3 * cos(step - L->delta));
        double d11 = 2 * L->a1 * sin(step / 2), d22 = 2 * L->a3 * sin(step / 2);
        if (d21 < ra1 + ra2 || d11 < 2 * ra1 || d22 < 2 * ra2)
            return sl_seterr(e, SL_EXIT_INPUT, "gear set: %d planet pairs collide", L->n),
                   GEAR_ERR_GEOMETRY;
    }
    return GEAR_OK;
}

void gear_world_pose(const gear_layout *L, const gear_angles *a, gear_world *w)
{
    memset(w, 0, sizeof *w);
    w->sun.rot = L->sun_phase + a->sun;
    w->ring.rot = L->ring_phase + a->ring;
    w->carrier.rot = a->carrier;
    for (int i = 0; i < L->n; i++) {
        double f1 = L->p1_ang[i] + a->carrier, f2 = L->p2_ang[i] + a->carrier;
        w->p1[i].cx = L->a1 * cos(f1);
        w->p1[i].cy = L->a1 * sin(f1);
        w->p1[i].rot = L->p1_phase[i] + a->carrier + a->p1_rel;
        w->p2[i].cx = L->a3 * cos(f2);
        w->p2[i].cy = L->a3 * sin(f2);
        w->p2[i].rot = L->p2_phase[i] + a->carrier + a->p2_rel;
    }
}

void gear_angles_rigid(const gear_layout *L, double sun, double carrier, gear_angles *a)
{
    double d = sun - carrier;
    a->sun = sun;
    a->carrier = carrier;
    a->p1_rel = -(double)L->sun.z / L->p1.z * d;
    a->p2_rel = (double)L->sun.z / L->p2.z * d;
    a->ring = carrier + (double)L->sun.z / L->ring.z * d;
}

void gear_poly_place(const gear_poly *in, const gear_place *p, gear_poly *out)
{
    if (!out->xy || out->n < in->n) {
        free(out->xy);
        out->xy = sl_reallocarray(NULL, in->n ? in->n : 1, 2 * sizeof(double));
    }
    out->n = in->n;
    double c = cos(p->rot), s = sin(p->rot);
    for (size_t i = 0; i < in->n; i++) {
        double x = in->xy[2 * i], y = in->xy[2 * i + 1];
        out->xy[2 * i] = p->cx + c * x - s * y;
        out->xy[2 * i + 1] = p->cy + s * x + c * y;
    }
}

/* }==================================================================== */

/* {====================================================================
** Polygon tests
** ===================================================================== */

static void bbox(const gear_poly *p, double b[4])
{
    b[0] = b[1] = INFINITY;
    b[2] = b[3] = -INFINITY;
    for (size_t i = 0; i < p->n; i++) {
        double x = p->xy[2 * i], y = p->xy[2 * i + 1];
        if (x < b[0]) b[0] = x;
        if (y < b[1]) b[1] = y;
        if (x > b[2]) b[2] = x;
        if (y > b[3]) b[3] = y;
    }
}

static int seg_cross(const double *p, const double *q, const double *r, const double *s)
{
    double d1x = q[0] - p[0], d1y = q[1] - p[1], d2x = s[0] - r[0], d2y = s[1] - r[1];
    double den = d1x * d2y - d1y * d2x;
    if (den == 0) return 0;
    double ex = r[0] - p[0], ey = r[1] - p[1];
    double t = (ex * d2y - ey * d2x) / den, u = (ex * d1y - ey * d1x) / den;
    return t >= 0 && t <= 1 && u >= 0 && u <= 1;
}

static int point_in(const gear_poly *p, double x, double y)
{
    int in = 0;
    for (size_t i = 0, j = p->n - 1; i < p->n; j = i++) {
        double xi = p->xy[2 * i], yi = p->xy[2 * i + 1], xj = p->xy[2 * j], yj = p->xy[2 * j + 1];
        if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) in = !in;
    }
    return in;
}

int gear_poly_overlap(const gear_poly *a, const gear_poly *b, int inner_b)
{
    if (a->n < 3 || b->n < 3) return 0;
    double ba[4], bb[4];
    bbox(a, ba);
    bbox(b, bb);
    if (!inner_b && (ba[2] < bb[0] || bb[2] < ba[0] || ba[3] < bb[1] || bb[3] < ba[1])) return 0;
    for (size_t i = 0; i < a->n; i++) {
        const double *p = &a->xy[2 * i], *q = &a->xy[2 * ((i + 1) % a->n)];
        double ex0 = fmin(p[0], q[0]), ex1 = fmax(p[0], q[0]);
        double ey0 = fmin(p[1], q[1]), ey1 = fmax(p[1], q[1]);
        if (ex1 < bb[0] || ex0 > bb[2] || ey1 < bb[1] || ey0 > bb[3]) continue;
        for (size_t j = 0; j < b->n; j++) {
            const double *r = &b->xy[2 * j], *s = &b->xy[2 * ((j + 1) % b->n)];
            if (fmax(r[0], s[0]) < ex0 || fmin(r[0], s[0]) > ex1 || fmax(r[1], s[1]) < ey0 ||
                fmin(r[1], s[1]) > ey1)
                continue;
            if (seg_cross(p, q, r, s)) return 1;
        }
    }
    if (inner_b) return !point_in(b, a->xy[0], a->xy[1]);
    return point_in(b, a->xy[0], a->xy[1]) || point_in(a, b->xy[0], b->xy[1]);
}

static double pt_seg(double x, double y, const double *p, const double *q)
{
    double dx = q[0] - p[0], dy = q[1] - p[1], l2 = dx * dx + dy * dy;
    double t = l2 > 0 ? ((x - p[0]) * dx + (y - p[1]) * dy) / l2 : 0;
    if (t < 0) t = 0;
    if (t > 1) t = 1;
    return hypot(x - p[0] - t * dx, y - p[1] - t * dy);
}

static double one_way(const gear_poly *a, const gear_poly *b)
{
    double best = INFINITY;
    for (size_t i = 0; i < a->n; i++) {
        double x = a->xy[2 * i], y = a->xy[2 * i + 1];
        for (size_t j = 0; j < b->n; j++) {
            const double *r = &b->xy[2 * j], *s = &b->xy[2 * ((j + 1) % b->n)];
            /* cheap reject against the current best */
            if (fabs(r[0] - x) > best + fabs(s[0] - r[0]) ||
                fabs(r[1] - y) > best + fabs(s[1] - r[1]))
                continue;
            double d = pt_seg(x, y, r, s);
            if (d < best) best = d;
        }
    }
    return best;
}

double gear_poly_distance(const gear_poly *a, const gear_poly *b)
{
    double d1 = one_way(a, b), d2 = one_way(b, a);
    return d1 < d2 ? d1 : d2;
}

/* }==================================================================== */
