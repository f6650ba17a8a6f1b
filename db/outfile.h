/* outfile: a file written whole or not at all, the one way droptest writes every output (CSV
 * histories, reports, campaign reports, plots, bench records).
 *
 * A regular file (or a new one) is written to a temporary made beside it with O_CREAT | O_EXCL
 * (mkstemp: a fresh, unguessable name, never through a link), flushed to disk and renamed over
 * the target when complete; a failure removes the temporary and leaves any earlier file
 * untouched. A target that exists and is not a regular file (a device such as /dev/null, a
 * FIFO) is written in place, never replaced. A target that is a symbolic link is refused: a
 * link planted at an output's name in a shared folder must not redirect the write; but a link
 * the system owns (in a folder under /dev or /proc that only its owner may write, such as
 * /dev/stdout) is followed and written in place. A target that is a file this run reads or
 * keeps (the results store and its -wal and -shm files, a gear, rig, record or campaign file:
 * outfile_protect) is refused, by device and inode (a hard link, another name) and by name (a
 * file not made yet). */
#ifndef DROPTEST_OUTFILE_H
#define DROPTEST_OUTFILE_H

#include <stddef.h>
#include <stdio.h>

struct outfile {
    FILE *f;    /* write here; stdout when no path was given */
    char *path; /* the target; NULL for stdout */
    char *tmp;  /* the temporary beside it; NULL when the target is written in place */
};

/* Records path as a file this run reads or keeps, so that outfile_open refuses to write over
 * it; what says which ("the results store", "the gear file"). A path that does not exist yet
 * is matched by its folder and name. */
void outfile_protect(const char *path, const char *what);

/* Forgets one record of path by outfile_protect (a store that was closed; a store opened
 * twice stays recorded until it is closed twice). */
void outfile_forget(const char *path);

/* Opens path for writing as above, or stdout when path is NULL. Returns 0, or -1 with
 * "PATH: cannot write: reason" or "PATH: is WHAT this run reads; droptest will not write over
 * it" in err (nothing is left behind). */
int outfile_open(struct outfile *o, const char *path, char *err, size_t errlen);

/* The name of the file being written, for a library that opens it by name itself (PLplot):
 * the temporary, or the target written in place; NULL for stdout. */
const char *outfile_name(const struct outfile *o);

/* Closes o: when ok is set and every write, the flush to disk and the rename succeeded, the
 * file is in place; otherwise the temporary is removed. Returns 0, or -1 with "PATH: write
 * failed: reason" in err (only when ok was set). stdout is flushed, not closed; a failed
 * flush is "stdout: write failed: reason". */
int outfile_close(struct outfile *o, int ok, char *err, size_t errlen);

/* The folders above a file, made when missing (the file's path is checked already); a real
 * failure shows when the file is written. */
void outfile_make_parents(const char *path);

#endif
