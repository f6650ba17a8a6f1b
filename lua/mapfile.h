/* mapfile: a register map file (Lua, run in the sandbox as gear and rig files are) read into
 * the plain struct the modbus driver and the emulator take (core/bench/modbus.h,
 * docs/bench.md "Writing a register map"). Every error names the map file, the line and the
 * field. */
#ifndef DROPTEST_MAPFILE_H
#define DROPTEST_MAPFILE_H

#include <stddef.h>

#include "modbus.h"

/* What the map's `emulator` section tells droptest emulate: the gear and rig files (paths
 * resolved against the map's folder) and the virtual rig's settings. */
struct mapfile_emulator {
    char gear[1100], rig[1100];
    struct bench_sim_params sim; /* the map's limits, the section's seed and faults */
};

/* Loads the map file at path into m, and its emulator section into em (NULL: not wanted; a
 * map without the section then loads). Returns 0, or -1 with err naming file, line and field. */
int mapfile_load(const char *path, struct bench_mb_map *m, struct mapfile_emulator *em, char *err,
                 size_t errlen);

#endif
