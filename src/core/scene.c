/*
 * scene.c — releasing what a scene and a result own (avanet/scene.h).
 */
#include "avanet/scene.h"

#include <stdlib.h>
#include <string.h>

void av_scene_release(av_scene *s) {
    if (!s) return;
    free(s->layers);
    free(s->poles);
    free(s->net.panels);
    memset(s, 0, sizeof *s);
}

void av_result_release(av_result *r) {
    if (!r) return;
    free(r->net.nodes_m);
    free(r->net.initial_nodes_m);
    free(r->net.fixed);
    free(r->net.wires);
    free(r->net.wire_kind);
    free(r->net.wire_wrap);
    free(r->net.tension_n);
    free(r->net.utilisation);
    free(r->fixed_points);
    for (int i = 0; i < r->n_poles && r->poles; i++)
        free(r->poles[i].profile_n);
    free(r->poles);
    free(r->snow.x2_m);
    free(r->snow.x3_m);
    free(r->snow.displacement_m);
    free(r->snow.velocity_m_s);
    free(r->snow.bond_fraction);
    free(r->history.time_s);
    free(r->history.structure_force_n);
    free(r->history.max_deflection_m);
    free(r->history.base_friction_n);
    memset(r, 0, sizeof *r);
}
