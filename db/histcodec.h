/* histcodec: a time history's compact form in the store (encoding 'q24' of the history table).
 *
 * Each channel is quantised to 24 bits of its own largest magnitude M: the stored integer is
 * c = round(x / q) with the step q = M / 2^23, so that |x - c q| <= M / 2^24 (6e-8 of the
 * channel's peak, below any drop-test instrument's resolution and the solver's rtol). The
 * integers are differenced (order 0, 1 or 2, whichever is smallest for that channel: a smooth
 * history's second differences are small) and written as zigzag LEB128 varints. A channel that
 * is zero throughout costs one byte; one holding a NaN or an infinity, or of magnitudes so small
 * (under 1e-301) that the step would not be a normal double, is kept as raw binary64, exactly.
 * docs/database.md gives the byte layout and a reader for other tools. */
#ifndef DROPTEST_HISTCODEC_H
#define DROPTEST_HISTCODEC_H

#include <stddef.h>

/* The largest error of a quantised sample, as a fraction of its channel's largest magnitude. */
#define HISTCODEC_BOUND (1.0 / 16777216.0) /* 2^-24 */

/* A growing output buffer; start it zeroed, free data when done. */
struct histcodec_buf {
    unsigned char *data;
    size_t len, cap;
};

/* Encodes nch channels of n samples; sample i of channel k is data[i * stride + k]. The blob
 * replaces out's contents (out->len bytes). Returns 0, or -1 when memory is short. */
int histcodec_encode(const double *data, size_t n, int nch, size_t stride,
                     struct histcodec_buf *out);

/* Decodes a blob of nch channels of n samples: sample i of channel k into
 * out[i * stride + k] (out NULL: only checked). Returns 0, or -1 with the reason in err for a blob
 * that is not a history of that shape (truncated, trailing bytes, a value out of range). */
int histcodec_decode(const unsigned char *blob, size_t len, size_t n, int nch, double *out,
                     size_t stride, char *err, size_t errlen);

/* Whether histcodec_decode would decode the blob (0, or -1 with the reason in err), without
 * its samples: out NULL there does the same. */
#define histcodec_check(blob, len, n, nch, err, errlen)                                            \
    histcodec_decode(blob, len, n, nch, NULL, 0, err, errlen)

#endif
