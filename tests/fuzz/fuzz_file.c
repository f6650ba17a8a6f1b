/* fuzz_file: one temporary file a process rewrites for each input (fuzz.h). */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fuzz.h"

static char path[512];
static int fd = -1;

static void remove_file(void)
{
    unlink(path);
}

const char *fuzz_file(const uint8_t *data, size_t size, const char *suffix)
{
    if (fd < 0) {
        const char *dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : getenv("TMPDIR");
        snprintf(path, sizeof path, "%s/droptest-fuzz-%s-XXXXXX", dir ? dir : "/tmp", suffix);
        fd = mkstemp(path);
        if (fd < 0) {
            fprintf(stderr, "fuzz: %s: %s\n", path, strerror(errno));
            *path = '\0';
            return NULL;
        }
        /* read through /proc, the file can go at once: a crash leaves nothing behind */
        char proc[64];
        snprintf(proc, sizeof proc, "/proc/self/fd/%d", fd);
        if (access(proc, R_OK) == 0 && unlink(path) == 0)
            snprintf(path, sizeof path, "%s", proc);
        else
            atexit(remove_file);
    }
    if (ftruncate(fd, 0) != 0) return NULL;
    for (size_t done = 0; done < size;) {
        ssize_t n = pwrite(fd, data + done, size - done, (off_t)done);
        if (n <= 0) return NULL;
        done += (size_t)n;
    }
    return path;
}
