/* names: "did you mean": the known name nearest to a misspelt one (a verb, an option, a field,
 * a unit), by edit distance, for every message that refuses a name. */
#ifndef DROPTEST_NAMES_H
#define DROPTEST_NAMES_H

#include <stddef.h>

/* The name of known (NULL-terminated) nearest to word by Levenshtein distance (insertions,
 * deletions, substitutions and, as one edit, a swap of neighbours), when it is close enough
 * to be a misspelling: at most 1 edit for words up to 4 characters, 2 up to 8, 3 beyond;
 * NULL otherwise (and for word itself, or a word longer than 64 characters). */
const char *names_nearest(const char *word, const char *const *known);

/* "; did you mean 'NAME'?" for names_nearest's answer, or "", into buf of n bytes (for the end
 * of a message that refuses word). Returns buf. */
char *names_hint(char *buf, size_t n, const char *word, const char *const *known);

#endif
