/*
 * test_dynamic_cap.c — the explicit steps of the dynamic integrator: the stable step of a
 * one-layer column against its closed form, av_dynamic_plan() counting the steps the
 * solver takes, and the cap on them ending a run with status failed and a message that
 * names it.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "avanet/design.h"
#include "design_testutil.h"

/* cases/reference/column_one_layer.json switched to the dynamic integrator over duration_s
 * in spans of step_s (a scene is plain data: the fields are set as the parser would). */
static void dynamic_column(av_scene *s, double duration_s, double step_s) {
    av_errors e;
    av_errors_init(&e);
    assert_int_equal(tu_load_scene("cases/reference/column_one_layer.json", s, &e), AV_OK);
    av_errors_free(&e);
    s->integrator = AV_INTEGRATOR_DYNAMIC;
    s->duration_s = duration_s;
    s->time_step_s = step_s;
    s->output_every_s = step_s;
}

/* The column's 10 rows of h = 0.1 m: the base cell, between the ground (half a cell below)
 * and the face above, has the stiffest row of the diagonal bound, 1.5 L w C / h against
 * its mass rho L w h, C = 2 beta0^2 K A_1313 the elastic shear modulus of intact bonds
 * (A_1313 = 1/15 on a uniform fabric, which the quadrature integrates exactly). The
 * Gershgorin bound doubles the diagonal for the terms off it, so omega^2 = 3 C / (rho h^2),
 * the step is 0.8 x 2 / omega, and mass scaling m lengthens it by sqrt(m). */
static void test_stable_step_closed_form(void **state) {
    (void)state;
    av_scene s;
    dynamic_column(&s, 0.01, 0.01);
    const av_layer *l = &s.layers[0];
    double beta0 = l->coordination * l->density_kg_m3 / AV_RHO_ICE_KG_M3;
    double c = 2.0 * beta0 * beta0 * l->ice.young_pa / 15.0, h = 0.1;
    double expect = 0.8 * 2.0 / sqrt(3.0 * c / (l->density_kg_m3 * h * h));
    double step, steps;
    assert_int_equal(av_dynamic_plan(&s, &step, &steps), AV_OK);
    assert_true(fabs(step - expect) <= 1e-9 * expect);
    assert_true(steps == ceil(0.01 / step));
    s.mass_scaling = 4.0;
    assert_int_equal(av_dynamic_plan(&s, &step, &steps), AV_OK);
    assert_true(fabs(step - 2.0 * expect) <= 1e-9 * expect);
    av_scene_release(&s);
}

/* The plan is the run: its step is the solver's and its count the explicit steps the run
 * takes, with spans that do not divide the duration (0.004, 0.004, 0.002 s). Non-linear,
 * failing bonds at a fine quadrature have the same elastic stiffness at rest, hence the
 * same step (to the 1e-11 by which the plan's linear bonds relax over its vanishing
 * step, tau = eta / K = 0.01 s here); linear bonds the same to round-off (the plan's
 * 4 x 4 directions and the run's 16 x 12 integrate the intact stiffness exactly, in
 * different sums). */
static void test_plan_is_the_run(void **state) {
    (void)state;
    for (int nonlinear = 0; nonlinear < 2; nonlinear++) {
        av_scene s;
        dynamic_column(&s, 0.01, 0.004);
        if (nonlinear) {
            s.layers[0].ice.exponent = 3.0;
            s.layers[0].ice.viscosity_pa_s = 1e8;
            s.n_theta = s.n_mu = 16;
        }
        double step, steps;
        assert_int_equal(av_dynamic_plan(&s, &step, &steps), AV_OK);
        assert_true(steps == 2 * ceil(0.004 / step) + ceil(0.002 / step));
        av_result r;
        assert_int_equal(av_solve(&s, NULL, &r), AV_OK);
        assert_int_equal(r.status, AV_STATUS_OK);
        assert_int_equal(r.numerics.steps, 3);
        assert_true(fabs(r.numerics.time_step_s - step) <= (nonlinear ? 1e-9 : 1e-14) * step);
        /* one iteration per explicit step */
        assert_true(fabs((double)r.numerics.iterations - steps) <= (nonlinear ? 3.0 : 0.0));
        av_result_release(&r);
        av_scene_release(&s);
    }
}

/* An hour of the column is some 6e7 explicit steps: past the cap, the run stops before
 * its first step, failed, and says which cap and how many steps it needed. */
static void test_cap_fails_the_run(void **state) {
    (void)state;
    av_scene s;
    dynamic_column(&s, 3600.0, 3600.0);
    double step, steps;
    assert_int_equal(av_dynamic_plan(&s, &step, &steps), AV_OK);
    assert_true(steps > 1e7);
    av_result r;
    assert_int_equal(av_solve(&s, NULL, &r), AV_OK);
    assert_int_equal(r.status, AV_STATUS_FAILED);
    assert_int_equal(r.numerics.steps, 0);
    assert_int_equal(r.n_messages, 1);
    assert_non_null(strstr(r.messages[0], "AV_DYNAMIC_MAX_STEPS"));
    assert_non_null(strstr(r.messages[0], "explicit steps"));
    av_result_release(&r);
    av_scene_release(&s);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stable_step_closed_form),
        cmocka_unit_test(test_plan_is_the_run),
        cmocka_unit_test(test_cap_fails_the_run),
    };
    return cmocka_run_group_tests_name("dynamic_cap", tests, NULL, NULL);
}
