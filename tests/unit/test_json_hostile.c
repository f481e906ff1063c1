/*
 * test_json_hostile.c — regressions found by fuzzing and by the bad-input corpus: JSON
 * text that must be refused before cJSON reads it, with the byte offset of the fault.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <string.h>

#include "avanet/jsonv.h"

/* Parse text; assert it is refused with one error at path "" whose message holds want. */
static void refused(const char *text, const char *want) {
    av_errors e;
    av_errors_init(&e);
    cJSON *root = av_json_parse(text, strlen(text), &e);
    assert_null(root);
    assert_int_equal(e.count, 1);
    assert_string_equal(av_errors_first_path(&e), "");
    assert_non_null(strstr(av_errors_first_message(&e), want));
    av_errors_free(&e);
}

static void accepted(const char *text) {
    av_errors e;
    av_errors_init(&e);
    cJSON *root = av_json_parse(text, strlen(text), &e);
    assert_non_null(root);
    assert_int_equal(e.count, 0);
    cJSON_Delete(root);
    av_errors_free(&e);
}

/* RFC 8259 section 7: control characters inside strings must be escaped. */
static void test_raw_control_characters_in_strings_are_refused(void **state) {
    (void)state;
    refused("{\"name\": \"a\x01"
            "b\"}",
            "control character in a string at byte 11");
    refused("{\"name\": \"tab\there\"}", "at byte 13");
    refused("{\"name\": \"line\nbreak\"}", "at byte 14");
    refused("{\"a\x1f\": 1}", "at byte 3");
    /* The same characters escaped are fine, and so is white space between tokens. */
    accepted("{\"name\": \"a\\u0001b\\tc\\nd\"}");
    accepted("{\n\t\"name\":\r\n \"x\"\n}");
    /* An escaped quote does not end the string: the control character after it is inside. */
    refused("{\"name\": \"q\\\"\x02\"}", "at byte 13");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_raw_control_characters_in_strings_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
