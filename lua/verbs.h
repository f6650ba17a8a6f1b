/* verbs: the droptest command-line verbs. Each takes the arguments after the verb name
 * (argv[0] is the verb) and returns the process exit code: 0 ok, 1 a run failed, 2 bad
 * arguments or input. */
#ifndef DROPTEST_VERBS_H
#define DROPTEST_VERBS_H

#include <getopt.h>

#include "units.h"

enum { EXIT_OK = 0, EXIT_RUN_FAILED = 1, EXIT_BAD_INPUT = 2 };

int verb_simulate(int argc, char **argv);
int verb_sql(int argc, char **argv);
int verb_report(int argc, char **argv);
int verb_run(int argc, char **argv);
int verb_plot(int argc, char **argv);
int verb_merge(int argc, char **argv);
int verb_emulate(int argc, char **argv);
int verb_slurm(int argc, char **argv);

int verb_diff(int argc, char **argv);
int verb_check(int argc, char **argv);

/* Parses --units' value, si or imperial, into *sys; 0, or -1 with the message on stderr. */
int verb_parse_units(const char *verb, const char *text, enum units_system *sys);

/* Says on stderr that arg is an unknown or incomplete option of verb, with the nearest of
 * longopts ("did you mean '--sink'?"), then the usage. Returns EXIT_BAD_INPUT. */
int verb_unknown_option(const char *verb, const char *arg, const struct option *longopts,
                        const char *usage);

/* Parses a whole decimal number into *out; 0 on success, -1 (with a message on stderr naming
 * the verb, the option, the value and the unit expected) otherwise. */
int verb_parse_number(const char *verb, const char *option, const char *text, const char *unit,
                      double *out);

/* SIGINT and SIGTERM to handler (by sigaction, which keeps it installed), until the caller
 * sets them back with signal(SIG_DFL). */
void verb_catch_signals(void (*handler)(int));

/* Parses a quantity, a number with an optional unit ("12 ft/s"), through units_parse into *out
 * in SI unit si; 0 on success, -1 (with the message on stderr: the option, the value, the
 * unit given and the kind expected, or the known units) otherwise. */
int verb_parse_quantity(const char *verb, const char *option, const char *text, const char *si,
                        double *out);

#endif
