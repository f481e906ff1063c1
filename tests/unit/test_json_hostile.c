/*
 * test_json_hostile.c — regressions found by fuzzing and by the bad-input corpus: JSON
 * text that must be refused before cJSON reads it, with the byte offset of the fault:
 * raw control characters, escaped NULs, numbers outside RFC 8259's grammar, a BOM.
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

/* cJSON ends a string at an escaped NUL: "draft\u0000junk" read as "draft", and a key
 * "name\u0000x" as the known key "name". */
static void test_escaped_nul_is_refused(void **state) {
    (void)state;
    refused("{\"accuracy\": \"draft\\u0000junk\"}", "escaped NUL (\\u0000) in a string at byte 19");
    refused("{\"name\\u0000x\": 1}", "at byte 6");
    accepted("{\"name\": \"\\u0001 \\\\u0000\"}"); /* an escaped backslash, then text */
}

/* RFC 8259 section 6: no leading zeros, digits after '.' and in an exponent. cJSON reads
 * numbers with strtod, which takes all three. */
static void test_number_grammar(void **state) {
    (void)state;
    refused("{\"a\": 035}", "a number with a leading zero at byte 6");
    refused("{\"a\": -012}", "leading zero at byte 7");
    refused("{\"a\": 35.}", "a number without digits after its '.' at byte 8");
    refused("[1, 2.e5]", "after its '.' at byte 5");
    refused("{\"a\": 1e}", "a number without digits in its exponent at byte 7");
    refused("[1E+]", "exponent at byte 2");
    accepted("[0, -0, 0.5, 10, -1.25e-3, 1E+2, 35, 100.0]");
    accepted("{\"s\": \"035 35.\"}"); /* inside a string it is text */
}

/* RFC 8259 section 8.1: a JSON text does not begin with a byte order mark; cJSON skips it. */
static void test_byte_order_mark_is_refused(void **state) {
    (void)state;
    refused("\xEF\xBB\xBF{\"a\": 1}", "byte order mark at byte 0");
    accepted("{\"a\": \"\xEF\xBB\xBF\"}");
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_raw_control_characters_in_strings_are_refused),
        cmocka_unit_test(test_escaped_nul_is_refused),
        cmocka_unit_test(test_number_grammar),
        cmocka_unit_test(test_byte_order_mark_is_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
