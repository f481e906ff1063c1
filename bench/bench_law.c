/*
 * bench_law.c — material-point updates per second (av_point_trial + av_point_commit, the
 * work of one snow element per accepted step with one equilibrium iteration) at
 * quadrature [8, 8], for linear intact bonds, linear bonds after failures, and
 * exponent-3 bonds; plus the cost of the failure check (av_point_break) per step.
 * Not a test: prints figures (best of three runs), asserts nothing.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "avanet/law.h"
#include "../tests/unit/law_fixture.h"

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Cyclic shear, small enough to stay bounded; dt of the order of the flow time. Or
 * (creep) a constant rate: the steady creep of a snow cover. */
static void increment(int creep, long i, double *d12, double *d13) {
    double ph = 0.01 * (double)i;
    *d12 = creep ? 1e-8 : 1e-7 * cos(ph);
    *d13 = creep ? 2e-8 : 2e-7 * sin(ph);
}

/* Updates per second of trial + (break) + commit over about min_s seconds. */
static double rate(const av_law *law, av_point *p, int creep, int with_break, double dt,
                   double min_s, double *check) {
    long n = 0, batch = 1000;
    double t0 = now_s(), t = t0, sum = 0;
    while (t - t0 < min_s) {
        for (long k = 0; k < batch; k++, n++) {
            double d12, d13, sigma[2], tan[2][2];
            increment(creep, n, &d12, &d13);
            av_point_trial(law, p, d12, d13, dt, sigma, tan);
            if (with_break) av_point_break(law, p, d12, d13, dt);
            av_point_commit(law, p, d12, d13, dt, 0);
            sum += sigma[1] + tan[1][1] * 1e-12;
        }
        t = now_s();
    }
    *check = sum;
    return (double)n / (t - t0);
}

static void run(const char *name, double eta, double alpha, double sf, int pre_break, int creep) {
    av_quad *q = av_quad_new(8, 8, 0.0);
    av_layer layer = fixture_layer(9e9, eta, alpha, sf, 0.0);
    av_law law;
    av_point p;
    if (!q || av_law_init(&law, &layer, q) != AV_OK || av_point_init(&law, &p) != AV_OK) {
        fprintf(stderr, "bench-law: setup failed\n");
        av_quad_free(q);
        return;
    }
    if (pre_break) {
        /* one large shear step breaks the most stressed bonds, then unload */
        av_point_break(&law, &p, 2e-4, 3e-4, 1.0);
        av_point_commit(&law, &p, 2e-4, 3e-4, 1.0, 0);
        av_point_commit(&law, &p, -2e-4, -3e-4, 1.0, 0);
    }
    /* best of three: the machine is shared, and the best run is the least disturbed */
    double check, dt = 1.0, r = 0, rb = 0;
    for (int rep = 0; rep < 3; rep++) {
        r = fmax(r, rate(&law, &p, creep, 0, dt, 0.3, &check));
        rb = fmax(rb, rate(&law, &p, creep, 1, dt, 0.3, &check));
    }
    printf("%-27s phi %.3f  trial+commit %10.0f /s   trial+break+commit %10.0f /s\n", name, p.phi,
           r, rb);
    if (!isfinite(check)) printf("  (non-finite stress)\n");
    av_point_release(&p);
    av_quad_free(q);
}

int main(void) {
    printf("bench-law: material-point updates per second, quadrature [8, 8] (64 directions)\n");
    run("linear, intact", 1e11, 1.0, INFINITY, 0, 0);
    run("linear, after failures", 1e11, 1.0, 1e5, 1, 0);
    run("exponent 3, intact", 1e7, 3.0, INFINITY, 0, 0);
    run("exponent 3, after failures", 1e7, 3.0, 1e5, 1, 0);
    run("exponent 3, steady creep", 1e7, 3.0, INFINITY, 0, 1);
    return 0;
}
