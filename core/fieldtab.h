/* fieldtab: the fields of a parameter set (a gear's, a rig's) as one table, each entry its path
 * as the file spells it, where it lives in the struct, its unit, its bounds, whether it is
 * required (or its default) and whether a calibration may free it.
 *
 * The table drives the file readers (lua/fields.c), the checks (gear_check, rig_check), the
 * parameters by path (gear_get_parameter, rig_set_parameter, ...), the canonical JSON the
 * store hashes (db/store.c) and the test that the docs' field tables list every field. A
 * group's children follow it and their paths start with its path; the order is the canonical
 * JSON's (so the stored content hashes stay as they are) and the order of the checks. */
#ifndef DROPTEST_FIELDTAB_H
#define DROPTEST_FIELDTAB_H

#include <stddef.h>

#include "table.h"

enum fieldtab_kind {
    FIELDTAB_GROUP,  /* a sub-table of the file */
    FIELDTAB_NUMBER, /* a double */
    FIELDTAB_COUNT,  /* an int, a whole number in the file */
    FIELDTAB_POINTS, /* a struct table of {x, y} points */
    /* a double (a constant orifice area) or, when the file gives a table, a struct table at
     * points (a metering pin): the number applies when the table is empty */
    FIELDTAB_NUMBER_OR_POINTS,
    FIELDTAB_CHOICE, /* an int (an enum): the index of the file's string in choices */
    FIELDTAB_NAME,   /* a char array of size bytes; the file's name when absent */
    FIELDTAB_TEXT,   /* free text the file may carry, not kept */
    FIELDTAB_SCALE,  /* not a file field: a factor on the curve at offset (1 as given) */
};

enum {
    FIELDTAB_REQUIRED = 1 << 0, /* the file must give it (else dflt) */
    FIELDTAB_OPEN = 1 << 1,     /* the lower bound is open: (lo, hi] rather than [lo, hi] */
    FIELDTAB_FREE = 1 << 2,     /* a calibration or a design may free it */
    /* 0 means "not given": not checked then, and out of the canonical form while exactly 0 (a
     * group: while its first field is). A new optional field must be this (or otherwise leave
     * the canonical form of a file that does not give it as it was): the stored gears' and
     * rigs' content hashes must not change (tests/test_fieldtab.c pins the shipped ones). */
    FIELDTAB_ZERO_UNSET = 1 << 3,
    /* its presence in the file sets the int at mark to mark_value (read before its siblings);
     * a marking group applies only while that int holds mark_value */
    FIELDTAB_MARKS = 1 << 4,
    /* the bounds are applied by check (through fieldtab_check_bounds) when it sees fit */
    FIELDTAB_BOUNDS_BY_CHECK = 1 << 5,
    FIELDTAB_UNBOUNDED = 1 << 6, /* no bounds of its own (a shape, a choice, or check decides) */
};

struct fieldtab {
    const char *path; /* as in the file: "strut.air.pressure" */
    enum fieldtab_kind kind;
    size_t offset; /* offsetof the value in the struct */
    const char *unit;
    unsigned flags;
    double lo, hi;        /* the bounds */
    const char *hi_field; /* when set, hi is this number field's value: "strut.stroke" */
    double dflt;          /* when not FIELDTAB_REQUIRED */
    const char *expect;   /* what a value out of range is told: "expected ..." */
    const char *range;    /* the range in words, for the docs, when the bounds do not say it */
    /* whether the field is part of this set at all (NULL: always; a group's children share its
     * answer): an air curve or the polytropic air */
    int (*applies)(const void *obj);
    /* a check in code at the field's place (a cross-field or a curve's shape), after the
     * bounds; 0 or -1 with the message in err */
    int (*check)(const struct fieldtab *f, const void *obj, char *err, size_t errlen);
    size_t mark;               /* FIELDTAB_MARKS: offsetof an int */
    int mark_value;            /* ... and the value it takes */
    size_t points;             /* FIELDTAB_NUMBER_OR_POINTS: offsetof the struct table */
    const char *xname, *yname; /* a curve's columns, for messages */
    enum table_extrapolation extrapolation; /* a curve's, beyond its points */
    const char *also;                       /* NUMBER_OR_POINTS: "or a metering-pin table" */
    const char *const *choices;             /* FIELDTAB_CHOICE: the names, NULL-terminated */
    size_t size;                            /* FIELDTAB_NAME: the array's size */
};

/* The table's entries end with one whose path is NULL. */

/* The entry of path in tab, or NULL. */
const struct fieldtab *fieldtab_find(const struct fieldtab *tab, const char *path);

/* The entry of the group that holds f (NULL at the top level), and f's key within it. */
const struct fieldtab *fieldtab_parent(const struct fieldtab *tab, const struct fieldtab *f);
const char *fieldtab_key(const struct fieldtab *f);

/* Whether f is part of obj: its own applies and its groups' (and their marks) say yes. */
int fieldtab_applies(const struct fieldtab *tab, const struct fieldtab *f, const void *obj);

/* The value of number field f in obj (a count as a double). */
double fieldtab_number(const struct fieldtab *f, const void *obj);

/* The upper bound of f for obj (hi, or the value of hi_field). */
double fieldtab_hi(const struct fieldtab *tab, const struct fieldtab *f, const void *obj);

/* f's bounds on its value in obj. Returns 0, or -1 with "path = value unit: expect" in err. */
int fieldtab_check_bounds(const struct fieldtab *tab, const struct fieldtab *f, const void *obj,
                          char *err, size_t errlen);

/* Every field's bounds and checks in table order. Returns 0, or -1 with the first refusal's
 * message in err. */
int fieldtab_check(const struct fieldtab *tab, const void *obj, char *err, size_t errlen);

/* The number a calibration may free at path in obj, or NULL when path is no such field or does
 * not apply to obj (FIELDTAB_SCALE fields have no number: the caller handles them). "path[k]"
 * is the value of point k (from 1) of a curve or a metering pin: "tire.curve[3]" the force of
 * the tire curve's third point, "strut.oil.main.orifice[2]" the pin's second area. */
double *fieldtab_parameter(const struct fieldtab *tab, const char *path, void *obj);

/* The SI unit of calibration parameter path (as fieldtab_parameter reads it): a field's own,
 * or for "path[k]" that of the curve's value column (a metering pin's area); NULL when path is
 * no field of tab. */
const char *fieldtab_parameter_unit(const struct fieldtab *tab, const char *path);

/* f's range as the docs write it ("(0, 5]", "[0, strut.stroke]", its range text, or ""), into
 * buf of n bytes. Returns buf. */
char *fieldtab_range_text(const struct fieldtab *tab, const struct fieldtab *f, char *buf,
                          size_t n);

#endif
