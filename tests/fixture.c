/* fixture: the paper gear and rig rebuilt from the images the build wrote (fixture.h). */
#include "fixture.h"

#include <stdio.h>
#include <string.h>

#include "table.h"

static int from_image(void *out, size_t size, const struct fixture_image *im, char *err,
                      size_t errlen)
{
    memset(out, 0, size);
    if (im->size != size) {
        snprintf(err, errlen, "fixture: an image of %zu bytes for a struct of %zu: rebuild",
                 im->size, size);
        return -1;
    }
    memcpy(out, im->bytes, size);
    for (int k = 0; k < im->ntables; k++) {
        const struct fixture_table *f = &im->tables[k];
        struct table *t = (struct table *)((char *)out + f->offset);
        memset(t, 0, sizeof *t);
        t->extrapolation = (enum table_extrapolation)f->extrapolation;
        if (f->n && table_init(t, f->n, f->x, f->y, t->extrapolation, err, errlen)) return -1;
    }
    return 0;
}

int fixture_paper_gear(struct gear *g, char *err, size_t errlen)
{
    return from_image(g, sizeof *g, &fixture_paper_gear_image, err, errlen);
}

int fixture_paper_rig(struct rig *r, char *err, size_t errlen)
{
    return from_image(r, sizeof *r, &fixture_paper_rig_image, err, errlen);
}
