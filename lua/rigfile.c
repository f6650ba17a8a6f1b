#include "rigfile.h"

#include <lauxlib.h>
#include <stdio.h>
#include <string.h>

#include "fields.h"
#include "outfile.h"

int rigfile_from_table(lua_State *L, int idx, const char *source, struct rig *r, char *err,
                       size_t errlen)
{
    struct fields rd = {L, source, err, errlen};
    idx = lua_absindex(L, idx);
    memset(r, 0, sizeof *r);
    if (lua_type(L, idx) != LUA_TTABLE)
        return fields_fail(&rd, "a rig file must return a table, not a %s", luaL_typename(L, idx));
    int rc = -1;
    if (fields_read(&rd, idx, rig_fields, r)) goto out;
    char msg[400];
    if (rig_check(r, msg, sizeof msg)) {
        rc = fields_fail(&rd, "%s", msg);
        goto out;
    }
    rc = 0;
out:
    if (rc) rig_free(r);
    return rc ? -1 : 0;
}

static int from_table(lua_State *L, int idx, const char *source, void *out, char *err,
                      size_t errlen)
{
    return rigfile_from_table(L, idx, source, out, err, errlen);
}

int rigfile_load(const char *path, struct rig *r, char *err, size_t errlen)
{
    memset(r, 0, sizeof *r);
    outfile_protect(path, "the rig file"); /* no output of this run replaces it */
    return fields_load(path, from_table, r, err, errlen);
}
