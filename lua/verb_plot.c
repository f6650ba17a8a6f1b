/* droptest plot: the load-stroke diagrams of Figs. 9-12, time histories and sweeps, drawn from
 * the database's stored runs into an SVG, PNG or PDF file. */
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plot.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest plot [--db FILE] (--run ID ... | --campaign NAME [--sink V])\n"
    "                     --kind load-stroke|time|sweep|contour --out FILE.svg|.png|.pdf\n"
    "\n"
    "Draws stored runs: one curve per run, the legend naming its source and condition.\n"
    "\n"
    "  --db FILE           the database (default droptest.db)\n"
    "  --run ID            a run to draw (repeat for more); or\n"
    "  --campaign NAME     the latest run of each source and condition of the campaign's\n"
    "                      latest execution (default: the latest campaign)\n"
    "  --sink V            only the conditions at sink speed V, m/s\n"
    "  --kind K            load-stroke: strut force against stroke and tire force against CG\n"
    "                      displacement (the paper's Figs. 9-12); time: channels against time;\n"
    "                      sweep: a metric against a condition variable across the campaign,\n"
    "                      a line per value of the other swept one; contour: a metric over\n"
    "                      the two swept condition variables\n"
    "  --channels A,B,...  time: the channels (default strut_force,tire_force,lift)\n"
    "  --metric M          sweep, contour: the metric (default max_tire_force)\n"
    "  --x VAR             sweep: the condition variable (default sink_speed)\n"
    "  --title TEXT        the title (default: from the kind)\n"
    "  --units SYSTEM      the axes in si (default: mm, kN, kJ, MPa) or imperial (in, lbf,\n"
    "                      ft-lbf, psi: NIST SP 811's exact factors)\n"
    "  --out FILE          the file; its suffix picks SVG, PNG or PDF. Written whole or not\n"
    "                      at all\n"
    "  -h, --help          this help\n"
    "\n"
    "Exit codes: 0 ok, 2 bad arguments, an unknown run, kind, channel or metric, a run without\n"
    "a stored time history, nothing to draw, a file that cannot be written.\n";

int verb_plot(int argc, char **argv)
{
    static const struct option longopts[] = {{"db", required_argument, NULL, 'd'},
                                             {"run", required_argument, NULL, 'r'},
                                             {"campaign", required_argument, NULL, 'c'},
                                             {"sink", required_argument, NULL, 's'},
                                             {"kind", required_argument, NULL, 'k'},
                                             {"channels", required_argument, NULL, 'C'},
                                             {"metric", required_argument, NULL, 'm'},
                                             {"x", required_argument, NULL, 'x'},
                                             {"title", required_argument, NULL, 't'},
                                             {"out", required_argument, NULL, 'o'},
                                             {"units", required_argument, NULL, 'u'},
                                             {"help", no_argument, NULL, 'h'},
                                             {NULL, 0, NULL, 0}};
    const char *path = STORE_DEFAULT_PATH, *out = NULL;
    int64_t runs[PLOT_MAX_RUNS];
    char channel_text[512] = "";
    const char *channels[PLOT_MAX_CHANNELS + 1];
    struct plot_request rq = {.sink = NAN, .lift = NAN};
    int have_kind = 0;
    optind = 1;
    opterr = 0;
    int ch;
    while ((ch = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'd': path = optarg; break;
        case 'r': {
            char *end;
            errno = 0;
            long long id = strtoll(optarg, &end, 10);
            if (errno || end == optarg || *end || id <= 0) {
                fprintf(stderr, "droptest plot: --run '%s': expected a run id (a number)\n",
                        optarg);
                return EXIT_BAD_INPUT;
            }
            if (rq.nruns == PLOT_MAX_RUNS) {
                fprintf(stderr, "droptest plot: at most %d runs in one plot\n", PLOT_MAX_RUNS);
                return EXIT_BAD_INPUT;
            }
            runs[rq.nruns++] = id;
            rq.runs = runs;
            break;
        }
        case 'c': rq.campaign = optarg; break;
        case 's':
            if (verb_parse_quantity("plot", "--sink", optarg, "m/s", &rq.sink))
                return EXIT_BAD_INPUT;
            break;
        case 'k':
            if (plot_kind_parse(optarg, &rq.kind)) {
                fprintf(stderr, "droptest plot: --kind '%s': expected load-stroke, time or sweep\n",
                        optarg);
                return EXIT_BAD_INPUT;
            }
            have_kind = 1;
            break;
        case 'C': snprintf(channel_text, sizeof channel_text, "%s", optarg); break;
        case 'm': rq.metric = optarg; break;
        case 'x': rq.x = optarg; break;
        case 't': rq.title = optarg; break;
        case 'o': out = optarg; break;
        case 'u':
            if (verb_parse_units("plot", optarg, &rq.units)) return EXIT_BAD_INPUT;
            break;
        case 'h': fputs(usage, stdout); return EXIT_OK;
        default: return verb_unknown_option("plot", argv[optind - 1], longopts, usage);
        }
    }
    if (optind < argc) {
        fprintf(stderr, "droptest plot: unexpected argument '%s'\n", argv[optind]);
        return EXIT_BAD_INPUT;
    }
    if (!have_kind || !out) {
        fprintf(stderr, "droptest plot: --kind and --out are required\n%s", usage);
        return EXIT_BAD_INPUT;
    }
    if (rq.runs && (rq.campaign || isfinite(rq.sink))) {
        fprintf(stderr, "droptest plot: give --run, or --campaign and --sink, not both\n");
        return EXIT_BAD_INPUT;
    }
    if (rq.kind == PLOT_SWEEP && rq.runs) {
        fprintf(stderr, "droptest plot: a sweep is of a campaign: give --campaign, not --run\n");
        return EXIT_BAD_INPUT;
    }
    if (*channel_text) {
        for (char *tok = strtok(channel_text, ","); tok; tok = strtok(NULL, ",")) {
            if (rq.nchannels == PLOT_MAX_CHANNELS) {
                fprintf(stderr, "droptest plot: --channels: at most %d\n", PLOT_MAX_CHANNELS);
                return EXIT_BAD_INPUT;
            }
            channels[rq.nchannels++] = tok;
        }
        rq.channels = channels;
    }
    char err[2400];
    struct store *s;
    if (store_open(&s, path, STORE_READ_ONLY, STORE_BUSY_MS, err, sizeof err)) {
        fprintf(stderr, "droptest plot: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    int rc = plot_write(s, &rq, out, err, sizeof err);
    store_close(s);
    if (rc) {
        fprintf(stderr, "droptest plot: %s\n", err);
        return EXIT_BAD_INPUT;
    }
    return EXIT_OK;
}
