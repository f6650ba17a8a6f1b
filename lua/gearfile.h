/* gearfile: reads a gear file, a Lua file that returns a table (docs/gear-file.md), in the
 * sandbox, and turns it into a checked struct gear. */
#ifndef DROPTEST_GEARFILE_H
#define DROPTEST_GEARFILE_H

#include <stddef.h>

#include <lua.h>

#include "gear.h"

/* Loads the gear file at path into *g. Returns 0, or -1 with a message in err that starts
 * with the file's path and names the line (Lua errors) or the parameter, its value, its unit
 * and what was expected; *g then owns nothing. */
int gearfile_load(const char *path, struct gear *g, char *err, size_t errlen);

/* Converts the gear table at index idx of L into *g, naming `source` in messages.
 * Same contract as gearfile_load. */
int gearfile_from_table(lua_State *L, int idx, const char *source, struct gear *g, char *err,
                        size_t errlen);

#endif
