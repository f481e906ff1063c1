/*
 * test_classic.c — the Swiss guideline's S'_N = (rho g H_v^2 / 2) K N against values
 * worked out by hand (H_v = H / cos psi, K = c sin 2 psi, c from its density table,
 * N from the ground class).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "avanet/classic.h"

#define CLOSE(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))

static void test_creep_table(void **state) {
    (void)state;
    CLOSE(av_classic_creep_c(200), 0.70, 1e-15);
    CLOSE(av_classic_creep_c(300), 0.76, 1e-15);
    CLOSE(av_classic_creep_c(400), 0.83, 1e-15);
    CLOSE(av_classic_creep_c(500), 0.92, 1e-15);
    CLOSE(av_classic_creep_c(600), 1.05, 1e-15);
    CLOSE(av_classic_creep_c(250), 0.73, 1e-15);  /* halfway 0.70 .. 0.76 */
    CLOSE(av_classic_creep_c(450), 0.875, 1e-15); /* halfway 0.83 .. 0.92 */
    CLOSE(av_classic_creep_c(310), 0.767, 1e-15); /* 0.76 + 0.1 x 0.07 */
    CLOSE(av_classic_creep_c(150), 0.70, 1e-15);  /* held below 200 */
    CLOSE(av_classic_creep_c(800), 1.05, 1e-15);  /* held above 600 */
}

static void test_glide_classes(void **state) {
    (void)state;
    CLOSE(av_classic_glide_n(1), 1.2, 0);
    CLOSE(av_classic_glide_n(2), 1.6, 0);
    CLOSE(av_classic_glide_n(3), 2.0, 0);
    CLOSE(av_classic_glide_n(4), 2.6, 0);
    CLOSE(av_classic_glide_n(5), 0.0, 0);
}

/* H = 1.5 m normal to a 35 degree slope, rho = 300 kg/m^3, class III:
 * H_v = 1.5 / cos 35 = 1.83116 m, H_v^2 = 3.35315 m^2, rho g H_v^2 / 2 = 4934.16 N/m,
 * K = 0.76 sin 70 = 0.714166, N = 2.0: S'_N = 4934.16 x 0.714166 x 2.0 = 7047.63 N/m. */
static void test_hand_value(void **state) {
    (void)state;
    av_classic c = av_classic_compute(35.0, 1.5, 300.0, 3, 3523.815);
    CLOSE(c.creep_factor_k, 0.714166, 1e-6);
    CLOSE(c.glide_factor_n, 2.0, 0);
    CLOSE(c.force_per_metre_n_m, 7047.63, 0.01);
    CLOSE(c.ratio, 0.5, 1e-5);
}

/* Two layers, 0.4 m at 250 and 0.6 m at 350 kg/m^3: mean 310, c = 0.767; 30 degrees,
 * class II: H_v = 1 / cos 30 = 1.15470, rho g H_v^2 / 2 = 310 x 9.81 x 1.33333 / 2
 * = 2027.4 N/m, K = 0.767 sin 60 = 0.664241, N = 1.6: S'_N = 2154.69 N/m. */
static void test_scene_mean_density(void **state) {
    (void)state;
    av_layer layers[2];
    memset(layers, 0, sizeof layers);
    layers[0].thickness_m = 0.4;
    layers[0].density_kg_m3 = 250;
    layers[1].thickness_m = 0.6;
    layers[1].density_kg_m3 = 350;
    av_scene s;
    memset(&s, 0, sizeof s);
    s.slope_deg = 30;
    s.ground_class = 2;
    s.n_layers = 2;
    s.layers = layers;
    av_classic c = av_classic_of_scene(&s, 0);
    CLOSE(c.creep_factor_k, 0.664241, 1e-6);
    CLOSE(c.glide_factor_n, 1.6, 0);
    CLOSE(c.force_per_metre_n_m, 2154.69, 0.01);
    CLOSE(c.ratio, 0, 0);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_creep_table),
        cmocka_unit_test(test_glide_classes),
        cmocka_unit_test(test_hand_value),
        cmocka_unit_test(test_scene_mean_density),
    };
    return cmocka_run_group_tests_name("classic", tests, NULL, NULL);
}
