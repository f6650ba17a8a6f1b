/* droptest report: the Tables 3-4 comparison of a campaign, from the database. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "htmlpdf.h"
#include "outfile.h"
#include "progress.h"
#include "report.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest report [--db FILE] [--campaign NAME] [--sink V] [--reference SOURCE]\n"
    "                       [--metrics A,B,...] [--conditions all|ID,ID,...]\n"
    "                       [--format md|csv|tex|html|pdf] [--units si|imperial] [--out FILE]\n"
    "\n"
    "Prints the comparison table of each condition in the layout of the paper's Tables 3-4:\n"
    "a row per source, then the relative errors against the reference row. A sweep (runs\n"
    "that differ in sink speed, lift ratio, attitude, horizontal speed, drop mass, gear, rig\n"
    "or source) gets a summary first: a row per condition, the verdict matrix over the first\n"
    "two swept variables and (html) the sweep's figures; the Tables 3-4 then are those of the\n"
    "conditions with a measured or bench row, or those chosen, and a note says how many were\n"
    "left out. In CSV a sweep gives the summary, or with --sink/--conditions the tables.\n"
    "Failed runs follow, each with its condition and stored reason (in CSV only when every\n"
    "run failed); a campaign whose runs all failed is reported so, exit 0.\n"
    "\n"
    "  --db FILE           the database (default droptest.db)\n"
    "  --campaign NAME     the latest campaign of that name (default: the latest with runs)\n"
    "  --sink V            only the conditions at sink speed V, m/s (or \"10 ft/s\"), matched\n"
    "                      within 0.5 %; none there: the speeds the campaign has are listed\n"
    "  --reference SOURCE  the row the errors are taken against (default: the measured or\n"
    "                      bench row of each condition)\n"
    "  --metrics A,B,...   the summary's metrics (default: the five of Tables 3-4 and those\n"
    "                      the campaign's criteria check; docs/metrics.md lists them)\n"
    "  --conditions C      the Tables 3-4 of these conditions: all, or condition ids as the\n"
    "                      summary's Condition column gives them, comma-separated\n"
    "  --format F          md (default), csv, tex, html, or pdf: the HTML report printed by\n"
    "                      headless Chromium (which it needs: apt-get install chromium)\n"
    "  --units SYSTEM      si (default: mm, kN, J, m/s, kg) or imperial (in, lbf, ft-lbf,\n"
    "                      ft/s, lb: NIST SP 811's exact factors); the store stays SI\n"
    "  --out FILE          write to FILE (replaced whole, or left untouched on failure)\n"
    "  -h, --help          this help\n"
    "\n"
    "Exit codes: 0 ok, 2 bad arguments, no such campaign or runs, a database error, no\n"
    "browser for --format pdf, or one that failed or took over $DROPTEST_PDF_TIMEOUT s (120);\n"
    "130, 143: SIGINT, SIGTERM while the browser printed.\n";

/* The HTML report printed to PDF (htmlpdf.h) into out, through a folder of its own. */
static int report_pdf(struct store *s, const struct report_options *o, FILE *out, int *interrupted,
                      char *err, size_t errlen)
{
    const char *tmp = getenv("TMPDIR");
    char dir[1024], html[1100], pdf[1100];
    snprintf(dir, sizeof dir, "%s/droptest-pdf-XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(dir)) {
        snprintf(err, errlen, "%s: cannot make a temporary folder: %s", dir, strerror(errno));
        return -1;
    }
    snprintf(html, sizeof html, "%s/report.html", dir);
    snprintf(pdf, sizeof pdf, "%s/report.pdf", dir);
    FILE *f = fopen(html, "w");
    int rc = f ? report_write(s, o, f, err, errlen) : -1;
    if (!f) snprintf(err, errlen, "%s: %s", html, strerror(errno));
    if (f && fclose(f) != 0 && rc == 0) {
        snprintf(err, errlen, "%s: write failed: %s", html, strerror(errno));
        rc = -1;
    }
    if (rc == 0) rc = htmlpdf_print(html, pdf, interrupted, err, errlen);
    FILE *in = rc == 0 ? fopen(pdf, "rb") : NULL;
    if (rc == 0 && !in) {
        snprintf(err, errlen, "%s: %s", pdf, strerror(errno));
        rc = -1;
    }
    char buf[65536];
    for (size_t n; in && (n = fread(buf, 1, sizeof buf, in)) > 0;)
        if (fwrite(buf, 1, n, out) != n) break; /* outfile_close tells a failed write */
    if (in) fclose(in);
    remove(html);
    remove(pdf);
    rmdir(dir);
    return rc;
}

int verb_report(int argc, char **argv)
{
    static const struct option longopts[] = {{"db", required_argument, NULL, 'd'},
                                             {"campaign", required_argument, NULL, 'c'},
                                             {"sink", required_argument, NULL, 's'},
                                             {"reference", required_argument, NULL, 'r'},
                                             {"format", required_argument, NULL, 'f'},
                                             {"out", required_argument, NULL, 'o'},
                                             {"metrics", required_argument, NULL, 'm'},
                                             {"conditions", required_argument, NULL, 'C'},
                                             {"units", required_argument, NULL, 'u'},
                                             {"help", no_argument, NULL, 'h'},
                                             {NULL, 0, NULL, 0}};
    const char *path = STORE_DEFAULT_PATH, *out_path = NULL;
    int pdf = 0;
    struct report_options o = {.sink = NAN, .format = REPORT_MD};
    int64_t conditions[256];
    optind = 1;
    opterr = 0;
    int ch;
    while ((ch = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'd': path = optarg; break;
        case 'c': o.campaign = optarg; break;
        case 's':
            if (verb_parse_quantity("report", "--sink", optarg, "m/s", &o.sink))
                return EXIT_BAD_INPUT;
            break;
        case 'r': o.reference = optarg; break;
        case 'f':
            pdf = strcmp(optarg, "pdf") == 0;
            if (pdf) o.format = REPORT_HTML;
            if (!pdf && report_format_parse(optarg, &o.format)) {
                fprintf(stderr,
                        "droptest report: --format '%s': expected md, csv, tex, html or pdf\n",
                        optarg);
                return EXIT_BAD_INPUT;
            }
            break;
        case 'o': out_path = optarg; break;
        case 'u':
            if (verb_parse_units("report", optarg, &o.units)) return EXIT_BAD_INPUT;
            break;
        case 'm': o.metrics = optarg; break;
        case 'C':
            if (strcmp(optarg, "all") == 0) {
                o.all_conditions = 1;
                break;
            }
            for (const char *p = optarg; *p;) {
                char *end;
                long long id = strtoll(p, &end, 10);
                if (end == p || (*end && *end != ',') || id < 1 ||
                    o.nconditions == (int)(sizeof conditions / sizeof conditions[0])) {
                    fprintf(stderr,
                            "droptest report: --conditions '%s': expected all, or at most %d "
                            "condition ids (positive integers) separated by commas\n",
                            optarg, (int)(sizeof conditions / sizeof conditions[0]));
                    return EXIT_BAD_INPUT;
                }
                conditions[o.nconditions++] = id;
                p = *end ? end + 1 : end;
            }
            o.conditions = conditions;
            break;
        case 'h': fputs(usage, stdout); return EXIT_OK;
        default: return verb_unknown_option("report", argv[optind - 1], longopts, usage);
        }
    }
    if (optind < argc) {
        fprintf(stderr, "droptest report: unexpected argument '%s'\n", argv[optind]);
        return EXIT_BAD_INPUT;
    }
    char err[2200];
    if (pdf && !out_path && isatty(STDOUT_FILENO)) {
        fputs("droptest report: --format pdf: a PDF is not for the terminal: --out FILE.pdf\n",
              stderr);
        return EXIT_BAD_INPUT;
    }
    struct store *s;
    if (store_open(&s, path, STORE_READ_ONLY, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "droptest report: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    struct outfile out;
    if (outfile_open(&out, out_path, err, sizeof err)) {
        fprintf(stderr, "droptest report: --out %s\n", err);
        store_close(s);
        return EXIT_BAD_INPUT;
    }
    struct progress bar;
    /* not over a report coming out on the same terminal */
    progress_begin(&bar, isatty(STDERR_FILENO) && (out_path || !isatty(STDOUT_FILENO)),
                   "conditions", 0);
    o.progress = progress_report;
    o.progress_user = &bar;
    int interrupted = 0;
    int rc = pdf ? report_pdf(s, &o, out.f, &interrupted, err, sizeof err)
                 : report_write(s, &o, out.f, err, sizeof err);
    store_close(s);
    if (outfile_close(&out, rc == 0, err, sizeof err)) rc = -1;
    if (rc) {
        fprintf(stderr, "droptest report: %s\n", err);
        return interrupted ? 128 + interrupted : EXIT_BAD_INPUT; /* 130 SIGINT, 143 SIGTERM */
    }
    return EXIT_OK;
}
