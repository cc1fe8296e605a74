/*
** test_gear.c -- involute geometry, outlines and the double-pinion layout
** (render/gear.c). The reference set is physics.md section 1: 54/21/19/108,
** 20 degree pressure angle, three planet pairs.
**
** Expected: the flank crosses the pitch circle at half the tooth thickness
** s = pi m/2 + 2 x m tan(alpha); centre distances a1 = 37.5 m, a2 = 20 m,
** a3 = 44.5 m and the P1-P2 angle 26.51 degrees; meshing outlines never overlap
** while turning with the kinematic ratios, but do overlap when one member is
** turned by more than the backlash (so the phases really mesh).
*/
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gear.h"

/* Double-precision comparison (cmocka's assert_float_equal works in float). */
#define assert_near(a, b, tol)                                                            \
    do {                                                                                  \
        double a_ = (a), b_ = (b);                                                        \
        if (!(fabs(a_ - b_) <= (tol)))                                                    \
            fail_msg("%s = %.17g, expected %.17g (tol %g)", #a, a_, b_, (double)(tol));   \
    } while (0)

#define DEG (M_PI / 180.0)

static gear_set_spec ref_set(double thin)
{
    gear_set_spec s = {.zs = 54, .zp1 = 21, .zp2 = 19, .zr = 108, .nplanets = 3,
                       .m = 2e-3, .alpha = 20 * DEG, .thin = thin};
    return s;
}

static void test_involute_basics(void **state)
{
    (void)state;
    gear_spec g = {.z = 21, .m = 2e-3, .alpha = 20 * DEG};
    double r = gear_pitch_radius(&g), rb = gear_base_radius(&g);
    assert_near(r, 0.021, 1e-15);
    assert_near(rb, 0.021 * cos(20 * DEG), 1e-15);
    /* involute point at the pitch circle: polar angle inv(alpha) = 0.014904 */
    double x, y;
    gear_involute_point(rb, r, &x, &y);
    assert_near(hypot(x, y), r, 1e-15);
    assert_near(atan2(y, x), 0.0149043839, 1e-9);
    /* the involute's defining property: the unwound string length r_b*(theta+phi)
    ** equals the tangent length sqrt(r^2 - rb^2) */
    double R = 0.0225, ar = acos(rb / R);
    gear_involute_point(rb, R, &x, &y);
    double pol = atan2(y, x);
    assert_near(rb * (pol + ar), sqrt(R * R - rb * rb), 1e-12);
    assert_near(gear_inv_inverse(gear_inv(0.4)), 0.4, 1e-12);
    assert_near(gear_inv_inverse(gear_inv(0.05)), 0.05, 1e-12);
}

static void test_thickness(void **state)
{
    (void)state;
    double xs[] = {0.0, 0.3, -0.2};
    for (int i = 0; i < 3; i++) {
        gear_spec g = {.z = 19, .m = 3e-3, .alpha = 20 * DEG, .x = xs[i]};
        double s = M_PI * g.m / 2 + 2 * xs[i] * g.m * tan(g.alpha);
        assert_near(gear_pitch_thickness(&g), s, 1e-15);
        assert_near(gear_thickness_at(&g, gear_pitch_radius(&g)), s, 1e-14);
        gear_spec r = {.z = 108, .internal = 1, .m = 3e-3, .alpha = 20 * DEG, .x = xs[i]};
        double sr = M_PI * r.m / 2 - 2 * xs[i] * r.m * tan(r.alpha);
        assert_near(gear_thickness_at(&r, gear_pitch_radius(&r)), sr, 1e-14);
    }
    gear_spec g = {.z = 54, .m = 2e-3, .alpha = 20 * DEG};
    assert_near(gear_tip_radius(&g), 0.056, 1e-15);
    assert_near(gear_root_radius(&g), 0.0515, 1e-15);
    gear_spec r = {.z = 108, .internal = 1, .m = 2e-3, .alpha = 20 * DEG};
    assert_near(gear_tip_radius(&r), 0.106, 1e-15);
    assert_near(gear_root_radius(&r), 0.1105, 1e-15);
}

/* Finds where the outline crosses radius R on the flank of tooth 0 with
** positive polar angle, and returns that polar angle. */
static double outline_angle_at(const gear_poly *p, double R, double lo, double hi)
{
    for (size_t i = 0; i < p->n; i++) {
        const double *a = &p->xy[2 * i], *b = &p->xy[2 * ((i + 1) % p->n)];
        double ra = hypot(a[0], a[1]), rb = hypot(b[0], b[1]);
        if ((ra - R) * (rb - R) > 0 || ra == rb) continue;
        double t = (R - ra) / (rb - ra);
        double x = a[0] + t * (b[0] - a[0]), y = a[1] + t * (b[1] - a[1]);
        double th = atan2(y, x);
        if (th > lo && th < hi) return th;
    }
    return NAN;
}

static void test_outline_pitch_point(void **state)
{
    (void)state;
    int zs[] = {54, 21, 19};
    for (int k = 0; k < 3; k++) {
        gear_spec g = {.z = zs[k], .m = 2e-3, .alpha = 20 * DEG, .x = 0.1};
        gear_poly p;
        assert_int_equal(gear_outline(&g, 200, &p, NULL), GEAR_OK);
        double r = gear_pitch_radius(&g);
        double th = outline_angle_at(&p, r, 0, M_PI / g.z);
        double expect = gear_pitch_thickness(&g) / (2 * r);
        assert_near(th, expect, 1e-5 * expect);
        /* tip and root circles are the extreme radii */
        double rmin = INFINITY, rmax = 0;
        for (size_t i = 0; i < p.n; i++) {
            double R = hypot(p.xy[2 * i], p.xy[2 * i + 1]);
            rmin = fmin(rmin, R);
            rmax = fmax(rmax, R);
        }
        assert_near(rmax, gear_tip_radius(&g), 1e-9);
        assert_near(rmin, gear_root_radius(&g), 1e-6 * r);
        gear_poly_free(&p);
    }
    /* ring: tooth 0 centred on +x, its flank crosses the pitch circle at half
    ** the ring tooth thickness */
    gear_spec r = {.z = 108, .internal = 1, .m = 2e-3, .alpha = 20 * DEG};
    gear_poly p;
    assert_int_equal(gear_outline(&r, 200, &p, NULL), GEAR_OK);
    double R = gear_pitch_radius(&r);
    double th = outline_angle_at(&p, R, 0, M_PI / r.z);
    double expect = gear_pitch_thickness(&r) / (2 * R);
    assert_near(th, expect, 1e-5 * expect);
    gear_poly_free(&p);
}

static void test_layout(void **state)
{
    (void)state;
    gear_set_spec s = ref_set(0);
    gear_layout L;
    assert_int_equal(gear_layout_compute(&s, &L, NULL), GEAR_OK);
    assert_near(L.a1, 37.5 * s.m, 1e-15);
    assert_near(L.a2, 20.0 * s.m, 1e-15);
    assert_near(L.a3, 44.5 * s.m, 1e-15);
    assert_near(L.delta / DEG, 26.51, 0.005);
    assert_true(L.assembly_error < 1e-9);
    gear_angles a = {0.3, 0.7, 0.1, 0.2, -0.4};
    gear_world w;
    gear_world_pose(&L, &a, &w);
    for (int i = 0; i < 3; i++) {
        assert_near(hypot(w.p1[i].cx, w.p1[i].cy), L.a1, 1e-15);
        assert_near(hypot(w.p2[i].cx, w.p2[i].cy), L.a3, 1e-15);
        assert_near(hypot(w.p2[i].cx - w.p1[i].cx, w.p2[i].cy - w.p1[i].cy), L.a2, 1e-15);
        /* orbit with the carrier, spin = phase + carrier + relative */
        assert_near(atan2(w.p1[i].cy, w.p1[i].cx),
                           remainder(2 * M_PI * i / 3 + 0.7, 2 * M_PI), 1e-12);
        assert_near(w.p2[i].rot, L.p2_phase[i] + 0.7 - 0.4, 1e-15);
    }
    /* infeasible sets */
    gear_set_spec bad = s;
    bad.nplanets = 4; /* (108-54)/4 not an integer */
    assert_int_equal(gear_layout_compute(&bad, &L, NULL), GEAR_ERR_GEOMETRY);
    bad = s;
    bad.zp2 = 90;
    sl_err e = {0};
    assert_int_equal(gear_layout_compute(&bad, &L, &e), GEAR_ERR_GEOMETRY);
    assert_non_null(strstr(e.msg, "triangle"));
    /* profile shift: working centre distance grows */
    gear_spec g1 = {.z = 21, .m = 1, .alpha = 20 * DEG, .x = 0.2};
    gear_spec g2 = {.z = 19, .m = 1, .alpha = 20 * DEG, .x = 0.1};
    double aw = gear_center_distance(&g1, &g2);
    double alw = acos(20 * cos(20 * DEG) / aw);
    assert_near(gear_inv(alw), gear_inv(20 * DEG) + 2 * tan(20 * DEG) * 0.3 / 40, 1e-12);
}

typedef struct meshset {
    gear_layout L;
    gear_poly sun, p1, p2, ring;
} meshset;

/* Outlines with `res` segments per flank; arc_seg as gear_outline_lod (0 =
** gear_outline's sampling). */
static void meshset_init_lod(meshset *m, double thin, int res, int arc_seg)
{
    gear_set_spec s = ref_set(thin);
    assert_int_equal(gear_layout_compute(&s, &m->L, NULL), GEAR_OK);
    assert_int_equal(gear_outline_lod(&m->L.sun, res, arc_seg, &m->sun, NULL), GEAR_OK);
    assert_int_equal(gear_outline_lod(&m->L.p1, res, arc_seg, &m->p1, NULL), GEAR_OK);
    assert_int_equal(gear_outline_lod(&m->L.p2, res, arc_seg, &m->p2, NULL), GEAR_OK);
    assert_int_equal(gear_outline_lod(&m->L.ring, res, arc_seg, &m->ring, NULL), GEAR_OK);
}

static void meshset_init(meshset *m, double thin) { meshset_init_lod(m, thin, 10, 0); }

static void meshset_free(meshset *m)
{
    gear_poly_free(&m->sun);
    gear_poly_free(&m->p1);
    gear_poly_free(&m->p2);
    gear_poly_free(&m->ring);
}

/* Number of overlapping meshes for the pose; *dmin gets the closest approach. */
static int count_overlaps(const meshset *m, const gear_angles *a, int pair, double *dmin)
{
    gear_world w;
    gear_world_pose(&m->L, a, &w);
    gear_poly S = {0}, P1 = {0}, P2 = {0}, R = {0};
    gear_poly_place(&m->sun, &w.sun, &S);
    gear_poly_place(&m->p1, &w.p1[pair], &P1);
    gear_poly_place(&m->p2, &w.p2[pair], &P2);
    gear_poly_place(&m->ring, &w.ring, &R);
    int n = gear_poly_overlap(&S, &P1, 0) + gear_poly_overlap(&P1, &P2, 0) +
            gear_poly_overlap(&P2, &R, 1) + gear_poly_overlap(&P2, &S, 0);
    if (dmin) {
        double d = gear_poly_distance(&S, &P1);
        d = fmin(d, gear_poly_distance(&P1, &P2));
        d = fmin(d, gear_poly_distance(&P2, &R));
        *dmin = d;
    }
    gear_poly_free(&S);
    gear_poly_free(&P1);
    gear_poly_free(&P2);
    gear_poly_free(&R);
    return n;
}

static void test_no_interpenetration(void **state)
{
    (void)state;
    meshset m;
    meshset_init(&m, 0.04);
    /* rotate following the rigid kinematics, low gear (carrier held) and a
    ** general motion (carrier turning too); 23 steps over a sun pitch and more */
    for (int k = 0; k < 23; k++) {
        double ths = k * 0.0131, thc = (k % 2) ? 0.0 : -0.37 * k * 0.0131;
        gear_angles a;
        gear_angles_rigid(&m.L, ths, thc, &a);
        for (int p = 0; p < 3; p++) {
            double d;
            assert_int_equal(count_overlaps(&m, &a, p, &d), 0);
            /* teeth are in close mesh: the gap is about the backlash, not more */
            assert_true(d < 0.04 * m.L.sun.m);
        }
    }
    /* turning one planet by twice the backlash angle makes it collide */
    gear_angles a;
    gear_angles_rigid(&m.L, 0.05, 0.0, &a);
    a.p1_rel += 0.1; /* 0.1 rad on the P1 pitch circle = 2.1 mm >> 0.08 mm backlash */
    assert_true(count_overlaps(&m, &a, 0, NULL) > 0);
    gear_angles_rigid(&m.L, 0.05, 0.0, &a);
    a.ring += 0.01;
    assert_true(count_overlaps(&m, &a, 1, NULL) > 0);
    meshset_free(&m);

    /* with a backlash of only 0.002 m (4 um here) the outlines still never
    ** cross: no tip/fillet interference anywhere along the path of contact.
    ** (At exactly zero backlash the ring's chorded tooth spaces are slightly
    ** narrower than the true involute ones, so a tangent contact shows up.) */
    meshset_init(&m, 0.002);
    for (int k = 0; k < 40; k++) {
        gear_angles_rigid(&m.L, 0.00531 * k, 0.0, &a);
        assert_int_equal(count_overlaps(&m, &a, k % 3, NULL), 0);
    }
    meshset_free(&m);
}

static void test_bad_specs(void **state)
{
    (void)state;
    gear_poly p;
    gear_spec g = {.z = 3, .m = 1, .alpha = 20 * DEG};
    assert_int_equal(gear_outline(&g, 10, &p, NULL), GEAR_ERR_ARG);
    gear_spec pointed = {.z = 10, .m = 1, .alpha = 20 * DEG, .x = 1.5};
    sl_err e = {0};
    assert_int_equal(gear_outline(&pointed, 10, &p, &e), GEAR_ERR_GEOMETRY);
    assert_non_null(strstr(e.msg, "pointed"));
}

/* The coarse outlines the renderer uses (2 segments per flank, one per tip
** half, fillet and root half arc): about 12 points per tooth, the same
** pitch-circle thickness, and still no interpenetration with the 0.04 m
** backlash allowance (the chord sagitta stays far below it). */
static void test_outline_lod(void **state)
{
    (void)state;
    meshset m;
    meshset_init_lod(&m, 0.04, 2, 1);
    const gear_poly *polys[4] = {&m.sun, &m.p1, &m.p2, &m.ring};
    const gear_spec *specs[4] = {&m.L.sun, &m.L.p1, &m.L.p2, &m.L.ring};
    for (int i = 0; i < 4; i++) {
        gear_poly fine = {0};
        assert_int_equal(gear_outline(specs[i], 10, &fine, NULL), GEAR_OK);
        assert_true(polys[i]->n <= 14 * (size_t)specs[i]->z);
        assert_true(polys[i]->n * 2 < fine.n);
        /* every coarse vertex lies on the fine outline's curves: within 1 um */
        for (size_t j = 0; j < polys[i]->n; j += 3) {
            gear_poly one = {1, polys[i]->xy + 2 * j};
            assert_true(gear_poly_distance(&one, &fine) < 1e-6);
        }
        gear_poly_free(&fine);
    }
    for (int k = 0; k < 23; k++) {
        gear_angles a;
        gear_angles_rigid(&m.L, k * 0.0131, (k % 2) ? 0.0 : -0.37 * k * 0.0131, &a);
        for (int p = 0; p < 3; p++) assert_int_equal(count_overlaps(&m, &a, p, NULL), 0);
    }
    meshset_free(&m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_involute_basics),
        cmocka_unit_test(test_thickness),
        cmocka_unit_test(test_outline_pitch_point),
        cmocka_unit_test(test_layout),
        cmocka_unit_test(test_no_interpenetration),
        cmocka_unit_test(test_bad_specs),
        cmocka_unit_test(test_outline_lod),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
