/* lbench: the droptest.bench Lua module (bench.open, bench.check), the "droptest.Bench" and
 * "droptest.Record" userdata, and what the campaign host needs of them to carry out a drop
 * test (docs/lua-api.md). */
#ifndef DROPTEST_LBENCH_H
#define DROPTEST_LBENCH_H

#include <stddef.h>

#include <lua.h>

#include "bench.h"
#include "modbus.h"
#include "host.h"

#define LBENCH_BENCH  "droptest.Bench"
#define LBENCH_RECORD "droptest.Record"

struct lgear;
struct lrig;
struct progress;

/* What bench.open takes, read from a Lua table. */
struct lbench_spec {
    char driver[16];
    char name[128];
    double timeout;              /* s */
    struct bench_sim_params sim; /* sim */
    struct lgear *gear;          /* sim */
    struct lrig *rig;            /* sim */
    char file[1100];             /* replay, resolved by host_path */
    char host[256];              /* modbus: the controller's address */
    int port, unit, retries;     /* modbus */
    struct bench_mb_map map;     /* modbus: the register map, read from its file */
};

struct fields;

/* The virtual rig's settings of the table at idx into p (defaults already there): seed,
 * attitude, horizontal_speed, limits, imperfections, faults, as bench.open's sim driver
 * takes them. Returns 0, or -1 with rd's err. */
int lbench_sim_options(struct fields *rd, int idx, struct bench_sim_params *p);

/* Reads the spec at idx. Returns 0, or -1 with err naming the field, its unit and what was
 * expected. */
int lbench_spec(lua_State *L, int idx, struct lbench_spec *s, char *err, size_t errlen);

/* Pushes a Bench opened from the spec. Returns 0, or -1 with err (nothing pushed). */
int lbench_open(lua_State *L, const struct lbench_spec *s, char *err, size_t errlen);

/* The open bench of the Bench at idx, or NULL (not a Bench, or closed). */
struct bench *lbench_get(lua_State *L, int idx);

/* The Bench at idx, open, or a raised argument error. */
struct bench *lbench_check(lua_State *L, int idx);

/* Returns the Bench at idx to its safe state and closes it, as its __close does. */
void lbench_close(lua_State *L, int idx);

/* Marks the Bench at idx as the host's (held 1) for a drop test, which the script may use but
 * not close, or gives it back (0). */
void lbench_hold(lua_State *L, int idx, int held);

/* Shows the driver calls of the Bench at idx on bar (progress_text: the step, what it waits
 * for, the last reading), each line starting with prefix; bar NULL: none. The bench's close
 * lets bar go. */
void lbench_progress(lua_State *L, int idx, struct progress *bar, const char *prefix);

/* Pushes a Record owning *r (r is emptied). */
void lbench_push_record(lua_State *L, struct bench_record *r);

/* The record of the Record at idx, or NULL. */
struct bench_record *lbench_record(lua_State *L, int idx);

/* The module's luaopen: pushes the droptest.bench table. */
int luaopen_droptest_bench(lua_State *L);

#endif
