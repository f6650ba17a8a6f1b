/* outfile: a file written whole or not at all. It is written beside its name (NAME.tmp) and
 * renamed into place when complete; a failure removes the partial file and leaves any earlier
 * file untouched. Used for CSV histories, reports and campaign reports. */
#ifndef DROPTEST_OUTFILE_H
#define DROPTEST_OUTFILE_H

#include <stddef.h>
#include <stdio.h>

struct outfile {
    FILE *f; /* write here; stdout when no path was given */
    char path[2048];
    char tmp[2100];
};

/* Opens path for writing through a temporary file, or stdout when path is NULL. Returns 0, or
 * -1 with "PATH: cannot write: reason" in err. */
int outfile_open(struct outfile *o, const char *path, char *err, size_t errlen);

/* Closes o: renames the temporary into place when ok is set and everything was written,
 * removes it otherwise. Returns 0, or -1 with "PATH: write failed: reason" in err (when ok was
 * set). stdout is flushed, not closed. */
int outfile_close(struct outfile *o, int ok, char *err, size_t errlen);

/* The folders above a file, made when missing (the file's path is checked already); a real
 * failure shows when the file is written. */
void outfile_make_parents(const char *path);

#endif
