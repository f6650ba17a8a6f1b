#include "fieldtab.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"

const struct fieldtab *fieldtab_find(const struct fieldtab *tab, const char *path)
{
    for (const struct fieldtab *f = tab; f->path; f++)
        if (strcmp(f->path, path) == 0) return f;
    return NULL;
}

const char *fieldtab_key(const struct fieldtab *f)
{
    const char *dot = strrchr(f->path, '.');
    return dot ? dot + 1 : f->path;
}

const struct fieldtab *fieldtab_parent(const struct fieldtab *tab, const struct fieldtab *f)
{
    size_t len = (size_t)(fieldtab_key(f) - f->path);
    if (len == 0) return NULL;
    for (const struct fieldtab *g = tab; g->path; g++)
        if (g->kind == FIELDTAB_GROUP && strlen(g->path) == len - 1 &&
            strncmp(g->path, f->path, len - 1) == 0)
            return g;
    return NULL;
}

static const void *at(const void *obj, size_t offset)
{
    return (const char *)obj + offset;
}

int fieldtab_applies(const struct fieldtab *tab, const struct fieldtab *f, const void *obj)
{
    for (; f; f = fieldtab_parent(tab, f)) {
        if (f->applies && !f->applies(obj)) return 0;
        if (f->kind == FIELDTAB_GROUP && (f->flags & FIELDTAB_MARKS) &&
            *(const int *)at(obj, f->mark) != f->mark_value)
            return 0;
    }
    return 1;
}

double fieldtab_number(const struct fieldtab *f, const void *obj)
{
    if (f->kind == FIELDTAB_COUNT) return *(const int *)at(obj, f->offset);
    return *(const double *)at(obj, f->offset);
}

double fieldtab_hi(const struct fieldtab *tab, const struct fieldtab *f, const void *obj)
{
    const struct fieldtab *h = f->hi_field ? fieldtab_find(tab, f->hi_field) : NULL;
    return h ? fieldtab_number(h, obj) : f->hi;
}

int fieldtab_check_bounds(const struct fieldtab *tab, const struct fieldtab *f, const void *obj,
                          char *err, size_t errlen)
{
    double v = fieldtab_number(f, obj), hi = fieldtab_hi(tab, f, obj);
    int open = (f->flags & FIELDTAB_OPEN) != 0;
    if (f->kind == FIELDTAB_COUNT) {
        int ok = (open ? v > f->lo : v >= f->lo) && v <= hi;
        if (!ok) snprintf(err, errlen, "%s = %d: %s", f->path, (int)v, f->expect);
        return ok ? 0 : -1;
    }
    /* a pure number's unit, "1", is not written after its value */
    const char *unit = strcmp(f->unit, "1") == 0 ? "" : f->unit;
    if (check_range(f->path, v, unit, f->lo, open, hi, f->expect, err, errlen) == 0) return 0;
    /* the words of the table's expect, and the range the check holds it to, from the same
     * bounds (the words alone may give one end only) */
    char range[96];
    size_t at = strlen(err);
    if (*fieldtab_range_text(tab, f, range, sizeof range) && at < errlen)
        snprintf(err + at, errlen - at, " (the range is %s%s%s)", range, *unit ? " " : "", unit);
    return -1;
}

static int check_field(const struct fieldtab *tab, const struct fieldtab *f, const void *obj,
                       char *err, size_t errlen)
{
    int bounded = !(f->flags & (FIELDTAB_UNBOUNDED | FIELDTAB_BOUNDS_BY_CHECK));
    switch (f->kind) {
    case FIELDTAB_NUMBER:
        if ((f->flags & FIELDTAB_ZERO_UNSET) && fieldtab_number(f, obj) == 0.0) return 0;
        /* fall through */
    case FIELDTAB_COUNT:
        if (bounded && fieldtab_check_bounds(tab, f, obj, err, errlen)) return -1;
        break;
    case FIELDTAB_NUMBER_OR_POINTS: /* check is the metering pin's, the bounds the number's */
        if (((const struct table *)at(obj, f->points))->n)
            return f->check ? f->check(f, obj, err, errlen) : 0;
        return bounded ? fieldtab_check_bounds(tab, f, obj, err, errlen) : 0;
    default: break;
    }
    return f->check ? f->check(f, obj, err, errlen) : 0;
}

int fieldtab_check(const struct fieldtab *tab, const void *obj, char *err, size_t errlen)
{
    for (const struct fieldtab *f = tab; f->path; f++)
        if (fieldtab_applies(tab, f, obj) && check_field(tab, f, obj, err, errlen)) return -1;
    return 0;
}

/* "path[k]": the value (y) of point k, from 1, of a curve or a metering pin of obj, or NULL
 * when path is no such field, does not apply, or has fewer points. */
static double *point_parameter(const struct fieldtab *tab, const char *path, void *obj)
{
    const char *open = strchr(path, '[');
    char name[128], *end;
    size_t len = (size_t)(open - path);
    if (len >= sizeof name) return NULL;
    memcpy(name, path, len);
    name[len] = '\0';
    /* k written one way only, digits without a sign, blank or leading zero: "[02]" or "[ +2]"
     * would free point 2 a second time under a name the duplicate check does not know */
    if (!(open[1] >= '1' && open[1] <= '9')) return NULL;
    long k = strtol(open + 1, &end, 10);
    if (end == open + 1 || strcmp(end, "]") != 0 || k < 1) return NULL;
    const struct fieldtab *f = fieldtab_find(tab, name);
    if (!f || !fieldtab_applies(tab, f, obj)) return NULL;
    size_t at_table = f->kind == FIELDTAB_POINTS             ? f->offset
                      : f->kind == FIELDTAB_NUMBER_OR_POINTS ? f->points
                                                             : (size_t)-1;
    if (at_table == (size_t)-1) return NULL;
    struct table *t = (struct table *)((char *)obj + at_table);
    return (size_t)k <= t->n ? &t->y[k - 1] : NULL;
}

const char *fieldtab_parameter_unit(const struct fieldtab *tab, const char *path)
{
    const char *open = strchr(path, '[');
    if (!open) {
        const struct fieldtab *f = fieldtab_find(tab, path);
        return f ? f->unit : NULL;
    }
    char name[128];
    size_t len = (size_t)(open - path);
    if (len >= sizeof name) return NULL;
    memcpy(name, path, len);
    name[len] = '\0';
    const struct fieldtab *f = fieldtab_find(tab, name);
    if (!f || !f->unit) return NULL;
    if (f->kind == FIELDTAB_NUMBER_OR_POINTS) return f->unit; /* a pin's area */
    if (f->kind != FIELDTAB_POINTS) return NULL;
    const char *y = strrchr(f->unit, ' '); /* "m, N": a point's value is its second column */
    return y ? y + 1 : f->unit;
}

double *fieldtab_parameter(const struct fieldtab *tab, const char *path, void *obj)
{
    if (strchr(path, '[')) return point_parameter(tab, path, obj);
    const struct fieldtab *f = fieldtab_find(tab, path);
    if (!f || !(f->flags & FIELDTAB_FREE) || !fieldtab_applies(tab, f, obj)) return NULL;
    if (f->kind == FIELDTAB_NUMBER_OR_POINTS && ((const struct table *)at(obj, f->points))->n)
        return NULL; /* a metering pin: no one number */
    if (f->kind != FIELDTAB_NUMBER && f->kind != FIELDTAB_NUMBER_OR_POINTS) return NULL;
    return (double *)((char *)obj + f->offset);
}

/* %g without the exponent's plus sign and leading zeros: 1e8, 1e-3. */
static void number_text(char *buf, size_t n, double v)
{
    char raw[32], *e;
    snprintf(raw, sizeof raw, "%g", v);
    e = strchr(raw, 'e');
    if (!e) {
        snprintf(buf, n, "%s", raw);
        return;
    }
    const char *digits = e + 1;
    int minus = *digits == '-';
    if (*digits == '+' || *digits == '-') digits++;
    while (*digits == '0' && digits[1])
        digits++;
    *e = '\0';
    snprintf(buf, n, "%se%s%s", raw, minus ? "-" : "", digits);
}

char *fieldtab_range_text(const struct fieldtab *tab, const struct fieldtab *f, char *buf, size_t n)
{
    (void)tab;
    int numeric = f->kind == FIELDTAB_NUMBER || f->kind == FIELDTAB_COUNT ||
                  f->kind == FIELDTAB_NUMBER_OR_POINTS;
    if (f->range) {
        snprintf(buf, n, "%s", f->range);
    } else if (!numeric || (f->flags & FIELDTAB_UNBOUNDED)) {
        snprintf(buf, n, "%s", "");
    } else {
        char lo[32], hi[64];
        number_text(lo, sizeof lo, f->lo);
        if (f->hi_field)
            snprintf(hi, sizeof hi, "%s", f->hi_field);
        else
            number_text(hi, sizeof hi, f->hi);
        snprintf(buf, n, "%s%s, %s]", f->flags & FIELDTAB_OPEN ? "(" : "[", lo, hi);
    }
    return buf;
}
