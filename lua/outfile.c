#include "outfile.h"

#include <sys/stat.h>

#include <errno.h>
#include <string.h>

int outfile_open(struct outfile *o, const char *path, char *err, size_t errlen)
{
    memset(o, 0, sizeof *o);
    if (!path) {
        o->f = stdout;
        return 0;
    }
    snprintf(o->path, sizeof o->path, "%s", path);
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp", path);
    o->f = fopen(o->tmp, "w");
    if (!o->f) {
        snprintf(err, errlen, "%s: cannot write: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

int outfile_close(struct outfile *o, int ok, char *err, size_t errlen)
{
    if (o->f == stdout) {
        fflush(stdout);
        return 0;
    }
    int bad = ferror(o->f);
    if (fclose(o->f) != 0) bad = 1;
    o->f = NULL;
    if (ok && !bad && rename(o->tmp, o->path) == 0) return 0;
    if (ok) snprintf(err, errlen, "%s: write failed: %s", o->path, strerror(errno));
    remove(o->tmp);
    return ok ? -1 : 0;
}

void outfile_make_parents(const char *path)
{
    char dir[2048];
    snprintf(dir, sizeof dir, "%s", path);
    for (char *p = dir + 1; *p; p++) {
        if (*p != '/') continue;
        *p = '\0';
        mkdir(dir, 0777); /* an existing folder says EEXIST */
        *p = '/';
    }
}
