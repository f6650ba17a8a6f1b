/* droptest diff: two campaigns, or two gear variants, side by side from the database. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diff.h"
#include "outfile.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest diff [--db FILE] [--db-b FILE] A B [--gear-a NAME] [--gear-b NAME]\n"
    "                     [--metrics A,B,...|all] [--format md|csv|json] [--units si|imperial]\n"
    "                     [--out FILE]\n"
    "\n"
    "Puts campaign B beside campaign A, condition by condition: the runs of the same source\n"
    "(model) at the same sink speed, lift ratio, drop mass, attitude and horizontal speed are\n"
    "matched (the latest successful run of each), and each figure is printed with both values,\n"
    "B - A with its unit and (B - A) / |A| in %. The verdicts that changed follow (a criterion\n"
    "that passed on one side and failed, or was not checked, on the other), then the conditions\n"
    "only one side has. A and B are campaign ids (the sql verb's campaign_id) or names (the\n"
    "latest campaign of that name); the same campaign twice with --gear-a and --gear-b compares\n"
    "two gear variants it ran; a side that ran several gears is matched gear by gear, by name.\n"
    "\n"
    "  --db FILE         the database of A (default droptest.db), and of B unless --db-b\n"
    "  --db-b FILE       the database of B\n"
    "  --gear-a NAME     only A's runs of this gear (its name as `sql` shows it)\n"
    "  --gear-b NAME     only B's runs of this gear\n"
    "  --metrics M       the figures compared: metric keys, comma-separated, or all (default:\n"
    "                    the five of Tables 3-4; docs/metrics.md lists them)\n"
    "  --format F        md (default), csv (a row per condition and figure, then a row per\n"
    "                    unmatched run) or json (one document, SI units)\n"
    "  --units SYSTEM    si (default: mm, kN, J) or imperial (in, lbf, ft-lbf, ft/s, lb)\n"
    "  --out FILE        write to FILE (replaced whole, or left untouched on failure)\n"
    "  -h, --help        this help\n"
    "\n"
    "Exit codes: 0 ok (whatever the differences), 2 bad arguments, no such campaign or metric,\n"
    "a database error.\n";

int verb_diff(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"db", required_argument, NULL, 'd'},      {"db-b", required_argument, NULL, 'D'},
        {"gear-a", required_argument, NULL, 'g'},  {"gear-b", required_argument, NULL, 'G'},
        {"metrics", required_argument, NULL, 'm'}, {"format", required_argument, NULL, 'f'},
        {"units", required_argument, NULL, 'u'},   {"out", required_argument, NULL, 'o'},
        {"help", no_argument, NULL, 'h'},          {NULL, 0, NULL, 0}};
    const char *path = STORE_DEFAULT_PATH, *path_b = NULL, *out_path = NULL;
    struct diff_side a = {0}, b = {0};
    struct diff_options o = {.format = DIFF_MD};
    optind = 1;
    opterr = 0;
    int ch;
    while ((ch = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'd': path = optarg; break;
        case 'D': path_b = optarg; break;
        case 'g': a.gear = optarg; break;
        case 'G': b.gear = optarg; break;
        case 'm': o.metrics = optarg; break;
        case 'f':
            if (diff_format_parse(optarg, &o.format)) {
                fprintf(stderr, "droptest diff: --format '%s': expected md, csv or json\n", optarg);
                return EXIT_BAD_INPUT;
            }
            break;
        case 'u':
            if (verb_parse_units("diff", optarg, &o.units)) return EXIT_BAD_INPUT;
            break;
        case 'o': out_path = optarg; break;
        case 'h': fputs(usage, stdout); return EXIT_OK;
        default: return verb_unknown_option("diff", argv[optind - 1], longopts, usage);
        }
    }
    if (argc - optind != 2) {
        fprintf(stderr, "droptest diff: expected two campaigns, A and B (ids or names), got %d\n%s",
                argc - optind, usage);
        return EXIT_BAD_INPUT;
    }
    a.campaign = argv[optind];
    b.campaign = argv[optind + 1];
    char err[2200];
    if (store_open(&a.store, path, STORE_READ_ONLY, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "droptest diff: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    b.store = a.store;
    if (path_b && store_open(&b.store, path_b, STORE_READ_ONLY, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "droptest diff: --db-b %s\n", err);
        store_close(a.store);
        return EXIT_BAD_INPUT;
    }
    struct outfile out;
    int rc = -1;
    if (outfile_open(&out, out_path, err, sizeof err) == 0) {
        rc = diff_write(&a, &b, &o, out.f, err, sizeof err);
        if (outfile_close(&out, rc == 0, err, sizeof err)) rc = -1;
    }
    if (b.store != a.store) store_close(b.store);
    store_close(a.store);
    if (rc) {
        fprintf(stderr, "droptest diff: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    return EXIT_OK;
}
