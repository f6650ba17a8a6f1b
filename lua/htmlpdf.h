/* htmlpdf: an HTML file printed to PDF by headless Chromium (docs/dependencies.md says why
 * Chromium, and that `report --format pdf` is the one thing that needs it at run time). */
#ifndef DROPTEST_HTMLPDF_H
#define DROPTEST_HTMLPDF_H

#include <stddef.h>

/* Prints the HTML file html (an absolute or relative path) into the new file pdf with the
 * browser $DROPTEST_CHROMIUM, else chromium or chromium-browser on PATH, in a profile folder
 * of its own made and removed here. Returns 0, or -1 with err: no browser found (naming the
 * package to install), the browser failing, writing no PDF or not done within $DROPTEST_PDF_TIMEOUT
 * s (default 120; then it and its process group are killed), or a SIGINT or SIGTERM while it
 * printed (the browser stopped, its folder removed, the signal in *interrupted; else 0). */
int htmlpdf_print(const char *html, const char *pdf, int *interrupted, char *err, size_t errlen);

#endif
