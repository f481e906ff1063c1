/*
 * test_property.c — random valid designs through the whole solver (parser, grid, every
 * effect, both integrators, both stencils) at draft accuracy and small sizes. Whatever the
 * design, the run must not crash, must give finite numbers, a documented status (ok,
 * unstable or failed, with a message unless ok), and for an ok result the global balance
 * within 1e-6 and no iteration cap (hard_testutil.h).
 *
 * Each design comes from one 64-bit seed (splitmix64), so a failure is replayed from its
 * seed alone: the failure report prints the seed and the design JSON, and
 * AVANET_SEED=<seed> build/tests/test_property runs that design after the fixed list.
 * A crash prints the same from a signal handler before the process dies.
 * AVANET_PROPERTY_VERBOSE=1 prints the status and solve time of every design, and the
 * designs that take longer than a second; AVANET_PROPERTY_PRINT=<seed> prints the design of
 * a seed (for build/avanet run) and exits. AVANET_PROPERTY_DESIGNS=<n> runs seeds 1..n
 * instead of the 200 of `make test` (the sanitizer run takes 50: it looks for memory
 * errors in code paths the first designs already go through; the plain run takes all), and
 * AVANET_PROPERTY_FIRST=<k> starts them at seed k (a search beyond the fixed list).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "avanet/design.h"
#include "hard_testutil.h"

#define N_FIXED_SEEDS 200

/* What the fixed list ends with today, for its first 50 seeds (the sanitizer run's) and for
 * all 200: a regression that makes more designs unstable or failed, or fewer, changes these
 * counts and fails the test (a counted change must be explained and the counts moved with
 * it). The two failed designs are seeds 42 and 199, both with the paper stencil (README;
 * seed 42's net held no snow before a node whose section holds no cell centre held a cell,
 * solver 0.4.0, which also made seeds 83, 144 and 177 ok instead of unstable);
 * no design with the compact stencil may end failed at all. The equilibrium iterations (Newton and
 * relaxation) of the list may be at most 1.5 times today's: a regression that makes the iterations
 * converge more slowly (a wrong tangent, a line search that stalls) shows here long before a
 * cap is reached. */
typedef struct fixed_outcome {
    int designs, unstable, failed;
    long iterations;
} fixed_outcome;
static const fixed_outcome fixed_outcomes[] = {{50, 4, 1, 43325L}, {200, 18, 2, 103012L}};

/* --- the generator --- */

typedef struct rng {
    uint64_t s;
} rng;

static uint64_t next_u64(rng *g) {
    uint64_t z = (g->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [lo, hi). */
static double uni(rng *g, double lo, double hi) {
    return lo + (hi - lo) * (double)(next_u64(g) >> 11) * 0x1.0p-53;
}

static int pick(rng *g, int n) {
    return (int)(next_u64(g) % (uint64_t)n);
}

/* A value rounded to 4 significant digits: designs print short and replay exactly. */
static double r4(double v) {
    if (v == 0.0) return 0.0;
    double e = pow(10.0, floor(log10(fabs(v))) - 3.0);
    return round(v / e) * e;
}

static cJSON *wire(rng *g) {
    cJSON *w = cJSON_CreateObject();
    cJSON_AddNumberToObject(w, "young_pa", r4(uni(g, 1.0e11, 2.1e11)));
    cJSON_AddNumberToObject(w, "area_m2", r4(pow(10.0, uni(g, -5.3, -4.0))));
    if (pick(g, 2)) cJSON_AddNumberToObject(w, "breaking_load_n", r4(uni(g, 1e4, 3e5)));
    return w;
}

static cJSON *layer(rng *g, int dynamic, int linear) {
    cJSON *l = cJSON_CreateObject(), *ice = cJSON_CreateObject(), *fab = cJSON_CreateObject();
    double rho = uni(g, 150, 550);
    cJSON_AddNumberToObject(l, "thickness_m", r4(uni(g, 0.15, 0.5)));
    cJSON_AddNumberToObject(l, "density_kg_m3", r4(rho));
    cJSON_AddNumberToObject(l, "coordination",
                            r4(2.0 + 3.0 * (rho - 150) / 400 + uni(g, -0.3, 0.3)));
    cJSON_AddNumberToObject(l, "grain_diameter_m", r4(uni(g, 0.001, 0.003)));
    cJSON_AddNumberToObject(ice, "young_pa", r4(pow(10.0, uni(g, 8.5, 10.0))));
    static const double exponents[] = {1, 1, 1, 1.5, 2, 3, 4};
    double alpha = linear ? 1.0 : exponents[pick(g, 7)];
    /* a dynamic run lasts a fraction of a second: elastic bonds more often */
    if (pick(g, dynamic ? 2 : 6) == 0)
        cJSON_AddNullToObject(ice, "viscosity_pa_s");
    else if (alpha == 1.0)
        cJSON_AddNumberToObject(ice, "viscosity_pa_s", r4(pow(10.0, uni(g, 8, 12))));
    else
        cJSON_AddNumberToObject(ice, "viscosity_pa_s", r4(pow(10.0, uni(g, 6.0, 9.0))));
    cJSON_AddNumberToObject(ice, "exponent", alpha);
    if (pick(g, 2))
        cJSON_AddNullToObject(ice, "failure_stress_pa");
    else
        cJSON_AddNumberToObject(ice, "failure_stress_pa", r4(pow(10.0, uni(g, 0, 6))));
    cJSON_AddItemToObject(l, "ice", ice);
    if (pick(g, 2)) {
        cJSON_AddStringToObject(fab, "phi_density", "uniform");
    } else {
        cJSON *a = cJSON_CreateObject();
        cJSON_AddNumberToObject(a, "cos2_anisotropy", r4(uni(g, -0.8, 0.8)));
        cJSON_AddItemToObject(fab, "phi_density", a);
    }
    cJSON_AddItemToObject(l, "fabric", fab);
    return l;
}

static cJSON *pole(double x2, double width, double height) {
    cJSON *p = cJSON_CreateObject();
    cJSON_AddNumberToObject(p, "x2_m", x2);
    cJSON_AddNumberToObject(p, "width_m", width);
    cJSON_AddNumberToObject(p, "height_m", height);
    return p;
}

static cJSON *panel(double a2, double a3, double b2, double b3, double c2, double c3) {
    cJSON *p = cJSON_CreateObject(), *v = cJSON_CreateArray();
    const double xy[3][2] = {{a2, a3}, {b2, b3}, {c2, c3}};
    for (int k = 0; k < 3; k++)
        cJSON_AddItemToArray(v, cJSON_CreateDoubleArray(xy[k], 2));
    cJSON_AddItemToObject(p, "vertices", v);
    return p;
}

/* Structure: 0 none, 1 poles, 2 poles and a row net, 3 a net of anchored panels. */
static cJSON *structure(rng *g, int kind, double w, double height) {
    cJSON *st = cJSON_CreateObject();
    if (kind == 1 || kind == 2) {
        int n = kind == 2 ? 2 + pick(g, 2) : 1 + pick(g, 3);
        /* w is a whole number of spacings: the row net's end panels reach 0 and w exactly */
        double spacing = w / n, pw = r4(uni(g, 0.05, fmin(0.3, 0.6 * spacing)));
        cJSON *poles = cJSON_AddArrayToObject(st, "poles");
        for (int i = 0; i < n; i++)
            cJSON_AddItemToArray(poles,
                                 pole((i + 0.5) * spacing, pw, r4(height * uni(g, 0.4, 1.6))));
    }
    if (kind == 2 || kind == 3) {
        cJSON *net = cJSON_CreateObject();
        double mesh = r4(uni(g, 0.3, 0.6));
        if (kind == 2) {
            cJSON_AddStringToObject(net, "layout", "row");
        } else {
            cJSON *panels = cJSON_AddArrayToObject(net, "panels");
            double top = r4(height * uni(g, 0.6, 1.4));
            cJSON_AddItemToArray(panels, panel(0, 0, w, 0, 0, top));
            if (pick(g, 2)) cJSON_AddItemToArray(panels, panel(w, 0, w, top, 0, top));
        }
        cJSON_AddNumberToObject(net, "mesh_m", mesh);
        cJSON_AddNumberToObject(net, "sag_m", pick(g, 5) ? r4(uni(g, 0.0, 0.4)) : 0.0);
        cJSON_AddNumberToObject(net, "contact_size_m", r4(mesh * uni(g, 0.4, 1.0)));
        cJSON_AddItemToObject(net, "wire", wire(g));
        cJSON_AddItemToObject(net, "perimeter", wire(g));
        cJSON_AddItemToObject(st, "net", net);
    }
    return st;
}

/* One random valid design, small enough to solve in a fraction of a second. */
static cJSON *random_design(uint64_t seed) {
    rng g = {seed};
    static const char *const sides[] = {"free", "blocked", "periodic"};
    int dynamic = pick(&g, 5) == 0, kind = pick(&g, 4);
    cJSON *d = cJSON_CreateObject(), *slope = cJSON_CreateObject(), *pack = cJSON_CreateObject();
    char name[64];
    snprintf(name, sizeof name, "property seed %llu", (unsigned long long)seed);
    cJSON_AddStringToObject(d, "name", name);
    cJSON_AddNumberToObject(slope, "angle_deg", r4(uni(&g, 10, 50)));
    cJSON_AddNumberToObject(slope, "ground_friction_deg", r4(uni(&g, 15, 45)));
    cJSON_AddItemToObject(d, "slope", slope);
    /* nets cost the most: keep their scenes the narrowest */
    double w = r4(kind >= 2 ? uni(&g, 0.8, 1.6) : uni(&g, 0.6, 2.4));
    if (kind == 1 || kind == 2) w = 0.01 * round(100.0 * w / 6.0) * 6.0; /* 2 or 3 spacings */
    cJSON_AddNumberToObject(pack, "length_m", r4(uni(&g, 1, 3)));
    cJSON_AddNumberToObject(pack, "width_m", w);
    cJSON_AddStringToObject(pack, "sides", sides[pick(&g, 3)]);
    cJSON *layers = cJSON_AddArrayToObject(pack, "layers");
    int nl = 1 + pick(&g, 3);
    double height = 0.0;
    /* non-linear bonds cost a Newton solve per direction and face at every equilibrium
     * iteration, and nets need the most iterations: non-linear nets only one in eight */
    int linear = kind >= 2 && pick(&g, 8) != 0;
    if (kind >= 2 && !linear) nl = 1;
    int nonlinear = 0;
    for (int i = 0; i < nl; i++) {
        cJSON *l = layer(&g, dynamic, linear);
        height += cJSON_GetObjectItem(l, "thickness_m")->valuedouble;
        nonlinear |=
            cJSON_GetObjectItem(cJSON_GetObjectItem(l, "ice"), "exponent")->valuedouble != 1.0;
        cJSON_AddItemToArray(layers, l);
    }
    cJSON_AddItemToObject(d, "snowpack", pack);
    if (kind > 0) cJSON_AddItemToObject(d, "structure", structure(&g, kind, w, height));
    cJSON *sim = cJSON_CreateObject();
    if (dynamic) {
        double dur = r4(uni(&g, 0.01, 0.05));
        cJSON_AddNumberToObject(sim, "duration_s", dur);
        cJSON_AddNumberToObject(sim, "time_step_s", r4(dur / (1 + pick(&g, 2))));
        cJSON_AddStringToObject(sim, "integrator", "dynamic");
    } else {
        double dt = 3600.0 * (1 + pick(&g, 12));
        /* one step with non-linear bonds: each of their iterations costs the most */
        int steps = 1 + pick(&g, 3);
        cJSON_AddNumberToObject(sim, "duration_s", dt * (nonlinear ? 1 : steps));
        cJSON_AddNumberToObject(sim, "time_step_s", dt);
        cJSON_AddStringToObject(sim, "integrator", "quasi-static");
    }
    cJSON_AddStringToObject(sim, "accuracy", "draft");
    cJSON_AddStringToObject(sim, "stencil", pick(&g, 2) ? "compact" : "paper");
    cJSON_AddNumberToObject(sim, "cell_m",
                            r4(kind >= 2 ? uni(&g, 0.25, 0.4) : uni(&g, 0.15, 0.35)));
    cJSON_AddItemToObject(d, "simulation", sim);
    return d;
}

/* --- crash report --- */

static char crash_text[1 << 14];
static size_t crash_len;

static void on_crash(int sig) {
    static const char head[] = "\nproperty: crashed on the design below\n";
    ssize_t ignored = write(2, head, sizeof head - 1);
    ignored = write(2, crash_text, crash_len);
    (void)ignored;
    signal(sig, SIG_DFL);
    raise(sig);
}

static void arm_crash_report(uint64_t seed, const char *json) {
    int n = snprintf(crash_text, sizeof crash_text, "seed %llu (replay: AVANET_SEED=%llu)\n%s\n",
                     (unsigned long long)seed, (unsigned long long)seed, json);
    crash_len = n < 0 ? 0 : (size_t)n < sizeof crash_text ? (size_t)n : sizeof crash_text - 1;
}

/* --- the property --- */

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Solve one design; NULL when every invariant holds, else why not (static storage). A design
 * with the compact stencil must not end failed: it has a symmetric tangent and converges
 * wherever an equilibrium exists (the paper stencil's failures are documented). */
static const char *check_design(const cJSON *d, int *status, long *iterations) {
    static char why[1024];
    av_scene s;
    av_result r;
    int prc;
    int rc = ht_solve(d, &s, &r, &prc, why, sizeof why);
    if (prc != AV_OK) return why; /* the generator makes valid designs only */
    const char *bad = NULL;
    if (rc != AV_OK) {
        snprintf(why, sizeof why, "av_solve returned %d (%s)", rc,
                 r.n_messages ? r.messages[0] : "no message");
        bad = why;
    } else {
        bad = ht_invariants(&s, &r);
        *status = (int)r.status;
        *iterations = r.numerics.iterations;
        if (!bad && r.status == AV_STATUS_FAILED && s.stencil == AV_STENCIL_COMPACT) {
            snprintf(why, sizeof why, "failed with the compact stencil: %s",
                     r.n_messages ? r.messages[0] : "no message");
            bad = why;
        }
    }
    if (bad && bad != why) {
        snprintf(why, sizeof why, "%s", bad);
        bad = why;
    }
    av_result_release(&r);
    av_scene_release(&s);
    return bad;
}

static void test_random_designs(void **state) {
    (void)state;
    uint64_t seeds[N_FIXED_SEEDS + 1];
    int n = 0, designs = N_FIXED_SEEDS;
    const char *count = getenv("AVANET_PROPERTY_DESIGNS");
    if (count && *count) designs = (int)strtol(count, NULL, 10);
    if (designs < 1 || designs > N_FIXED_SEEDS) designs = N_FIXED_SEEDS;
    const char *first_text = getenv("AVANET_PROPERTY_FIRST");
    uint64_t first = first_text && *first_text ? strtoull(first_text, NULL, 10) : 1;
    for (int i = 0; i < designs; i++)
        seeds[n++] = first + (uint64_t)i;
    const char *env = getenv("AVANET_SEED");
    int verbose = getenv("AVANET_PROPERTY_VERBOSE") != NULL;
    if (env && *env) seeds[n++] = strtoull(env, NULL, 10);
    int failures = 0, by_status[3] = {0, 0, 0};
    long iterations = 0;
    void (*old_segv)(int) = signal(SIGSEGV, on_crash);
    void (*old_fpe)(int) = signal(SIGFPE, on_crash);
    void (*old_abrt)(int) = signal(SIGABRT, on_crash);
    for (int i = 0; i < n; i++) {
        cJSON *d = random_design(seeds[i]);
        char *text = cJSON_Print(d);
        assert_non_null(text);
        arm_crash_report(seeds[i], text);
        /* solve the design as printed, so that the printed text replays it bit for bit */
        cJSON *printed = cJSON_Parse(text);
        assert_non_null(printed);
        int status = -1;
        long its = 0;
        double t0 = verbose ? now_s() : 0.0;
        const char *bad = check_design(printed, &status, &its);
        iterations += its;
        cJSON_Delete(printed);
        if (verbose) {
            double spent = now_s() - t0;
            fprintf(stderr, "property: seed %llu status %d %.2f s\n", (unsigned long long)seeds[i],
                    status, spent);
            if (spent > 1.0) fprintf(stderr, "%s\n", text);
        }
        if (bad) {
            fprintf(stderr, "property: seed %llu (replay: AVANET_SEED=%llu): %s\n%s\n",
                    (unsigned long long)seeds[i], (unsigned long long)seeds[i], bad, text);
            failures++;
        } else if (status >= 0 && status < 3) {
            by_status[status]++;
        }
        free(text);
        cJSON_Delete(d);
    }
    signal(SIGSEGV, old_segv);
    signal(SIGFPE, old_fpe);
    signal(SIGABRT, old_abrt);
    fprintf(stderr,
            "property: %d designs, %d ok, %d unstable, %d failed, %d broke an invariant, "
            "%ld iterations\n",
            n, by_status[0], by_status[1], by_status[2], failures, iterations);
    assert_true(n >= designs);
    assert_int_equal(failures, 0);
    for (size_t k = 0; k < sizeof fixed_outcomes / sizeof *fixed_outcomes; k++) {
        const fixed_outcome *o = &fixed_outcomes[k];
        if (first != 1 || designs != o->designs || n != designs) continue;
        long bound = 3L * o->iterations / 2L;
        if (iterations > bound)
            fprintf(stderr, "property: %ld iterations, above the bound %ld\n", iterations, bound);
        assert_int_equal(by_status[AV_STATUS_UNSTABLE], o->unstable);
        assert_int_equal(by_status[AV_STATUS_FAILED], o->failed);
        assert_true(iterations <= bound);
    }
}

/* The generator itself: every design it makes is valid, and one seed gives one design. */
static void test_generator_valid_and_replayable(void **state) {
    (void)state;
    for (uint64_t seed = 1; seed <= N_FIXED_SEEDS; seed++) {
        cJSON *a = random_design(seed), *b = random_design(seed);
        char *ta = cJSON_PrintUnformatted(a), *tb = cJSON_PrintUnformatted(b);
        assert_string_equal(ta, tb);
        av_scene s;
        av_errors e;
        av_errors_init(&e);
        int rc = av_design_from_json(a, &s, &e);
        if (rc != AV_OK)
            fprintf(stderr, "seed %llu invalid: %s %s\n%s\n", (unsigned long long)seed,
                    av_errors_first_path(&e), av_errors_first_message(&e), ta);
        av_errors_free(&e);
        assert_int_equal(rc, AV_OK);
        av_scene_release(&s);
        free(ta);
        free(tb);
        cJSON_Delete(a);
        cJSON_Delete(b);
    }
}

int main(void) {
    const char *print = getenv("AVANET_PROPERTY_PRINT");
    if (print && *print) {
        cJSON *d = random_design(strtoull(print, NULL, 10));
        char *text = cJSON_Print(d);
        printf("%s\n", text ? text : "");
        free(text);
        cJSON_Delete(d);
        return 0;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_generator_valid_and_replayable),
        cmocka_unit_test(test_random_designs),
    };
    return cmocka_run_group_tests_name("property", tests, NULL, NULL);
}
