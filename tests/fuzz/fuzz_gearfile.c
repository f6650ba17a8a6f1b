/* fuzz_gearfile: a gear file (docs/gear-file.md) through the loader the program uses,
 * gearfile_load. Oracle: no crash, no sanitizer report, and a refusal is a message that names
 * the file (docs/security.md, "Fuzzing", says where a message does not start with it). */
#include <string.h>

#include "fuzz.h"
#include "gearfile.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_file(data, size, "gear");
    if (!path) return 0;
    struct gear g;
    char err[2048] = "";
    if (gearfile_load(path, &g, err, sizeof err) == 0) {
        gear_free(&g);
        return 0;
    }
    FUZZ_ASSERT(strstr(err, path), "message '%s'", err);
    return 0;
}
