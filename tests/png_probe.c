/* png_probe: what a screenshot shows, for the browser test of the HTML report. For each colour
 * given as R,G,B it prints how many pixels are within 10 of it in every channel, and the count
 * of pixels that are not near white, one number per line.
 *   png_probe FILE.png R,G,B ... */
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv)
{
    if (argc < 2) {
        fputs("usage: png_probe FILE.png R,G,B ...\n", stderr);
        return 2;
    }
    png_image im;
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&im, argv[1])) {
        fprintf(stderr, "png_probe: %s: %s\n", argv[1], im.message);
        return 2;
    }
    im.format = PNG_FORMAT_RGB;
    size_t size = PNG_IMAGE_SIZE(im);
    unsigned char *px = malloc(size);
    if (!px || !png_image_finish_read(&im, NULL, px, 0, NULL)) {
        fprintf(stderr, "png_probe: %s: %s\n", argv[1], px ? im.message : "out of memory");
        free(px);
        return 2;
    }
    size_t n = (size_t)im.width * im.height, inked = 0;
    for (size_t i = 0; i < n; i++)
        if (px[3 * i] < 235 || px[3 * i + 1] < 235 || px[3 * i + 2] < 235) inked++;
    for (int a = 2; a < argc; a++) {
        int c[3];
        if (sscanf(argv[a], "%d,%d,%d", &c[0], &c[1], &c[2]) != 3) {
            fprintf(stderr, "png_probe: '%s': expected R,G,B\n", argv[a]);
            free(px);
            return 2;
        }
        size_t hits = 0;
        for (size_t i = 0; i < n; i++) {
            int near = 1;
            for (int k = 0; k < 3; k++)
                if (abs((int)px[3 * i + k] - c[k]) > 10) near = 0;
            hits += (size_t)near;
        }
        printf("%zu\n", hits);
    }
    printf("%zu\n", inked);
    free(px);
    return 0;
}
