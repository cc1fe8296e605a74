/*
** aa.c -- the edge-directed anti-aliasing filter of aa.h.
**
** Luma is computed once per frame into a byte plane (0..255, Rec. 601
** weights on the stored sRGB values). Pixels outside the image are those of
** the nearest edge (clamped). Only pixels that pass the contrast test (about
** a sixth of the gear region) take the float path. Flat runs are skipped
** FLAT_RUN pixels at a time: when the luma of the three rows over the run
** and one pixel either side spans less than edge_min, every pixel of the run
** fails the contrast test (its cross lies inside), so the run is copied as
** the per-pixel test would copy it (SSE2 byte min/max; the same bytes out).
*/
#include "aa.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "util.h"

const aa_params AA_DEFAULTS = {8, 0.125, 0.75, 4, 0};

/* pixels x .. x + FLAT_RUN - 1 read the 16 luma bytes x - 1 .. x + 14 */
#define FLAT_RUN 14

#if defined(__SSE2__)
/* max - min of the 16 bytes at a, b and c (one 16-byte window per row) */
static inline int span16(const unsigned char *a, const unsigned char *b, const unsigned char *c)
{
    __m128i va = _mm_loadu_si128((const __m128i *)a), vb = _mm_loadu_si128((const __m128i *)b),
            vc = _mm_loadu_si128((const __m128i *)c);
    __m128i mn = _mm_min_epu8(_mm_min_epu8(va, vb), vc), mx = _mm_max_epu8(_mm_max_epu8(va, vb), vc);
    /* fold the upper half onto the lower: 8, 4, 2, 1 bytes */
    mn = _mm_min_epu8(mn, _mm_srli_si128(mn, 8));
    mx = _mm_max_epu8(mx, _mm_srli_si128(mx, 8));
    mn = _mm_min_epu8(mn, _mm_srli_si128(mn, 4));
    mx = _mm_max_epu8(mx, _mm_srli_si128(mx, 4));
    mn = _mm_min_epu8(mn, _mm_srli_si128(mn, 2));
    mx = _mm_max_epu8(mx, _mm_srli_si128(mx, 2));
    mn = _mm_min_epu8(mn, _mm_srli_si128(mn, 1));
    mx = _mm_max_epu8(mx, _mm_srli_si128(mx, 1));
    return (_mm_cvtsi128_si32(mx) & 0xff) - (_mm_cvtsi128_si32(mn) & 0xff);
}

/* The luma of the row's pixels 4 at a time (the same integer expression);
** returns how many it did (a multiple of 4). */
static int luma4(const unsigned char *s, unsigned char *o, int w, int bgr)
{
    /* per pixel (c0, c1, c2, a) as 16-bit lanes: pmaddwd gives (k0 c0 + k1 c1, k2 c2) */
    const __m128i k = bgr ? _mm_setr_epi16(29, 150, 77, 0, 29, 150, 77, 0)
                          : _mm_setr_epi16(77, 150, 29, 0, 77, 150, 29, 0);
    const __m128i z = _mm_setzero_si128(), r = _mm_set1_epi32(128);
    int x = 0;
    for (; x + 4 <= w; x += 4) {
        __m128i p = _mm_loadu_si128((const __m128i *)(s + 4 * x));
        __m128i lo = _mm_madd_epi16(_mm_unpacklo_epi8(p, z), k); /* pixels 0, 1 */
        __m128i hi = _mm_madd_epi16(_mm_unpackhi_epi8(p, z), k); /* pixels 2, 3 */
        /* add each pixel's two partial sums: (lo0 + lo1, lo2 + lo3, hi0 + hi1, hi2 + hi3) */
        __m128i a = _mm_castps_si128(_mm_shuffle_ps(_mm_castsi128_ps(lo), _mm_castsi128_ps(hi),
                                                    _MM_SHUFFLE(2, 0, 2, 0)));
        __m128i b = _mm_castps_si128(_mm_shuffle_ps(_mm_castsi128_ps(lo), _mm_castsi128_ps(hi),
                                                    _MM_SHUFFLE(3, 1, 3, 1)));
        __m128i l = _mm_srli_epi32(_mm_add_epi32(_mm_add_epi32(a, b), r), 8);
        l = _mm_packs_epi32(l, z);
        l = _mm_packus_epi16(l, z);
        int v = _mm_cvtsi128_si32(l);
        memcpy(o + x, &v, 4);
    }
    return x;
}
#endif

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
        int x = 0;
#if defined(__SSE2__)
        if (!prm->per_pixel) x = luma4(s, o, w, bgr);
#endif
        for (; x < w; x++)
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
#if defined(__SSE2__)
            if (!prm->per_pixel && x >= 1 && x + FLAT_RUN + 1 <= w &&
                span16(lu + x - 1, lr + x - 1, ld + x - 1) < prm->edge_min) {
                memcpy(o + 4 * x, s + 4 * x, 4 * FLAT_RUN);
                x += FLAT_RUN - 1;
                continue;
            }
#endif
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
