/* fixture: the paper gear and rig (campaigns/gears/paper_mlg.lua, campaigns/rigs/paper_rig.lua)
 * for the tests of core/ and db/, which link neither lua/ nor its Lua interpreter. The build
 * reads both files once with lua/'s gear and rig readers (tests/fixture_gen.c) and writes
 * what they made into paper_fixture.c; these functions rebuild the structs from it. */
#ifndef DROPTEST_FIXTURE_H
#define DROPTEST_FIXTURE_H

#include <stddef.h>

#include "gear.h"
#include "rig.h"

/* One table of a struct's image: where it lies in the struct and its points. */
struct fixture_table {
    size_t offset, n;
    int extrapolation;
    const double *x, *y;
};

/* A struct as the reader left it, its tables' own fields zeroed, and its tables apart. */
struct fixture_image {
    const unsigned char *bytes;
    size_t size;
    const struct fixture_table *tables;
    int ntables;
};

extern const struct fixture_image fixture_paper_gear_image, fixture_paper_rig_image;

/* The paper gear (the paper rig) as its file's reader makes it; the caller frees it with
 * gear_free (rig_free). Returns 0, or -1 with err (memory short, or a stale image). */
int fixture_paper_gear(struct gear *g, char *err, size_t errlen);
int fixture_paper_rig(struct rig *r, char *err, size_t errlen);

#endif
