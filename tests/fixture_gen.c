/* fixture_gen OUT.c: reads the paper gear and rig with lua/'s gear and rig file readers and
 * writes them into OUT.c as fixture images (fixture.h): each struct's bytes, its tables' own
 * fields zeroed, and each table's points as exact hexadecimal doubles. Run by the build. */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gearfile.h"
#include "rigfile.h"

/* The tables of each struct: the only fields this file names. */
static const size_t gear_tables[] = {offsetof(struct gear, strut.air.curve),
                                     offsetof(struct gear, strut.oil.main.pin),
                                     offsetof(struct gear, tire.curve)};
static const size_t rig_tables[] = {offsetof(struct rig, slip_curve)};

static void points(FILE *f, const double *v, size_t n)
{
    fprintf(f, "(const double[]){");
    for (size_t i = 0; i < n; i++)
        fprintf(f, "%s%a", i ? ", " : "", v[i]);
    fprintf(f, "%s}", n ? "" : "0");
}

static void image(FILE *f, const char *name, const void *s, size_t size, const size_t *tables,
                  int ntables)
{
    unsigned char *bytes = malloc(size);
    if (!bytes) exit(1);
    memcpy(bytes, s, size);
    for (int k = 0; k < ntables; k++)
        memset(bytes + tables[k], 0, sizeof(struct table));
    fprintf(f, "const struct fixture_image %s = {\n    .bytes = (const unsigned char[]){", name);
    for (size_t i = 0; i < size; i++)
        fprintf(f, "%s%s%u", i ? "," : "", i % 24 ? "" : "\n        ", bytes[i]);
    fprintf(f, "},\n    .size = %zu,\n    .tables = (const struct fixture_table[]){\n", size);
    for (int k = 0; k < ntables; k++) {
        const struct table *t = (const struct table *)((const char *)s + tables[k]);
        fprintf(f, "        {%zu, %zu, %d, ", tables[k], t->n, (int)t->extrapolation);
        points(f, t->x, t->n);
        fprintf(f, ", ");
        points(f, t->y, t->n);
        fprintf(f, "},\n");
    }
    fprintf(f, "    },\n    .ntables = %d};\n", ntables);
    free(bytes);
}

int main(int argc, char **argv)
{
    struct gear g;
    struct rig r;
    char err[2048];
    if (argc != 2) {
        fprintf(stderr, "usage: fixture_gen OUT.c\n");
        return 2;
    }
    if (gearfile_load(DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua", &g, err, sizeof err) ||
        rigfile_load(DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig.lua", &r, err, sizeof err)) {
        fprintf(stderr, "fixture_gen: %s\n", err);
        return 1;
    }
    FILE *f = fopen(argv[1], "w");
    if (!f) {
        perror(argv[1]);
        return 1;
    }
    fprintf(f, "/* Written by tests/fixture_gen.c from campaigns/gears/paper_mlg.lua and "
               "campaigns/rigs/paper_rig.lua. */\n#include \"fixture.h\"\n\n");
    image(f, "fixture_paper_gear_image", &g, sizeof g, gear_tables,
          (int)(sizeof gear_tables / sizeof *gear_tables));
    image(f, "fixture_paper_rig_image", &r, sizeof r, rig_tables,
          (int)(sizeof rig_tables / sizeof *rig_tables));
    gear_free(&g);
    rig_free(&r);
    return fclose(f) == 0 ? 0 : 1;
}
