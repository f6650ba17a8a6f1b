/* droptest sql: a query over the results store, printed as an aligned table, CSV or JSON.
 * The file is opened read-only: changes are the campaign's business (or the sqlite3 shell's). */
#include <cjson/cJSON.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fields.h"
#include "report.h"
#include "store_raw.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest sql [--db FILE] [--csv | --json] \"SELECT ...\"\n"
    "\n"
    "Runs SQL over the results store (read-only) and prints the result.\n"
    "Tables and views: docs/database.md. Values are SI units. Only reading passes: a\n"
    "statement that would write, ATTACH, VACUUM, transactions and the pragmas that set\n"
    "something are refused before anything runs.\n"
    "\n"
    "  --db FILE    the database (default droptest.db)\n"
    "  --csv        print CSV (RFC 4180) instead of an aligned table\n"
    "  --json       print a JSON array of objects (numbers exactly as stored); with\n"
    "               several statements one array holding each statement's array\n"
    "  -h, --help   this help\n"
    "\n"
    "Exit codes: 0 ok, 2 bad arguments, a database that cannot be opened, an SQL error, a\n"
    "statement refused.\n";

enum format { TABLE, CSV, JSON };

/* The shortest decimal form of a finite v that reads back as the same double: 0.1 stays
 * "0.1", 0.1 + 0.2 is "0.30000000000000004", and 5.0 is "5.0", a real still (an infinity
 * is "inf"). */
static void exact_double(char *buf, size_t n, double v)
{
    for (int digits = 15; digits <= 17; digits++) {
        snprintf(buf, n, "%.*g", digits, v);
        if (strtod(buf, NULL) == v) break;
    }
    if (!strpbrk(buf, ".en")) strncat(buf, ".0", n - strlen(buf) - 1);
}

/* One result cell as text; NULL as "NULL" in a table and empty in CSV. A table rounds reals
 * to ten digits for reading; CSV gives them exactly. */
static char *cell_text(sqlite3_stmt *st, int c, enum format fmt)
{
    char buf[64];
    switch (sqlite3_column_type(st, c)) {
    case SQLITE_NULL: return strdup(fmt == CSV ? "" : "NULL");
    case SQLITE_INTEGER: snprintf(buf, sizeof buf, "%lld", sqlite3_column_int64(st, c)); break;
    case SQLITE_FLOAT:
        if (fmt == TABLE)
            snprintf(buf, sizeof buf, "%.10g", sqlite3_column_double(st, c));
        else
            exact_double(buf, sizeof buf, sqlite3_column_double(st, c));
        break;
    case SQLITE_BLOB:
        snprintf(buf, sizeof buf, "<blob %d bytes>", sqlite3_column_bytes(st, c));
        break;
    default: return strdup((const char *)sqlite3_column_text(st, c));
    }
    return strdup(buf);
}

static void csv_field(const char *s)
{
    if (!strpbrk(s, ",\"\r\n")) {
        fputs(s, stdout);
        return;
    }
    putchar('"');
    for (; *s; s++) {
        if (*s == '"') putchar('"');
        putchar(*s);
    }
    putchar('"');
}

/* A number cell as JSON, printed as it is stored rather than through cJSON's double: an
 * integer exactly (2^53 + 1 too), a real so that it reads back equal, an infinity as null
 * (JSON has none; SQLite stores NaN as NULL already). */
static cJSON *json_number(sqlite3_stmt *st, int c, int type)
{
    char buf[64];
    if (type == SQLITE_INTEGER) {
        snprintf(buf, sizeof buf, "%lld", sqlite3_column_int64(st, c));
        return cJSON_CreateRaw(buf);
    }
    double v = sqlite3_column_double(st, c);
    if (!isfinite(v)) return cJSON_CreateNull();
    exact_double(buf, sizeof buf, v);
    return cJSON_CreateRaw(buf);
}

/* Appends a row of cells for the aligned table: st's column names when header is set. */
static int append_row(char ***cells, size_t *nrows, size_t *cap, sqlite3_stmt *st, int ncol,
                      int header)
{
    if (*nrows == *cap) {
        size_t grown = *cap ? 2 * *cap : 64;
        char **p = realloc(*cells, grown * (size_t)ncol * sizeof *p);
        if (!p) return -1;
        *cells = p;
        *cap = grown;
    }
    char **row = *cells + *nrows * (size_t)ncol;
    for (int c = 0; c < ncol; c++) {
        row[c] = header ? strdup(sqlite3_column_name(st, c)) : cell_text(st, c, TABLE);
        /* for the terminal: a name with an escape sequence must not act on it (CSV and JSON
         * are data, and keep the text as stored) */
        if (row[c]) fields_term(row[c], strlen(row[c]) + 1, row[c], 0);
    }
    (*nrows)++;
    return 0;
}

/* Prints one statement's rows; in JSON adds its array of objects to doc instead, which the
 * caller prints. Returns 0, or -1 with the SQLite error. */
static int print_result(sqlite3_stmt *st, enum format fmt, cJSON *doc)
{
    int ncol = sqlite3_column_count(st), rc;
    size_t nrows = 0, cap = 0;
    char **cells = NULL; /* rows x ncol, header first */
    cJSON *array = fmt == JSON ? cJSON_CreateArray() : NULL;
    if (array) cJSON_AddItemToArray(doc, array); /* a statement without columns: [] */
    if (ncol == 0) {
        while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        }
        return rc == SQLITE_DONE ? 0 : -1;
    }
    if (fmt == CSV) {
        for (int c = 0; c < ncol; c++) {
            if (c) putchar(',');
            csv_field(sqlite3_column_name(st, c));
        }
        putchar('\n');
    }
    if (fmt == TABLE && append_row(&cells, &nrows, &cap, st, ncol, 1)) return -1;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
        if (fmt == JSON) {
            cJSON *o = cJSON_CreateObject();
            for (int c = 0; c < ncol; c++) {
                const char *name = sqlite3_column_name(st, c);
                int type = sqlite3_column_type(st, c);
                if (type == SQLITE_NULL)
                    cJSON_AddNullToObject(o, name);
                else if (type == SQLITE_INTEGER || type == SQLITE_FLOAT)
                    cJSON_AddItemToObject(o, name, json_number(st, c, type));
                else {
                    char *t = cell_text(st, c, fmt);
                    cJSON_AddStringToObject(o, name, t);
                    free(t);
                }
            }
            cJSON_AddItemToArray(array, o);
        } else if (fmt == CSV) {
            for (int c = 0; c < ncol; c++) {
                char *t = cell_text(st, c, fmt);
                if (c) putchar(',');
                /* text from scripts and gear files, guarded against a spreadsheet's formulas
                 * as the reports' CSV is (docs/security.md); numbers stay bare */
                if (sqlite3_column_type(st, c) == SQLITE_TEXT)
                    report_csv_text(stdout, t);
                else
                    csv_field(t);
                free(t);
            }
            putchar('\n');
        } else if (append_row(&cells, &nrows, &cap, st, ncol, 0)) {
            break;
        }
    }
    if (fmt == TABLE && nrows > 1) {
        size_t *w = calloc((size_t)ncol, sizeof *w);
        for (size_t r = 0; r < nrows; r++)
            for (int c = 0; c < ncol; c++) {
                size_t len = strlen(cells[r * (size_t)ncol + (size_t)c]);
                if (len > w[c]) w[c] = len;
            }
        for (size_t r = 0; r < nrows; r++) {
            for (int c = 0; c < ncol; c++)
                printf("%s%-*s", c ? "  " : "", c + 1 < ncol ? (int)w[c] : 0,
                       cells[r * (size_t)ncol + (size_t)c]);
            putchar('\n');
            if (r == 0) {
                for (int c = 0; c < ncol; c++) {
                    printf("%s", c ? "  " : "");
                    for (size_t k = 0; k < w[c]; k++)
                        putchar('-');
                }
                putchar('\n');
            }
        }
        free(w);
    }
    for (size_t i = 0; i < nrows * (size_t)ncol; i++)
        free(cells[i]);
    free(cells);
    return rc == SQLITE_DONE ? 0 : -1;
}

int verb_sql(int argc, char **argv)
{
    static const struct option longopts[] = {{"db", required_argument, NULL, 'd'},
                                             {"csv", no_argument, NULL, 'c'},
                                             {"json", no_argument, NULL, 'j'},
                                             {"help", no_argument, NULL, 'h'},
                                             {NULL, 0, NULL, 0}};
    const char *path = STORE_DEFAULT_PATH;
    enum format fmt = TABLE;
    optind = 1;
    opterr = 0;
    int ch;
    while ((ch = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'd': path = optarg; break;
        case 'c': fmt = CSV; break;
        case 'j': fmt = JSON; break;
        case 'h': fputs(usage, stdout); return EXIT_OK;
        default: return verb_unknown_option("sql", argv[optind - 1], longopts, usage);
        }
    }
    if (optind != argc - 1) {
        fprintf(stderr, "droptest sql: expected one SQL text argument\n%s", usage);
        return EXIT_BAD_INPUT;
    }
    const char *sql = argv[optind];
    char err[1024];
    struct store *s;
    if (store_open(&s, path, STORE_READ_ONLY, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "droptest sql: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    /* every statement of the text checked before any runs: a refusal prints nothing */
    sqlite3_stmt **sts = NULL;
    size_t n = 0, cap = 0;
    int code = EXIT_OK;
    for (;;) {
        sqlite3_stmt *st = NULL;
        const char *tail = NULL;
        if (store_query_prepare(s, sql, &st, &tail, err, sizeof err)) {
            fprintf(stderr, "droptest sql: %s: %s\n", path, err);
            code = EXIT_BAD_INPUT;
            break;
        }
        if (!st) break;
        if (n == cap) {
            size_t grown = cap ? 2 * cap : 8;
            sqlite3_stmt **p = realloc(sts, grown * sizeof *p);
            if (!p) {
                sqlite3_finalize(st);
                fprintf(stderr, "droptest sql: out of memory\n");
                code = EXIT_BAD_INPUT;
                break;
            }
            sts = p;
            cap = grown;
        }
        sts[n++] = st;
        sql = tail;
    }
    if (code == EXIT_OK && n == 0) { /* "" or a comment: --json would print no document */
        fputs("droptest sql: the SQL text holds no statement (only blanks or comments)\n", stderr);
        code = EXIT_BAD_INPUT;
    }
    /* then each in turn, printing its rows; JSON is one document, printed once every statement
     * ran: a statement's array of objects, or with several an array of their arrays */
    cJSON *doc = fmt == JSON ? cJSON_CreateArray() : NULL;
    for (size_t i = 0; i < n && code == EXIT_OK; i++)
        if (print_result(sts[i], fmt, doc)) {
            if ((sqlite3_errcode(store_db(s)) & 0xff) == SQLITE_AUTH) /* refused as it ran */
                fprintf(stderr,
                        "droptest sql: %s: refused: %s; droptest sql only reads the store\n", path,
                        *store_query_refused(s) ? store_query_refused(s)
                                                : sqlite3_errmsg(store_db(s)));
            else
                fprintf(stderr, "droptest sql: %s: %s\n", path, sqlite3_errmsg(store_db(s)));
            code = EXIT_BAD_INPUT;
        }
    if (doc && code == EXIT_OK && n > 0) {
        char *text = cJSON_Print(n == 1 ? cJSON_GetArrayItem(doc, 0) : doc);
        if (text) puts(text);
        free(text);
    }
    cJSON_Delete(doc);
    for (size_t i = 0; i < n; i++)
        sqlite3_finalize(sts[i]);
    free(sts);
    store_close(s);
    return code;
}
