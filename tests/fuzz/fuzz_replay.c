/* fuzz_replay: a bench record file (docs/bench.md) through the reader replay uses,
 * bench_record_fread, and a record it accepts through the analysis a replayed drop gets,
 * bench_analyse. Oracle: no crash, no sanitizer report, and a refusal is a message that names
 * the file. */
#include <string.h>

#include "bench.h"
#include "fuzz.h"
#include "metrics.h"

#define NAME "record.csv"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    FILE *f = fmemopen((void *)data, size, "r");
    if (!f) return 0; /* glibc refuses an empty buffer */
    struct bench_record r;
    char err[2048] = "";
    int rc = bench_record_fread(&r, f, NAME, err, sizeof err);
    fclose(f);
    if (rc) {
        FUZZ_ASSERT(strncmp(err, NAME ":", strlen(NAME ":")) == 0, "message '%s'", err);
        return 0;
    }
    struct metrics m;
    err[0] = '\0';
    if (bench_analyse(&r, &m, err, sizeof err)) FUZZ_ASSERT(*err, "an empty message");
    bench_record_free(&r);
    return 0;
}
