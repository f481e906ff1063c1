/*
 * net_mesh.c — geometry of the cable net (Nicot et al., Part I, section 3.2.3;
 * DESIGN.md section 4): the panels of the "row" layout, the regular subdivision of each
 * triangular panel (every interior node has six neighbours, Fig. 11), merging of the
 * nodes and ropes that panels share, the initial bulge (3.2.3.2)
 * x1 = L + sag 27 b1 b2 b3, rest lengths and node masses.
 *
 * Choices where the paper is silent:
 * - A panel is cut into N = ceil(longest edge / mesh_m) divisions per edge. Panels that
 *   share an edge must cut it alike, so every panel takes the largest N of the panels it
 *   is joined to (through shared edges, transitively): no wire is longer than mesh_m.
 * - Vertices closer than 1e-6 mesh_m are one point. A vertex lying inside another panel's
 *   edge (a T-junction) would leave the meshes unjoined and is refused.
 * - On periodic sides a point and its image a period away are one node, so the periodic
 *   row's seam triangle shares the first pole's upright edge as panels inside the row share
 *   theirs (one rope, not one per panel); a wire that reaches a node's image says so in
 *   av_net.wrap.
 * - Overlapping panels are not detected (the design parser keeps panels inside the
 *   snowpack; the row layout never overlaps).
 * - Row layout: a pole's head is the point (x2, height) (its width is the snow contact's
 *   business, not the net's); the end poles' upright triangles reach half a spacing
 *   beyond them, so the design must leave that room inside the snowpack's width, unless
 *   the sides are periodic: then the row closes on the first pole's image.
 * - Node numbering: the distinct panel vertices first (the fixed nodes), then the nodes
 *   inside each distinct edge, then each panel's interior nodes.
 */
#include <assert.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/law.h"
#include "avanet/net.h"

/* A net larger than this is a design error, not a job to run. */
#define NET_MAX_NODES 4000000L

typedef struct edge {
    int lo, hi; /* distinct-vertex ids, lo < hi */
    int wrap;   /* hi is that vertex's image wrap periods on from lo (periodic sides) */
    int owner;  /* first panel using it: the one that lays its rope */
    int other;  /* second panel, -1 if none */
    int n;      /* divisions */
    int first;  /* node id of its first inner node (t = 1 from lo) */
} edge;

typedef struct builder {
    int n_panels;
    const av_panel *panels;
    double tol;    /* same-point distance, m */
    double period; /* of periodic sides (0: none): a point and its images are one vertex */
    int n_vert;
    double (*vert)[2];       /* distinct vertices */
    int (*pvert)[3];         /* [panel][corner] -> vertex id */
    signed char (*pwrap)[3]; /* [panel][corner] -> the corner is its vertex's image this
                                many periods on */
    int n_edges;
    edge *edges;
    int (*pedge)[3];  /* [panel][e] -> edge id; edge e is opposite corner e */
    int *n_div;       /* divisions per panel */
    int *first_inner; /* node id of each panel's first interior node */
} builder;

static void say(char *msg, size_t len, const char *fmt, ...) {
    if (!msg || len == 0) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

static double dist(const double a[2], const double b[2]) {
    return hypot(a[0] - b[0], a[1] - b[1]);
}

int av_net_row_panels(const av_pole *poles, int n_poles, double period_m, av_panel *out) {
    int k = 0, periodic = period_m > 0.0;
    double wrap = periodic ? poles[0].x2_m + period_m - poles[n_poles - 1].x2_m : 0.0;
    for (int p = 0; p < n_poles; p++) {
        double x = poles[p].x2_m, h = poles[p].height_m;
        double before = p > 0 ? x - poles[p - 1].x2_m : periodic ? wrap : poles[1].x2_m - x;
        double after = p < n_poles - 1 ? poles[p + 1].x2_m - x : periodic ? wrap : before;
        av_panel up = {{{x, h}, {x - 0.5 * before, 0.0}, {x + 0.5 * after, 0.0}}};
        out[k++] = up;
        if (p < n_poles - 1 || periodic) {
            double xq = p < n_poles - 1 ? poles[p + 1].x2_m : poles[0].x2_m + period_m;
            double hq = p < n_poles - 1 ? poles[p + 1].height_m : poles[0].height_m;
            av_panel down = {{{x, h}, {xq, hq}, {0.5 * (x + xq), 0.0}}};
            out[k++] = down;
        }
    }
    return k;
}

/* The distinct vertex at v, or at one of v's images a period away (*wrap: v is that
 * vertex's image *wrap periods on), made if there is none. */
static int find_vertex(builder *b, const double v[2], signed char *wrap) {
    int images = b->period > 0.0 ? 1 : 0;
    for (int k = 0; k <= 2 * images; k++) {
        int shift = k == 0 ? 0 : k == 1 ? 1 : -1;
        double at[2] = {v[0] - shift * b->period, v[1]};
        for (int i = 0; i < b->n_vert; i++)
            if (dist(b->vert[i], at) <= b->tol) {
                *wrap = (signed char)shift;
                return i;
            }
    }
    *wrap = 0;
    b->vert[b->n_vert][0] = v[0];
    b->vert[b->n_vert][1] = v[1];
    return b->n_vert++;
}

/* The edge from vertex u (seen at its image wu periods on) to w (at ww): an edge is one
 * rope where its ends are the same vertices, the same periods apart. */
static int find_edge(builder *b, int u, int wu, int w, int ww, int panel) {
    /* an edge from a vertex to its own image runs from the lower image */
    int lo = u < w ? u : w, hi = u < w ? w : u;
    int wrap = u < w ? ww - wu : u > w ? wu - ww : abs(ww - wu);
    for (int i = 0; i < b->n_edges; i++) {
        edge *e = &b->edges[i];
        if (e->lo == lo && e->hi == hi && e->wrap == wrap) {
            if (e->other < 0)
                e->other = panel;
            else
                return -1; /* a third panel on one edge: panels overlap */
            return i;
        }
    }
    edge e = {lo, hi, wrap, panel, -1, 0, 0};
    b->edges[b->n_edges] = e;
    return b->n_edges++;
}

/* Union-find root with path halving. */
static int root(int *parent, int i) {
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

/* Vertices, edges, divisions; EINPUT with a message on impossible geometry. */
static int build_topology(builder *b, double mesh_m, char *msg, size_t msg_len) {
    int rc = AV_OK;
    int *parent = NULL;
    for (int p = 0; p < b->n_panels; p++) {
        const double(*v)[2] = b->panels[p].v;
        double longest = 0.0;
        for (int c = 0; c < 3; c++) {
            if (!isfinite(v[c][0]) || !isfinite(v[c][1])) {
                say(msg, msg_len, "net panel %d: vertex %d is not a finite point", p, c);
                return AV_EINPUT;
            }
            longest = fmax(longest, dist(v[c], v[(c + 1) % 3]));
        }
        double cross =
            (v[1][0] - v[0][0]) * (v[2][1] - v[0][1]) - (v[1][1] - v[0][1]) * (v[2][0] - v[0][0]);
        if (!(fabs(cross) > 1e-9 * longest * longest)) {
            say(msg, msg_len,
                "net panel %d has zero area: vertices (%g, %g), (%g, %g), (%g, %g) m (x2, x3) "
                "are on one line",
                p, v[0][0], v[0][1], v[1][0], v[1][1], v[2][0], v[2][1]);
            return AV_EINPUT;
        }
        double n = ceil(longest / mesh_m - 1e-9);
        if (n < 1.0) n = 1.0;
        if (n > 2000.0) {
            say(msg, msg_len, "net panel %d: mesh_m %g m cuts its %g m edge into too many wires", p,
                mesh_m, longest);
            return AV_EINPUT;
        }
        b->n_div[p] = (int)n;
        for (int c = 0; c < 3; c++)
            b->pvert[p][c] = find_vertex(b, v[c], &b->pwrap[p][c]);
        int same = 0;
        for (int c = 0; c < 3; c++)
            same |= b->pvert[p][c] == b->pvert[p][(c + 1) % 3] &&
                    b->pwrap[p][c] == b->pwrap[p][(c + 1) % 3];
        if (same) {
            say(msg, msg_len, "net panel %d has zero area: two of its vertices are one point", p);
            return AV_EINPUT;
        }
    }
    for (int p = 0; p < b->n_panels; p++)
        for (int e = 0; e < 3; e++) {
            int u = (e + 1) % 3, w = (e + 2) % 3;
            int id =
                find_edge(b, b->pvert[p][u], b->pwrap[p][u], b->pvert[p][w], b->pwrap[p][w], p);
            if (id < 0) {
                say(msg, msg_len, "net panel %d: its edge %d is shared by more than two panels", p,
                    e);
                return AV_EINPUT;
            }
            b->pedge[p][e] = id;
        }
    /* A vertex inside another edge would leave the two meshes unjoined. */
    for (int i = 0; i < b->n_edges; i++) {
        const double *a = b->vert[b->edges[i].lo], *c = b->vert[b->edges[i].hi];
        double ex = c[0] + b->edges[i].wrap * b->period - a[0], ey = c[1] - a[1];
        double len = hypot(ex, ey);
        for (int k = 0; k < b->n_vert; k++) {
            if (k == b->edges[i].lo || k == b->edges[i].hi) continue;
            double px = b->vert[k][0] - a[0], py = b->vert[k][1] - a[1];
            double t = (px * ex + py * ey) / (len * len);
            double off = fabs(px * ey - py * ex) / len;
            if (t > 0.0 && t < 1.0 && off <= b->tol) {
                say(msg, msg_len,
                    "net panels: vertex (%g, %g) m lies inside the edge of panel %d; split "
                    "that panel so the meshes join",
                    b->vert[k][0], b->vert[k][1], b->edges[i].owner);
                return AV_EINPUT;
            }
        }
    }
    /* Joined panels share the largest division count. */
    parent = malloc((size_t)b->n_panels * sizeof *parent);
    if (!parent) return AV_ENOMEM;
    for (int p = 0; p < b->n_panels; p++)
        parent[p] = p;
    for (int i = 0; i < b->n_edges; i++)
        if (b->edges[i].other >= 0)
            parent[root(parent, b->edges[i].owner)] = root(parent, b->edges[i].other);
    for (int p = 0; p < b->n_panels; p++) {
        int r = root(parent, p);
        if (b->n_div[p] > b->n_div[r]) b->n_div[r] = b->n_div[p];
    }
    for (int p = 0; p < b->n_panels; p++)
        b->n_div[p] = b->n_div[root(parent, p)];
    for (int i = 0; i < b->n_edges; i++)
        b->edges[i].n = b->n_div[b->edges[i].owner];
    free(parent);
    return rc;
}

/* Global node of the point with integer barycentric weights c[3] (sum N) in panel p; *wrap:
 * the point is that node's image *wrap periods on. */
static int node_of(const builder *b, int p, const int c[3], int *wrap) {
    int n = b->n_div[p];
    for (int e = 0; e < 3; e++)
        if (c[e] == n) {
            *wrap = b->pwrap[p][e];
            return b->pvert[p][e];
        }
    for (int e = 0; e < 3; e++) {
        if (c[e] != 0) continue;
        int a = (e + 1) % 3, z = (e + 2) % 3;
        const edge *ed = &b->edges[b->pedge[p][e]];
        int a_lo = ed->lo != ed->hi ? ed->lo == b->pvert[p][a] : b->pwrap[p][a] < b->pwrap[p][z];
        int t = a_lo ? c[z] : c[a]; /* divisions from the edge's lo end */
        *wrap = b->pwrap[p][a_lo ? a : z];
        return ed->first + t - 1;
    }
    /* interior: rows i = 1..N-2, in each row j = 1..N-1-i */
    *wrap = 0;
    int i = c[0], j = c[1];
    int before = (i - 1) * (n - 2) - (i - 1) * (i - 2) / 2; /* nodes in rows 1..i-1 */
    return b->first_inner[p] + before + (j - 1);
}

static void panel_point(const av_panel *pan, const int c[3], int n, double length_m, double sag_m,
                        double x[3]) {
    double b0 = (double)c[0] / n, b1 = (double)c[1] / n, b2 = (double)c[2] / n;
    x[0] = length_m + sag_m * 27.0 * b0 * b1 * b2;
    x[1] = b0 * pan->v[0][0] + b1 * pan->v[1][0] + b2 * pan->v[2][0];
    x[2] = b0 * pan->v[0][1] + b1 * pan->v[1][1] + b2 * pan->v[2][1];
}

static void builder_free(builder *b) {
    free(b->vert);
    free(b->pvert);
    free(b->pwrap);
    free(b->edges);
    free(b->pedge);
    free(b->n_div);
    free(b->first_inner);
}

static int check_spec(const av_net_spec *spec, int n_poles, double period_m, char *msg,
                      size_t msg_len) {
    if (!(spec->mesh_m > 0.0) || !isfinite(spec->mesh_m)) {
        say(msg, msg_len, "net mesh_m must be a length > 0 m (got %g)", spec->mesh_m);
        return AV_EINPUT;
    }
    if (!isfinite(spec->sag_m)) {
        say(msg, msg_len, "net sag_m must be finite");
        return AV_EINPUT;
    }
    const av_wire_prop *w[2] = {&spec->wire, &spec->perimeter};
    const char *name[2] = {"wire", "perimeter"};
    for (int i = 0; i < 2; i++)
        if (!(w[i]->young_pa > 0.0) || !(w[i]->area_m2 > 0.0) || !isfinite(w[i]->young_pa) ||
            !isfinite(w[i]->area_m2)) {
            say(msg, msg_len, "net %s needs young_pa > 0 and area_m2 > 0", name[i]);
            return AV_EINPUT;
        }
    if (!(spec->node_mass_kg >= 0.0) || !isfinite(spec->node_mass_kg)) {
        say(msg, msg_len, "net node_mass_kg must be >= 0 (0: from the steel)");
        return AV_EINPUT;
    }
    int least = period_m > 0.0 ? 1 : 2; /* an endless row's unit cell may hold one pole */
    if (spec->layout_row && n_poles < least) {
        say(msg, msg_len, "net layout \"row\" needs at least %d pole%s%s (got %d)", least,
            least > 1 ? "s" : "", least > 1 ? " unless the sides are periodic" : "", n_poles);
        return AV_EINPUT;
    }
    if (!spec->layout_row && (spec->n_panels < 1 || !spec->panels)) {
        say(msg, msg_len, "net needs a layout or at least one panel");
        return AV_EINPUT;
    }
    return AV_OK;
}

int av_net_build(const av_net_spec *spec, const av_pole *poles, int n_poles, double length_m,
                 double period_m, av_net *net, char *msg, size_t msg_len) {
    int rc = AV_OK;
    builder b;
    memset(&b, 0, sizeof b);
    memset(net, 0, sizeof *net);
    if (msg && msg_len) msg[0] = '\0';

    rc = check_spec(spec, n_poles, period_m, msg, msg_len);
    if (rc != AV_OK) return rc;
    if (!isfinite(length_m)) {
        say(msg, msg_len, "net: the snowpack length must be finite");
        return AV_EINPUT;
    }

    int np = spec->layout_row ? 2 * n_poles : spec->n_panels;
    net->panels = malloc((size_t)np * sizeof *net->panels);
    if (!net->panels) return AV_ENOMEM;
    net->n_panels = np;
    if (spec->layout_row) {
        for (int p = 0; p < n_poles; p++)
            if (!isfinite(poles[p].x2_m) || !isfinite(poles[p].height_m) ||
                (p > 0 && !(poles[p].x2_m > poles[p - 1].x2_m))) {
                say(msg, msg_len,
                    "net layout \"row\": poles must be distinct and sorted by x2 "
                    "(pole %d)",
                    p);
                return AV_EINPUT;
            }
        np = net->n_panels = av_net_row_panels(poles, n_poles, period_m, net->panels);
    } else {
        memcpy(net->panels, spec->panels, (size_t)np * sizeof *net->panels);
    }

    b.n_panels = np;
    b.panels = net->panels;
    b.tol = 1e-6 * spec->mesh_m;
    b.period = period_m > 0.0 ? period_m : 0.0;
    b.vert = malloc((size_t)3 * np * sizeof *b.vert);
    b.pvert = malloc((size_t)np * sizeof *b.pvert);
    b.pwrap = malloc((size_t)np * sizeof *b.pwrap);
    b.edges = malloc((size_t)3 * np * sizeof *b.edges);
    b.pedge = malloc((size_t)np * sizeof *b.pedge);
    b.n_div = malloc((size_t)np * sizeof *b.n_div);
    b.first_inner = malloc((size_t)np * sizeof *b.first_inner);
    if (!b.vert || !b.pvert || !b.pwrap || !b.edges || !b.pedge || !b.n_div || !b.first_inner) {
        rc = AV_ENOMEM;
        goto cleanup;
    }
    rc = build_topology(&b, spec->mesh_m, msg, msg_len);
    if (rc != AV_OK) goto cleanup;

    /* Count and number the nodes; count the wires (shared ropes once). */
    long nodes = b.n_vert, wires = 0;
    for (int i = 0; i < b.n_edges; i++) {
        b.edges[i].first = (int)nodes;
        nodes += b.edges[i].n - 1;
        if (b.edges[i].other >= 0) wires -= b.edges[i].n;
    }
    for (int p = 0; p < np; p++) {
        long n = b.n_div[p];
        b.first_inner[p] = (int)nodes;
        nodes += (n - 1) * (n - 2) / 2;
        wires += 3 * n * (n + 1) / 2;
        if (nodes > NET_MAX_NODES) {
            say(msg, msg_len, "net: mesh_m %g m gives more than %ld nodes", spec->mesh_m,
                NET_MAX_NODES);
            rc = AV_EINPUT;
            goto cleanup;
        }
    }
    net->n_nodes = (int)nodes;
    net->x0 = calloc((size_t)nodes, sizeof *net->x0);
    net->mass_kg = calloc((size_t)nodes, sizeof *net->mass_kg);
    net->fixed = calloc((size_t)nodes, sizeof *net->fixed);
    net->wire = malloc((size_t)wires * sizeof *net->wire);
    net->wrap = calloc((size_t)wires + 1, sizeof *net->wrap);
    net->period_m = b.period;
    net->l0_m = malloc((size_t)wires * sizeof *net->l0_m);
    net->es_n = malloc((size_t)wires * sizeof *net->es_n);
    net->breaking_n = malloc((size_t)wires * sizeof *net->breaking_n);
    net->kind = malloc((size_t)wires * sizeof *net->kind);
    if (!net->x0 || !net->mass_kg || !net->fixed || !net->wire || !net->wrap || !net->l0_m ||
        !net->es_n || !net->breaking_n || !net->kind) {
        rc = AV_ENOMEM;
        goto cleanup;
    }

    /* Positions: every panel writes the nodes it touches (shared ones agree to rounding,
     * and carry no bulge: 27 b1 b2 b3 vanishes on the perimeter). */
    for (int i = 0; i < b.n_vert; i++)
        net->fixed[i] = 1;
    for (int p = 0; p < np; p++) {
        int n = b.n_div[p];
        for (int i = 0; i <= n; i++)
            for (int j = 0; j <= n - i; j++) {
                int c[3] = {i, j, n - i - j}, wrap;
                double *x = net->x0[node_of(&b, p, c, &wrap)];
                panel_point(&net->panels[p], c, n, length_m, spec->sag_m, x);
                x[1] -= wrap * b.period; /* where the node itself is */
            }
    }

    /* Wires: from each node (i, j, k) towards (i-1, j+1, k), (i-1, j, k+1), (i, j-1, k+1).
     * The coordinate both ends keep equal is zero on a perimeter rope. */
    int w = 0;
    for (int p = 0; p < np; p++) {
        int n = b.n_div[p];
        for (int i = 0; i <= n; i++)
            for (int j = 0; j <= n - i; j++) {
                int c[3] = {i, j, n - i - j};
                static const int step[3][3] = {{-1, 1, 0}, {-1, 0, 1}, {0, -1, 1}};
                static const int kept[3] = {2, 1, 0};
                for (int s = 0; s < 3; s++) {
                    int d[3] = {c[0] + step[s][0], c[1] + step[s][1], c[2] + step[s][2]};
                    if (d[0] < 0 || d[1] < 0) continue;
                    int on_edge = c[kept[s]] == 0;
                    if (on_edge && b.edges[b.pedge[p][kept[s]]].owner != p) continue;
                    int wa, wz, a = node_of(&b, p, c, &wa), z = node_of(&b, p, d, &wz);
                    const av_wire_prop *prop = on_edge ? &spec->perimeter : &spec->wire;
                    net->wire[w][0] = a;
                    net->wire[w][1] = z;
                    net->wrap[w] = (signed char)(wz - wa);
                    double v[3];
                    av_net_wire_vector(net, w, (const double(*)[3])net->x0, v);
                    net->l0_m[w] = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                    net->es_n[w] = prop->young_pa * prop->area_m2;
                    net->breaking_n[w] = prop->breaking_load_n > 0.0 ? prop->breaking_load_n : 0.0;
                    net->kind[w] = on_edge ? AV_WIRE_PERIMETER : AV_WIRE_MESH;
                    if (spec->node_mass_kg <= 0.0) {
                        double half = 0.5 * AV_STEEL_DENSITY_KG_M3 * prop->area_m2 * net->l0_m[w];
                        net->mass_kg[a] += half;
                        net->mass_kg[z] += half;
                    }
                    w++;
                }
            }
    }
    assert(w == wires);
    net->n_wires = w;
    if (spec->node_mass_kg > 0.0)
        for (int i = 0; i < net->n_nodes; i++)
            net->mass_kg[i] = spec->node_mass_kg;

cleanup:
    builder_free(&b);
    return rc;
}

void av_net_release(av_net *net) {
    if (!net) return;
    free(net->x0);
    free(net->mass_kg);
    free(net->fixed);
    free(net->wire);
    free(net->wrap);
    free(net->l0_m);
    free(net->es_n);
    free(net->breaking_n);
    free(net->kind);
    free(net->panels);
    memset(net, 0, sizeof *net);
}
