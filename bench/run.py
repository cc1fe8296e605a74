#!/usr/bin/env python3
"""make bench: every benchmark of the project in one run, printed as a table
and written to out/bench/results.json (with the machine description).

Each section is a function registered with @section; it measures side by side
(interleaved rounds where two programs are compared), takes medians of >= 5,
and adds keys to `results`. A missing tool or failed section is reported in
`notes`, never faked. To add a benchmark: write a section, and add its keys
with their targets to TARGETS (the README's performance table shows these
rows).

Sections:
  core      build/bench_core: baseline case and paper campaign, solve only
            (in process, no files), median of 7; the `shiftlab run` processes.
  startup   `shiftlab --version` CPU (startup_cpu_ms), median of 21.
  peers     bench/bench_peers.py: the exported C program (the limit), the
            exported SciPy and Octave scripts, interleaved rounds.
  figures   bench/figures_bench.sh: `shiftlab plot` vs matplotlib on the same
            CSVs; once on all cores (wall), once pinned to one CPU each
            (figures_cpu_vs_matplotlib: CPU time, one thread each).
  frames    the animation pipeline (`shiftlab animate`, 2 cores) against
            libpng alone encoding the frames it wrote, at the same level, on
            the same two threads (bench/png_encode.c); and the old bench_anim
            benchmark, build/bench_anim (frames_per_s, frames_vs_png_encode).
  video     build/bench_video: the report's video pipeline (WebP + MP4,
            1280x720, no PNG frames, rendering included), median of 3:
            video_frames_per_s and video_cpu_ms_per_frame (the default
            anti-aliasing, fxaa), then the same with msaa4 (video_msaa4_*);
            build/anim_quality: PSNR of each anti-aliasing mode against a
            64-sample reference and its GL + filter CPU per frame (aa_*).
  long_run  peak RSS of `shiftlab run` for a 200 s and a 2000 s baseline.
  report    `make report`: median wall and CPU (whole process tree) of 5 runs, peak
            RSS, size of the report directory, load average around the runs.
  trans_video  the ZF 8HP's sequence video (`shiftlab animate`, 1280x720, real
            time, 4 gearsets): trans_video_frames_per_s, _cpu_ms_per_frame;
            `shiftlab report zf8hp.ini`: trans_report_wall_s, _cpu_s, _dir_mb.
  study     bench/study_bench.py: a 10 000-case metrics-only study, cases/s
            and peak RSS.
"""
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
os.chdir(ROOT)
OUT = os.path.join("out", "bench")
os.makedirs(OUT, exist_ok=True)
results = {}
notes = []
SECTIONS = []


def section(name):
    def reg(fn):
        SECTIONS.append((name, fn))
        return fn
    return reg


def sh(cmd, env=None, check=True):
    e = dict(os.environ)
    if env:
        e.update(env)
    p = subprocess.run(cmd, shell=True, capture_output=True, text=True, env=e)
    if check and p.returncode != 0:
        raise RuntimeError("%s: exit %d\n%s" % (cmd, p.returncode, p.stderr[-2000:]))
    return p


def timed(cmd, env=None):
    """Runs cmd (a list) as one child: (stdout, cpu_s, wall_s, maxrss_mb) of
    that child alone, from wait4."""
    e = dict(os.environ)
    if env:
        e.update(env)
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, env=e)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        rc = os.waitstatus_to_exitcode(status)
        fo.seek(0)
        fe.seek(0)
        out, err = fo.read().decode(errors="replace"), fe.read().decode(errors="replace")
    if rc != 0:
        raise RuntimeError("%s: exit %d\n%s" % (" ".join(cmd), rc, err[-2000:]))
    return out, ru.ru_utime + ru.ru_stime, wall, ru.ru_maxrss / 1024.0


def machine():
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                mem = "%.1f GiB" % (int(line.split()[1]) / 1048576)
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "memory": mem,
            "os": platform.platform(), "python": platform.python_version(),
            "load_average": list(os.getloadavg())}


@section("core")
def core():
    p = sh("./build/bench_core scenarios/baseline.ini scenarios/paper.ini 7")
    r = json.loads(p.stdout.strip().splitlines()[-1])
    results.update({"baseline_solve_cpu_ms": r["baseline_cpu_ms"],
                    "baseline_solve_wall_ms": r["baseline_wall_ms"],
                    "campaign_cases": r["campaign_cases"],
                    "campaign_solve_cpu_s": r["campaign_cpu_s"],
                    "campaign_solve_wall_s": r["campaign_wall_s"],
                    "campaign_solve_wall_s_2threads": r["campaign_wall_s_2threads"]})
    walls, cpus = [], []
    for i in range(8):
        _, cpu, wall, _ = timed(["./shiftlab", "run", "scenarios/baseline.ini", "-o",
                                 "out/bench/run_baseline", "--quiet"])
        if i:
            walls.append(wall)
            cpus.append(cpu)
    results["baseline_process_wall_s"] = statistics.median(walls)
    results["baseline_process_cpu_ms"] = 1e3 * statistics.median(cpus)
    walls = []
    for i in range(6):
        _, _, wall, _ = timed(["./shiftlab", "run", "scenarios/paper.ini", "-o",
                               "out/bench/run_paper", "--quiet", "-j", "2"])
        if i:
            walls.append(wall)
    results["campaign_process_wall_s_j2"] = statistics.median(walls)


@section("startup")
def startup():
    cpus = []
    for _ in range(21):
        _, cpu, _, _ = timed(["./shiftlab", "--version"])
        cpus.append(cpu)
    results["startup_cpu_ms"] = 1e3 * statistics.median(cpus)
    # the floor on this machine: a C program that only prints (libc alone)
    src = os.path.join(OUT, "hello.c")
    with open(src, "w") as f:
        f.write('#include <stdio.h>\nint main(void) { puts("hello"); return 0; }\n')
    if sh("cc -O2 -o %s/hello %s" % (OUT, src), check=False).returncode == 0:
        cpus = [timed([os.path.join(OUT, "hello")])[1] for _ in range(21)]
        results["startup_floor_hello_cpu_ms"] = 1e3 * statistics.median(cpus)


@section("peers")
def peers():
    p = sh("%s bench/bench_peers.py --runs 5" % sys.executable, check=False)
    sys.stderr.write(p.stderr[-3000:])
    for line in reversed(p.stdout.strip().splitlines()):
        if line.strip().startswith("{"):
            results.update(json.loads(line))
            return
    notes.append("peers: no result (%s)" % (p.stderr[-300:] or p.stdout[-300:]))


def figures_run(env, n, label):
    p = sh("sh bench/figures_bench.sh out/bench/run_paper %d" % n, env=env, check=False)
    sys.stderr.write(p.stdout[-800:])
    w = re.search(r"median of \d+, wall: ours ([0-9.]+) s, matplotlib ([0-9.]+) s", p.stdout)
    c = re.search(r"median of \d+, cpu:  ours ([0-9.]+) s, matplotlib ([0-9.]+) s", p.stdout)
    if not w:
        notes.append("figures (%s): no result (%s)" % (label, p.stderr[-300:] or p.stdout[-300:]))
    return w, c


@section("figures")
def figures():
    w, c = figures_run({}, 7, "all cores")
    if w:
        ours, mpl = float(w.group(1)), float(w.group(2))
        results["figures_wall_s"] = ours
        results["figures_matplotlib_wall_s"] = mpl
        results["figures_vs_matplotlib"] = mpl / ours
    # one thread each: both pinned to CPU 0 (the figure workers follow the
    # affinity mask; BLAS and OpenMP in matplotlib's process limited to 1)
    one = {"OURS": "taskset -c 0 ./shiftlab plot --quiet", "MPL_PREFIX": "taskset -c 0",
           "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    if not shutil.which("taskset"):
        notes.append("figures: taskset missing (util-linux): no one-thread comparison")
        return
    w, c = figures_run(one, 5, "one thread")
    if c:
        ours, mpl = float(c.group(1)), float(c.group(2))
        results["figures_cpu_one_thread_s"] = ours
        results["figures_matplotlib_cpu_one_thread_s"] = mpl
        results["figures_cpu_vs_matplotlib"] = mpl / ours


@section("frames")
def frames():
    """Like with like: `shiftlab animate` writing the PNG frames and no video
    (animation.video = none: no WebP or MP4, which the reference does not
    make; the poster and contact sheet stay, 2 images beside 301 frames)
    against libpng encoding those very frames at the same level and filter
    on the same two threads. Interleaved rounds (animate, reference, ...),
    medians of 5; the wall ratio is the key (2 cores), the CPU ratio
    (process CPU of animate / libpng's encoding CPU) is the one a loaded
    machine does not bias: under load the pipeline's six threads take a
    larger share of the cores than libpng's two, which flatters the wall
    ratio (1.9 measured so, 3.7 quiet)."""
    run = "out/bench/run_frames"
    aa = os.environ.get("FRAMES_ANTIALIAS")  # e.g. msaa4, to compare with the default fxaa
    sh("./shiftlab run scenarios/baseline.ini -o %s --quiet --set animation.frames=png "
       "--set animation.video=none%s" % (run, " --set animation.antialias=" + aa if aa else ""))
    timed(["./shiftlab", "animate", run, "--quiet"])  # warm-up; writes the frames
    fdir = os.path.join(run, "animation", "frames")
    pngs = sorted(os.path.join(fdir, f) for f in os.listdir(fdir)) if os.path.isdir(fdir) else []
    pngs = [f for f in pngs if f.endswith(".png")]
    if not pngs:
        notes.append("frames: the pipeline wrote no PNG frames: no libpng reference")
        return
    sh("cc -O2 -o %s/png_encode bench/png_encode.c $(pkg-config --cflags --libs libpng) "
       "-lpthread" % OUT)
    level = os.environ.get("FRAMES_PNG_LEVEL", "6")  # anim_opts_default: png_level 6
    walls, cpus, rwalls, rcpus = [], [], [], []
    ref = None
    for _ in range(5):
        _, cpu, wall, _ = timed(["./shiftlab", "animate", run, "--quiet"])
        walls.append(wall)
        cpus.append(cpu)
        p = sh("%s/png_encode %s 2 1 %s" % (OUT, level, " ".join(pngs)))
        ref = json.loads(p.stdout.strip().splitlines()[-1])
        rwalls.append(ref["encode_wall_s"])
        rcpus.append(ref["encode_cpu_s"])
    pipe, pcpu = statistics.median(walls), statistics.median(cpus)
    rw, rc = statistics.median(rwalls), statistics.median(rcpus)
    results["animate_wall_s"] = pipe
    results["animate_cpu_s"] = pcpu
    results["animate_frames"] = len(pngs)
    results["animate_frames_per_s"] = len(pngs) / pipe
    results["animate_cpu_ms_per_frame"] = 1e3 * pcpu / len(pngs)
    results["png_encode_same_frames_2threads_s"] = rw
    results["png_encode_same_frames_cpu_s"] = rc
    results["frames_vs_png_encode_same_cores"] = pipe / rw
    results["frames_vs_png_encode_cpu"] = pcpu / rc
    ref["encode_wall_s_rounds"] = rwalls
    ref["encode_cpu_s_rounds"] = rcpus
    ref["animate_wall_s_rounds"] = walls
    ref["animate_cpu_s_rounds"] = cpus
    results["frames_reference"] = ref
    # the earlier benchmark (kept keys): bench_anim's synthetic pipeline run
    exe = "build/bench_anim"
    if not os.path.exists(exe):
        notes.append("frames: build/bench_anim missing")
        return
    p = sh(exe, env={"SHIFTLAB_BENCH_DIR": "out/bench/frames"}, check=False)
    m = re.search(r"BENCH_JSON (\{.*\})", p.stdout + p.stderr)
    if m:
        results.update(json.loads(m.group(1)))
    else:
        notes.append("frames: no BENCH_JSON line in the bench_anim output")


@section("video")
def video():
    """WebP + MP4 at 1280x720 as the report makes them, rendering included;
    then with llvmpipe's 4x MSAA instead of the default fxaa (one run each,
    default first, each a median of 3); then the anti-aliasing quality."""
    exe = "build/bench_video"
    if not os.path.exists(exe):
        notes.append("video: build/bench_video missing")
        return
    for mode, prefix in (("", "video_"), ("msaa4", "video_msaa4_")):
        p = sh(exe + (" " + mode if mode else ""), check=False)
        sys.stderr.write(p.stderr[-1500:])
        m = re.search(r"BENCH_JSON (\{.*\})", p.stdout + p.stderr)
        if not m:
            notes.append("video: no BENCH_JSON line in the bench_video %s output" % mode)
            continue
        for k, v in json.loads(m.group(1)).items():
            results[prefix + k[len("video_"):]] = v
    exe = "build/anim_quality"
    if not os.path.exists(exe):
        notes.append("video: build/anim_quality missing")
        return
    p = sh(exe, check=False)
    sys.stderr.write(p.stdout[-1500:])
    m = re.search(r"BENCH_JSON (\{.*\})", p.stdout + p.stderr)
    if m:
        results.update(json.loads(m.group(1)))
    else:
        notes.append("video: no BENCH_JSON line in the anim_quality output")


@section("long_run")
def long_run():
    for end, key in ((200, "run_200s_peak_rss_mb"), (2000, "long_run_peak_rss_mb")):
        d = "out/bench/long_run"
        n = int(end / 0.001) + 10
        _, cpu, wall, rss = timed(["./shiftlab", "run", "scenarios/baseline.ini", "-o", d,
                                   "--quiet", "--set", "sim.end=%d" % end,
                                   "--set", "sim.max_samples=%d" % n])
        results[key] = rss
        results["run_%ds_cpu_s" % end] = cpu
        shutil.rmtree(d, ignore_errors=True)


def du_mb(path):
    total = 0
    for dp, _, fs in os.walk(path):
        for f in fs:
            try:
                total += os.lstat(os.path.join(dp, f)).st_size
            except OSError:
                pass
    return total / 1048576.0


@section("report")
def report():
    """`make report` after the build: median of 5 runs (wall, and CPU of the
    whole process tree from wait4: the animation process and the figure
    workers included), peak RSS (the largest process of the tree), the size
    of out/paper, and the load average around the runs."""
    sh("make --no-print-directory report >/dev/null", check=False)  # warm caches, build
    load0 = os.getloadavg()[0]
    runs = []
    for _ in range(5):
        try:
            _, cpu, wall, rss = timed(["make", "--no-print-directory", "report"])
        except RuntimeError as ex:
            notes.append("report: %s" % str(ex).splitlines()[0])
            return
        runs.append((wall, cpu, rss))
    results["report_wall_s"] = statistics.median(r[0] for r in runs)
    results["report_cpu_s"] = statistics.median(r[1] for r in runs)
    results["report_peak_rss_mb"] = max(r[2] for r in runs)
    results["report_wall_s_runs"] = [round(r[0], 2) for r in runs]
    results["report_load_avg"] = [round(load0, 2), round(os.getloadavg()[0], 2)]
    if os.path.isdir("out/paper"):
        results["report_dir_mb"] = du_mb("out/paper")


@section("trans_video")
def trans_video():
    """The ZF 8HP70's whole upshift sequence as a video (WebP + MP4, 1280x720,
    real time: 558 frames of 4 gearsets, rendering included), `shiftlab
    animate` of one run, median of 3 (CPU per frame from wait4); and
    `shiftlab report scenarios/transmissions/zf8hp.ini` wall and CPU."""
    d = os.path.join(OUT, "trans")
    shutil.rmtree(d, ignore_errors=True)
    timed(["./shiftlab", "run", "scenarios/transmissions/zf8hp.ini", "-o", d, "--quiet"])
    runs = []
    for _ in range(3):
        _, cpu, wall, _ = timed(["./shiftlab", "animate", d, "--quiet"])
        runs.append((cpu, wall))
    out = subprocess.run(["ffprobe", "-v", "error", "-select_streams", "v:0", "-count_packets",
                          "-show_entries", "stream=nb_read_packets", "-of", "csv=p=0",
                          os.path.join(d, "animation", "gearset.mp4")],
                         capture_output=True, text=True).stdout.strip()
    mp4_frames = int(out) if out.isdigit() else 0
    frames = mp4_frames - 45 if mp4_frames > 45 else 0  # 1.5 s title card at 30 frames/s
    if frames:
        results["trans_video_frames"] = frames
        results["trans_video_cpu_ms_per_frame"] = 1e3 * statistics.median(r[0] for r in runs) / frames
        results["trans_video_frames_per_s"] = frames / statistics.median(r[1] for r in runs)
    shutil.rmtree(d, ignore_errors=True)
    _, cpu, wall, rss = timed(["./shiftlab", "report", "scenarios/transmissions/zf8hp.ini",
                               "-o", d, "--quiet"])
    results["trans_report_wall_s"] = wall
    results["trans_report_cpu_s"] = cpu
    results["trans_report_peak_rss_mb"] = rss
    results["trans_report_dir_mb"] = du_mb(d)
    shutil.rmtree(d, ignore_errors=True)


@section("study")
def study():
    sys.path.insert(0, os.path.join(ROOT, "bench"))
    import study_bench
    results.update(study_bench.measure(sh, ROOT, OUT))


# key, comparison, target, unit, what (the README performance table)
TARGETS = [
    ("baseline_solve_cpu_ms", "<", 20, "ms", "baseline 20 s case, solve (CPU, in process)"),
    ("campaign_solve_cpu_s", "<", 0.3, "s", "paper campaign, solve, one core (CPU)"),
    ("campaign_solve_wall_s_2threads", "<", 0.3, "s", "paper campaign, solve, two threads"),
    ("campaign_process_wall_s_j2", "<", 0.3, "s", "`shiftlab run paper.ini -j 2` (files)"),
    ("baseline_process_wall_s", "<", 0.25, "s", "`shiftlab run baseline.ini` process (wall)"),
    ("startup_cpu_ms", "<=", 5, "ms", "`shiftlab --version` (CPU)"),
    ("run_vs_exported_c", "<=", 1.3, "x", "our run process / exported C process (CPU)"),
    ("solve_vs_exported_c", "<=", 1.2, "x",
     "our in-process solve / exported C solve, same work: integration + output rows (CPU)"),
    ("solve_metrics_vs_exported_c", "<=", 1.2, "x",
     "ours with the streaming metrics and energy ledger / the same C solve (CPU)"),
    ("run_vs_scipy_process", ">=", 25, "x", "exported SciPy process / our process (CPU)"),
    ("run_vs_octave_process", ">=", 30, "x", "exported Octave process / our process (CPU)"),
    ("solve_vs_scipy", ">=", 50, "x", "SciPy solve / our solve, same work (CPU)"),
    ("solve_vs_octave", ">=", 10, "x", "Octave solve / our solve, same work (CPU)"),
    ("figures_wall_s", "<", 1, "s", "Figures 6-15, PNG + SVG (wall)"),
    ("figures_vs_matplotlib", ">=", 10, "x", "matplotlib / ours, all cores (wall)"),
    ("figures_cpu_vs_matplotlib", ">=", 10, "x", "matplotlib / ours, one thread each (CPU)"),
    ("frames_per_s", ">=", 20, "frames/s", "animation pipeline 1280x720 (bench_anim)"),
    ("frames_vs_png_encode", "<=", 1.5, "x", "pipeline / libpng, synthetic, 1 thread (old)"),
    ("frames_vs_png_encode_same_cores", "<=", 2.0, "x",
     "`shiftlab animate` / libpng on the same frames, level, 2 threads (wall)"),
    ("frames_vs_png_encode_cpu", "<=", 2.0, "x",
     "the same, process CPU / libpng's encoding CPU"),
    ("video_frames_per_s", ">=", 40, "frames/s",
     "video pipeline 1280x720, WebP + MP4, rendering included (bench_video)"),
    ("trans_video_frames_per_s", ">=", 20, "frames/s",
     "8HP sequence video 1280x720, 4 gearsets, WebP + MP4 (`shiftlab animate`, wall)"),
    ("long_run_peak_rss_mb", "<=", 80, "MB", "peak RSS of a 2000 s baseline run"),
    ("report_wall_s", "<=", 5, "s", "`make report` after the build (wall)"),
    ("report_peak_rss_mb", "<", 1024, "MB", "`make report` peak RSS"),
    ("report_dir_mb", "<=", 30, "MB", "report directory size"),
    ("study_cases_per_s", ">=", 100, "cases/s", "10 000-case metrics-only study, -j 2 (wall)"),
    ("study_peak_rss_mb", "<", 300, "MB", "that study's peak RSS"),
]


def main():
    sh("make --no-print-directory all build/bench_core build/bench_anim build/bench_video "
       "build/anim_quality")
    results["machine_before"] = machine()
    only = set(sys.argv[1:])
    for name, fn in SECTIONS:
        if only and name not in only:
            continue
        sys.stderr.write("bench: %s\n" % name)
        try:
            fn()
        except Exception as ex:  # report and go on: one section must not hide the others
            notes.append("%s: %s" % (name, ex))
    results["machine"] = machine()
    results["notes"] = notes
    path = os.path.join(OUT, "results.json")
    if only and os.path.exists(path):  # a partial run updates the last full one
        with open(path) as f:
            old = json.load(f)
        old.update(results)
        results.clear()
        results.update(old)
    with open(path + ".tmp", "w") as f:
        json.dump(results, f, indent=2)
    os.replace(path + ".tmp", path)
    print("%-34s %12s   %s" % ("measure", "value", "target"))
    for key, op, tgt, unit, _ in TARGETS:
        v = results.get(key)
        if v is None:
            print("%-34s %12s   %s %g %s" % (key, "n/a", op, tgt, unit))
            continue
        ok = {"<": v < tgt, "<=": v <= tgt, ">=": v >= tgt}[op]
        print("%-34s %12.4g   %s %g %s  %s" % (key, v, op, tgt, unit, "met" if ok else "NOT MET"))
    for n in notes:
        print("note:", n)
    print("written: %s" % path)


if __name__ == "__main__":
    main()
