#include "units.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "names.h"

/* NIST SP 811 (2008), Appendix B.8-B.9: the exact definitions of the US customary units. */
#define FT  0.3048          /* m */
#define IN  0.0254          /* m */
#define LBF 4.4482216152605 /* N */
#define LB  0.45359237      /* kg */
#define PI  3.14159265358979323846

/* Every unit typed in, grouped by the SI unit (its kind) it measures. */
static const struct units_unit table[] = {
    {"m", 1, "m"},
    {"mm", 1e-3, "m"},
    {"cm", 1e-2, "m"},
    {"km", 1e3, "m"},
    {"ft", FT, "m"},
    {"in", IN, "m"},
    {"m/s", 1, "m/s"},
    {"mm/s", 1e-3, "m/s"},
    {"ft/s", FT, "m/s"},
    {"in/s", IN, "m/s"},
    {"N", 1, "N"},
    {"kN", 1e3, "N"},
    {"MN", 1e6, "N"},
    {"lbf", LBF, "N"},
    {"klbf", 1e3 * LBF, "N"},
    {"J", 1, "J"},
    {"kJ", 1e3, "J"},
    {"MJ", 1e6, "J"},
    {"ft-lbf", FT *LBF, "J"},
    {"in-lbf", IN *LBF, "J"},
    {"s", 1, "s"},
    {"ms", 1e-3, "s"},
    {"kg", 1, "kg"},
    {"t", 1e3, "kg"},
    {"lb", LB, "kg"},
    {"Pa", 1, "Pa"},
    {"kPa", 1e3, "Pa"},
    {"MPa", 1e6, "Pa"},
    {"bar", 1e5, "Pa"},
    {"psi", LBF / (IN * IN), "Pa"},
    {"m2", 1, "m2"},
    {"cm2", 1e-4, "m2"},
    {"mm2", 1e-6, "m2"},
    {"in2", IN *IN, "m2"},
    {"m3", 1, "m3"},
    {"L", 1e-3, "m3"},
    {"cm3", 1e-6, "m3"},
    {"in3", IN *IN *IN, "m3"},
    {"N/m", 1, "N/m"},
    {"kN/m", 1e3, "N/m"},
    {"N/mm", 1e3, "N/m"},
    {"lbf/in", LBF / IN, "N/m"},
    {"N s/m", 1, "N s/m"},
    {"lbf s/in", LBF / IN, "N s/m"},
    {"kg/m3", 1, "kg/m3"},
    {"lb/in3", LB / (IN * IN * IN), "kg/m3"},
    {"kg m2", 1, "kg m2"},
    {"s/m", 1, "s/m"},
    {"rad", 1, "rad"},
    {"deg", PI / 180.0, "rad"},
    {"rad/s", 1, "rad/s"},
    {"rpm", 2 * PI / 60, "rad/s"},
    {"m/s2", 1, "m/s2"},
    {"g", 9.80665, "m/s2"}, /* standard gravity, CGPM 1901 (NIST SP 811 B.8) */
    {"Hz", 1, "Hz"},
    {"1", 1, "1"},
    {"%", 1e-2, "1"},
};
#define NUNITS (sizeof table / sizeof table[0])

static const struct {
    const char *si, *kind;
} kinds[] = {
    {"m", "a length"},
    {"m/s", "a speed"},
    {"N", "a force"},
    {"J", "an energy"},
    {"s", "a time"},
    {"kg", "a mass"},
    {"Pa", "a pressure"},
    {"m2", "an area"},
    {"m3", "a volume"},
    {"N/m", "a stiffness"},
    {"N s/m", "a damping coefficient"},
    {"kg/m3", "a density"},
    {"kg m2", "a moment of inertia"},
    {"s/m", "a damping per speed"},
    {"rad", "an angle"},
    {"rad/s", "an angular speed"},
    {"m/s2", "an acceleration"},
    {"Hz", "a frequency"},
    {"1", "a ratio"},
};

const struct units_unit *units_find(const char *name)
{
    for (size_t i = 0; name && i < NUNITS; i++)
        if (strcmp(table[i].name, name) == 0) return &table[i];
    return NULL;
}

const struct units_unit *units_at(int i)
{
    return i >= 0 && (size_t)i < NUNITS ? &table[i] : NULL;
}

const char *units_kind(const char *si)
{
    for (size_t i = 0; si && i < sizeof kinds / sizeof kinds[0]; i++)
        if (strcmp(kinds[i].si, si) == 0) return kinds[i].kind;
    return "a quantity in SI";
}

char *units_list(char *buf, size_t n, const char *si)
{
    size_t used = 0;
    if (n) buf[0] = '\0';
    for (size_t i = 0; i < NUNITS && used < n; i++) {
        if (si && strcmp(table[i].si, si) != 0) continue;
        int w = snprintf(buf + used, n - used, "%s%s", used ? ", " : "", table[i].name);
        if (w < 0) break;
        used += (size_t)w;
    }
    return buf;
}

/* Whether s[0, len) is spelt as a decimal number (digits, sign, point, exponent): strtod's
 * hexadecimal, infinities and NaNs are not what a user types for a quantity. */
static int decimal_spelling(const char *s, size_t len)
{
    for (size_t i = 0; i < len; i++)
        if (!strchr("0123456789+-.eE", s[i])) return 0;
    return len > 0;
}

int units_parse(const char *text, const char *expect, const char *what, double *out,
                const char **given, char *err, size_t errlen)
{
    if (!what) what = "value";
    if (given) *given = NULL;
    const char *p = text ? text : "";
    while (*p == ' ' || *p == '\t')
        p++;
    char *end = NULL;
    errno = 0;
    double v = strtod(p, &end);
    if (end == p || errno == ERANGE || !isfinite(v) || !decimal_spelling(p, (size_t)(end - p))) {
        snprintf(err, errlen, "%s = '%s': expected a number, with a unit or not ('%s')", what, p,
                 expect && strcmp(expect, "1") != 0 ? "12 ft/s, 320 mm" : "0.8");
        return -1;
    }
    while (*end == ' ' || *end == '\t')
        end++;
    size_t len = strlen(end);
    while (len && (end[len - 1] == ' ' || end[len - 1] == '\t'))
        len--;
    if (len == 0) {
        *out = v + 0.0; /* "-0" is 0: never a "-0.000 m/s" printed back */
        return 0;
    }
    char name[32];
    const struct units_unit *u = NULL;
    if (len < sizeof name) {
        memcpy(name, end, len);
        name[len] = '\0';
        u = units_find(name);
    } else {
        snprintf(name, sizeof name, "%.*s...", (int)(sizeof name - 4), end);
    }
    if (!u) {
        char list[600], hint[96];
        const char *known[NUNITS + 1];
        for (size_t i = 0; i < NUNITS; i++)
            known[i] = table[i].name;
        known[NUNITS] = NULL;
        /* "FT/S", "KN": a unit in the wrong case, the expected kind's first */
        const struct units_unit *cased = NULL;
        for (size_t i = 0; i < NUNITS && len < sizeof name; i++)
            if (strcasecmp(table[i].name, name) == 0 &&
                (!cased || (expect && strcmp(table[i].si, expect) == 0)))
                cased = &table[i];
        snprintf(err, errlen, "%s = '%s': unknown unit '%s' (%s: %s)%s", what, p, name,
                 expect && units_find(expect) ? "the units of this field" : "known units",
                 units_list(list, sizeof list, expect && units_find(expect) ? expect : NULL),
                 cased ? (snprintf(hint, sizeof hint, "; did you mean '%s'?", cased->name), hint)
                       : names_hint(hint, sizeof hint, name, known));
        return -1;
    }
    if (expect && strcmp(u->si, expect) != 0) {
        char list[300];
        snprintf(err, errlen, "%s = '%s': %s is %s (%s), expected %s (%s: %s)", what, p, u->name,
                 units_kind(u->si), u->si, units_kind(expect), expect,
                 units_list(list, sizeof list, expect));
        return -1;
    }
    double si = v * u->factor;
    if (!isfinite(si) || (si == 0 && v != 0)) { /* 1e306 km: out of a double's range in SI */
        snprintf(err, errlen, "%s = '%s': out of range in %s", what, p, u->si);
        return -1;
    }
    *out = si + 0.0; /* "-0 ft/s" is 0 */
    if (given) *given = u->si;
    return 0;
}

struct units_display units_display(const char *si, enum units_system sys)
{
    static const struct {
        const char *si;
        struct units_display d[2]; /* SI, imperial */
    } shown[] = {
        {"m", {{"mm", 1e3, 2}, {"in", 1.0 / IN, 3}}},
        {"N", {{"kN", 1e-3, 2}, {"lbf", 1.0 / LBF, 0}}},
        {"J", {{"J", 1.0, 2}, {"ft-lbf", 1.0 / (FT * LBF), 1}}},
        {"kg", {{"kg", 1.0, 1}, {"lb", 1.0 / LB, 1}}},
        {"s", {{"s", 1.0, 4}, {"s", 1.0, 4}}},
        {"m/s", {{"m/s", 1.0, 3}, {"ft/s", 1.0 / FT, 2}}},
        {"Pa", {{"MPa", 1e-6, 4}, {"psi", IN * IN / LBF, 1}}},
        {"rad/s", {{"rad/s", 1.0, 2}, {"rad/s", 1.0, 2}}},
        {"m/s2", {{"m/s2", 1.0, 2}, {"ft/s2", 1.0 / FT, 2}}},
        {"rad", {{"deg", 57.29577951308232, 3}, {"deg", 57.29577951308232, 3}}},
    };
    for (size_t i = 0; si && i < sizeof shown / sizeof shown[0]; i++)
        if (strcmp(shown[i].si, si) == 0) return shown[i].d[sys == UNITS_IMPERIAL];
    return (struct units_display){"", 1.0, 6};
}

int units_system_parse(const char *name, enum units_system *sys)
{
    if (name && strcmp(name, "si") == 0)
        *sys = UNITS_SI;
    else if (name && strcmp(name, "imperial") == 0)
        *sys = UNITS_IMPERIAL;
    else
        return -1;
    return 0;
}
