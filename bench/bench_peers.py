#!/usr/bin/env python3
"""
bench_peers.py -- shiftlab against the same case exported to C (CVODES, the
limit: "what a careful engineer would hand-write"), to SciPy (solve_ivp, BDF)
and to Octave (ode15s): same equations, rtol, per-state atol, max step, BDF
order limit (2) and output grid.

One round runs, side by side: (1) build/bench_core, the baseline solve in
process, two ways, each one solve in a fresh process: `rows` (integration and
output rows sampled, the exported C program's --no-output work) and the full
solve (the same plus the streaming metrics and the energy ledger; no files);
(2) the whole `shiftlab run` process (start-up, solve, trajectory.csv,
metrics, manifest); (3) the exported C program as a whole process writing
the same trajectory.csv; (4) the C program's solve alone (--no-output:
integration and output sampling, rows not formatted); (5) the SciPy script
process; (6) the Octave script process. Process CPU time (user + sys) comes
from wait4 of each child; the scripts also report their own solve CPU time
(integration and output sampling, without interpreter start-up and CSV
writing). The three in-process solves (ours two ways, the C program's) take
a few ms each and the host's noise is of that order, so each round repeats
them --solve-reps times, interleaved (and the two processes --process-reps
times). Medians over all of them; ratios:
  run_vs_exported_c     our process CPU / C process CPU            (<= 1.3)
  solve_vs_exported_c   our rows solve / C solve (same work)       (<= 1.2)
  solve_metrics_vs_exported_c  our full solve (+ metrics, ledger) / C solve
  run_vs_scipy_process  SciPy process CPU / our process CPU        (>= 25)
  run_vs_octave_process Octave process CPU / our process CPU       (>= 30)
  solve_vs_scipy, solve_vs_octave   their solve CPU / our rows solve (same work)
Our rows' column sums must equal the C program's "check" (the same rows).

Usage (from the repository root, after `make all build/bench_core`):
    python3 bench/bench_peers.py [--runs 5] [--octave-runs N] [--shiftlab ./shiftlab]
                                 [--scenario scenarios/baseline.ini] [--json FILE]
Prints a table on stderr and a JSON fragment on stdout (one line, as
bench/run.py reads it). A peer that is not installed (python3 with scipy:
Debian python3-scipy; octave; cc with libsundials-dev) is reported as null.
"""
import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def find_python():
    """An interpreter that imports scipy: $PYTHON, python3, /usr/bin/python3."""
    for cand in (os.environ.get('PYTHON'), 'python3', '/usr/bin/python3', sys.executable):
        if not cand:
            continue
        try:
            r = subprocess.run([cand, '-c', 'import scipy.integrate'],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        except OSError:
            continue
        if r.returncode == 0:
            return cand
    return None


def timed(cmd, cwd=None):
    """Runs cmd as one child; returns (stdout, cpu_s, wall_s, maxrss_mb), the CPU
    time (user + sys) and peak RSS of that child alone (wait4)."""
    with tempfile.TemporaryFile() as fo, tempfile.TemporaryFile() as fe:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, cwd=cwd, stdout=fo, stderr=fe)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        fo.seek(0)
        fe.seek(0)
        out = fo.read().decode(errors='replace')
        err = fe.read().decode(errors='replace')
    if p.returncode != 0:
        raise RuntimeError('%s failed (%d): %s' % (' '.join(cmd), p.returncode, err[-2000:]))
    return out, ru.ru_utime + ru.ru_stime, wall, ru.ru_maxrss / 1024.0


def last_json(text):
    lines = [ln for ln in text.splitlines() if ln.strip().startswith('{')]
    if not lines:
        raise RuntimeError('no JSON in: %s' % text[-500:])
    return json.loads(lines[-1])


def version(cmd):
    try:
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        lines = [ln for ln in r.stdout.splitlines() if ln.strip()]
        for ln in lines:
            if 'version' in ln.lower() or 'python' in ln.lower():
                return ln.strip()
        return lines[0].strip() if lines else None
    except OSError:
        return None


def med(v):
    return statistics.median(v) if v else None


def ratio(a, b):
    return round(a / b, 3) if a and b else None


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--solve-reps', type=int, default=9,
                    help='in-process solves of each kind per round (interleaved)')
    ap.add_argument('--process-reps', type=int, default=3,
                    help='`shiftlab run` and C program processes per round (interleaved)')
    ap.add_argument('--octave-runs', type=int, default=None,
                    help='runs of the Octave script (default: --runs)')
    ap.add_argument('--shiftlab', default='./shiftlab')
    ap.add_argument('--bench-core', default='build/bench_core')
    ap.add_argument('--scenario', default='scenarios/baseline.ini')
    ap.add_argument('--json', default=None, help='write the JSON fragment here too')
    a = ap.parse_args(argv)
    runs = max(1, a.runs)
    oruns = max(0, a.octave_runs if a.octave_runs is not None else runs)
    for f in (a.shiftlab, a.bench_core):
        if not os.access(f, os.X_OK):
            sys.exit('bench_peers: %s not found (make all build/bench_core)' % f)
    shiftlab = os.path.abspath(a.shiftlab)
    py = find_python()
    octave = shutil.which('octave')
    cc = shutil.which('cc')
    tmp = tempfile.mkdtemp(prefix='shiftlab_bench_')
    scripts = {}
    if py:
        scripts['py'] = os.path.join(tmp, 'baseline.py')
        subprocess.run([shiftlab, 'export', a.scenario, '--format', 'python', '-o',
                        scripts['py'], '--quiet'], check=True)
    if octave:
        scripts['m'] = os.path.join(tmp, 'baseline.m')
        subprocess.run([shiftlab, 'export', a.scenario, '--format', 'octave', '-o',
                        scripts['m'], '--quiet'], check=True)
    cexe = None
    if cc:
        src = os.path.join(tmp, 'baseline.c')
        subprocess.run([shiftlab, 'export', a.scenario, '--format', 'c', '-o', src, '--quiet'],
                       check=True)
        cexe = os.path.join(tmp, 'baseline_c')
        r = subprocess.run([cc, '-O2', '-o', cexe, src, '-lsundials_cvodes',
                            '-lsundials_nvecserial', '-lsundials_sunmatrixdense',
                            '-lsundials_sunlinsoldense', '-lm'], capture_output=True, text=True)
        if r.returncode != 0:
            print('bench_peers: the exported C does not build: %s' % r.stderr[-1000:],
                  file=sys.stderr)
            cexe = None
    os.makedirs(os.path.join(tmp, 'c'), exist_ok=True)

    m = {k: [] for k in ('solve', 'rows', 'run_cpu', 'run_wall', 'c_cpu', 'c_wall', 'c_solve',
                         'py_cpu', 'py_solve', 'oc_cpu', 'oc_solve', 'rows_minflt', 'c_minflt')}
    sp_stats = oc_stats = c_stats = rows_stats = None
    reps = max(1, a.solve_reps)
    preps = max(1, a.process_reps)
    for i in range(runs):
        for _ in range(reps):
            out, _, _, _ = timed([a.bench_core, a.scenario, '-', '1'])
            m['solve'].append(last_json(out)['baseline_cpu_ms'] / 1e3)
            out, _, _, _ = timed([a.bench_core, a.scenario, 'rows', '1'])
            rows_stats = last_json(out)
            m['rows'].append(rows_stats['rows_cpu_ms'] / 1e3)
            m['rows_minflt'].append(rows_stats['rows_minflt_first'])
            if cexe:
                out, _, _, _ = timed([cexe, '--no-output', '--stats'])
                c_stats = last_json(out)
                m['c_solve'].append(c_stats['solve_cpu_s'])
                if 'solve_minflt' in c_stats:
                    m['c_minflt'].append(c_stats['solve_minflt'])
        for _ in range(preps):
            _, cpu, wall, _ = timed([shiftlab, 'run', a.scenario, '-o', os.path.join(tmp, 'ours'),
                                     '--quiet'])
            m['run_cpu'].append(cpu)
            m['run_wall'].append(wall)
            if cexe:
                _, cpu, wall, _ = timed([cexe, '-o', os.path.join(tmp, 'c', 'trajectory.csv')])
                m['c_cpu'].append(cpu)
                m['c_wall'].append(wall)
        if py:
            out, cpu, _, _ = timed([py, scripts['py'], '-o', os.path.join(tmp, 'py.csv'),
                                    '--stats'])
            sp_stats = last_json(out)
            m['py_cpu'].append(cpu)
            m['py_solve'].append(sp_stats['solve_cpu_s'])
        if octave and i < oruns:
            out, cpu, _, _ = timed([octave, '--no-gui', '-q', scripts['m'], '-o',
                                    os.path.join(tmp, 'oct.csv'), '--stats'])
            oc_stats = last_json(out)
            m['oc_cpu'].append(cpu)
            m['oc_solve'].append(oc_stats['solve_cpu_s'])
        print('bench_peers: round %d/%d: solve %.1f ms (rows %.1f ms), run %.1f ms CPU%s%s%s' % (
            i + 1, runs, 1e3 * med(m['solve'][-reps:]), 1e3 * med(m['rows'][-reps:]),
            1e3 * med(m['run_cpu'][-preps:]),
            ', C run %.1f ms / solve %.1f ms' % (1e3 * med(m['c_cpu'][-preps:]),
                                                  1e3 * med(m['c_solve'][-reps:]))
            if cexe else '',
            ', scipy %.2f s' % m['py_cpu'][-1] if py else '',
            ', octave %.2f s' % m['oc_cpu'][-1] if octave and i < oruns else ''),
            file=sys.stderr)
    same_csv = None
    if cexe:
        with open(os.path.join(tmp, 'ours', 'cases', 'baseline', 'trajectory.csv'), 'rb') as f1, \
                open(os.path.join(tmp, 'c', 'trajectory.csv'), 'rb') as f2:
            same_csv = f1.read() == f2.read()
    shutil.rmtree(tmp, ignore_errors=True)

    M = {k: med(v) for k, v in m.items()}
    res = {
        'run_vs_exported_c': ratio(M['run_cpu'], M['c_cpu']),
        'solve_vs_exported_c': ratio(M['rows'], M['c_solve']),
        'solve_metrics_vs_exported_c': ratio(M['solve'], M['c_solve']),
        'run_vs_scipy_process': ratio(M['py_cpu'], M['run_cpu']),
        'run_vs_octave_process': ratio(M['oc_cpu'], M['run_cpu']),
        'solve_vs_scipy': ratio(M['py_solve'], M['rows']),
        'solve_vs_octave': ratio(M['oc_solve'], M['rows']),
        'peers': {
            'case': a.scenario,
            'method': 'same exported equations, tolerances (rtol, per-state atol, max step, '
                      'BDF order <= 2) and output grid; CPU seconds (user + sys from wait4 for '
                      'processes); medians of interleaved rounds',
            'shiftlab_solve_cpu_s': M['solve'],
            'shiftlab_rows_solve_cpu_s': M['rows'],
            'shiftlab_rows_minflt': M['rows_minflt'],
            'c_solve_minflt': M['c_minflt'],
            'rows_check_equal': (rows_stats['check'] == c_stats['check'])
                                if rows_stats and c_stats else None,
            'solve_reps_per_round': reps,
            'process_reps_per_round': preps,
            'shiftlab_process_cpu_s': M['run_cpu'],
            'shiftlab_process_wall_s': M['run_wall'],
            'c_process_cpu_s': M['c_cpu'],
            'c_process_wall_s': M['c_wall'],
            'c_solve_cpu_s': M['c_solve'],
            'c_trajectory_identical': same_csv,
            'scipy_process_cpu_s': M['py_cpu'],
            'scipy_solve_cpu_s': M['py_solve'],
            'octave_process_cpu_s': M['oc_cpu'],
            'octave_solve_cpu_s': M['oc_solve'],
            'runs': {k: len(v) for k, v in m.items()},
            'c_stats': c_stats,
            'scipy_stats': sp_stats,
            'octave_stats': oc_stats,
            'cc': version([cc, '--version']) if cc else None,
            'python': version([py, '-c', 'import sys, scipy, numpy; print("Python %s, '
                               'SciPy %s, NumPy %s" % (sys.version.split()[0], '
                               'scipy.__version__, numpy.__version__))']) if py else None,
            'octave': version([octave, '--version']) if octave else None,
            'system': platform.platform(),
        },
    }
    print('\n%-34s %12s' % ('baseline case', 'CPU s'), file=sys.stderr)
    for k, lab in (('rows', 'shiftlab rows solve (in process)'),
                   ('solve', 'shiftlab solve + metrics, ledger'), ('run_cpu', 'shiftlab run (process)'),
                   ('c_solve', 'exported C solve'), ('c_cpu', 'exported C (process)'),
                   ('py_cpu', 'SciPy script (process)'), ('oc_cpu', 'Octave script (process)')):
        print('%-34s %12s' % (lab, '%.4f' % M[k] if M[k] else 'skipped'), file=sys.stderr)
    for k in ('run_vs_exported_c', 'solve_vs_exported_c', 'solve_metrics_vs_exported_c',
              'run_vs_scipy_process',
              'run_vs_octave_process', 'solve_vs_scipy', 'solve_vs_octave'):
        print('%-34s %12s' % (k, res[k]), file=sys.stderr)
    if a.json:
        with open(a.json + '.tmp', 'w') as fp:
            fp.write(json.dumps(res, indent=2) + '\n')
        os.replace(a.json + '.tmp', a.json)
    print(json.dumps(res))  # one line: bench/run.py merges the last JSON line
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
