/*
** aa.c -- the edge-directed anti-aliasing filter of aa.h.
**
** Luma is computed once per frame into a byte plane (0..255, Rec. 601
** weights on the stored sRGB values). Pixels outside the image are those of
** the nearest edge (clamped). Only pixels that pass the contrast test (about
** a sixth of the gear region) take the float path.
*/
#include "aa.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"

const aa_params AA_DEFAULTS = {8, 0.125, 0.75, 4};

#define MIN2(a, b) ((a) < (b) ? (a) : (b))
#define MAX2(a, b) ((a) > (b) ? (a) : (b))
#define MIN5(a, b, c, d, e) MIN2(MIN2(MIN2(a, b), MIN2(c, d)), e)
#define MAX5(a, b, c, d, e) MAX2(MAX2(MAX2(a, b), MAX2(c, d)), e)

typedef struct plane {
    const unsigned char *l;
    int w, h;
} plane;

static inline int lum_at(const plane *P, int x, int y)
{
    if (x < 0) x = 0;
    if (x >= P->w) x = P->w - 1;
    if (y < 0) y = 0;
    if (y >= P->h) y = P->h - 1;
    return P->l[(size_t)y * P->w + x];
}

void aa_fxaa(const unsigned char *src, size_t sstride, int w, int h, int bgr,
             unsigned char *dst, size_t dstride, const aa_params *prm)
{
    if (!prm) prm = &AA_DEFAULTS;
    if (w < 1 || h < 1) return;
    unsigned char *lp = sl_malloc((size_t)w * h);
    const int ri = bgr ? 2 : 0, bi = bgr ? 0 : 2;
    for (int y = 0; y < h; y++) {
        const unsigned char *s = src + (size_t)y * sstride;
        unsigned char *o = lp + (size_t)y * w;
        for (int x = 0; x < w; x++)
            o[x] = (unsigned char)((77 * s[4 * x + ri] + 150 * s[4 * x + 1] + 29 * s[4 * x + bi] +
                                    128) >> 8);
    }
    plane P = {lp, w, h};
    for (int y = 0; y < h; y++) {
        const unsigned char *s = src + (size_t)y * sstride;
        unsigned char *o = dst + (size_t)y * dstride;
        const unsigned char *lr = lp + (size_t)y * w;
        const unsigned char *lu = y > 0 ? lr - w : lr, *ld = y + 1 < h ? lr + w : lr;
        for (int x = 0; x < w; x++) {
            int xl = x > 0 ? x - 1 : x, xr = x + 1 < w ? x + 1 : x;
            int lM = lr[x], lN = lu[x], lS = ld[x], lW = lr[xl], lE = lr[xr];
            int lo = MIN5(lM, lN, lS, lW, lE), hi = MAX5(lM, lN, lS, lW, lE);
            int range = hi - lo;
            if (range < prm->edge_min || range < hi * prm->edge_rel) {
                memcpy(o + 4 * x, s + 4 * x, 4);
                continue;
            }
            int lNW = lu[xl], lNE = lu[xr], lSW = ld[xl], lSE = ld[xr];
            /* horizontal edge: luma changes along y (second differences per column) */
            int eh = abs(lNW + lSW - 2 * lW) + 2 * abs(lN + lS - 2 * lM) + abs(lNE + lSE - 2 * lE);
            int ev = abs(lNW + lNE - 2 * lN) + 2 * abs(lW + lE - 2 * lM) + abs(lSW + lSE - 2 * lS);
            int hz = eh >= ev;
            int l1 = hz ? lN : lW, l2 = hz ? lS : lE;
            int g1 = l1 - lM, g2 = l2 - lM;
            int side = abs(g1) >= abs(g2) ? -1 : 1; /* across the edge: -1 up/left, +1 down/right */
            double gs = 0.25 * (abs(g1) > abs(g2) ? abs(g1) : abs(g2));
            double ll = 0.5 * ((side < 0 ? l1 : l2) + lM);
            /* along the edge: a = unit step, c = the pixel across */
            int ax = hz ? 1 : 0, ay = hz ? 0 : 1, cx = hz ? 0 : side, cy = hz ? side : 0;
#define EDGE_L(i) (0.5 * (lum_at(&P, x + (i) * ax, y + (i) * ay) + \
                          lum_at(&P, x + (i) * ax + cx, y + (i) * ay + cy)))
            int i1 = -1, i2 = 1;
            double d1 = EDGE_L(i1) - ll, d2 = EDGE_L(i2) - ll;
            int r1 = fabs(d1) >= gs, r2 = fabs(d2) >= gs;
            for (int it = 0; it < prm->steps && !(r1 && r2); it++) {
                int k = it < 2 ? 1 : 2;
                if (!r1) { i1 -= k; d1 = EDGE_L(i1) - ll; r1 = fabs(d1) >= gs; }
                if (!r2) { i2 += k; d2 = EDGE_L(i2) - ll; r2 = fabs(d2) >= gs; }
            }
#undef EDGE_L
            double t1 = -i1, t2 = i2;
            int near1 = t1 < t2;
            double f = 0.5 - (near1 ? t1 : t2) / (t1 + t2);
            if (((near1 ? d1 : d2) < 0) == (lM < ll)) f = 0;
            double la = (2.0 * (lN + lS + lE + lW) + lNE + lNW + lSE + lSW) / 12.0;
            double sp = fabs(la - lM) / range;
            if (sp > 1) sp = 1;
            sp = (3 - 2 * sp) * sp * sp;
            sp = sp * sp * prm->sub_q;
            if (sp > f) f = sp;
            int qx = x + cx, qy = y + cy;
            if (qx < 0) qx = 0;
            if (qx >= w) qx = w - 1;
            if (qy < 0) qy = 0;
            if (qy >= h) qy = h - 1;
            const unsigned char *m = s + 4 * x, *n = src + (size_t)qy * sstride + 4 * (size_t)qx;
            int fw = (int)lrint(f * 256);
            for (int c = 0; c < 3; c++)
                o[4 * x + c] = (unsigned char)((m[c] * (256 - fw) + n[c] * fw + 128) >> 8);
            o[4 * x + 3] = m[3];
        }
    }
    free(lp);
}
