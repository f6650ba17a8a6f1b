#include "names.h"

#include <stdio.h>
#include <string.h>

#define LONGEST 64

/* The optimal string alignment distance of a and b (Damerau-Levenshtein without repeated
 * edits of one substring), capped at cap + 1: Wagner and Fischer's table, three rows. */
static size_t distance(const char *a, const char *b, size_t cap)
{
    size_t la = strlen(a), lb = strlen(b);
    if (la > LONGEST || lb > LONGEST) return cap + 1;
    if ((la > lb ? la - lb : lb - la) > cap) return cap + 1;
    size_t rows[3][LONGEST + 1], *prev2 = rows[0], *prev = rows[1], *cur = rows[2];
    for (size_t j = 0; j <= lb; j++)
        prev[j] = j;
    for (size_t i = 1; i <= la; i++) {
        cur[0] = i;
        for (size_t j = 1; j <= lb; j++) {
            size_t cost = a[i - 1] != b[j - 1];
            size_t d = prev[j] + 1;
            if (cur[j - 1] + 1 < d) d = cur[j - 1] + 1;
            if (prev[j - 1] + cost < d) d = prev[j - 1] + cost;
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] &&
                prev2[j - 2] + 1 < d)
                d = prev2[j - 2] + 1;
            cur[j] = d;
        }
        size_t *t = prev2;
        prev2 = prev;
        prev = cur;
        cur = t;
    }
    return prev[lb];
}

const char *names_nearest(const char *word, const char *const *known)
{
    if (!word || !known) return NULL;
    size_t len = strlen(word);
    if (len == 0 || len > LONGEST) return NULL;
    size_t cap = len <= 4 ? 1 : len <= 8 ? 2 : 3, best = cap + 1;
    const char *found = NULL;
    for (const char *const *k = known; *k; k++) {
        if (strcmp(*k, word) == 0) return NULL;
        size_t d = distance(word, *k, cap);
        if (d < best) {
            best = d;
            found = *k;
        }
    }
    return found;
}

char *names_hint(char *buf, size_t n, const char *word, const char *const *known)
{
    const char *near = names_nearest(word, known);
    if (near)
        snprintf(buf, n, "; did you mean '%s'?", near);
    else if (n)
        buf[0] = '\0';
    return buf;
}
