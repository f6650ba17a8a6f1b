/* droptest: landing-gear drop-test campaigns. main() dispatches to the verbs. */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "names.h"
#include "verbs.h"

static const struct verb {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} verbs[] = {
    {"simulate", verb_simulate, "drop a gear once with a model and print its figures"},
    {"run", verb_run, "carry out a campaign script and store everything"},
    {"sql", verb_sql, "query the results store with SQL"},
    {"report", verb_report, "print the Tables 3-4 comparison of a campaign"},
    {"plot", verb_plot, "draw load-stroke diagrams, time histories and sweeps"},
    {"merge", verb_merge, "bring the stores of a campaign's shards (run --shard) into one"},
    {"emulate", verb_emulate, "serve the virtual rig as a Modbus TCP rig controller"},
    {"slurm", verb_slurm, "run a campaign in shards on a Slurm cluster, merged into one store"},
    {"diff", verb_diff,
     "put two campaigns (or gear variants) side by side, condition by condition"},
    {"check", verb_check, "validate gear, rig, campaign and record files without running them"},
    {NULL, NULL, NULL},
};

static void usage(FILE *f)
{
    fputs("usage: droptest VERB [options]      droptest VERB --help for a verb's options\n"
          "       droptest --version           print the version\n\n"
          "verbs:\n",
          f);
    for (const struct verb *v = verbs; v->name; v++)
        fprintf(f, "  %-10s %s\n", v->name, v->summary);
    fputs("\nExit codes (docs/cli.md): 0 ok; 1 simulate's run failed, or run's criterion or drop\n"
          "test failed; 2 bad arguments or input (an option, a file, the database, SQL); 3 run's\n"
          "runs failed (wins over 1); 124 the watchdog ended work that went on 2 s past its time\n"
          "limit; 130 run interrupted by SIGINT (Ctrl-C), 143 by SIGTERM (a second signal ends at\n"
          "once, with the same code).\n",
          f);
}

/* The verb's exit code, or 2 when what it printed did not all reach standard output (a full
 * disk behind a redirection, /dev/full): said once here for every verb. A verb that failed
 * keeps its own code. */
static int stdout_checked(const char *verb, int rc)
{
    errno = 0;
    int e = fflush(stdout) != 0 ? errno : 0;
    if (!e && !ferror(stdout)) return rc;
    /* a write that failed earlier left no reason behind */
    fprintf(stderr, "droptest %s: standard output: write failed: %s\n", verb,
            e ? strerror(e) : "part of what was printed was lost");
    return rc == EXIT_OK ? EXIT_BAD_INPUT : rc;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return EXIT_BAD_INPUT;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 ||
        strcmp(argv[1], "help") == 0) {
        if (argc > 2 && strcmp(argv[1], "help") == 0) {
            for (const struct verb *v = verbs; v->name; v++) {
                if (strcmp(v->name, argv[2]) == 0) {
                    char help[] = "--help";
                    char *args[] = {argv[2], help, NULL};
                    return stdout_checked(v->name, v->run(2, args));
                }
            }
        }
        usage(stdout);
        return EXIT_OK;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("droptest %s\n", DROPTEST_VERSION);
        return EXIT_OK;
    }
    for (const struct verb *v = verbs; v->name; v++)
        if (strcmp(v->name, argv[1]) == 0)
            return stdout_checked(v->name, v->run(argc - 1, argv + 1));
    const char *known[sizeof verbs / sizeof verbs[0]];
    size_t n = 0;
    for (const struct verb *v = verbs; v->name; v++)
        known[n++] = v->name;
    known[n] = NULL;
    char hint[96];
    fprintf(stderr, "droptest: unknown verb '%s'%s\n", argv[1],
            names_hint(hint, sizeof hint, argv[1], known));
    usage(stderr);
    return EXIT_BAD_INPUT;
}
