/*
 * test_net_mech.c — mechanics of the cable net relaxed with av_relax: the two-bar problem
 * against its exact large-displacement equilibrium (GSL root of the scalar equation),
 * Föppl–Hencky's clamped circular membrane against the six-neighbour lattice (built by
 * hand, and by the net generator's regular subdivision of a flat panel), tension
 * only, a 3-D chain with a stiffness contrast of 1e6, the balance of wire forces, loads and
 * reactions, the stiffness bound against the tangent (finite differences), and the bound
 * of a slack wire folded to zero length.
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

#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

#include "avanet/law.h"
#include "avanet/net.h"

static const double PI = 3.14159265358979323846;

/* A net with room for n nodes and w wires, zeroed; av_net_release() frees it. */
static void net_alloc(av_net *net, int n, int w) {
    memset(net, 0, sizeof *net);
    net->n_nodes = n;
    net->n_wires = w;
    net->x0 = calloc((size_t)n, sizeof *net->x0);
    net->mass_kg = calloc((size_t)n, sizeof *net->mass_kg);
    net->fixed = calloc((size_t)n, sizeof *net->fixed);
    net->wire = calloc((size_t)(w > 0 ? w : 1), sizeof *net->wire);
    net->l0_m = calloc((size_t)(w > 0 ? w : 1), sizeof *net->l0_m);
    net->es_n = calloc((size_t)(w > 0 ? w : 1), sizeof *net->es_n);
    net->breaking_n = calloc((size_t)(w > 0 ? w : 1), sizeof *net->breaking_n);
    net->kind = calloc((size_t)(w > 0 ? w : 1), sizeof *net->kind);
    assert_true(net->x0 && net->mass_kg && net->fixed && net->wire && net->l0_m && net->es_n &&
                net->breaking_n && net->kind);
}

static void add_wire(av_net *net, int w, int a, int b, double es_n) {
    net->wire[w][0] = a;
    net->wire[w][1] = b;
    const double *p = net->x0[a], *q = net->x0[b];
    net->l0_m[w] = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                        (p[2] - q[2]) * (p[2] - q[2]));
    net->es_n[w] = es_n;
}

static double (*copy_x0(const av_net *net))[3] {
    double(*x)[3] = malloc((size_t)net->n_nodes * sizeof *x);
    assert_non_null(x);
    memcpy(x, net->x0, (size_t)net->n_nodes * sizeof *x);
    return x;
}

/* ---- two bars: exact equilibrium 2 T(l) w / l = P, l = sqrt(a^2 + w^2) ---- */
typedef struct two_bar {
    double a, es, p;
} two_bar;

static double two_bar_eq(double w, void *params) {
    const two_bar *t = params;
    double l = hypot(t->a, w);
    return 2.0 * t->es * (l - t->a) / t->a * w / l - t->p;
}

static double two_bar_exact(two_bar *t) {
    gsl_function fn = {two_bar_eq, t};
    gsl_root_fsolver *s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
    assert_non_null(s);
    double hi = t->a; /* widen until the bars carry more than the load */
    while (two_bar_eq(hi, t) < 0.0)
        hi *= 2.0;
    assert_int_equal(gsl_root_fsolver_set(s, &fn, 0.0, hi), GSL_SUCCESS);
    double w = 0.0;
    for (int i = 0; i < 200; i++) {
        gsl_root_fsolver_iterate(s);
        w = gsl_root_fsolver_root(s);
        double lo = gsl_root_fsolver_x_lower(s), up = gsl_root_fsolver_x_upper(s);
        if (gsl_root_test_interval(lo, up, 0.0, 1e-14) == GSL_SUCCESS) break;
    }
    gsl_root_fsolver_free(s);
    return w;
}

static void test_two_bar_large_displacement(void **state) {
    (void)state;
    /* two bars along x2 between fixed points 1 m either side; the free node weighs 20 kg
     * on a 35 degree slope and takes a point load of 2 kN down the fall line */
    const double a = 1.0, es = 2.0e6, mass = 20.0, psi = 35.0 * PI / 180.0, p1 = 2000.0;
    av_net net;
    net_alloc(&net, 3, 2);
    net.x0[0][1] = -a;
    net.x0[2][1] = a;
    net.fixed[0] = net.fixed[2] = 1;
    net.mass_kg[1] = mass;
    add_wire(&net, 0, 0, 1, es);
    add_wire(&net, 1, 1, 2, es);
    double load[3][3] = {{0}};
    load[1][0] = p1;
    double(*x)[3] = copy_x0(&net);

    double g1 = mass * AV_G_M_S2 * sin(psi) + p1, g3 = -mass * AV_G_M_S2 * cos(psi);
    two_bar t = {a, es, hypot(g1, g3)};
    double w = two_bar_exact(&t);

    av_relax_opts o = {1e-10, t.p, 200000, 1};
    av_relax_stats st;
    assert_int_equal(av_net_relax(&net, psi, (const double(*)[3])load, &o, x, &st), AV_OK);
    /* by symmetry the node moves along the resultant, normal to the bars */
    double w1 = x[1][0], w3 = x[1][2], got = hypot(w1, w3);
    printf("# two bars: %ld iterations, w = %.9f m, exact %.9f m (rel. error %.2e)\n",
           st.iterations, got, w, fabs(got - w) / w);
    assert_true(w > 0.05 * a); /* a large-displacement case: the bars turn by several degrees */
    assert_true(fabs(got - w) <= 1e-6 * w);
    assert_true(fabs(x[1][1]) <= 1e-9 * a);
    assert_true(fabs(w1 * g3 - w3 * g1) <= 1e-6 * got * t.p); /* along the resultant */
    assert_true(x[0][1] == -a && x[2][1] == a);               /* supports stay put */
    free(x);
    av_net_release(&net);
}

/* ---- Föppl–Hencky: clamped circular membrane under uniform pressure ---- */

/* Relax a flat net of equilateral cells of edge l and axial stiffness es (N) in the
 * (x2, x3) plane, clamped on a circle of radius a, under the pressure q (Pa) along x1
 * shared as q times the lattice's area per node; compare the deflection of node centre
 * with w0 = 0.645 a (q a / Y)^(1/3), Y = 2 E S / (sqrt 3 l) (the membrane stiffness E h
 * of the lattice, Poisson 1/3), within 5 %. */
static void assert_foppl_hencky(const char *what, const av_net *net, int centre, double a, double l,
                                double es, double q) {
    const double y = 2.0 * es / (sqrt(3.0) * l), cell = sqrt(3.0) / 2.0 * l * l;
    int n = net->n_nodes, interior = 0;
    double(*load)[3] = calloc((size_t)n, sizeof *load);
    assert_non_null(load);
    for (int k = 0; k < n; k++)
        if (!net->fixed[k]) {
            load[k][0] = q * cell;
            interior++;
        }
    double(*x)[3] = copy_x0(net);
    av_relax_opts o = {1e-7, q * cell, 2000000, 1};
    av_relax_stats st;
    assert_int_equal(av_net_relax(net, 0.0, (const double(*)[3])load, &o, x, &st), AV_OK);
    double w0 = 0.645 * a * cbrt(q * a / y);
    double got = x[centre][0] - net->x0[centre][0];
    printf("# Foppl-Hencky, %s: %d free nodes, %d wires, %ld iterations, w0 = %.5f m, "
           "closed form %.5f m (error %+.2f %%)\n",
           what, interior, net->n_wires, st.iterations, got, w0, 100.0 * (got / w0 - 1.0));
    assert_true(fabs(got / w0 - 1.0) <= 0.05);
    /* the deflection is largest at the centre and the net bulges along the load */
    for (int k = 0; k < n; k++) {
        double w = x[k][0] - net->x0[k][0];
        assert_true(w >= -1e-12 && w <= got + 1e-12);
    }
    free(x);
    free(load);
}

static void test_foppl_hencky_lattice(void **state) {
    (void)state;
    /* a triangular lattice of edge l built by hand, its ring of nodes nearest the circle
     * r = a moved onto it */
    const double a = 1.0, l = a / 12.0, es = 1.0e4, q = 20.0;
    const int m = 14; /* lattice indices -m..m cover the disc */
    const int side = 2 * m + 1;
    int *id = malloc((size_t)side * side * sizeof *id);
    assert_non_null(id);
    int n = 0;
    double(*pos)[2] = malloc((size_t)side * side * sizeof *pos);
    unsigned char *fixed = malloc((size_t)side * side);
    assert_true(pos && fixed);
    for (int j = -m; j <= m; j++)
        for (int i = -m; i <= m; i++) {
            double x2 = (i + 0.5 * j) * l, x3 = j * sqrt(3.0) / 2.0 * l, r = hypot(x2, x3);
            int k = (j + m) * side + (i + m);
            id[k] = -1;
            if (r > a + 0.5 * l) continue;
            if (r > a - 0.5 * l) { /* the clamped ring, moved onto the circle */
                x2 *= a / r;
                x3 *= a / r;
            }
            id[k] = n;
            pos[n][0] = x2;
            pos[n][1] = x3;
            fixed[n] = r > a - 0.5 * l;
            n++;
        }
    int nw = 0;
    int(*pairs)[2] = malloc((size_t)3 * n * sizeof *pairs);
    assert_non_null(pairs);
    const int nb[3][2] = {{1, 0}, {0, 1}, {-1, 1}}; /* the three lattice directions */
    for (int j = -m; j <= m; j++)
        for (int i = -m; i <= m; i++) {
            int u = id[(j + m) * side + (i + m)];
            if (u < 0) continue;
            for (int d = 0; d < 3; d++) {
                int i2 = i + nb[d][0], j2 = j + nb[d][1];
                if (i2 < -m || i2 > m || j2 < -m || j2 > m) continue;
                int v = id[(j2 + m) * side + (i2 + m)];
                if (v < 0 || (fixed[u] && fixed[v])) continue;
                pairs[nw][0] = u;
                pairs[nw][1] = v;
                nw++;
            }
        }
    av_net net;
    net_alloc(&net, n, nw);
    int centre = -1;
    for (int k = 0; k < n; k++) {
        net.x0[k][1] = pos[k][0];
        net.x0[k][2] = pos[k][1];
        net.fixed[k] = fixed[k];
        if (hypot(pos[k][0], pos[k][1]) < 1e-12) centre = k;
    }
    for (int w = 0; w < nw; w++)
        add_wire(&net, w, pairs[w][0], pairs[w][1], es);
    assert_true(centre >= 0);
    assert_foppl_hencky("hand-built lattice", &net, centre, a, l, es, q);
    free(pairs);
    free(id);
    free(pos);
    free(fixed);
    av_net_release(&net);
}

static void test_foppl_hencky_generated_panel(void **state) {
    (void)state;
    /* the library's own mesh: one flat explicit equilateral panel of side 4a centred on the
     * origin, cut by the regular subdivision into N = 48 (edge l = a / 12; N is a multiple
     * of 3, so the centroid is a node); the nodes nearest the circle r = a and all beyond
     * it are fixed where they are (the clamped edge is the lattice's ragged ring) */
    const double a = 1.0, side = 4.0 * a, es = 1.0e4, q = 20.0, r_out = side / sqrt(3.0);
    const int n_div = 48;
    const double l = side / n_div;
    av_panel tri = {{{0.0, r_out}, {-0.5 * side, -0.5 * r_out}, {0.5 * side, -0.5 * r_out}}};
    av_net_spec s;
    memset(&s, 0, sizeof s);
    s.present = 1;
    s.n_panels = 1;
    s.panels = &tri;
    s.mesh_m = l;
    s.sag_m = 0.0;                         /* flat: the closed form starts from a plane membrane */
    s.wire = (av_wire_prop){es, 1.0, 0.0}; /* E S = es */
    s.perimeter = s.wire;
    av_net net;
    char msg[256];
    assert_int_equal(av_net_build(&s, NULL, 0, 0.0, 0.0, &net, msg, sizeof msg), AV_OK);
    assert_int_equal(net.n_nodes, (n_div + 1) * (n_div + 2) / 2);
    int centre = -1;
    for (int k = 0; k < net.n_nodes; k++) {
        double r = hypot(net.x0[k][1], net.x0[k][2]);
        assert_true(net.x0[k][0] == 0.0);
        net.fixed[k] = r > a - 0.5 * l;
        net.mass_kg[k] = 0.0; /* weightless: the closed form has the pressure alone */
        if (r < 1e-9 * a) centre = k;
    }
    for (int w = 0; w < net.n_wires; w++) /* the generator's lattice: equilateral, edge l */
        assert_true(fabs(net.l0_m[w] - l) <= 1e-12 * l && net.es_n[w] == es);
    assert_true(centre >= 0);
    assert_foppl_hencky("generated panel", &net, centre, a, l, es, q);
    av_net_release(&net);
}

/* ---- a hanging chain in 3-D with a stiffness contrast of 1e6 ---- */
static void test_hanging_chain_stiffness_contrast(void **state) {
    (void)state;
    /* a chain of bars along a skew direction e, fixed at its first node, each free node
     * pulled along e by p: bar j carries the loads of the nodes beyond it, (n - j) p, and
     * stretches by that times l0 / ES; steel-like and soft bars alternate */
    enum { N = 10 };
    const double e[3] = {1.0 / 3.0, 2.0 / 3.0, -2.0 / 3.0}, l0 = 0.5, p = 50.0;
    av_net net;
    net_alloc(&net, N + 1, N);
    net.fixed[0] = 1;
    for (int k = 0; k <= N; k++)
        for (int c = 0; c < 3; c++)
            net.x0[k][c] = k * l0 * e[c];
    double(*load)[3] = calloc(N + 1, sizeof *load);
    assert_non_null(load);
    for (int j = 0; j < N; j++) {
        add_wire(&net, j, j, j + 1, j % 2 ? 1.0e4 : 1.0e10);
        for (int c = 0; c < 3; c++)
            load[j + 1][c] = p * e[c];
    }
    double(*x)[3] = copy_x0(&net);
    /* the residual of a 2e10 N/m bar is only known to ~1e-16 * 2e10 * 5 m: tol above it */
    av_relax_opts o = {1e-5, p, 2000000, 1};
    av_relax_stats st;
    assert_int_equal(av_net_relax(&net, 0.0, (const double(*)[3])load, &o, x, &st), AV_OK);
    /* Error bounds from the residual left (at most tol p per component, sqrt(3) tol p per
     * node): along e, bar j's tension is off by at most the residuals beyond it, over
     * its E S / l0; across e, the chain is held by its geometric stiffness, at least
     * p / l0 (the last bar). */
    const double r_node = sqrt(3.0) * o.tol * o.force_scale;
    double s_exact = 0.0, bound = 0.0, along = 0.0, across = 0.0;
    int within = 1;
    for (int j = 0; j < N; j++) {
        s_exact += l0 * (1.0 + (N - j) * p / net.es_n[j]);
        bound += (N - j) * r_node * l0 / net.es_n[j];
        double d[3], dot = 0.0;
        for (int c = 0; c < 3; c++) {
            d[c] = x[j + 1][c] - s_exact * e[c];
            dot += d[c] * e[c];
        }
        double ac = sqrt(fmax(0.0, d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - dot * dot));
        within &= fabs(dot) <= bound && ac <= N * r_node / (p / l0);
        along = fmax(along, fabs(dot));
        across = fmax(across, ac);
    }
    printf("# hanging chain 1e6 contrast: %ld iterations, %ld peaks, error %.2e m along "
           "(bound %.2e) and %.2e m across, of a %.4f m stretch\n",
           st.iterations, st.energy_peaks, along, bound, across, s_exact - N * l0);
    assert_true(within);
    free(x);
    free(load);
    av_net_release(&net);
}

/* ---- tension only ---- */
static void test_compressed_wire_carries_nothing(void **state) {
    (void)state;
    /* a node between two supports on the x1 axis, pushed along it: the wire behind it is
     * stretched, the one ahead compressed and slack, so the first takes the whole load */
    const double es = 1.0e5, p = 300.0;
    av_net net;
    net_alloc(&net, 3, 2);
    net.x0[0][0] = -1.0;
    net.x0[2][0] = 1.0;
    net.fixed[0] = net.fixed[2] = 1;
    add_wire(&net, 0, 0, 1, es);
    add_wire(&net, 1, 1, 2, es);
    double load[3][3] = {{0}};
    load[1][0] = p;
    double(*x)[3] = copy_x0(&net);
    av_relax_opts o = {1e-10, p, 100000, 1};
    av_relax_stats st;
    assert_int_equal(av_net_relax(&net, 0.0, (const double(*)[3])load, &o, x, &st), AV_OK);
    double t[2], f[3][3];
    av_net_forces(&net, 0.0, (const double(*)[3])x, f, t);
    printf("# tension only: %ld iterations, u = %.9f m, exact %.9f m\n", st.iterations, x[1][0],
           p / es);
    assert_true(fabs(x[1][0] - p / es) <= 1e-8);
    assert_true(t[1] == 0.0);
    assert_true(fabs(t[0] - p) <= 1e-8 * p);
    assert_true(f[2][0] == 0.0 && f[2][1] == 0.0 && f[2][2] == 0.0); /* slack: no reaction */

    /* and directly: pushed together, a wire neither pushes nor pulls */
    x[1][0] = 0.5;
    av_net_forces(&net, 0.0, (const double(*)[3])x, f, t);
    assert_true(t[1] == 0.0);
    assert_true(fabs(t[0] - es * 0.5) <= 1e-9 * es);
    free(x);
    av_net_release(&net);
}

/* ---- balances on a real net ---- */
static void test_force_balance_row_net(void **state) {
    (void)state;
    av_pole poles[3] = {{2.0, 0.15, 2.5}, {6.0, 0.15, 2.5}, {10.0, 0.15, 2.5}};
    av_net_spec s;
    memset(&s, 0, sizeof s);
    s.present = 1;
    s.layout_row = 1;
    s.mesh_m = 1.0;
    s.sag_m = 0.3;
    s.wire = (av_wire_prop){1.6e11, 2.0e-5, 3.0e4};
    s.perimeter = (av_wire_prop){1.6e11, 1.2e-4, 2.0e5};
    const double psi = 30.0 * PI / 180.0, p1 = 500.0; /* snow-like push per free node */
    av_net net;
    char msg[256];
    assert_int_equal(av_net_build(&s, poles, 3, 12.0, 0.0, &net, msg, sizeof msg), AV_OK);
    int n = net.n_nodes;
    double(*load)[3] = calloc((size_t)n, sizeof *load);
    double(*f)[3] = malloc((size_t)n * sizeof *f);
    double *t = malloc((size_t)net.n_wires * sizeof *t);
    assert_true(load && f && t);
    int n_free = 0;
    for (int i = 0; i < n; i++)
        if (!net.fixed[i]) {
            load[i][0] = p1;
            n_free++;
        }

    /* at rest as built: no wire is stressed */
    av_net_forces(&net, psi, (const double(*)[3])net.x0, f, t);
    for (int w = 0; w < net.n_wires; w++)
        assert_true(t[w] == 0.0);

    double(*x)[3] = copy_x0(&net);
    av_relax_opts o = {1e-8, p1, 1000000, 1};
    av_relax_stats st;
    assert_int_equal(av_net_relax(&net, psi, (const double(*)[3])load, &o, x, &st), AV_OK);
    av_net_forces(&net, psi, (const double(*)[3])x, f, t);

    const double g[3] = {AV_G_M_S2 * sin(psi), 0.0, -AV_G_M_S2 * cos(psi)};
    double wires[3] = {0}, scale = 0.0, applied[3] = {0}, react[3] = {0}, tmax = 0.0;
    for (int w = 0; w < net.n_wires; w++)
        tmax = fmax(tmax, t[w]);
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++) {
            double weight = net.mass_kg[i] * g[c];
            wires[c] += f[i][c] - weight; /* the wires' share of the node force */
            scale += fabs(f[i][c] - weight);
            applied[c] += weight + load[i][c];
            if (net.fixed[i]) react[c] -= f[i][c]; /* what the supports push back with */
        }
    double total = n_free * p1;
    printf("# row net: %d nodes, %d wires, %ld iterations, max tension %.1f N, "
           "reactions + loads = (%.2e, %.2e, %.2e) N of %.3e N\n",
           n, net.n_wires, st.iterations, tmax, react[0] + applied[0], react[1] + applied[1],
           react[2] + applied[2], total);
    assert_true(tmax > 0.0);
    for (int c = 0; c < 3; c++) {
        assert_true(fabs(wires[c]) <= 1e-12 * scale);
        /* equilibrium up to the residual left on each free node */
        assert_true(fabs(react[c] + applied[c]) <= n_free * o.tol * o.force_scale + 1e-9 * total);
    }
    assert_true(react[0] < -0.9 * total); /* the supports hold the push back */

    /* the stiffness bound holds the tangent: |d f_ic / d x_jd| summed over the node's own
     * and its neighbours' coordinates (a Gershgorin row) is at most 1 + sqrt 3 times k_ic,
     * which keeps the fictitious step of 1 stable (relax.c); central differences */
    double(*k)[3] = malloc((size_t)n * sizeof *k);
    double(*fp)[3] = malloc((size_t)n * sizeof *fp), (*fm)[3] = malloc((size_t)n * sizeof *fm);
    double(*row)[3] = calloc((size_t)n, sizeof *row);
    assert_true(k && fp && fm && row);
    av_net_stiffness(&net, (const double(*)[3])x, k);
    for (int j = 0; j < n; j++) /* column j d: how every force moves with x_jd */
        for (int d = 0; d < 3; d++) {
            double h = 1e-7, keep = x[j][d];
            x[j][d] = keep + h;
            av_net_forces(&net, psi, (const double(*)[3])x, fp, NULL);
            x[j][d] = keep - h;
            av_net_forces(&net, psi, (const double(*)[3])x, fm, NULL);
            x[j][d] = keep;
            for (int i = 0; i < n; i++)
                for (int c = 0; c < 3; c++)
                    row[i][c] += fabs(fp[i][c] - fm[i][c]) / (2.0 * h);
        }
    double worst = 0.0;
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 3; c++)
            if (!net.fixed[i]) worst = fmax(worst, row[i][c] / k[i][c]);
    printf("# stiffness bound: largest Gershgorin row / k = %.3f (stable below 4)\n", worst);
    assert_true(worst > 0.5 && worst <= 1.0 + sqrt(3.0) + 1e-6);
    free(k);
    free(fp);
    free(fm);
    free(row);
    free(x);
    free(t);
    free(f);
    free(load);
    av_net_release(&net);
}

/* Two nodes of a slack net can meet (seed 3871 of the property test: the part of a net
 * above the snow hung free, and a node fell onto the one below it). The wire between them
 * then has no length and no direction: it carries nothing, and its stiffness bound is that
 * of every direction, (1 + sqrt 3) / 2 E S / l0 (the largest |n_c| sum_d |n_d| over unit
 * vectors), finite where the direction d / |d| was 0 / 0. */
static void test_folded_wire_has_a_bound(void **state) {
    (void)state;
    av_net net;
    net_alloc(&net, 2, 1);
    net.x0[1][2] = 0.1;
    net.mass_kg[0] = net.mass_kg[1] = 0.5;
    add_wire(&net, 0, 0, 1, 2e6);
    double x[2][3] = {{0.3, 0.2, 0.05}, {0.3, 0.2, 0.05}}, f[2][3], k[2][3], t;
    av_net_forces(&net, 0.5, (const double(*)[3])x, f, &t);
    assert_true(t == 0.0);
    for (int c = 0; c < 3; c++)
        assert_true(f[0][c] == f[1][c] && isfinite(f[0][c]));
    av_net_stiffness(&net, (const double(*)[3])x, k);
    double a = 2e6 / 0.1, bound = 0.5 * (1.0 + sqrt(3.0)) * a;
    for (int j = 0; j < 2; j++)
        for (int c = 0; c < 3; c++)
            assert_true(fabs(k[j][c] - bound) <= 1e-12 * bound);
    /* and it bounds the wire once it opens taut in any direction: a n_c sum_d |n_d| */
    for (int i = 0; i < 200; i++) {
        double th = 0.0157 * i, ph = 0.0421 * i;
        double n[3] = {sin(th) * cos(ph), sin(th) * sin(ph), cos(th)};
        double sum = fabs(n[0]) + fabs(n[1]) + fabs(n[2]);
        for (int c = 0; c < 3; c++)
            assert_true(a * fabs(n[c]) * sum <= bound * (1.0 + 1e-12));
    }
    av_net_release(&net);
}

int main(void) {
    gsl_set_error_handler_off();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_bar_large_displacement),
        cmocka_unit_test(test_foppl_hencky_lattice),
        cmocka_unit_test(test_foppl_hencky_generated_panel),
        cmocka_unit_test(test_hanging_chain_stiffness_contrast),
        cmocka_unit_test(test_compressed_wire_carries_nothing),
        cmocka_unit_test(test_force_balance_row_net),
        cmocka_unit_test(test_folded_wire_has_a_bound),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
