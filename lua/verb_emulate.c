/* droptest emulate: the virtual rig (the sim driver: its physics, imperfections and faults)
 * served as a Modbus TCP rig controller through a register map, with the controller's
 * watchdog, for the modbus driver to be tested against (docs/bench.md). */
#define _POSIX_C_SOURCE 200809L

#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fields.h"
#include "gearfile.h"
#include "mapfile.h"
#include "rigfile.h"
#include "verbs.h"

static const char usage[] =
    "usage: droptest emulate --map MAP.lua --port P [--seed S] [--host 127.0.0.1]\n"
    "                        [--timeout S]\n"
    "\n"
    "Serves the virtual rig (the sim driver's physics, imperfections and faults, as the\n"
    "map's emulator section sets them) as a Modbus TCP rig controller through the register\n"
    "map MAP.lua, until SIGINT or SIGTERM. A fresh virtual rig, seeded as the sim driver's,\n"
    "starts with each session (a connection to a safe rig that nobody holds). Its watchdog:\n"
    "when the heartbeat stops for longer than the map's watchdog time, the rig is vented and\n"
    "lowered by itself, and says so on standard error, as it says every command it carries\n"
    "out. Prints 'droptest emulate: listening on HOST:PORT' on standard output when ready.\n"
    "\n"
    "  --map FILE     the register map (docs/bench.md), with its emulator section\n"
    "  --port P       the TCP port; 0 picks a free one (printed)\n"
    "  --seed S       the virtual rig's seed (default: the map's, else 1)\n"
    "  --host ADDR    the address to listen on (default 127.0.0.1, the loopback)\n"
    "  --timeout S    the controller's bound of each operation, s (default 60)\n"
    "  -h, --help     this help\n"
    "\n"
    "Exit codes: 0 never (it serves until stopped), 2 bad arguments, a map, gear or rig file\n"
    "that does not load, a port that cannot be listened on; 130 after SIGINT, 143 after\n"
    "SIGTERM, the rig made safe first.\n";

static volatile sig_atomic_t stop;

static void on_signal(int sig)
{
    stop = sig;
}

struct rig_source {
    struct gear gear;
    struct rig rig;
    struct bench_sim_params sim;
    const char *name;
};

static int make_rig(void *ctx, const struct bench_driver **d, void **self, char *err, size_t errlen)
{
    struct rig_source *s = ctx;
    return bench_sim_new(&s->gear, &s->rig, &s->sim, s->name, d, self, err, errlen);
}

int verb_emulate(int argc, char **argv)
{
    static const struct option longopts[] = {{"map", required_argument, NULL, 'm'},
                                             {"port", required_argument, NULL, 'p'},
                                             {"seed", required_argument, NULL, 's'},
                                             {"host", required_argument, NULL, 'H'},
                                             {"timeout", required_argument, NULL, 't'},
                                             {"help", no_argument, NULL, 'h'},
                                             {NULL, 0, NULL, 0}};
    const char *map_path = NULL, *host = "127.0.0.1";
    double port = -1, seed = -1, timeout = 60.0;
    int have_port = 0;
    optind = 1;
    opterr = 0;
    int ch;
    while ((ch = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (ch) {
        case 'm': map_path = optarg; break;
        case 'H': host = optarg; break;
        case 'p':
            if (verb_parse_number("emulate", "--port", optarg, "a TCP port", &port))
                return EXIT_BAD_INPUT;
            have_port = 1;
            break;
        case 's':
            if (verb_parse_number("emulate", "--seed", optarg, "a whole number", &seed))
                return EXIT_BAD_INPUT;
            break;
        case 't':
            if (verb_parse_number("emulate", "--timeout", optarg, "s", &timeout))
                return EXIT_BAD_INPUT;
            break;
        case 'h': fputs(usage, stdout); return EXIT_OK;
        default:
            fprintf(stderr, "droptest emulate: unknown option '%s'\n%s", argv[optind - 1], usage);
            return EXIT_BAD_INPUT;
        }
    }
    if (optind < argc || !map_path || !have_port) {
        fprintf(stderr, "droptest emulate: expected --map FILE and --port P\n%s", usage);
        return EXIT_BAD_INPUT;
    }
    if (!(port >= 0 && port <= 65535) || port != (int)port) {
        fprintf(stderr, "droptest emulate: --port %g: expected a TCP port, 0 to 65535\n", port);
        return EXIT_BAD_INPUT;
    }
    if (seed != -1 && (seed != (double)(uint64_t)seed || seed < 0 || seed > 9007199254740992.0)) {
        fprintf(stderr, "droptest emulate: --seed %g: expected a whole number >= 0\n", seed);
        return EXIT_BAD_INPUT;
    }
    if (!(timeout > 0.0) || timeout > 86400.0) {
        fprintf(stderr, "droptest emulate: --timeout %g s: expected above 0 s, up to a day\n",
                timeout);
        return EXIT_BAD_INPUT;
    }
    static struct bench_mb_map map;
    static struct mapfile_emulator em;
    static struct rig_source src;
    char err[2048];
    if (mapfile_load(map_path, &map, &em, err, sizeof err) ||
        gearfile_load(em.gear, &src.gear, err, sizeof err) ||
        rigfile_load(em.rig, &src.rig, err, sizeof err)) {
        fprintf(stderr, "droptest emulate: %s\n", fields_term(err, sizeof err, err, 1));
        gear_free(&src.gear);
        return EXIT_BAD_INPUT;
    }
    src.sim = em.sim;
    if (seed >= 0) src.sim.seed = (uint64_t)seed;
    src.name = map.name;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN); /* a client gone mid-reply is a closed connection, not our end */
    struct bench_emulator *e;
    int bound = 0, rc = EXIT_BAD_INPUT;
    if (bench_emulate_new(&e, &map, make_rig, &src, timeout, host, (int)port, &bound, err,
                          sizeof err) == 0) {
        printf("droptest emulate: listening on %s:%d\n", host, bound);
        fflush(stdout);
        fprintf(stderr, "droptest emulate: %s, seed %llu, watchdog %g s, on %s:%d\n", map.name,
                (unsigned long long)src.sim.seed, map.watchdog, host, bound);
        if (bench_emulate_serve(e, &stop, stderr, err, sizeof err) == 0)
            rc = 128 + (int)stop;
        else
            fprintf(stderr, "droptest emulate: %s\n", err);
        bench_emulate_free(e);
    } else {
        fprintf(stderr, "droptest emulate: %s\n", err);
    }
    gear_free(&src.gear);
    rig_free(&src.rig);
    return rc;
}
