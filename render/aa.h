/*
** aa.h -- anti-aliasing of a single-sampled GL frame on the CPU: an
** edge-directed filter in the manner of FXAA, applied where the frame is
** composed (the pipeline's worker threads), so it runs beside rendering
** instead of after it on the GL thread.
**
** Per pixel: a luma contrast test against its four neighbours (pixels below
** the threshold are copied); the edge's orientation from the second
** differences of the 3x3 neighbourhood; the side of the steeper gradient;
** a walk along the edge, between this pixel row and the one across it, to
** the points where the average luma leaves the edge's; and a blend of the
** pixel with its neighbour across the edge by the coverage a straight edge
** between those ends gives at this pixel (0.5 - distance to the nearer end /
** edge length), or by the 3x3 sub-pixel contrast when that is larger (thin
** features). Why not in a GL shader, and the measurements: README
** "Animation and video", "Anti-aliasing".
*/
#ifndef SL_AA_H
#define SL_AA_H

#include <stddef.h>

/* Tuning (aa_fxaa with NULL uses AA_DEFAULTS). */
typedef struct aa_params {
    int edge_min;  /* absolute luma contrast (0..255) below which a pixel is kept */
    double edge_rel; /* the same relative to the brightest of the five pixels */
    double sub_q;  /* weight of the sub-pixel blend, 0..1 */
    int steps;     /* steps of the walk along an edge, each way (1, 1, then 2 px) */
    int per_pixel; /* 1: test every pixel alone (no flat-run skip; the tests' reference) */
} aa_params;

extern const aa_params AA_DEFAULTS;

/* Filters the w x h image src (4 bytes per pixel, BGRA when bgr != 0, else
** RGBA; sstride bytes per row) into dst (dstride bytes per row; dst must not
** overlap src). Alpha is kept. prm NULL: AA_DEFAULTS. */
void aa_fxaa(const unsigned char *src, size_t sstride, int w, int h, int bgr,
             unsigned char *dst, size_t dstride, const aa_params *prm);

#endif
