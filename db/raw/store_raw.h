/* store_raw: the results store's SQLite connection, for the `sql` verb (lua/verb_sql.c) and
 * db/'s own reports and plots; every other caller asks the store by a named function
 * (store.h). This header lives apart, in db/raw/, and only droptest_store, verb_sql.c and the
 * store's own tests have it on their include path: SQL written elsewhere does not compile. */
#ifndef DROPTEST_STORE_RAW_H
#define DROPTEST_STORE_RAW_H

#include <sqlite3.h>

#include "store.h"

/* The connection, for the read queries of the sql verb, the reports and the plots; owned by
 * the store. */
sqlite3 *store_db(struct store *s);

/* Prepares the next statement of sql for the `sql` verb: *st NULL at the end of the text
 * (only white space or comments left). Returns 0, or -1 with the reason in err (an SQL
 * error, or a statement that would write). *tail is where the next statement starts.
 * From the first call on, the connection's authorizer lets through only reads: SELECT, reading
 * tables and views, functions but load_extension and its kind, the pragmas that only read;
 * a table-valued pragma (pragma_journal_mode) that does not only read is refused here too. */
int store_query_prepare(struct store *s, const char *sql, sqlite3_stmt **st, const char **tail,
                        char *err, size_t errlen);

/* What the query authorizer last refused ("PRAGMA journal_mode"), or "" : for a refusal that
 * comes when a statement steps (SQLITE_AUTH) rather than at store_query_prepare. */
const char *store_query_refused(const struct store *s);

/* sql with its lists of the built-in metrics written out, malloc'd (NULL: out of memory):
 * "@@" their columns of run_metric (schema 14) in metric_info's order, "@X.@" the same each
 * after "X.", "@?@" the parameters ?2 to ?(METRIC_COUNT + 1). A statement so names the columns
 * metric_info names: SQLite refuses to prepare it where the table lacks one. */
char *store_metric_sql(const char *sql);

#endif
