/*
 * cost_terms.c — the counts behind a design's cost estimate (av_design_cost_terms,
 * include/avanet/design.h), one JSON object per design, for bench/cost.py to fit the
 * seconds per unit of each term against measured runs.
 * Usage: cost_terms DESIGN.json ...; exit 2 if a design cannot be read or is invalid.
 */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>

#include "avanet/design.h"
#include "avanet/jsonv.h"

static char *slurp(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *text = NULL;
    if (fseek(f, 0, SEEK_END) == 0) {
        long n = ftell(f);
        if (n >= 0 && fseek(f, 0, SEEK_SET) == 0 && (text = malloc((size_t)n + 1))) {
            *len = fread(text, 1, (size_t)n, f);
            text[*len] = '\0';
        }
    }
    fclose(f);
    return text;
}

int main(int argc, char **argv) {
    int code = 0;
    for (int a = 1; a < argc; a++) {
        size_t len = 0;
        char *text = slurp(argv[a], &len);
        av_errors e;
        av_errors_init(&e);
        av_scene s;
        cJSON *root = text ? av_json_parse(text, len, &e) : NULL;
        if (root && av_design_from_json(root, &s, &e) == AV_OK) {
            double t[AV_COST_TERMS];
            av_design_cost_terms(&s, t);
            printf("{\"design\": \"%s\", \"estimate_s\": %.9g, \"terms\": [", argv[a],
                   av_design_cost_s(&s));
            for (int i = 0; i < AV_COST_TERMS; i++)
                printf("%s%.9g", i ? ", " : "", t[i]);
            printf("]}\n");
            av_scene_release(&s);
        } else {
            fprintf(stderr, "cost_terms: %s: %s\n", argv[a],
                    text ? av_errors_first_message(&e) : "cannot read");
            code = 2;
        }
        cJSON_Delete(root);
        av_errors_free(&e);
        free(text);
    }
    return code;
}
