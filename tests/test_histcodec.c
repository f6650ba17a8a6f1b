/* The compact time history (db/histcodec.c): the bound it promises on every sample (2^-24 of
 * its channel's largest magnitude), the peaks and the zero and non-finite channels kept exactly,
 * the size of a real drop's history, and the refusal of every damaged blob. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "drop.h"
#include "fixture.h"
#include "histcodec.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

enum { N = 601, NCH = 5 };

/* Channels: a smooth transient, a noisy one, zero, one holding a NaN, a constant. */
static void signals(double *x)
{
    uint64_t s = 12345;
    for (int i = 0; i < N; i++) {
        double t = i * 1e-3;
        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
        double noise = (double)(s >> 11) / 9007199254740992.0 - 0.5;
        x[i * NCH + 0] = 3.2e5 * exp(-8.0 * t) * sin(2.0 * M_PI * 4.0 * t);
        x[i * NCH + 1] = 0.43 * (1.0 - cos(2.0 * M_PI * 2.0 * t)) + 1e-3 * noise;
        x[i * NCH + 2] = 0.0;
        x[i * NCH + 3] = i == 300 ? NAN : -1.5 * t;
        x[i * NCH + 4] = 9.80665;
    }
}

static void every_sample_is_within_the_bound_of_its_channels_peak(void **state)
{
    (void)state;
    double x[N * NCH], y[N * NCH];
    signals(x);
    struct histcodec_buf b = {0};
    assert_int_equal(histcodec_encode(x, N, NCH, NCH, &b), 0);
    char err[256];
    assert_int_equal(histcodec_decode(b.data, b.len, N, NCH, y, NCH, err, sizeof err), 0);
    for (int k = 0; k < NCH; k++) {
        double peak = 0.0;
        for (int i = 0; i < N; i++)
            if (isfinite(x[i * NCH + k])) peak = fmax(peak, fabs(x[i * NCH + k]));
        for (int i = 0; i < N; i++) {
            double a = x[i * NCH + k], r = y[i * NCH + k];
            if (k == 3) { /* a channel with a NaN: raw, bit for bit */
                assert_memory_equal(&a, &r, sizeof a);
                continue;
            }
            /* the quantisation's half step, and the rounding of c * q */
            assert_near(r, a, HISTCODEC_BOUND * peak * (1.0 + 1e-9));
        }
        if (k == 2) /* zero throughout: exact */
            for (int i = 0; i < N; i++)
                assert_true(y[i * NCH + k] == 0.0);
    }
    /* the peak itself is 2^23 steps of peak / 2^23: exact */
    double peak0 = 0.0, got0 = 0.0;
    for (int i = 0; i < N; i++) {
        if (fabs(x[i * NCH]) > peak0) {
            peak0 = fabs(x[i * NCH]);
            got0 = fabs(y[i * NCH]);
        }
    }
    assert_true(got0 == peak0);
    /* the constant costs a byte and a step; the raw channel 8 bytes a sample */
    assert_true(b.len < 4 + 8 * N + 6 * N + 2 * 1000);
    free(b.data);
}

static void a_paper_drop_at_1_khz_for_0_6_s_fits_in_16_kB(void **state)
{
    (void)state;
    struct gear g;
    char err[1024];
    if (fixture_paper_gear(&g, err, sizeof err)) fail_msg("%s", err);
    struct drop_options o;
    drop_options_default(&o);
    o.duration = 0.6;
    struct drop_condition c = {.sink_speed = 5.0, .lift_ratio = 1.0};
    struct drop_result r;
    if (drop_run(&g, NULL, DROP_THEORETICAL, &c, &o, &r)) fail_msg("%s", r.message);
    const struct drop_history *h = &r.history;
    assert_int_equal(h->n, 601);
    struct histcodec_buf b = {0};
    assert_int_equal(histcodec_encode(h->data, h->n, h->nch, (size_t)h->nch, &b), 0);
    /* issue 16's bound, against 601 x 13 x 8 = 62 504 bytes of binary64 */
    assert_true(b.len <= 16000);
    double *y = malloc(h->n * (size_t)h->nch * sizeof *y);
    assert_int_equal(
        histcodec_decode(b.data, b.len, h->n, h->nch, y, (size_t)h->nch, err, sizeof err), 0);
    for (int k = 0; k < h->nch; k++) {
        double peak = 0.0;
        for (size_t i = 0; i < h->n; i++)
            peak = fmax(peak, fabs(h->data[i * (size_t)h->nch + (size_t)k]));
        for (size_t i = 0; i < h->n; i++)
            assert_near(y[i * (size_t)h->nch + (size_t)k], h->data[i * (size_t)h->nch + (size_t)k],
                        HISTCODEC_BOUND * peak * (1.0 + 1e-9));
    }
    print_message("paper drop, 0.6 s at 1 kHz, 13 channels: %zu bytes\n", b.len);
    free(y);
    free(b.data);
    drop_result_free(&r);
    gear_free(&g);
}

static void a_damaged_blob_is_refused_whatever_is_cut(void **state)
{
    (void)state;
    double x[N * NCH], y[N * NCH];
    signals(x);
    struct histcodec_buf b = {0};
    assert_int_equal(histcodec_encode(x, N, NCH, NCH, &b), 0);
    char err[256];
    /* every truncation */
    for (size_t len = 0; len < b.len; len++)
        assert_int_equal(histcodec_decode(b.data, len, N, NCH, y, NCH, err, sizeof err), -1);
    /* a byte too many, a shape it is not */
    unsigned char *more = malloc(b.len + 1);
    memcpy(more, b.data, b.len);
    more[b.len] = 0;
    assert_int_equal(histcodec_decode(more, b.len + 1, N, NCH, y, NCH, err, sizeof err), -1);
    assert_non_null(strstr(err, "1 bytes after its 5 channels"));
    static double longer[(N + 1) * NCH]; /* room for the samples it is asked for */
    assert_int_equal(histcodec_decode(b.data, b.len, N + 1, NCH, longer, NCH, err, sizeof err), -1);
    /* not ours: raw binary64 of an old store */
    assert_int_equal(
        histcodec_decode((const unsigned char *)x, sizeof x, N, NCH, y, NCH, err, sizeof err), -1);
    assert_non_null(strstr(err, "not a compact time history"));
    /* a varint that never ends, an unknown kind, a step that is not positive */
    const unsigned char endless[] = {'D',  'T',  'H',  '1',  2,    0,    0,    0,
                                     0,    0,    0,    0xf0, 0x3f, 0xff, 0xff, 0xff,
                                     0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0x01};
    assert_int_equal(histcodec_decode(endless, sizeof endless, 1, 1, y, 1, err, sizeof err), -1);
    const unsigned char kind[] = {'D', 'T', 'H', '1', 9};
    assert_int_equal(histcodec_decode(kind, sizeof kind, 1, 1, y, 1, err, sizeof err), -1);
    const unsigned char step[] = {'D', 'T', 'H', '1', 2, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    assert_int_equal(histcodec_decode(step, sizeof step, 1, 1, y, 1, err, sizeof err), -1);
    free(more);
    free(b.data);
}

static void a_channel_too_small_for_a_normal_step_is_kept_raw(void **state)
{
    (void)state;
    /* found by the fuzzer: samples of 1e-320 would need a step of 1e-327, below the normal
     * doubles, and came back refused; such a channel is kept exactly instead */
    double x[3] = {1e-320, -2e-320, 0.0}, y[3];
    struct histcodec_buf b = {0};
    assert_int_equal(histcodec_encode(x, 3, 1, 1, &b), 0);
    char err[256];
    assert_int_equal(histcodec_decode(b.data, b.len, 3, 1, y, 1, err, sizeof err), 0);
    assert_memory_equal(x, y, sizeof x);
    free(b.data);
}

static void an_empty_history_round_trips(void **state)
{
    (void)state;
    struct histcodec_buf b = {0};
    assert_int_equal(histcodec_encode(NULL, 0, 3, 3, &b), 0);
    char err[256];
    double y[1];
    assert_int_equal(histcodec_decode(b.data, b.len, 0, 3, y, 3, err, sizeof err), 0);
    free(b.data);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_sample_is_within_the_bound_of_its_channels_peak),
        cmocka_unit_test(a_paper_drop_at_1_khz_for_0_6_s_fits_in_16_kB),
        cmocka_unit_test(a_damaged_blob_is_refused_whatever_is_cut),
        cmocka_unit_test(a_channel_too_small_for_a_normal_step_is_kept_raw),
        cmocka_unit_test(an_empty_history_round_trips),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
