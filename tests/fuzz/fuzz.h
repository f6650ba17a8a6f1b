/* fuzz: what the fuzz targets share (docs/security.md, "Fuzzing"). Each target is one
 * LLVMFuzzerTestOneInput, linked either with libFuzzer (`make fuzz`, build-fuzz) or with
 * regress.c, which feeds it the seeds and the regression files in the normal test suite. */
#ifndef DROPTEST_FUZZ_H
#define DROPTEST_FUZZ_H
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* The path of a file of this process that holds data, for a loader that takes a path: made
 * once in /dev/shm (or $TMPDIR) with mkstemp and unlinked at once (read as /proc/self/fd/N),
 * rewritten for each input. Returns the path, or NULL when it cannot be written. */
const char *fuzz_file(const uint8_t *data, size_t size, const char *suffix);

/* An oracle failed: prints what and aborts, which libFuzzer and the regression test report as
 * a crash. */
#define FUZZ_ASSERT(cond, ...)                                                                     \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            fprintf(stderr, "fuzz oracle failed: %s: ", #cond);                                    \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fputc('\n', stderr);                                                                   \
            abort();                                                                               \
        }                                                                                          \
    } while (0)

#endif
