#include "outfile.h"

#include <sys/stat.h>
#include <sys/types.h>

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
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

/* The folder part of path ("." for none, "/" for a file at the root), malloc'd; *base is
 * where the file's own name starts. */
static char *folder_of(const char *path, const char **base)
{
    const char *slash = strrchr(path, '/');
    *base = slash ? slash + 1 : path;
    if (!slash) return copy(".");
    char *dir = copy(path);
    if (dir) dir[slash - path + (slash == path)] = '\0';
    return dir;
}

/* The temporary's name: ".NAME.XXXXXX" in the target's folder, for mkstemp; NAME cut short
 * when that would be longer than the folder's longest name (NAME_MAX), so that a target with
 * a name near the limit can still be written. */
static char *temp_name(const char *path)
{
    const char *base;
    char *dir = folder_of(path, &base);
    if (!dir) return NULL;
    long max = pathconf(dir, _PC_NAME_MAX);
    free(dir);
    if (max <= 0) max = NAME_MAX;
    size_t lead = (size_t)(base - path), n = strlen(base);
    if (n + sizeof ".." - 1 + sizeof "XXXXXX" - 1 > (size_t)max)
        n = (size_t)max > 8 ? (size_t)max - 8 : 0; /* a prefix of NAME, then ".XXXXXX" */
    char *t = malloc(lead + n + sizeof "..XXXXXX");
    if (!t) return NULL;
    memcpy(t, path, lead);
    t[lead] = '.';
    memcpy(t + lead + 1, base, n);
    memcpy(t + lead + 1 + n, ".XXXXXX", sizeof ".XXXXXX");
    return t;
}

/* ---- the files this run reads or keeps, never written over ------------------------------- */

struct guard {
    char *path; /* as recorded, for outfile_forget */
    char *what; /* "the results store" */
    int count;  /* times recorded (a gear file loaded again, a store opened twice) */
    int file;   /* it existed: dev and ino are its own */
    dev_t dev;
    ino_t ino;
    int folder; /* its folder existed: ddev and dino are the folder's, base its name there */
    dev_t ddev;
    ino_t dino;
    const char *base; /* in path */
};

static struct guard *guards;
static size_t nguards, guards_cap;

/* The folder of path (its device and inode) and the file's name in it; 0 when there is none. */
static int folder_id(const char *path, struct stat *d, const char **base)
{
    char *dir = folder_of(path, base);
    int ok =
        dir && **base && strcmp(*base, ".") != 0 && strcmp(*base, "..") != 0 && stat(dir, d) == 0;
    free(dir);
    return ok;
}

void outfile_protect(const char *path, const char *what)
{
    if (!path || !*path) return;
    for (size_t i = 0; i < nguards; i++) {
        if (strcmp(guards[i].path, path) == 0 && strcmp(guards[i].what, what) == 0) {
            guards[i].count++;
            return;
        }
    }
    if (nguards == guards_cap) {
        size_t cap = guards_cap ? 2 * guards_cap : 8;
        struct guard *g = realloc(guards, cap * sizeof *g);
        if (!g) return;
        guards = g;
        guards_cap = cap;
    }
    struct guard *g = &guards[nguards];
    memset(g, 0, sizeof *g);
    g->path = copy(path);
    g->what = copy(what);
    if (!g->path || !g->what) {
        free(g->path);
        free(g->what);
        return;
    }
    struct stat st;
    if (stat(g->path, &st) == 0) { /* through links: the file itself */
        g->file = 1;
        g->dev = st.st_dev;
        g->ino = st.st_ino;
    }
    if (folder_id(g->path, &st, &g->base)) {
        g->folder = 1;
        g->ddev = st.st_dev;
        g->dino = st.st_ino;
    }
    g->count = 1;
    nguards++;
}

void outfile_forget(const char *path)
{
    for (size_t i = nguards; i-- > 0;) {
        if (strcmp(guards[i].path, path) != 0) continue;
        if (--guards[i].count > 0) break;
        free(guards[i].path);
        free(guards[i].what);
        memmove(&guards[i], &guards[i + 1], (nguards - i - 1) * sizeof *guards);
        nguards--;
        break;
    }
    if (!nguards) {
        free(guards);
        guards = NULL;
        guards_cap = 0;
    }
}

/* What path is among the files recorded, or NULL: the same file (through any link or other
 * name), or the same name in the same folder (a file not made yet, such as a store's -wal). */
static const char *guarded(const char *path)
{
    struct stat st, d;
    const char *base;
    int file = stat(path, &st) == 0, folder = folder_id(path, &d, &base);
    for (size_t i = 0; i < nguards; i++) {
        const struct guard *g = &guards[i];
        if (file && g->file && g->dev == st.st_dev && g->ino == st.st_ino) return g->what;
        if (folder && g->folder && g->ddev == d.st_dev && g->dino == d.st_ino &&
            strcmp(g->base, base) == 0)
            return g->what;
    }
    return NULL;
}

/* Whether the symbolic link at path is one the system owns, followed as the file it names:
 * its folder is on the file system of /dev or of /proc (/dev/stdout, /proc/self/fd/1; the
 * folder itself, not its name, so that "/dev/../tmp" is not) and may be written only by its
 * owner, root or this user (not /dev/shm, where anyone may plant a link). */
static int system_link(const char *path)
{
    const char *base;
    char *dir = folder_of(path, &base);
    struct stat d, top;
    int ok = dir && stat(dir, &d) == 0 && !(d.st_mode & (S_IWGRP | S_IWOTH)) &&
             (d.st_uid == 0 || d.st_uid == geteuid()) &&
             ((stat("/dev", &top) == 0 && top.st_dev == d.st_dev) ||
              (stat("/proc", &top) == 0 && top.st_dev == d.st_dev));
    free(dir);
    return ok;
}

/* A descriptor for a target written in place: standard output or error duplicated when the
 * target is that very file (/dev/stdout), so that what droptest prints there and the file
 * share one position and neither writes over the other; otherwise the target opened, without
 * O_CREAT (it exists), appending to a regular file. */
static int open_in_place(const char *path, const struct stat *st, int follow)
{
    for (int std = 1; follow && std <= 2; std++) {
        struct stat s;
        if (fstat(std, &s) == 0 && s.st_dev == st->st_dev && s.st_ino == st->st_ino) {
            fflush(std == 1 ? stdout : stderr);
            return fcntl(std, F_DUPFD_CLOEXEC, 3);
        }
    }
    return open(path, O_WRONLY | O_NOCTTY | O_CLOEXEC | (follow ? 0 : O_NOFOLLOW) |
                          (S_ISREG(st->st_mode) ? O_APPEND : 0));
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
    int exists = lstat(path, &st) == 0, follow = 0;
    if (!exists && errno != ENOENT) return refuse(o, path, strerror(errno), err, errlen);
    if (exists && S_ISLNK(st.st_mode)) {
        if (!system_link(path))
            return refuse(o, path, "it is a symbolic link (name the file it points to)", err,
                          errlen);
        if (stat(path, &st) != 0) return refuse(o, path, strerror(errno), err, errlen);
        follow = 1; /* /dev/stdout: written in place, whatever it names */
    }
    if (exists && S_ISDIR(st.st_mode)) return refuse(o, path, "it is a folder", err, errlen);
    const char *what = guarded(path);
    if (what) {
        snprintf(err, errlen, "%s: is %s this run reads; droptest will not write over it", path,
                 what);
        clear(o);
        return -1;
    }
    o->path = copy(path);
    if (!o->path) return refuse(o, path, "out of memory", err, errlen);
    int fd;
    if (exists && (follow || !S_ISREG(st.st_mode))) {
        /* a device, a FIFO or a link the system owns: written in place, never replaced (no
         * O_CREAT: it exists; no link followed but the system's should one have taken its
         * place since) */
        fd = open_in_place(path, &st, follow);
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
