/*
 * scene.c — ownership of the plain-data scene and result (scene.h).
 */
#include <stdlib.h>
#include <string.h>

#include "avanet/scene.h"

void av_scene_release(av_scene *s) {
    free(s->layers);
    free(s->poles);
    free(s->net.panels);
    memset(s, 0, sizeof *s);
}

void av_result_release(av_result *r) {
    for (int p = 0; p < r->n_poles && r->poles; p++)
        free(r->poles[p].profile_n);
    void *owned[] = {r->net.nodes_m,
                     r->net.initial_nodes_m,
                     r->net.fixed,
                     r->net.wires,
                     r->net.wire_kind,
                     r->net.tension_n,
                     r->net.utilisation,
                     r->fixed_points,
                     r->poles,
                     r->snow.x2_m,
                     r->snow.x3_m,
                     r->snow.displacement_m,
                     r->snow.velocity_m_s,
                     r->snow.bond_fraction,
                     r->history.time_s,
                     r->history.structure_force_n,
                     r->history.max_deflection_m,
                     r->history.base_friction_n};
    for (size_t i = 0; i < sizeof owned / sizeof *owned; i++)
        free(owned[i]);
    memset(r, 0, sizeof *r);
}
