/*
 * grid.c — the Lagrangian grid of snow elements (Nicot et al., Part I, section 3.2.2;
 * DESIGN.md section 3): layers cut into whole rows, columns across the slope, cells as
 * bars of length L along k1 with volume (46), and the shear faces between them, each a
 * material point of section 2 with its own bond state.
 *
 * A face on a layer boundary takes the law of the weaker layer over the effective
 * distance d_eff = h_weak/2 + (h_strong/2) mu_weak/mu_strong, so that linear creep sees
 * the two half cells exactly in series. The ground is a face half a base cell below its
 * centre, so the no-slip condition sits on the ground itself (second order); a blocked
 * side is a face to a wall half a column away.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/cells.h"
#include "model.h"

double av_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Rows of a layer: the rule shared with the design validator (cells.h). */
static int rows_of(const av_layer *layer, double cell_m) {
    return av_layer_rows(layer->thickness_m, cell_m, av_rve_radius_m(layer));
}

int av_scene_one_column(const av_scene *s) {
    return s->n_poles == 0 && !s->net.present && s->sides != AV_SIDES_BLOCKED;
}

int av_scene_columns(const av_scene *s) {
    return av_scene_one_column(s) ? 1 : av_grid_columns(s->width_m, s->cell_m);
}

/* Shear viscosity (or modulus for elastic bonds) of an intact layer: what "weaker" means. */
static double layer_strength(const av_law *law, int *elastic) {
    double ch = law->beta0 * law->beta0;
    *elastic = isinf(law->ice.viscosity_pa_s);
    return *elastic ? ch * law->ice.young_pa / 15.0 : ch * law->ice.viscosity_pa_s / 15.0;
}

/* Law index and effective distance of the face between rows r (below) and r + 1. */
static void interlayer(const av_model *m, int r, int *law, double *dist) {
    int la = m->row_layer[r], lb = m->row_layer[r + 1];
    double ha = m->row_h[r], hb = m->row_h[r + 1];
    if (la == lb) {
        *law = la;
        *dist = 0.5 * (ha + hb);
        return;
    }
    int ea, eb;
    double sa = layer_strength(&m->laws[la], &ea), sb = layer_strength(&m->laws[lb], &eb);
    /* a viscous layer is weaker than an elastic one: it creeps, the other does not */
    int a_weak = (ea == eb) ? sa <= sb : !ea;
    double ratio = (ea == eb) ? (a_weak ? sa / sb : sb / sa) : 0.0;
    *law = a_weak ? la : lb;
    *dist = a_weak ? 0.5 * ha + 0.5 * hb * ratio : 0.5 * hb + 0.5 * ha * ratio;
}

static av_face *add_face(av_model *m, av_face_kind kind, int a, int b, int law, double area,
                         double dist) {
    av_face *f = &m->faces[m->n_faces++]; /* zero: the array is calloc'ed */
    f->kind = kind;
    f->a = a;
    f->b = b;
    f->law = law;
    f->area_m2 = area;
    f->dist_m = dist;
    return f;
}

static int build_faces(av_model *m) {
    const av_scene *s = m->scene;
    int n2 = m->n2, n3 = m->n3;
    int periodic = s->sides == AV_SIDES_PERIODIC && n2 > 1;
    int walls = s->sides == AV_SIDES_BLOCKED;
    int cap = n2 * n3 /* up + ground */ + n2 * n3 /* side */ + 2 * n3 /* walls */;
    m->faces = calloc((size_t)cap, sizeof *m->faces);
    if (!m->faces) return AV_ENOMEM;
    double L = s->length_m;
    for (int j = 0; j < n2; j++) {
        int c0 = j * n3;
        add_face(m, AV_FACE_GROUND, c0, -1, m->row_layer[0], L * m->w_e, 0.5 * m->row_h[0]);
        for (int r = 0; r + 1 < n3; r++) {
            int law;
            double dist;
            interlayer(m, r, &law, &dist);
            add_face(m, AV_FACE_UP, c0 + r, c0 + r + 1, law, L * m->w_e, dist);
        }
    }
    for (int r = 0; r < n3; r++) {
        double area = L * m->row_h[r];
        int law = m->row_layer[r];
        for (int j = 0; j + 1 < n2; j++)
            add_face(m, AV_FACE_SIDE, j * n3 + r, (j + 1) * n3 + r, law, area, m->w_e);
        if (periodic) add_face(m, AV_FACE_SIDE, (n2 - 1) * n3 + r, r, law, area, m->w_e);
        if (walls) {
            add_face(m, AV_FACE_WALL, r, -1, law, area, 0.5 * m->w_e)->wall_side = -1;
            add_face(m, AV_FACE_WALL, (n2 - 1) * n3 + r, -1, law, area, 0.5 * m->w_e)->wall_side =
                1;
        }
    }
    /* Every face starts unstressed and intact. A point that owns no arrays (linear bonds,
     * all intact) is the same for every face of its law: it is built once per run of faces
     * of one law and copied, instead of summing the quadrature's directions again. */
    av_point fresh;
    int fresh_law = -1;
    for (int i = 0; i < m->n_faces; i++) {
        av_face *f = &m->faces[i];
        if (f->law == fresh_law) {
            f->pt = fresh;
            continue;
        }
        if (av_point_init(&m->laws[f->law], &f->pt) != AV_OK) return AV_ENOMEM;
        if (!f->pt.lambda && !f->pt.sig) {
            fresh = f->pt;
            fresh_law = f->law;
        }
    }
    /* faces of each cell, compressed rows */
    m->cell_face_ptr = calloc((size_t)m->n_cells + 1, sizeof(int));
    m->cell_faces = malloc(sizeof(int) * (size_t)(2 * m->n_faces + 1));
    if (!m->cell_face_ptr || !m->cell_faces) return AV_ENOMEM;
    for (int i = 0; i < m->n_faces; i++) {
        m->cell_face_ptr[m->faces[i].a + 1]++;
        if (m->faces[i].b >= 0) m->cell_face_ptr[m->faces[i].b + 1]++;
    }
    for (int c = 0; c < m->n_cells; c++)
        m->cell_face_ptr[c + 1] += m->cell_face_ptr[c];
    int *fill = calloc((size_t)m->n_cells, sizeof(int));
    if (!fill) return AV_ENOMEM;
    for (int i = 0; i < m->n_faces; i++) {
        int a = m->faces[i].a, b = m->faces[i].b;
        m->cell_faces[m->cell_face_ptr[a] + fill[a]++] = i;
        if (b >= 0) m->cell_faces[m->cell_face_ptr[b] + fill[b]++] = i;
    }
    free(fill);
    return AV_OK;
}

static int build_laws(av_model *m) {
    const av_scene *s = m->scene;
    m->quads = calloc((size_t)s->n_layers, sizeof *m->quads);
    m->laws = calloc((size_t)s->n_layers, sizeof *m->laws);
    if (!m->quads || !m->laws) return AV_ENOMEM;
    for (int l = 0; l < s->n_layers; l++) {
        const av_layer *ly = &s->layers[l];
        m->quads[l] = av_quad_new(s->n_theta, s->n_mu, ly->fabric_a);
        if (!m->quads[l]) return AV_ENOMEM;
        int rc = av_law_init(&m->laws[l], ly, m->quads[l]);
        if (rc != AV_OK) return rc;
        if (!isinf(ly->ice.failure_stress_pa)) m->on[AV_FX_FAILURE] = 1;
        if (ly->ice.exponent != 1.0) m->on[AV_FX_NONLINEAR] = 1;
    }
    return AV_OK;
}

static int build_cells(av_model *m) {
    const av_scene *s = m->scene;
    m->n3 = 0;
    for (int l = 0; l < s->n_layers; l++)
        m->n3 += rows_of(&s->layers[l], s->cell_m);
    m->n2 = av_scene_columns(s);
    m->w_e = s->width_m / m->n2;
    m->n_cells = m->n2 * m->n3;
    size_t nc = (size_t)m->n_cells, n3 = (size_t)m->n3;
    m->row_h = calloc(n3, sizeof(double));
    m->row_z = calloc(n3, sizeof(double));
    m->row_layer = calloc(n3, sizeof(int));
    m->cell_mass = calloc(nc, sizeof(double));
    m->cell_weight1 = calloc(nc, sizeof(double));
    m->column_normal = calloc((size_t)m->n2, sizeof(double));
    m->u = calloc(nc, sizeof(double));
    m->du = calloc(nc, sizeof(double));
    m->du_last = calloc(nc, sizeof(double));
    m->glide = calloc((size_t)m->n2, sizeof(double));
    m->ground_force = calloc(nc, sizeof(double));
    m->ground_force_c = calloc(nc, sizeof(double));
    m->blocked = calloc(nc, 1);
    m->cell_pole = malloc(nc * sizeof(int));
    m->reaction = calloc(nc, sizeof(double));
    m->kcell = calloc(nc, sizeof(double));
    m->contact = calloc(nc, sizeof(av_cell_contact));
    m->cell_node = malloc(nc * sizeof(int));
    m->tie = calloc(nc, sizeof(av_tie));
    m->gap = calloc(nc, sizeof(double));
    m->cell_dof = malloc(nc * sizeof(int));
    if (!m->row_h || !m->row_z || !m->row_layer || !m->cell_mass || !m->cell_weight1 ||
        !m->column_normal || !m->u || !m->du || !m->du_last || !m->glide || !m->ground_force ||
        !m->ground_force_c || !m->blocked || !m->cell_pole || !m->reaction || !m->kcell ||
        !m->contact || !m->cell_node || !m->tie || !m->gap || !m->cell_dof)
        return AV_ENOMEM;
    int r = 0;
    double z = 0.0;
    for (int l = 0; l < s->n_layers; l++) {
        int n = rows_of(&s->layers[l], s->cell_m);
        double h = s->layers[l].thickness_m / n;
        for (int k = 0; k < n; k++, r++) {
            m->row_h[r] = h;
            m->row_z[r] = z + 0.5 * h;
            m->row_layer[r] = l;
            z += h;
        }
    }
    double g = AV_G_M_S2, cos_psi = cos(m->slope_rad);
    m->force_scale = 0.0;
    for (int c = 0; c < m->n_cells; c++) {
        int row = c % m->n3;
        double mass =
            s->layers[m->row_layer[row]].density_kg_m3 * m->row_h[row] * m->w_e * s->length_m;
        m->cell_mass[c] = mass;
        m->cell_weight1[c] = mass * m->g1;
        m->column_normal[c / m->n3] += mass * g * cos_psi;
        if (m->cell_weight1[c] > m->force_scale) m->force_scale = m->cell_weight1[c];
        m->cell_pole[c] = -1;
        m->cell_node[c] = -1;
    }
    if (m->force_scale <= 0.0) {
        /* a flat slope: compare residuals with the largest cell weight itself */
        for (int c = 0; c < m->n_cells; c++)
            if (m->cell_mass[c] * g > m->force_scale) m->force_scale = m->cell_mass[c] * g;
    }
    return AV_OK;
}

int av_model_build(av_model *m, const av_scene *s, char *msg, size_t msg_len) {
    memset(m, 0, sizeof *m);
    m->scene = s;
    m->slope_rad = s->slope_deg * M_PI / 180.0;
    m->mu_ground = tan(s->ground_friction_deg * M_PI / 180.0);
    m->g1 = AV_G_M_S2 * sin(m->slope_rad);
    m->g3 = -AV_G_M_S2 * cos(m->slope_rad);
    m->on[AV_FX_SNOW] = 1;
    m->on[AV_FX_FRICTION] = 1;
    m->on[AV_FX_WALLS] = s->sides == AV_SIDES_BLOCKED;
    int rc = build_laws(m);
    if (rc == AV_OK) rc = build_cells(m);
    if (rc == AV_OK) rc = build_faces(m);
    if (rc == AV_OK && s->n_poles > 0) {
        m->on[AV_FX_POLES] = 1;
        rc = av_poles_block(m, msg, msg_len);
    }
    for (int i = 0; rc == AV_OK && i < m->n_faces; i++) {
        m->faces[i].dist0_m = m->faces[i].dist_m;
        m->faces[i].area0_m2 = m->faces[i].area_m2;
    }
    if (rc == AV_OK && s->net.present) {
        m->has_net = 1;
        m->on[AV_FX_NET] = m->on[AV_FX_CONTACT] = 1;
        double period = s->sides == AV_SIDES_PERIODIC ? s->width_m : 0.0;
        rc =
            av_net_build(&s->net, s->poles, s->n_poles, s->length_m, period, &m->net, msg, msg_len);
        if (rc == AV_OK) {
            size_t nn = (size_t)m->net.n_nodes;
            m->x = malloc(nn * sizeof *m->x);
            m->dx = calloc(nn, sizeof *m->dx);
            m->dx_last = calloc(nn, sizeof *m->dx_last);
            m->node_force = calloc(nn, sizeof *m->node_force);
            m->node_dof = malloc(nn * sizeof *m->node_dof);
            m->tension = calloc((size_t)m->net.n_wires + 1, sizeof(double));
            m->node_force_c = calloc(nn, sizeof *m->node_force_c);
            m->tension_c = calloc((size_t)m->net.n_wires + 1, sizeof(double));
            m->xt = calloc(nn, sizeof *m->xt);
            m->knode = calloc(nn, sizeof *m->knode);
            m->cell_owner = malloc((size_t)m->n_cells * sizeof *m->cell_owner);
            m->node_holds = malloc(nn * sizeof *m->node_holds);
            if (!m->cell_owner || !m->node_holds || !m->x || !m->dx || !m->dx_last ||
                !m->node_force || !m->node_dof || !m->tension || !m->node_force_c ||
                !m->tension_c || !m->xt || !m->knode)
                rc = AV_ENOMEM;
            else
                memcpy(m->x, m->net.x0, nn * sizeof *m->x);
        }
    }
    if (rc == AV_ENOMEM) snprintf(msg, msg_len, "out of memory building the scene");
    return rc;
}

void av_model_release(av_model *m) {
    if (m->faces) {
        for (int i = 0; i < m->n_faces; i++)
            av_point_release(&m->faces[i].pt);
    }
    if (m->quads) {
        for (int l = 0; l < m->scene->n_layers; l++)
            av_quad_free(m->quads[l]);
    }
    void *owned[] = {
        m->quads,    m->laws,      m->faces,     m->cell_faces,   m->cell_face_ptr, m->row_h,
        m->row_z,    m->row_layer, m->cell_mass, m->cell_weight1, m->column_normal, m->u,
        m->du,       m->du_last,   m->glide,     m->ground_force, m->blocked,       m->cell_pole,
        m->reaction, m->contact,   m->cell_node, m->tie,          m->gap,           m->cell_dof,
        m->x,        m->dx,        m->dx_last,   m->node_force,   m->node_dof,      m->tension,
        m->xt,       m->knode,     m->kcell};
    for (size_t i = 0; i < sizeof owned / sizeof *owned; i++)
        free(owned[i]);
    free(m->ground_force_c); /* the committed state's forces */
    free(m->cell_owner);
    free(m->node_holds);
    free(m->node_force_c);
    free(m->tension_c);
    if (m->has_net) av_net_release(&m->net);
    memset(m, 0, sizeof *m);
}
