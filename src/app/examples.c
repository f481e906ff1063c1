/*
 * examples.c — GET /api/v1/examples: the designs of cases/ and cases/reference/, read once
 * at start. A file is either a design or a verification case holding one under "design".
 */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avanet/jsonv.h"
#include "commands.h"
#include "serve.h"

static int by_name(const void *a, const void *b) {
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The *.json names of dir, sorted; NULL-terminated list the caller frees, NULL if none. */
static char **json_files(const char *dir) {
    DIR *d = opendir(dir);
    char **names = NULL;
    size_t n = 0;
    if (!d) return NULL;
    for (struct dirent *de; (de = readdir(d));) {
        size_t len = strlen(de->d_name);
        if (de->d_name[0] == '.' || len < 6 || strcmp(de->d_name + len - 5, ".json") != 0) continue;
        char **nn = realloc(names, (n + 2) * sizeof *nn);
        if (!nn) break;
        names = nn;
        if (!(names[n] = strdup(de->d_name))) break;
        names[++n] = NULL;
    }
    closedir(d);
    if (names) qsort(names, n, sizeof *names, by_name);
    return names;
}

static void add_file(cJSON *list, const char *dir, const char *sub, const char *file) {
    char path[4096], label[512];
    size_t len = 0;
    av_errors e;
    snprintf(path, sizeof path, "%s/%s%s%s", dir, sub, *sub ? "/" : "", file);
    snprintf(label, sizeof label, "%s%s%.*s", sub, *sub ? "/" : "", (int)(strlen(file) - 5), file);
    char *text = av_read_file(path, &len);
    av_errors_init(&e);
    cJSON *root = text ? av_json_parse(text, len, &e) : NULL;
    cJSON *design = root ? cJSON_GetObjectItemCaseSensitive(root, "design") : NULL;
    if (!cJSON_IsObject(design)) design = root;
    if (!cJSON_IsObject(design)) {
        fprintf(stderr, "avanet serve: example %s skipped: %s\n", path,
                text ? av_errors_first_message(&e) : "unreadable");
        goto cleanup;
    }
    const cJSON *name = cJSON_GetObjectItemCaseSensitive(design, "name");
    const cJSON *desc = cJSON_GetObjectItemCaseSensitive(root, "description");
    const char *d = cJSON_IsString(name)   ? name->valuestring
                    : cJSON_IsString(desc) ? desc->valuestring
                                           : label;
    cJSON *item = cJSON_CreateObject();
    cJSON_AddStringToObject(item, "name", label);
    cJSON_AddStringToObject(item, "description", d);
    cJSON_AddItemToObject(item, "design", cJSON_Duplicate(design, 1));
    cJSON_AddItemToArray(list, item);
cleanup:
    cJSON_Delete(root);
    free(text);
    av_errors_free(&e);
}

char *av_examples_load(const char *dir) {
    static const char *const subs[] = {"", "reference"};
    cJSON *root = cJSON_CreateObject();
    cJSON *list = cJSON_AddArrayToObject(root, "examples");
    for (size_t i = 0; dir && i < sizeof subs / sizeof subs[0]; i++) {
        char sub_dir[4096];
        snprintf(sub_dir, sizeof sub_dir, "%s%s%s", dir, *subs[i] ? "/" : "", subs[i]);
        char **files = json_files(sub_dir);
        for (char **f = files; f && *f; f++) {
            add_file(list, dir, subs[i], *f);
            free(*f);
        }
        free(files);
    }
    char *text = cJSON_PrintUnformatted(root);
    cJSON_Delete(root);
    return text;
}
