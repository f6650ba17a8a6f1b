/* A blob is "DTH1", then each channel in turn: a kind byte (0 zero throughout; 1 raw
 * little-endian binary64, 8 n bytes follow; 2, 3 or 4 quantised with differences of order
 * 0, 1 or 2: the step q as little-endian binary64, then n zigzag LEB128 varints). */
#include "histcodec.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAGIC    "DTH1"
#define FULL     8388608.0 /* 2^23: the largest quantised magnitude */
#define K_ZERO   0
#define K_RAW    1
#define K_QUANT0 2

static int reserve(struct histcodec_buf *b, size_t more)
{
    if (b->len + more <= b->cap) return 0;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < b->len + more)
        cap *= 2;
    unsigned char *grown = realloc(b->data, cap);
    if (!grown) return -1;
    b->data = grown;
    b->cap = cap;
    return 0;
}

static void put_u64(struct histcodec_buf *b, uint64_t u)
{
    for (int k = 0; k < 8; k++)
        b->data[b->len++] = (unsigned char)(u >> (8 * k));
}

static void put_double(struct histcodec_buf *b, double x)
{
    uint64_t u;
    memcpy(&u, &x, 8);
    put_u64(b, u);
}

/* Zigzag (0, -1, 1, -2, ... to 0, 1, 2, 3, ...) and LEB128: 7 bits a byte, low first, at p
 * (room reserved). Returns the byte after it. */
static unsigned char *put_varint(unsigned char *p, int64_t v)
{
    uint64_t z = ((uint64_t)v << 1) ^ (uint64_t)(v >> 63);
    while (z >= 0x80) {
        *p++ = (unsigned char)(z | 0x80);
        z >>= 7;
    }
    *p++ = (unsigned char)z;
    return p;
}

/* The d-th difference at i of the integers c (c[i] - c[i-1] ..., the first ones as they are). */
static int64_t difference(const int32_t *c, size_t i, int order)
{
    if (order == 0 || i == 0) return c[i];
    if (order == 1 || i == 1) return (int64_t)c[i] - c[i - 1];
    return (int64_t)c[i] - 2 * (int64_t)c[i - 1] + c[i - 2];
}

static int encode_channel(const double *data, size_t n, size_t stride, int32_t *c,
                          struct histcodec_buf *out)
{
    double peak = 0.0;
    int finite = 1;
    for (size_t i = 0; i < n && finite; i++) {
        double a = fabs(data[i * stride]);
        finite = isfinite(a);
        if (a > peak) peak = a;
    }
    if (finite && peak == 0.0) {
        if (reserve(out, 1)) return -1;
        out->data[out->len++] = K_ZERO;
        return 0;
    }
    double q = peak / FULL;
    /* a NaN or an infinity, or a step below the normal doubles (a channel of magnitudes
     * under 1e-301, whose step would lose its own precision): raw, exactly */
    if (!finite || q < DBL_MIN) {
        if (reserve(out, 1 + 8 * n)) return -1;
        out->data[out->len++] = K_RAW;
        for (size_t j = 0; j < n; j++)
            put_double(out, data[j * stride]);
        return 0;
    }
    /* c = round(x / q), halves away from zero as lround does, without its call: r - (int)r is
     * exact for |r| <= 2^23 */
    for (size_t i = 0; i < n; i++) {
        double r = data[i * stride] / q;
        int32_t k = (int32_t)r;
        double f = r - k;
        c[i] = k + (f >= 0.5) - (f <= -0.5);
    }
    /* the order whose differences are smallest in sum: a proxy for the varints' length (the
     * first one or two terms, the same for every order, left out) */
    uint64_t sum[3] = {0, 0, 0};
    for (size_t i = 2; i < n; i++) {
        int64_t d1 = (int64_t)c[i] - c[i - 1], d2 = d1 - ((int64_t)c[i - 1] - c[i - 2]);
        sum[0] += (uint64_t)(c[i] < 0 ? -(int64_t)c[i] : c[i]);
        sum[1] += (uint64_t)(d1 < 0 ? -d1 : d1);
        sum[2] += (uint64_t)(d2 < 0 ? -d2 : d2);
    }
    int order = 0;
    for (int d = 1; d < 3; d++)
        if (sum[d] < sum[order]) order = d;
    if (reserve(out, 9 + 10 * n)) return -1;
    out->data[out->len++] = (unsigned char)(K_QUANT0 + order);
    put_double(out, q);
    unsigned char *p = out->data + out->len;
    for (size_t i = 0; i < n && i < (size_t)order; i++) /* the first terms as they are */
        p = put_varint(p, difference(c, i, order));
    for (size_t i = (size_t)order; i < n; i++) /* then the order's differences, unbranched */
        p = put_varint(p, order == 0   ? c[i]
                          : order == 1 ? (int64_t)c[i] - c[i - 1]
                                       : (int64_t)c[i] - 2 * (int64_t)c[i - 1] + c[i - 2]);
    out->len = (size_t)(p - out->data);
    return 0;
}

int histcodec_encode(const double *data, size_t n, int nch, size_t stride,
                     struct histcodec_buf *out)
{
    out->len = 0;
    int32_t *c = malloc((n + 1) * sizeof *c);
    if (!c || reserve(out, 4)) {
        free(c);
        return -1;
    }
    memcpy(out->data, MAGIC, 4);
    out->len = 4;
    for (int k = 0; k < nch; k++) {
        if (encode_channel(data + k, n, stride, c, out)) {
            free(c);
            return -1;
        }
    }
    free(c);
    return 0;
}

/* ---- reading ------------------------------------------------------------------------------- */

struct reader {
    const unsigned char *p, *end;
};

static int get_double(struct reader *r, double *x)
{
    if (r->end - r->p < 8) return -1;
    uint64_t u = 0;
    for (int k = 0; k < 8; k++)
        u |= (uint64_t)r->p[k] << (8 * k);
    r->p += 8;
    memcpy(x, &u, 8);
    return 0;
}

static int get_varint(struct reader *r, int64_t *v)
{
    uint64_t z = 0;
    for (int shift = 0; shift < 64; shift += 7) {
        if (r->p == r->end) return -1;
        unsigned char b = *r->p++;
        z |= (uint64_t)(b & 0x7f) << shift;
        if (!(b & 0x80)) {
            *v = (int64_t)(z >> 1) ^ -(int64_t)(z & 1);
            return 0;
        }
    }
    return -1; /* longer than any 64-bit value */
}

static int decode_channel(struct reader *r, size_t n, double *out, size_t stride)
{
    if (r->p == r->end) return -1;
    int kind = *r->p++;
    if (kind == K_ZERO) {
        for (size_t i = 0; out && i < n; i++)
            out[i * stride] = 0.0;
        return 0;
    }
    if (kind == K_RAW) {
        double x;
        for (size_t i = 0; i < n; i++)
            if (get_double(r, out ? &out[i * stride] : &x)) return -1;
        return 0;
    }
    int order = kind - K_QUANT0;
    double q;
    if (order < 0 || order > 2 || get_double(r, &q) || !(q > 0.0) || !isfinite(q)) return -1;
    int64_t c1 = 0, c2 = 0; /* the integers one and two samples back */
    for (size_t i = 0; i < n; i++) {
        int64_t d, c;
        if (get_varint(r, &d) || d < -4 * (int64_t)FULL || d > 4 * (int64_t)FULL) return -1;
        if (order == 0 || i == 0)
            c = d;
        else if (order == 1 || i == 1)
            c = d + c1;
        else
            c = d + 2 * c1 - c2;
        if (c < -(int64_t)FULL - 1 || c > (int64_t)FULL + 1) return -1;
        if (out) out[i * stride] = (double)c * q;
        c2 = c1;
        c1 = c;
    }
    return 0;
}

int histcodec_decode(const unsigned char *blob, size_t len, size_t n, int nch, double *out,
                     size_t stride, char *err, size_t errlen)
{
    struct reader r = {blob, blob + len};
    if (!blob || len < 4 || memcmp(blob, MAGIC, 4) != 0) {
        snprintf(err, errlen, "not a compact time history (no \"%s\" at its start)", MAGIC);
        return -1;
    }
    r.p += 4;
    for (int k = 0; k < nch; k++) {
        if (decode_channel(&r, n, out ? out + k : NULL, stride)) {
            snprintf(err, errlen,
                     "a damaged time history: channel %d of %d does not hold %zu samples", k + 1,
                     nch, n);
            return -1;
        }
    }
    if (r.p != r.end) {
        snprintf(err, errlen, "a damaged time history: %zu bytes after its %d channels",
                 (size_t)(r.end - r.p), nch);
        return -1;
    }
    return 0;
}
