/*
 * test_net_mesh.c — geometry of the cable net: node and wire counts of the regular
 * subdivision against their closed forms, six neighbours inside, merging of shared edges
 * in the row layout, perimeter ropes, the bulge, node masses and the refused geometries.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/law.h"
#include "avanet/net.h"

static av_net_spec spec_of(double mesh_m, double sag_m) {
    av_net_spec s;
    memset(&s, 0, sizeof s);
    s.present = 1;
    s.mesh_m = mesh_m;
    s.sag_m = sag_m;
    s.contact_size_m = 0.08;
    s.wire = (av_wire_prop){1.6e11, 2.0e-5, 3.0e4};
    s.perimeter = (av_wire_prop){1.6e11, 1.2e-4, 2.0e5};
    return s;
}

static int *degrees(const av_net *net) {
    int *deg = calloc((size_t)net->n_nodes, sizeof *deg);
    assert_non_null(deg);
    for (int w = 0; w < net->n_wires; w++) {
        deg[net->wire[w][0]]++;
        deg[net->wire[w][1]]++;
    }
    return deg;
}

/* Distance of point p from the segment a-b in the (x2, x3) plane, and whether its
 * projection falls inside the segment. */
static double off_segment(const double p[2], const double a[2], const double b[2], int *inside) {
    double ex = b[0] - a[0], ey = b[1] - a[1], len2 = ex * ex + ey * ey;
    double t = ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / len2;
    *inside = t > -1e-9 && t < 1 + 1e-9;
    return fabs((p[0] - a[0]) * ey - (p[1] - a[1]) * ex) / sqrt(len2);
}

static int on_panel_edge(const av_panel *pan, const double x[3], int e) {
    int inside;
    double d = off_segment(&x[1], pan->v[(e + 1) % 3], pan->v[(e + 2) % 3], &inside);
    return inside && d < 1e-9;
}

/* Every pair of nodes at least d_m apart in the (x2, x3) plane: merged, not doubled. */
static void assert_nodes_apart(const av_net *net, double d_m) {
    for (int i = 0; i < net->n_nodes; i++)
        for (int j = i + 1; j < net->n_nodes; j++)
            assert_true(hypot(net->x0[i][1] - net->x0[j][1], net->x0[i][2] - net->x0[j][2]) > d_m);
}

/* Row layout of two poles of unequal heights, 3 m apart. */
static void build_row_of_two(av_net_spec *s, av_net *net) {
    av_pole poles[2] = {{1.0, 0.2, 2.0}, {4.0, 0.2, 2.5}};
    s->layout_row = 1;
    assert_int_equal(av_net_build(s, poles, 2, 5.0, 0.0, net, NULL, 0), AV_OK);
}

static void test_single_panel_counts(void **state) {
    (void)state;
    av_panel tri = {{{0.0, 0.0}, {3.0, 0.0}, {0.5, 2.0}}}; /* longest edge sqrt(10.25) */
    double longest = sqrt(2.5 * 2.5 + 4.0);
    const double meshes[] = {5.0, 3.2, 1.0, 0.5, 0.33, 0.2};
    for (size_t m = 0; m < sizeof meshes / sizeof meshes[0]; m++) {
        av_net_spec s = spec_of(meshes[m], 0.3);
        s.n_panels = 1;
        s.panels = &tri;
        av_net net;
        char msg[256];
        assert_int_equal(av_net_build(&s, NULL, 0, 10.0, 0.0, &net, msg, sizeof msg), AV_OK);
        int n = (int)ceil(longest / meshes[m]);
        assert_int_equal(net.n_nodes, (n + 1) * (n + 2) / 2);
        assert_int_equal(net.n_wires, 3 * n * (n + 1) / 2);
        int *deg = degrees(&net);
        int fixed = 0, perimeter = 0;
        for (int i = 0; i < net.n_nodes; i++) {
            int edges = 0;
            for (int e = 0; e < 3; e++)
                edges += on_panel_edge(&tri, net.x0[i], e);
            fixed += net.fixed[i];
            if (edges == 2) assert_int_equal(deg[i], 2); /* a vertex: two ropes */
            if (edges == 1) assert_int_equal(deg[i], 4);
            if (edges == 0) assert_int_equal(deg[i], 6);
            assert_int_equal(net.fixed[i], edges == 2);
        }
        assert_int_equal(fixed, 3);
        for (int w = 0; w < net.n_wires; w++) {
            const double *a = net.x0[net.wire[w][0]], *b = net.x0[net.wire[w][1]];
            int same_edge = 0;
            for (int e = 0; e < 3; e++)
                same_edge |= on_panel_edge(&tri, a, e) && on_panel_edge(&tri, b, e);
            assert_int_equal(net.kind[w] == AV_WIRE_PERIMETER, same_edge);
            perimeter += same_edge;
            /* no wire longer than the mesh opening in the panel's plane */
            assert_true(hypot(a[1] - b[1], a[2] - b[2]) <= meshes[m] * (1 + 1e-12));
            assert_true(net.es_n[w] == (same_edge ? 1.6e11 * 1.2e-4 : 1.6e11 * 2.0e-5));
        }
        assert_int_equal(perimeter, 3 * n);
        free(deg);
        av_net_release(&net);
    }
}

static void test_bulge(void **state) {
    (void)state;
    av_panel tri = {{{0.0, 0.0}, {3.0, 0.0}, {1.5, 2.5}}};
    av_net_spec s = spec_of(0.34, 0.3); /* longest edge 3 -> N = 9, the centroid is a node */
    s.n_panels = 1;
    s.panels = &tri;
    av_net net;
    assert_int_equal(av_net_build(&s, NULL, 0, 20.0, 0.0, &net, NULL, 0), AV_OK);
    assert_int_equal(net.n_nodes, 55);
    double c2 = 1.5, c3 = 2.5 / 3;
    int found = 0, interior = 0;
    for (int i = 0; i < net.n_nodes; i++) {
        int edge = 0;
        for (int e = 0; e < 3; e++)
            edge |= on_panel_edge(&tri, net.x0[i], e);
        /* barycentric coordinates of the node's (x2, x3) in the panel, by Cramer's rule */
        const double(*v)[2] = tri.v;
        double px = net.x0[i][1] - v[0][0], py = net.x0[i][2] - v[0][1];
        double ax = v[1][0] - v[0][0], ay = v[1][1] - v[0][1];
        double bx = v[2][0] - v[0][0], by = v[2][1] - v[0][1], det = ax * by - ay * bx;
        double b2 = (px * by - py * bx) / det, b3 = (ax * py - ay * px) / det, b1 = 1 - b2 - b3;
        if (edge) {
            assert_true(net.x0[i][0] == 20.0);
        } else {
            interior++;
            assert_true(b1 > 0 && b2 > 0 && b3 > 0);
            assert_true(fabs(net.x0[i][0] - (20.0 + 0.3 * 27 * b1 * b2 * b3)) <= 1e-12 * 20.0);
        }
        if (hypot(net.x0[i][1] - c2, net.x0[i][2] - c3) < 1e-9) {
            found = 1;
            assert_true(fabs(net.x0[i][0] - 20.3) < 1e-12);
        }
    }
    assert_true(found);
    assert_int_equal(interior, 8 * 7 / 2); /* (N - 1)(N - 2) / 2 */
    /* rest lengths are the initial 3-D lengths: the net is unstressed as built */
    for (int w = 0; w < net.n_wires; w++) {
        const double *a = net.x0[net.wire[w][0]], *b = net.x0[net.wire[w][1]];
        double l = sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                        (a[2] - b[2]) * (a[2] - b[2]));
        assert_true(fabs(l - net.l0_m[w]) <= 1e-12 * l);
    }
    av_net_release(&net);
}

static void test_row_of_three_poles_merges_shared_edges(void **state) {
    (void)state;
    av_pole poles[3] = {{2.0, 0.15, 2.5}, {6.0, 0.15, 2.5}, {10.0, 0.15, 2.5}};
    av_net_spec s = spec_of(0.5, 0.3);
    s.layout_row = 1;
    av_net net;
    char msg[256];
    assert_int_equal(av_net_build(&s, poles, 3, 12.0, 0.0, &net, msg, sizeof msg), AV_OK);
    assert_int_equal(net.n_panels, 5);
    /* every panel has edges 4 and sqrt(2^2 + 2.5^2): N = 8; four edges are shared */
    const int n = 8;
    assert_int_equal(net.n_nodes, 5 * (n + 1) * (n + 2) / 2 - 4 * (n + 1));
    assert_int_equal(net.n_wires, 5 * 3 * n * (n + 1) / 2 - 4 * n);

    /* the fixed points: three heads and four ground anchors (0, 4, 8, 12 m) */
    const double support[7][2] = {{2, 2.5}, {6, 2.5}, {10, 2.5}, {0, 0}, {4, 0}, {8, 0}, {12, 0}};
    int fixed = 0;
    for (int i = 0; i < net.n_nodes; i++) {
        if (!net.fixed[i]) continue;
        fixed++;
        int hit = 0;
        for (int k = 0; k < 7; k++)
            hit += hypot(net.x0[i][1] - support[k][0], net.x0[i][2] - support[k][1]) < 1e-12;
        assert_int_equal(hit, 1);
    }
    assert_int_equal(fixed, 7);

    /* no two nodes at one point, no wire twice */
    assert_nodes_apart(&net, 0.1);
    for (int w = 0; w < net.n_wires; w++)
        for (int v = w + 1; v < net.n_wires; v++) {
            int same = (net.wire[w][0] == net.wire[v][0] && net.wire[w][1] == net.wire[v][1]) ||
                       (net.wire[w][0] == net.wire[v][1] && net.wire[w][1] == net.wire[v][0]);
            assert_false(same);
        }

    /* nodes on the shared edges (pole head to the anchor midway) have six neighbours,
     * those on the outline four, those inside a panel six */
    const double shared[4][2][2] = {
        {{2, 2.5}, {4, 0}}, {{6, 2.5}, {4, 0}}, {{6, 2.5}, {8, 0}}, {{10, 2.5}, {8, 0}}};
    int *deg = degrees(&net);
    int on_shared = 0, perimeter = 0;
    for (int i = 0; i < net.n_nodes; i++) {
        if (net.fixed[i]) continue;
        int sh = 0, inside;
        for (int k = 0; k < 4; k++)
            sh |= off_segment(&net.x0[i][1], shared[k][0], shared[k][1], &inside) < 1e-9 && inside;
        on_shared += sh;
        if (net.x0[i][0] > 12.0 || sh)
            assert_int_equal(deg[i], 6);
        else
            assert_int_equal(deg[i], 4);
    }
    assert_int_equal(on_shared, 4 * (n - 1));
    for (int w = 0; w < net.n_wires; w++)
        perimeter += net.kind[w] == AV_WIRE_PERIMETER;
    assert_int_equal(perimeter, (5 * 3 - 4) * n); /* 11 distinct panel edges */
    free(deg);
    av_net_release(&net);
}

/* On periodic sides the row is endless: the last pole's neighbour is the first one's image
 * one period on. Poles at 1, 4 and 8 m in a 10 m period: the end poles' upright triangles
 * take the 3 m spacing across the seam (bases from -0.5 m and to 9.5 m), and a fourth
 * inverted triangle joins the last head to the image of the first at 11 m, its apex on
 * the ground at 9.5 m; the panels' areas then add up to the period times the heads'
 * height, the band the row covers. */
static void test_periodic_row_closes_on_the_first_pole(void **state) {
    (void)state;
    av_pole poles[3] = {{1.0, 0.15, 2.0}, {4.0, 0.15, 2.0}, {8.0, 0.15, 2.0}};
    av_panel p[6];
    assert_int_equal(av_net_row_panels(poles, 3, 0.0, p), 5);
    assert_int_equal(av_net_row_panels(poles, 3, 10.0, p), 6);
    const double up0[3][2] = {{1, 2}, {-0.5, 0}, {2.5, 0}}, up2[3][2] = {{8, 2}, {6, 0}, {9.5, 0}};
    const double seam[3][2] = {{8, 2}, {11, 2}, {9.5, 0}};
    for (int k = 0; k < 3; k++)
        for (int c = 0; c < 2; c++) {
            assert_true(fabs(p[0].v[k][c] - up0[k][c]) < 1e-12);
            assert_true(fabs(p[4].v[k][c] - up2[k][c]) < 1e-12);
            assert_true(fabs(p[5].v[k][c] - seam[k][c]) < 1e-12);
        }
    double area = 0.0;
    for (int i = 0; i < 6; i++)
        area += 0.5 * fabs((p[i].v[1][0] - p[i].v[0][0]) * (p[i].v[2][1] - p[i].v[0][1]) -
                           (p[i].v[2][0] - p[i].v[0][0]) * (p[i].v[1][1] - p[i].v[0][1]));
    assert_true(fabs(area - 10.0 * 2.0) < 1e-12);
    /* the net builds from them: six panels, no T-junction */
    av_net_spec spec = spec_of(0.5, 0.3);
    av_net net;
    spec.layout_row = 1;
    assert_int_equal(av_net_build(&spec, poles, 3, 12.0, 10.0, &net, NULL, 0), AV_OK);
    assert_int_equal(net.n_panels, 6);
    av_net_release(&net);
}

static void test_node_masses(void **state) {
    (void)state;
    av_net_spec s = spec_of(0.4, 0.2);
    av_net net;
    build_row_of_two(&s, &net);
    double steel = 0.0, nodes = 0.0;
    double *half = calloc((size_t)net.n_nodes, sizeof *half);
    assert_non_null(half);
    for (int w = 0; w < net.n_wires; w++) {
        double area = net.kind[w] == AV_WIRE_PERIMETER ? s.perimeter.area_m2 : s.wire.area_m2;
        double kg = AV_STEEL_DENSITY_KG_M3 * area * net.l0_m[w];
        steel += kg;
        half[net.wire[w][0]] += 0.5 * kg;
        half[net.wire[w][1]] += 0.5 * kg;
    }
    for (int i = 0; i < net.n_nodes; i++) {
        nodes += net.mass_kg[i];
        assert_true(fabs(net.mass_kg[i] - half[i]) <= 1e-12 * half[i]);
    }
    assert_true(fabs(nodes - steel) <= 1e-12 * steel);
    free(half);
    av_net_release(&net);

    s.node_mass_kg = 0.7;
    build_row_of_two(&s, &net);
    for (int i = 0; i < net.n_nodes; i++)
        assert_true(net.mass_kg[i] == 0.7);
    av_net_release(&net);
}

static void test_joined_panels_share_divisions(void **state) {
    (void)state;
    /* edges 3.04 m between the heads, at most 3 m elsewhere: with mesh_m 0.38 the middle
     * panel needs N = 9 and its neighbours 8; all three take 9 so the shared edges match */
    av_net_spec s = spec_of(0.38, 0.2);
    av_net net;
    build_row_of_two(&s, &net);
    const int n = 9;
    assert_int_equal(net.n_nodes, 3 * (n + 1) * (n + 2) / 2 - 2 * (n + 1));
    assert_int_equal(net.n_wires, 3 * 3 * n * (n + 1) / 2 - 2 * n);
    assert_nodes_apart(&net, 0.1);
    av_net_release(&net);
}

static void expect_refusal(av_net_spec *s, const av_pole *poles, int n_poles, const char *why) {
    av_net net;
    char msg[256];
    assert_int_equal(av_net_build(s, poles, n_poles, 10.0, 0.0, &net, msg, sizeof msg), AV_EINPUT);
    if (!strstr(msg, why)) fail_msg("message \"%s\" does not say \"%s\"", msg, why);
    av_net_release(&net);
}

static void test_impossible_geometry(void **state) {
    (void)state;
    av_panel flat = {{{0.0, 0.0}, {1.0, 1.0}, {2.0, 2.0}}};
    av_net_spec s = spec_of(0.5, 0.3);
    s.n_panels = 1;
    s.panels = &flat;
    expect_refusal(&s, NULL, 0, "zero area");

    av_panel sliver = {{{0.0, 0.0}, {1.0, 0.0}, {1.0, 1e-8}}}; /* thinner than the tolerance */
    s.panels = &sliver;
    expect_refusal(&s, NULL, 0, "zero area");

    av_panel ok = {{{0.0, 0.0}, {1.0, 0.0}, {0.0, 1.0}}};
    s.panels = &ok;
    s.mesh_m = 0.0;
    expect_refusal(&s, NULL, 0, "mesh_m");
    s.mesh_m = -1.0;
    expect_refusal(&s, NULL, 0, "mesh_m");

    av_pole poles[3] = {{2.0, 0.1, 2.0}, {6.0, 0.1, 2.0}, {5.0, 0.1, 2.0}};
    s = spec_of(0.5, 0.3);
    s.layout_row = 1;
    expect_refusal(&s, poles, 1, "at least 2 poles");
    expect_refusal(&s, poles, 3, "sorted");
    poles[1].height_m = 0.0; /* a head on the ground: the triangles between collapse */
    expect_refusal(&s, poles, 2, "zero area");

    /* a vertex inside a neighbour's edge: the meshes could not be joined */
    av_panel t[2] = {{{{0.0, 0.0}, {2.0, 0.0}, {0.0, 2.0}}},
                     {{{1.0, 0.0}, {2.0, -1.0}, {3.0, 0.0}}}};
    s = spec_of(0.5, 0.3);
    s.n_panels = 2;
    s.panels = t;
    expect_refusal(&s, NULL, 0, "inside the edge");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_single_panel_counts),
        cmocka_unit_test(test_bulge),
        cmocka_unit_test(test_row_of_three_poles_merges_shared_edges),
        cmocka_unit_test(test_periodic_row_closes_on_the_first_pole),
        cmocka_unit_test(test_node_masses),
        cmocka_unit_test(test_joined_panels_share_divisions),
        cmocka_unit_test(test_impossible_geometry),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
