/* near: a double-precision closeness check for cmocka (whose assert_float_equal rounds to
 * float), printing both values and the tolerance when it fails. */
#ifndef DROPTEST_TEST_NEAR_H
#define DROPTEST_TEST_NEAR_H

#include <math.h>

#define assert_near(a, b, tol)                                                                     \
    do {                                                                                           \
        double a_ = (a), b_ = (b), t_ = (tol);                                                     \
        if (!(fabs(a_ - b_) <= t_))                                                                \
            fail_msg("%s = %.12g, expected %s = %.12g within %.3g", #a, a_, #b, b_, t_);           \
    } while (0)

/* |a - b| <= r |b|: a relative tolerance. */
#define assert_rel(a, b, r)                                                                        \
    do {                                                                                           \
        double ra_ = (a), rb_ = (b), rr_ = (r);                                                    \
        if (!(fabs(ra_ - rb_) <= rr_ * fabs(rb_)))                                                 \
            fail_msg("%s = %.12g, expected %s = %.12g within %.3g relative", #a, ra_, #b, rb_,     \
                     rr_);                                                                         \
    } while (0)

#endif
