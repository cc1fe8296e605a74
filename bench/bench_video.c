/*
** bench_video.c -- times the presentation pipeline as `shiftlab report` runs
** it: WebP + MP4 (H.264), no PNG frames, 1280x720, 4x MSAA, rendering
** included, on the synthetic 14 s upshift of bench_anim (window 9..13 s at
** time scale 0.4: 301 frames, no title card). Median of 3 runs of the frame
** rate (wall) and of the process CPU time per frame. Prints one BENCH_JSON
** line on stderr for bench/run.py (video_frames_per_s, target >= 40 on two
** free cores).
**   build/bench_video [fxaa|msaa4|none]   anti-aliasing (default: anim_opts')
*/
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "anim.h"

static double median3(double a, double b, double c)
{
    double lo = a < b ? a : b, hi = a < b ? b : a;
    double m = hi < c ? hi : c;
    return lo > m ? lo : m;
}

int main(int argc, char **argv)
{
    anim_gears g;
    anim_gears_default(&g);
    anim_synth s;
    anim_synth_upshift(&s, &g, 14, 0.001, 10, 2);
    anim_opts o;
    anim_opts_default(&o);
    o.start = 9;
    o.end = 13;
    o.time_scale = 0.4;
    o.write_frames = 0;
    o.title_s = 0;   /* frames of the gear set only */
    o.quiet = 1;
    o.outputs = ANIM_OUT_WEBP | ANIM_OUT_MP4;
    if (argc > 1) {
        if (strcmp(argv[1], "fxaa") == 0) o.antialias = ANIM_AA_FXAA;
        else if (strcmp(argv[1], "msaa4") == 0) o.antialias = ANIM_AA_MSAA, o.msaa = 4;
        else if (strcmp(argv[1], "none") == 0) o.antialias = ANIM_AA_NONE;
        else {
            fprintf(stderr, "usage: bench_video [fxaa|msaa4|none]\n");
            return 2;
        }
    }
    char tmpl[] = "/tmp/bench_video.XXXXXX";
    if (!mkdtemp(tmpl)) {
        perror("bench_video: mkdtemp");
        return 1;
    }
    o.outdir = tmpl;
    double fps[3] = {0}, cpu[3] = {0}, mp4_mb = 0, webp_mb = 0;
    int rc = ANIM_OK;
    for (int i = 0; i < 3 && rc == ANIM_OK; i++) {
        anim_stats st;
        sl_err e = {0};
        rc = anim_render(&g, &s.track, &o, &st, &e);
        if (rc != ANIM_OK) {
            fprintf(stderr, "bench_video: %s\n", e.msg);
            break;
        }
        fps[i] = st.fps;
        cpu[i] = 1e3 * st.cpu_s / st.frames;
        mp4_mb = st.mp4_bytes / 1048576.0;
        webp_mb = st.webp_bytes / 1048576.0;
        fprintf(stderr, "bench: video pipeline %d frames %dx%d (webp+mp4, %s): %.1f frames/s, "
                "%.1f ms CPU per frame (GL thread %.1f ms/frame, mp4 thread busy %.1f ms/frame)\n",
                st.frames, st.width, st.height, anim_aa_name(&o), st.fps, cpu[i],
                1e3 * st.render_s / st.frames,
                1e3 * st.mp4_s / st.frames);
    }
    if (rc == ANIM_OK)
        fprintf(stderr, "BENCH_JSON {\"video_frames_per_s\": %.3f, \"video_cpu_ms_per_frame\": "
                "%.3f, \"video_mp4_mb\": %.3f, \"video_webp_mb\": %.3f, \"video_antialias\": "
                "\"%s\"}\n", median3(fps[0], fps[1], fps[2]), median3(cpu[0], cpu[1], cpu[2]),
                mp4_mb, webp_mb, anim_aa_name(&o));
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpl);
    if (system(cmd) != 0) fprintf(stderr, "bench_video: cannot remove %s\n", tmpl);
    anim_synth_free(&s);
    return rc == ANIM_OK ? 0 : 1;
}
