/*
 * test_jobq.c — the FIFO of waiting jobs: order, growth past its first buffer with the
 * ring wrapped, removal from the middle, positions.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "../../src/app/jobq.h"

static void test_fifo_order(void **state) {
    (void)state;
    av_jobq q;
    int64_t id = 0;
    av_jobq_init(&q);
    assert_int_equal(av_jobq_pop(&q, &id), 0);
    for (int64_t i = 1; i <= 3; i++)
        assert_int_equal(av_jobq_push(&q, i), 0);
    for (int64_t i = 1; i <= 3; i++) {
        assert_int_equal(av_jobq_pop(&q, &id), 1);
        assert_true(id == i);
    }
    assert_int_equal(av_jobq_pop(&q, &id), 0);
    av_jobq_free(&q);
}

static void test_growth_keeps_order_when_wrapped(void **state) {
    (void)state;
    av_jobq q;
    int64_t id = 0, next_out = 1, next_in = 1;
    av_jobq_init(&q);
    /* Move the head forward so that growing happens with the ring wrapped around. */
    for (int i = 0; i < 10; i++)
        assert_int_equal(av_jobq_push(&q, next_in++), 0);
    for (int i = 0; i < 7; i++) {
        assert_int_equal(av_jobq_pop(&q, &id), 1);
        assert_true(id == next_out++);
    }
    for (int i = 0; i < 100; i++)
        assert_int_equal(av_jobq_push(&q, next_in++), 0);
    assert_int_equal(q.len, 103);
    while (av_jobq_pop(&q, &id))
        assert_true(id == next_out++);
    assert_true(next_out == next_in);
    av_jobq_free(&q);
}

static void test_remove_and_position(void **state) {
    (void)state;
    av_jobq q;
    int64_t id = 0;
    av_jobq_init(&q);
    for (int64_t i = 10; i < 15; i++)
        av_jobq_push(&q, i);
    assert_int_equal(av_jobq_position(&q, 10), 1);
    assert_int_equal(av_jobq_position(&q, 14), 5);
    assert_int_equal(av_jobq_position(&q, 99), 0);
    assert_int_equal(av_jobq_remove(&q, 12), 1);
    assert_int_equal(av_jobq_remove(&q, 12), 0);
    assert_int_equal(q.len, 4);
    assert_int_equal(av_jobq_position(&q, 13), 3);
    static const int64_t expect[] = {10, 11, 13, 14};
    for (int i = 0; i < 4; i++) {
        assert_int_equal(av_jobq_pop(&q, &id), 1);
        assert_true(id == expect[i]);
    }
    av_jobq_free(&q);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fifo_order),
        cmocka_unit_test(test_growth_keeps_order_when_wrapped),
        cmocka_unit_test(test_remove_and_position),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
