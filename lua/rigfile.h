/* rigfile: reads a rig file, a Lua file that returns a table (docs/rig-file.md), in the
 * sandbox, and turns it into a checked struct rig. */
#ifndef DROPTEST_RIGFILE_H
#define DROPTEST_RIGFILE_H

#include <stddef.h>

#include <lua.h>

#include "rig.h"

/* Loads the rig file at path into *r. Returns 0, or -1 with a message in err that starts with
 * the file's path and names the line (Lua errors) or the parameter, its value, its unit and
 * what was expected; *r then owns nothing. */
int rigfile_load(const char *path, struct rig *r, char *err, size_t errlen);

/* Converts the rig table at index idx of L into *r, naming `source` in messages. Same contract
 * as rigfile_load. */
int rigfile_from_table(lua_State *L, int idx, const char *source, struct rig *r, char *err,
                       size_t errlen);

#endif
