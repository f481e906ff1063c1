/*
 * openapi.c — the OpenAPI document docs/openapi.json, built into the binary so the daemon
 * serves exactly the document of the source it was built from (mk/service.mk makes this
 * object depend on the file).
 */
#include "serve.h"

__asm__(".section .rodata\n"
        ".balign 16\n"
        "av_openapi_json_blob:\n"
        ".incbin \"docs/openapi.json\"\n"
        ".byte 0\n"
        ".previous\n");

extern const char av_openapi_json_blob[] __asm__("av_openapi_json_blob");

const char *av_openapi_text(void) {
    return av_openapi_json_blob;
}
