/* fuzz_sql: the `sql` verb's statement check (store_query_prepare, lua/verb_sql.c) on SQL text.
 * One store per process, made in a folder of its own in /dev/shm (or $TMPDIR) with a campaign
 * in it; each input opens it read-only as the verb does, prepares its statements one by one and
 * steps each (at most 10 000 rows, a million VM steps: a query may be slow, not endless).
 * Oracle: no crash, no sanitizer report; every statement let through is read-only
 * (sqlite3_stmt_readonly) and changes nothing; a refusal has a message; and the file's bytes
 * and the folder's files are the same after the input as before: a statement that writes is a
 * finding. */
#include <dirent.h>
#include <errno.h>
#include <sqlite3.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fuzz.h"
#include "store_raw.h"

static char dir[512], path[600];
static unsigned char *image; /* the file's bytes after it was made */
static size_t image_size;
static char files[1024]; /* the folder's names after it was made */

/* The bytes of the file at p into *size (malloc'd), or NULL. */
static unsigned char *slurp(const char *p, size_t *size)
{
    FILE *f = fopen(p, "rb");
    if (!f) return NULL;
    struct stat st;
    unsigned char *buf = NULL;
    if (fstat(fileno(f), &st) == 0 && (buf = malloc((size_t)st.st_size + 1)))
        *size = fread(buf, 1, (size_t)st.st_size, f);
    fclose(f);
    return buf;
}

/* The names in dir, sorted and joined by '/', into out. */
static void listing(char *out, size_t n)
{
    char names[16][64];
    int k = 0;
    DIR *d = opendir(dir);
    for (struct dirent *e; d && (e = readdir(d));)
        if (e->d_name[0] != '.' && k < 16) snprintf(names[k++], sizeof *names, "%.63s", e->d_name);
    if (d) closedir(d);
    qsort(names, (size_t)k, sizeof *names, (int (*)(const void *, const void *))strcmp);
    out[0] = '\0';
    for (int i = 0; i < k; i++)
        snprintf(out + strlen(out), n - strlen(out), "%s/", names[i]);
}

static void remove_store(void)
{
    char p[1024];
    DIR *d = opendir(dir);
    for (struct dirent *e; d && (e = readdir(d));)
        if (e->d_name[0] != '.') {
            snprintf(p, sizeof p, "%.511s/%.255s", dir, e->d_name);
            unlink(p);
        }
    if (d) closedir(d);
    rmdir(dir);
}

/* Makes the store once: a campaign, a source, its end. Returns 0, or -1 (reported). */
static int make_store(void)
{
    const char *tmp = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : getenv("TMPDIR");
    snprintf(dir, sizeof dir, "%s/droptest-fuzz-sql-XXXXXX", tmp ? tmp : "/tmp");
    if (!mkdtemp(dir)) {
        fprintf(stderr, "fuzz_sql: %s: %s\n", dir, strerror(errno));
        return -1;
    }
    atexit(remove_store);
    snprintf(path, sizeof path, "%s/fuzz.db", dir);
    struct store *s;
    char err[1024];
    int64_t id;
    if (store_open(&s, path, STORE_READ_WRITE, STORE_BUSY_MS, err, sizeof err) ||
        store_campaign_begin(s, "fuzz", "-- a campaign", "{\"n\": 3}", &id, err, sizeof err) ||
        store_source(s, "drop test", "bench", "Drop test", err, sizeof err) ||
        store_campaign_end(s, id, "completed", NULL, err, sizeof err)) {
        fprintf(stderr, "fuzz_sql: %s\n", err);
        store_close(s);
        return -1;
    }
    store_close(s);
    image = slurp(path, &image_size);
    /* what a read-only open and close leave beside the file (nothing, or a -shm file) */
    if (store_open(&s, path, STORE_READ_ONLY, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "fuzz_sql: %s\n", err);
        return -1;
    }
    store_close(s);
    listing(files, sizeof files);
    return image ? 0 : -1;
}

static int progress(void *steps)
{
    return ++*(long *)steps > 1000; /* calls, each 1000 VM steps */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int made;
    if (!made) {
        if (make_store()) abort();
        made = 1;
    }
    char *sql = malloc(size + 1);
    if (!sql) return 0;
    memcpy(sql, data, size);
    sql[size] = '\0';
    struct store *s;
    char err[1024] = "";
    if (store_open(&s, path, STORE_READ_ONLY, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "fuzz_sql: %s\n", err);
        abort();
    }
    sqlite3 *db = store_db(s);
    long steps = 0;
    sqlite3_progress_handler(db, 1000, progress, &steps);
    sqlite3_limit(db, SQLITE_LIMIT_LENGTH, 1 << 20);
    /* as the verb does: every statement checked before any runs, then each stepped */
    enum { MAX = 256 };
    sqlite3_stmt *sts[MAX];
    int n = 0, refused = 0;
    for (const char *next = sql; n < MAX;) {
        sqlite3_stmt *st = NULL;
        const char *tail = NULL;
        err[0] = '\0';
        if (store_query_prepare(s, next, &st, &tail, err, sizeof err)) {
            FUZZ_ASSERT(*err && !st, "a refusal without a message, or with a statement");
            refused = 1;
            break;
        }
        if (!st) break;
        FUZZ_ASSERT(sqlite3_stmt_readonly(st), "let through: %s", sqlite3_sql(st));
        FUZZ_ASSERT(tail > next && tail <= sql + size, "the tail does not move on in the text");
        sts[n++] = st;
        next = tail;
    }
    for (int i = 0; i < n; i++) {
        int rows = 0;
        while (!refused && sqlite3_step(sts[i]) == SQLITE_ROW && ++rows < 10000)
            for (int c = 0; c < sqlite3_column_count(sts[i]); c++)
                (void)sqlite3_column_text(sts[i], c);
        sqlite3_finalize(sts[i]);
    }
    FUZZ_ASSERT(sqlite3_total_changes(db) == 0, "%d rows changed", sqlite3_total_changes(db));
    store_close(s);
    free(sql);
    size_t bytes = 0;
    unsigned char *now = slurp(path, &bytes);
    FUZZ_ASSERT(now && bytes == image_size && memcmp(now, image, bytes) == 0,
                "the store's file changed");
    free(now);
    char after[1024];
    listing(after, sizeof after);
    FUZZ_ASSERT(strcmp(files, after) == 0, "files were '%s', are '%s'", files, after);
    return 0;
}
