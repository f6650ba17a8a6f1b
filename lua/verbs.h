/* verbs: the droptest command-line verbs. Each takes the arguments after the verb name
 * (argv[0] is the verb) and returns the process exit code: 0 ok, 1 a run failed, 2 bad
 * arguments or input. */
#ifndef DROPTEST_VERBS_H
#define DROPTEST_VERBS_H

enum { EXIT_OK = 0, EXIT_RUN_FAILED = 1, EXIT_BAD_INPUT = 2 };

int verb_simulate(int argc, char **argv);
int verb_sql(int argc, char **argv);
int verb_report(int argc, char **argv);
int verb_run(int argc, char **argv);
int verb_plot(int argc, char **argv);
int verb_merge(int argc, char **argv);
int verb_emulate(int argc, char **argv);
int verb_slurm(int argc, char **argv);

/* Parses a whole decimal number into *out; 0 on success, -1 (with a message on stderr naming
 * the verb, the option, the value and the unit expected) otherwise. */
int verb_parse_number(const char *verb, const char *option, const char *text, const char *unit,
                      double *out);

/* SIGINT and SIGTERM to handler (by sigaction, which keeps it installed), until the caller
 * sets them back with signal(SIG_DFL). */
void verb_catch_signals(void (*handler)(int));

#endif
