/* fuzz_history: a stored time history's blob (db/histcodec.c, docs/database.md) through the
 * decoder that reads every history of a store, which may come from anyone's file. The input's
 * first byte is the channel count (1 to 32), its next two the sample count (little-endian), the
 * rest the blob. Oracles: no crash, no sanitizer report; a refusal says why; what decodes
 * encodes again and decodes to within the codec's bound of itself. */
#include <math.h>
#include <string.h>

#include "fuzz.h"
#include "histcodec.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 3) return 0;
    int nch = 1 + data[0] % 32;
    size_t n = (size_t)data[1] | (size_t)data[2] << 8;
    double *x = malloc((n * (size_t)nch + 1) * sizeof *x),
           *y = malloc((n * (size_t)nch + 1) * sizeof *y);
    char err[256] = "";
    if (!x || !y) abort();
    if (histcodec_decode(data + 3, size - 3, n, nch, x, (size_t)nch, err, sizeof err)) {
        FUZZ_ASSERT(*err, "a refusal without a message");
        goto out;
    }
    struct histcodec_buf b = {0};
    FUZZ_ASSERT(histcodec_encode(x, n, nch, (size_t)nch, &b) == 0, "out of memory");
    FUZZ_ASSERT(histcodec_decode(b.data, b.len, n, nch, y, (size_t)nch, err, sizeof err) == 0,
                "its own blob refused: %s", err);
    for (int k = 0; k < nch; k++) {
        double peak = 0.0;
        int finite = 1;
        for (size_t i = 0; i < n; i++) {
            double v = x[i * (size_t)nch + (size_t)k];
            finite = finite && isfinite(v);
            if (isfinite(v)) peak = fmax(peak, fabs(v));
        }
        for (size_t i = 0; i < n; i++) {
            double a = x[i * (size_t)nch + (size_t)k], r = y[i * (size_t)nch + (size_t)k];
            if (!finite)
                FUZZ_ASSERT(memcmp(&a, &r, sizeof a) == 0, "raw channel %d changed", k);
            else
                FUZZ_ASSERT(fabs(a - r) <= HISTCODEC_BOUND * peak * (1.0 + 1e-9),
                            "channel %d sample %zu: %.17g came back %.17g", k, i, a, r);
        }
    }
    free(b.data);
out:
    free(x);
    free(y);
    return 0;
}
