#include "outfile.h"

#include <sys/stat.h>
#include <sys/types.h>

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char *copy(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

static void clear(struct outfile *o)
{
    free(o->path);
    free(o->tmp);
    o->path = o->tmp = NULL;
    o->f = NULL;
}

static int refuse(struct outfile *o, const char *path, const char *why, char *err, size_t errlen)
{
    snprintf(err, errlen, "%s: cannot write: %s", path, why);
    if (o->tmp) unlink(o->tmp);
    clear(o);
    return -1;
}

/* The temporary's name: ".NAME.XXXXXX" in the target's folder, for mkstemp. */
static char *temp_name(const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t dir = slash ? (size_t)(slash - path) + 1 : 0, n = strlen(path);
    char *t = malloc(n + sizeof ".XXXXXX" + 1);
    if (!t) return NULL;
    memcpy(t, path, dir);
    t[dir] = '.';
    memcpy(t + dir + 1, path + dir, n - dir);
    memcpy(t + n + 1, ".XXXXXX", sizeof ".XXXXXX");
    return t;
}

int outfile_open(struct outfile *o, const char *path, char *err, size_t errlen)
{
    memset(o, 0, sizeof *o);
    if (!path) {
        o->f = stdout;
        return 0;
    }
    if (!*path) return refuse(o, path, "an empty file name", err, errlen);
    struct stat st;
    int exists = lstat(path, &st) == 0;
    if (!exists && errno != ENOENT) return refuse(o, path, strerror(errno), err, errlen);
    if (exists && S_ISLNK(st.st_mode))
        return refuse(o, path, "it is a symbolic link (name the file it points to)", err, errlen);
    if (exists && S_ISDIR(st.st_mode)) return refuse(o, path, "it is a folder", err, errlen);
    o->path = copy(path);
    if (!o->path) return refuse(o, path, "out of memory", err, errlen);
    int fd;
    if (exists && !S_ISREG(st.st_mode)) {
        /* a device or a FIFO: written in place, never replaced (no O_CREAT: it exists; no
         * link followed should one have taken its place since) */
        fd = open(path, O_WRONLY | O_NOCTTY | O_NOFOLLOW | O_CLOEXEC);
        if (fd < 0) return refuse(o, path, strerror(errno), err, errlen);
    } else {
        o->tmp = temp_name(path);
        if (!o->tmp) return refuse(o, path, "out of memory", err, errlen);
        fd = mkstemp(o->tmp); /* O_CREAT | O_EXCL, mode 0600 */
        if (fd < 0) {
            int e = errno;
            free(o->tmp);
            o->tmp = NULL; /* nothing was made */
            return refuse(o, path, strerror(e), err, errlen);
        }
        /* the mode the file has, or a new file's: 0666 less the umask */
        mode_t mode = st.st_mode & 0777;
        if (!exists) {
            mode_t mask = umask(0);
            umask(mask);
            mode = 0666 & ~mask;
        }
        if (fchmod(fd, mode) != 0) {
            int e = errno;
            close(fd);
            return refuse(o, path, strerror(e), err, errlen);
        }
    }
    o->f = fdopen(fd, "w");
    if (!o->f) {
        int e = errno;
        close(fd);
        return refuse(o, path, strerror(e), err, errlen);
    }
    return 0;
}

const char *outfile_name(const struct outfile *o)
{
    return o->tmp ? o->tmp : o->path;
}

/* The rename made durable: the folder's entry flushed too (a failure here loses nothing that
 * was not already lost). */
static void sync_folder(const char *path)
{
    const char *slash = strrchr(path, '/');
    char *dir = slash ? copy(path) : copy(".");
    if (!dir) return;
    if (slash) dir[slash - path + (slash == path)] = '\0';
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd >= 0) {
        (void)fsync(fd);
        close(fd);
    }
    free(dir);
}

int outfile_close(struct outfile *o, int ok, char *err, size_t errlen)
{
    if (o->f == stdout) {
        int e = fflush(stdout) != 0 ? errno : ferror(stdout) ? EIO : 0;
        clearerr(stdout);
        if (ok && e) {
            snprintf(err, errlen, "stdout: write failed: %s", strerror(e));
            return -1;
        }
        return 0;
    }
    if (!o->f) {
        clear(o);
        return 0;
    }
    /* every write, the flush to disk and the close checked: ENOSPC shows here */
    const char *why = NULL;
    int e = fflush(o->f) != 0 ? errno : ferror(o->f) ? EIO : 0;
    if (!e && o->tmp) {
        struct stat a, b;
        if (fstat(fileno(o->f), &a) != 0 || lstat(o->tmp, &b) != 0 || a.st_dev != b.st_dev ||
            a.st_ino != b.st_ino)
            why = "its temporary was replaced while being written";
        else if (fsync(fileno(o->f)) != 0 && errno != EINVAL)
            e = errno;
    }
    if (fclose(o->f) != 0 && !e) e = errno;
    o->f = NULL;
    int good = !e && !why;
    if (ok && good && o->tmp && rename(o->tmp, o->path) != 0) {
        e = errno;
        good = 0;
    }
    if (o->tmp && (!ok || !good) && !why) unlink(o->tmp); /* not a file put in its place */
    if (ok && good && o->tmp) sync_folder(o->path);
    int rc = 0;
    if (ok && !good) {
        snprintf(err, errlen, "%s: write failed: %s", o->path, why ? why : strerror(e));
        rc = -1;
    }
    clear(o);
    return rc;
}

void outfile_make_parents(const char *path)
{
    char *dir = copy(path);
    if (!dir) return;
    for (char *p = dir + 1; *p; p++) {
        if (*p != '/') continue;
        *p = '\0';
        mkdir(dir, 0777); /* an existing folder says EEXIST */
        *p = '/';
    }
    free(dir);
}
