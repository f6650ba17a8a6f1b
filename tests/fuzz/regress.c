/* regress: the fuzz targets in the normal test suite. Feeds a target every regular file of the
 * folders given (its seeds and its regression files, tests/fuzz/regress/), one at a time, as
 * libFuzzer would; an input that crashes or breaks an oracle fails the test. */
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz.h"

static int cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Runs the target on the file at path; returns 0, or -1 when it cannot be read. */
static int feed(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    size_t cap = 4096, n = 0;
    uint8_t *buf = malloc(cap);
    for (size_t got; buf && (got = fread(buf + n, 1, cap - n, f)) > 0;) {
        n += got;
        if (n == cap) {
            uint8_t *grown = realloc(buf, cap *= 2);
            if (!grown) free(buf);
            buf = grown;
        }
    }
    fclose(f);
    if (!buf) return -1;
    /* libFuzzer hands a target a buffer of exactly the input's size: so does this */
    uint8_t *exact = malloc(n ? n : 1);
    if (!exact) {
        free(buf);
        return -1;
    }
    memcpy(exact, buf, n);
    free(buf);
    LLVMFuzzerTestOneInput(exact, n);
    free(exact);
    return 0;
}

int main(int argc, char **argv)
{
    int inputs = 0;
    for (int a = 1; a < argc; a++) {
        DIR *d = opendir(argv[a]);
        if (!d) continue; /* a target without regression files yet */
        char **names = NULL;
        size_t n = 0;
        for (struct dirent *e; (e = readdir(d));) {
            if (e->d_name[0] == '.' || strcmp(e->d_name, "README.md") == 0) continue;
            char **grown = realloc(names, (n + 1) * sizeof *names);
            if (!grown) return 2;
            names = grown;
            names[n++] = strdup(e->d_name);
        }
        closedir(d);
        qsort(names, n, sizeof *names, cmp);
        for (size_t i = 0; i < n; i++) {
            char path[4096];
            snprintf(path, sizeof path, "%s/%s", argv[a], names[i]);
            struct stat st;
            if (stat(path, &st) != 0 || !S_ISREG(st.st_mode)) { /* a folder of notes, say */
                free(names[i]);
                continue;
            }
            if (feed(path)) {
                fprintf(stderr, "regress: %s: cannot read\n", path);
                return 2;
            }
            inputs++;
            free(names[i]);
        }
        free(names);
    }
    printf("%d inputs, none crashed\n", inputs);
    return inputs ? 0 : 1;
}
