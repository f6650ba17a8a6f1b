#include "gearfile.h"

#include <lauxlib.h>
#include <stdio.h>
#include <string.h>

#include "fields.h"
#include "outfile.h"

int gearfile_from_table(lua_State *L, int idx, const char *source, struct gear *g, char *err,
                        size_t errlen)
{
    struct fields rd = {L, source, err, errlen};
    idx = lua_absindex(L, idx);
    memset(g, 0, sizeof *g);
    if (lua_type(L, idx) != LUA_TTABLE) {
        fields_fail(&rd, "a gear file must return a table, not a %s", luaL_typename(L, idx));
        return -1;
    }
    int rc = -1;
    if (fields_read(&rd, idx, gear_fields, g)) goto out;
    char msg[400];
    if (gear_check(g, msg, sizeof msg)) {
        rc = fields_fail(&rd, "%s", msg);
        goto out;
    }
    rc = 0;
out:
    if (rc) gear_free(g);
    return rc;
}

static int from_table(lua_State *L, int idx, const char *source, void *out, char *err,
                      size_t errlen)
{
    return gearfile_from_table(L, idx, source, out, err, errlen);
}

int gearfile_load(const char *path, struct gear *g, char *err, size_t errlen)
{
    memset(g, 0, sizeof *g);
    outfile_protect(path, "the gear file"); /* no output of this run replaces it */
    return fields_load(path, from_table, g, err, errlen);
}
