/* The field tables (core/fieldtab.h): the docs' field tables list every field with the table's
 * unit and range, and no other; the parameters by path follow the table. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "gear.h"
#include "gearfile.h"
#include "rig.h"
#include "rigfile.h"
#include "store.h"

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *text = malloc((size_t)n + 1);
    assert_non_null(text);
    assert_int_equal(fread(text, 1, (size_t)n, f), (size_t)n);
    text[n] = '\0';
    fclose(f);
    return text;
}

/* Whether the docs list f: every field of the file, and the groups whose presence means
 * something (a marking group: strut.oil, strut.oil.rebound). */
static int documented(const struct fieldtab *f)
{
    if (f->kind == FIELDTAB_SCALE) return 0;
    return f->kind != FIELDTAB_GROUP || (f->flags & FIELDTAB_MARKS);
}

/* Cell i (0: the field) of a table row "| `path` | unit | range | ...", trimmed, into out. */
static int cell(const char *row, int i, char *out, size_t n)
{
    const char *p = row;
    for (int k = 0; k <= i; k++) {
        p = strchr(p, '|');
        if (!p) return -1;
        p++;
    }
    const char *end = strchr(p, '|');
    if (!end) return -1;
    while (p < end && (*p == ' ' || *p == '`'))
        p++;
    while (end > p && (end[-1] == ' ' || end[-1] == '`'))
        end--;
    snprintf(out, n, "%.*s", (int)(end - p), p);
    return 0;
}

/* 0 when the "## Fields" table of doc lists exactly tab's documented fields, each with the
 * table's unit and range; else -1 with the first difference in why. */
static int doc_agrees(const struct fieldtab *tab, const char *doc, char *why, size_t n)
{
    const char *start = strstr(doc, "\n## Fields\n");
    if (!start) return snprintf(why, n, "no '## Fields' section"), -1;
    const char *end = strstr(start + 1, "\n## ");
    if (!end) end = start + strlen(start);
    int seen[256] = {0};
    for (const char *line = start; line && line < end; line = strchr(line + 1, '\n')) {
        if (strncmp(line, "\n| `", 4) != 0) continue;
        char row[2048], path[128], unit[64], range[128], text[128];
        const char *eol = strchr(line + 1, '\n');
        snprintf(row, sizeof row, "%.*s", (int)((eol ? eol : end) - line - 1), line + 1);
        if (cell(row, 0, path, sizeof path) || cell(row, 1, unit, sizeof unit) ||
            cell(row, 2, range, sizeof range))
            return snprintf(why, n, "a row with too few columns: %.200s", row), -1;
        const struct fieldtab *f = fieldtab_find(tab, path);
        if (!f || !documented(f)) return snprintf(why, n, "'%s' is not in the table", path), -1;
        seen[f - tab] = 1;
        const char *want = f->unit ? f->unit : "";
        if (strcmp(unit, want) != 0)
            return snprintf(why, n, "%s: the doc's unit '%s', the table's '%s'", path, unit, want),
                   -1;
        fieldtab_range_text(tab, f, text, sizeof text);
        if (strcmp(range, text) != 0)
            return snprintf(why, n, "%s: the doc's range '%s', the table's '%s'", path, range,
                            text),
                   -1;
    }
    for (const struct fieldtab *f = tab; f->path; f++)
        if (documented(f) && !seen[f - tab])
            return snprintf(why, n, "'%s' is missing from the doc", f->path), -1;
    return 0;
}

static void expect_agreement(const struct fieldtab *tab, const char *name)
{
    char path[512], why[512] = "";
    snprintf(path, sizeof path, "%s/docs/%s", DROPTEST_SOURCE_DIR, name);
    char *doc = slurp(path);
    int rc = doc_agrees(tab, doc, why, sizeof why);
    if (rc) print_error("docs/%s: %s\n", name, why);
    assert_int_equal(rc, 0);
    free(doc);
}

static void the_gear_doc_lists_every_field_of_the_table_and_no_other(void **state)
{
    (void)state;
    expect_agreement(gear_fields, "gear-file.md");
}

static void the_rig_doc_lists_every_field_of_the_table_and_no_other(void **state)
{
    (void)state;
    expect_agreement(rig_fields, "rig-file.md");
}

/* The check itself can fail: a row taken out, a unit or a range changed, a row too many. */
static void a_doc_that_misses_a_field_or_differs_is_caught(void **state)
{
    (void)state;
    char path[512], why[512];
    snprintf(path, sizeof path, "%s/docs/gear-file.md", DROPTEST_SOURCE_DIR);
    char *doc = slurp(path);
    char *row = strstr(doc, "\n| `strut.friction.velocity`");
    assert_non_null(row);
    char *copy = strdup(doc);
    char *next = strchr(row + 1, '\n');
    memmove(copy + (row - doc), copy + (next - doc), strlen(next) + 1); /* the row taken out */
    assert_int_equal(doc_agrees(gear_fields, copy, why, sizeof why), -1);
    assert_non_null(strstr(why, "'strut.friction.velocity' is missing"));

    strcpy(copy, doc); /* the unit changed */
    char *unit = strstr(copy, "`strut.friction.velocity` | m/s |") + 28;
    memcpy(unit, "m/h", 3);
    assert_int_equal(doc_agrees(gear_fields, copy, why, sizeof why), -1);
    assert_non_null(strstr(why, "unit 'm/h'"));

    strcpy(copy, doc); /* the range changed */
    char *range = strstr(copy, "`tire.radius` | m | (0, 5]");
    assert_non_null(range);
    range[strlen("`tire.radius` | m | (0, ")] = '6';
    assert_int_equal(doc_agrees(gear_fields, copy, why, sizeof why), -1);
    assert_non_null(strstr(why, "tire.radius: the doc's range '(0, 6]'"));

    strcpy(copy, doc); /* a field the table does not have */
    char *name = strstr(copy, "`tire.radius`");
    memcpy(name, "`tire.radios`", 13);
    assert_int_equal(doc_agrees(gear_fields, copy, why, sizeof why), -1);
    assert_non_null(strstr(why, "'tire.radios' is not in the table"));
    free(copy);
    free(doc);
}

/* docs/calibration.md names every parameter a calibration may free: the gear's by their path,
 * the rig's as rig. and theirs. */
static void the_calibration_doc_names_every_free_parameter(void **state)
{
    (void)state;
    char path[512], name[160];
    snprintf(path, sizeof path, "%s/docs/calibration.md", DROPTEST_SOURCE_DIR);
    char *doc = slurp(path);
    const struct fieldtab *tabs[] = {gear_fields, rig_fields};
    for (int t = 0; t < 2; t++) {
        for (const struct fieldtab *f = tabs[t]; f->path; f++) {
            if (!(f->flags & FIELDTAB_FREE)) continue;
            snprintf(name, sizeof name, "`%s%s`", t ? "rig." : "", f->path);
            if (!strstr(doc, name)) print_error("docs/calibration.md does not name %s\n", name);
            assert_non_null(strstr(doc, name));
        }
    }
    free(doc);
}

/* The free paths are the table's FREE entries, and each applies only where the gear has it. */
static void the_free_parameters_are_the_tables_and_apply_where_the_gear_has_them(void **state)
{
    (void)state;
    struct gear g;
    char err[512], path[512];
    snprintf(path, sizeof path, "%s/campaigns/gears/paper_mlg.lua", DROPTEST_SOURCE_DIR);
    assert_int_equal(gearfile_load(path, &g, err, sizeof err), 0);
    int free_fields = 0;
    for (const struct fieldtab *f = gear_fields; f->path; f++) {
        double v;
        int rc = gear_get_parameter(&g, f->path, &v);
        if (!(f->flags & FIELDTAB_FREE)) {
            assert_int_equal(rc, -1);
            continue;
        }
        free_fields++;
        int has = fieldtab_applies(gear_fields, f, &g);
        assert_int_equal(rc, has ? 0 : -1);
        if (has && f->kind == FIELDTAB_NUMBER) {
            assert_int_equal(gear_set_parameter(&g, &g, f->path, v * 1.5), 0);
            assert_true(*(double *)((char *)&g + f->offset) == v * 1.5);
        }
    }
    assert_int_equal(free_fields, 15);
    g.strut.oil.has_rebound = 0; /* no rebound chamber: its fields are not this gear's */
    double v;
    assert_int_equal(gear_get_parameter(&g, "strut.oil.rebound.cd", &v), -1);
    assert_int_equal(gear_get_parameter(&g, "strut.oil.main.cd", &v), 0);
    assert_int_equal(gear_get_parameter(&g, "strut.stroke", &v), -1); /* not free */
    gear_free(&g);
}

/* The canonical form of a gear or a rig is what the store hashes into content_hash, and users'
 * stores hold those hashes: a change of the table (a new optional field that writes itself into
 * every gear's form, a renamed key, another order) must not move them. Pinned: the shipped gear
 * and rig, and a gear with every optional part (an air curve, a metering pin, a rebound chamber
 * with its compression orifice, seal and bending friction, a fore-aft compliance, two tires),
 * each hash as droptest stored it before the field tables (b4166fe). */
static const char variant[] =
    "return {\n"
    "  name = 'hash variant', sprung_mass = 9000, unsprung_mass = 400,\n"
    "  strut = {\n"
    "    stroke = 0.45, operating_stroke = 0.43, limit_stiffness = 1e8,\n"
    "    air = { curve = { {0, 1.5e4}, {0.2, 4e4}, {0.45, 2.5e5} } },\n"
    "    oil = { density = 860,\n"
    "            main = { area = 0.012, cd = 0.7,\n"
    "                     orifice = { {0, 2e-4}, {0.2, 1.2e-4}, {0.45, 0.8e-4} } },\n"
    "            rebound = { area = 0.004, cd = 0.6, orifice = 2e-5,\n"
    "                        orifice_compression = 1e-4 } },\n"
    "    friction = { seal = 0.02, bending = 0.1, velocity = 0.002 },\n"
    "    fore_aft = { stiffness = 5e6, damping = 2e3 },\n"
    "  },\n"
    "  tire = { count = 2, radius = 0.5, damping = 0.03,\n"
    "           curve = { {0, 0}, {0.05, 1e5}, {0.12, 3.5e5} } },\n"
    "}\n";

/* and one that gives no optional field at all: each must stay out of its form */
static const char minimal[] =
    "return {\n"
    "  name = 'hash minimal', sprung_mass = 5000, unsprung_mass = 300,\n"
    "  strut = { stroke = 0.3,\n"
    "            air = { area = 0.01, volume = 0.004, pressure = 1.5e6, polytropic = 1.2 },\n"
    "            oil = { density = 850, main = { area = 0.008, cd = 0.8, orifice = 5e-5 } } },\n"
    "  tire = { radius = 0.4, curve = { {0, 0}, {0.1, 2e5} } },\n"
    "}\n";

static void expect_file_hash(const char *name, const char *text, const char *want);

static void expect_hash(char *json, const char *want)
{
    assert_non_null(json);
    char hex[65];
    store_sha256(json, strlen(json), hex);
    if (strcmp(hex, want) != 0)
        fail_msg("content hash %s, stored ones are %s; canonical form now: %s", hex, want, json);
    free(json);
}

static void the_stored_content_hashes_do_not_move(void **state)
{
    (void)state;
    struct gear g;
    struct rig r;
    char err[2048];
    if (gearfile_load(DROPTEST_SOURCE_DIR "/campaigns/gears/paper_mlg.lua", &g, err, sizeof err))
        fail_msg("%s", err);
    expect_hash(store_gear_json(&g),
                "2bda392637d8c84320f13523072364ff20b7c478740389c1d3f0a05954f34680");
    gear_free(&g);
    if (rigfile_load(DROPTEST_SOURCE_DIR "/campaigns/rigs/paper_rig.lua", &r, err, sizeof err))
        fail_msg("%s", err);
    expect_hash(store_rig_json(&r),
                "bda18c0f362c0154b05bcbb126183e67386b66e7437b798cdd2137674a6ff827");
    rig_free(&r);
    expect_file_hash("hash_variant.lua", variant,
                     "01a0bedda10cc0a14a7e7ef70054ba379244fb1730faacaa1853116620080b8b");
    expect_file_hash("hash_minimal.lua", minimal,
                     "d7eab3c67e9ba860dc25d218da265470f7ea8253696eff29785a137c2aee1926");
}

static void expect_file_hash(const char *name, const char *text, const char *want)
{
    char path[1024], err[2048];
    snprintf(path, sizeof path, "%s/%s", DROPTEST_BINARY_DIR, name);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    struct gear g;
    if (gearfile_load(path, &g, err, sizeof err)) fail_msg("%s", err);
    expect_hash(store_gear_json(&g), want);
    gear_free(&g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(the_gear_doc_lists_every_field_of_the_table_and_no_other),
        cmocka_unit_test(the_stored_content_hashes_do_not_move),
        cmocka_unit_test(the_rig_doc_lists_every_field_of_the_table_and_no_other),
        cmocka_unit_test(a_doc_that_misses_a_field_or_differs_is_caught),
        cmocka_unit_test(the_calibration_doc_names_every_free_parameter),
        cmocka_unit_test(the_free_parameters_are_the_tables_and_apply_where_the_gear_has_them),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
