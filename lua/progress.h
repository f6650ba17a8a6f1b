/* progress: the progress line of a long phase (runs, a calibration's or a design's
 * evaluations, a report's conditions) on stderr, rewritten in place, only when it is a
 * terminal; the caller says whether (struct campaign's progress, isatty). */
#ifndef DROPTEST_PROGRESS_H
#define DROPTEST_PROGRESS_H

struct progress {
    int on;            /* print at all */
    const char *what;  /* "runs", "evaluations", "conditions"; NULL: progress_text's line */
    int total;         /* 0: not known ahead */
    double t0, shown;  /* s: the phase's start, the line's last printing */
    int printed;       /* a line is on the terminal */
    int done, pending; /* the last update, and whether it is not shown yet */
    char extra[160];
};

/* Starts a phase of total steps (0: unknown) named what; nothing printed yet. */
void progress_begin(struct progress *p, int on, const char *what, int total);

/* The line after done steps, with an ETA when the total is known and extra (or NULL) after it;
 * printed at most ten times a second, and always at the last step and at the end. */
void progress_update(struct progress *p, int done, const char *extra);

/* The line is `line` itself (a drop test's wait: the step, what it waits for, the last
 * reading), cut at the terminal's width, instead of a count; at most ten times a second. */
void progress_text(struct progress *p, const char *line);

/* Erases the line (when one is shown) so that a message can take its place; the next update
 * draws it again. */
void progress_clear(struct progress *p);

/* Ends the phase's line: its last update shown, then a newline (when anything was printed). */
void progress_end(struct progress *p);

/* report_options' progress function, user a struct progress begun by the caller: the
 * conditions written, the line ended at the last call (done = total). */
void progress_report(void *user, int done, int total);

#endif
