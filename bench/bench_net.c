/*
 * bench_net.c — cost of the net's equilibrium by dynamic relaxation (relax.c, net.c):
 * the row net of the API example (three poles 4 m apart, 2.5 m high, steel wires) on a
 * 30 degree slope under its weight and a 5 kPa push down the fall line, at several mesh
 * openings. Prints nodes, wires, iterations, energy peaks, CPU time and the deflection.
 * Usage: bench_net [mesh_m ...] (default 1.0 0.5 0.25 0.125).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "avanet/law.h"
#include "avanet/net.h"

static int run(double mesh_m) {
    int rc = AV_OK;
    double(*load)[3] = NULL, (*x)[3] = NULL;
    av_pole poles[3] = {{2.0, 0.15, 2.5}, {6.0, 0.15, 2.5}, {10.0, 0.15, 2.5}};
    av_net_spec s;
    memset(&s, 0, sizeof s);
    s.present = 1;
    s.layout_row = 1;
    s.mesh_m = mesh_m;
    s.sag_m = 0.3;
    s.wire = (av_wire_prop){1.6e11, 2.0e-5, 3.0e4};
    s.perimeter = (av_wire_prop){1.6e11, 1.2e-4, 2.0e5};
    av_net net;
    char msg[256];
    rc = av_net_build(&s, poles, 3, 12.0, 0.0, &net, msg, sizeof msg);
    if (rc != AV_OK) {
        fprintf(stderr, "bench_net: %s\n", msg);
        goto cleanup;
    }
    int n = net.n_nodes;
    load = calloc((size_t)n, sizeof *load);
    x = malloc((size_t)n * sizeof *x);
    if (!load || !x) {
        rc = AV_ENOMEM;
        goto cleanup;
    }
    memcpy(x, net.x0, (size_t)n * sizeof *x);
    /* 5 kPa over the lattice's area per node */
    double p = 5000.0 * mesh_m * mesh_m * sqrt(3.0) / 2.0;
    for (int i = 0; i < n; i++)
        if (!net.fixed[i]) load[i][0] = p;
    av_relax_opts o = {1e-6, p, 10000000, 1};
    av_relax_stats st;
    clock_t c0 = clock();
    rc = av_net_relax(&net, 30.0 * 3.14159265358979323846 / 180.0, (const double(*)[3])load, &o, x,
                      &st);
    double cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
    double defl = 0.0;
    for (int i = 0; i < n; i++)
        defl = fmax(defl, x[i][0] - net.x0[i][0]);
    printf("mesh_m %.3f: %6d nodes %6d wires  status %d  %8ld iterations %5ld peaks  %7.3f s  "
           "max deflection %.4f m\n",
           mesh_m, n, net.n_wires, rc, st.iterations, st.energy_peaks, cpu, defl);
cleanup:
    free(load);
    free(x);
    av_net_release(&net);
    return rc;
}

int main(int argc, char **argv) {
    const double preset[] = {1.0, 0.5, 0.25, 0.125};
    int rc = 0;
    if (argc > 1)
        for (int i = 1; i < argc; i++)
            rc |= run(atof(argv[i]));
    else
        for (size_t i = 0; i < sizeof preset / sizeof preset[0]; i++)
            rc |= run(preset[i]);
    return rc ? 1 : 0;
}
