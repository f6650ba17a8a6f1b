/* test_report_plan: every statement the report (db/report.c) and its figures (db/plot.c)
 * prepare finds its rows of the large tables through an index: none reads run, run_metric or
 * user_metric (the metric view's, schema 14), verdict, history, history_channel or comparison
 * whole, so that a report of a 100 000-run
 * campaign in a store of a million runs reads its own rows only. A whole read shows in the
 * statement's bytecode (EXPLAIN) as a Rewind or Last on a cursor opened on that table or one
 * of its indexes: what EXPLAIN QUERY PLAN prints as SCAN. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "plot.h"
#include "report.h"
#include "store_raw.h"

static const char *const large[] = {"run",     "run_metric",      "user_metric", "verdict",
                                    "history", "history_channel", "comparison"};

/* The table a b-tree's root page belongs to (a table's or one of its indexes'), or "". */
static void table_of(sqlite3 *db, int root, char *out, size_t n)
{
    sqlite3_stmt *st;
    out[0] = '\0';
    assert_int_equal(sqlite3_prepare_v2(db,
                                        "SELECT tbl_name FROM sqlite_schema WHERE rootpage = ?1",
                                        -1, &st, NULL),
                     SQLITE_OK);
    sqlite3_bind_int(st, 1, root);
    if (sqlite3_step(st) == SQLITE_ROW)
        snprintf(out, n, "%s", (const char *)sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
}

/* The large table sql reads whole, or NULL. */
static const char *scanned(sqlite3 *db, const char *sql, char *table, size_t n)
{
    char explain[8192];
    snprintf(explain, sizeof explain, "EXPLAIN %s", sql);
    sqlite3_stmt *st;
    if (sqlite3_prepare_v2(db, explain, -1, &st, NULL) != SQLITE_OK)
        fail_msg("%s: %s", sql, sqlite3_errmsg(db));
    int root[256] = {0}; /* a cursor's root page */
    const char *found = NULL;
    while (!found && sqlite3_step(st) == SQLITE_ROW) {
        const char *op = (const char *)sqlite3_column_text(st, 1);
        int p1 = sqlite3_column_int(st, 2), p2 = sqlite3_column_int(st, 3);
        if (p1 < 0 || p1 >= 256) continue;
        if (strcmp(op, "OpenRead") == 0) root[p1] = p2;
        if ((strcmp(op, "Rewind") == 0 || strcmp(op, "Last") == 0) && root[p1] > 0) {
            table_of(db, root[p1], table, n);
            for (size_t i = 0; i < sizeof large / sizeof large[0]; i++)
                if (strcmp(table, large[i]) == 0) found = table;
        }
    }
    sqlite3_finalize(st);
    return found;
}

static struct store *fresh_store(void)
{
    static char path[1024];
    snprintf(path, sizeof path, "%s/report_plan.db", DROPTEST_BINARY_DIR);
    remove(path);
    struct store *s;
    char err[1024];
    if (store_open(&s, path, STORE_READ_WRITE, 2000, err, sizeof err)) fail_msg("%s", err);
    return s;
}

static void every_report_statement_reads_the_large_tables_by_an_index(void **state)
{
    (void)state;
    struct store *s = fresh_store();
    char table[128];
    int n = 0;
    for (const char *sql; (sql = report_statement(n)) != NULL; n++)
        if (scanned(store_db(s), sql, table, sizeof table))
            fail_msg("report statement %d reads %s whole: %s", n, table, sql);
    assert_true(n >= 16);
    store_close(s);
}

static void every_figure_statement_reads_the_large_tables_by_an_index(void **state)
{
    (void)state;
    struct store *s = fresh_store();
    char table[128], buf[4096];
    int n = 0;
    for (const char *sql; (sql = plot_statement(n, buf, sizeof buf)) != NULL; n++)
        if (scanned(store_db(s), sql, table, sizeof table))
            fail_msg("figure statement %d reads %s whole: %s", n, table, sql);
    assert_true(n >= 7);
    store_close(s);
}

/* The views of Tables 3-4, as a user queries them for one campaign and condition. */
static void the_table34_views_read_one_campaign_by_an_index(void **state)
{
    (void)state;
    struct store *s = fresh_store();
    char table[128];
    static const char *const views[] = {
        "SELECT * FROM table34 WHERE campaign_id = ?1 AND condition_id = ?2",
        "SELECT * FROM table34_error WHERE campaign_id = ?1 AND condition_id = ?2",
        "SELECT * FROM table34 WHERE campaign_id = ?1"};
    for (size_t i = 0; i < sizeof views / sizeof views[0]; i++)
        if (scanned(store_db(s), views[i], table, sizeof table))
            fail_msg("%s reads %s whole", views[i], table);
    /* and the check itself sees a whole read */
    assert_non_null(scanned(store_db(s), "SELECT count(*) FROM run_overview", table, sizeof table));
    store_close(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_report_statement_reads_the_large_tables_by_an_index),
        cmocka_unit_test(every_figure_statement_reads_the_large_tables_by_an_index),
        cmocka_unit_test(the_table34_views_read_one_campaign_by_an_index),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
