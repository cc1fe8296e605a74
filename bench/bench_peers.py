#!/usr/bin/env python3
"""
bench_peers.py -- shiftlab's solve of the baseline case against the same model
exported to SciPy (solve_ivp, BDF) and to Octave (ode15s): same equations, same
rtol / per-state atol / max step / BDF order limit (2), same output grid.

Interleaved A B C A B C ... (A = build/bench_core, one run; B = the exported
Python script; C = the exported Octave script), median of N runs of each. Times
are CPU seconds of the solve alone: bench_core's baseline_cpu_ms (in-process,
integration + output sampling + metrics and energy ledger), the scripts'
solve_cpu_s (integration + output sampling, without interpreter start-up and CSV
writing). Ratios are peer time / our time.

Usage (from the repository root, after `make all build/bench_core`):
    python3 bench/bench_peers.py [--runs 5] [--octave-runs N] [--shiftlab ./shiftlab]
                                 [--scenario scenarios/baseline.ini] [--json FILE]
Prints a table on stderr and a JSON fragment on stdout (or into --json FILE)
to merge into out/bench/results.json (one line, as bench/run.py reads it). A peer that is not installed (python3
with scipy: Debian python3-scipy; octave) is skipped and reported as null.
Needs only the Python standard library itself.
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


def run_json(cmd, cwd=None):
    r = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       text=True)
    if r.returncode != 0:
        raise RuntimeError('%s failed (%d): %s' % (' '.join(cmd), r.returncode,
                                                    r.stderr.strip()[-2000:]))
    lines = [ln for ln in r.stdout.splitlines() if ln.strip().startswith('{')]
    if not lines:
        raise RuntimeError('%s printed no JSON: %s' % (' '.join(cmd), r.stdout[-500:]))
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


def machine():
    cpu = None
    try:
        with open('/proc/cpuinfo') as fp:
            for ln in fp:
                if ln.startswith('model name'):
                    cpu = ln.split(':', 1)[1].strip()
                    break
    except OSError:
        pass
    return {'cpu': cpu, 'cores': os.cpu_count(), 'system': platform.platform()}


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--octave-runs', type=int, default=None,
                    help='runs of the Octave script (default: --runs)')
    ap.add_argument('--shiftlab', default='./shiftlab')
    ap.add_argument('--bench-core', default='build/bench_core')
    ap.add_argument('--scenario', default='scenarios/baseline.ini')
    ap.add_argument('--paper', default='scenarios/paper.ini')
    ap.add_argument('--json', default=None, help='write the JSON fragment here too')
    a = ap.parse_args(argv)
    runs = max(1, a.runs)
    oruns = max(0, a.octave_runs if a.octave_runs is not None else runs)

    for f in (a.shiftlab, a.bench_core):
        if not os.access(f, os.X_OK):
            sys.exit('bench_peers: %s not found (make all build/bench_core)' % f)
    py = find_python()
    octave = shutil.which('octave')
    tmp = tempfile.mkdtemp(prefix='shiftlab_bench_')
    scripts = {}
    if py:
        scripts['py'] = os.path.join(tmp, 'baseline.py')
        subprocess.run([a.shiftlab, 'export', a.scenario, '--format', 'python', '-o',
                        scripts['py'], '--quiet'], check=True)
    if octave:
        scripts['m'] = os.path.join(tmp, 'baseline.m')
        subprocess.run([a.shiftlab, 'export', a.scenario, '--format', 'octave', '-o',
                        scripts['m'], '--quiet'], check=True)

    ours, sp, oc, sp_stats, oc_stats = [], [], [], None, None
    for i in range(runs):
        r = run_json([a.bench_core, a.scenario, a.paper, '1'])
        ours.append(r['baseline_cpu_ms'] / 1e3)
        if py:
            s = run_json([py, scripts['py'], '-o', os.path.join(tmp, 'py.csv'), '--stats'])
            sp.append(s['solve_cpu_s'])
            sp_stats = s
        if octave and i < oruns:
            s = run_json([octave, '--no-gui', '-q', scripts['m'], '-o',
                          os.path.join(tmp, 'oct.csv'), '--stats'])
            oc.append(s['solve_cpu_s'])
            oc_stats = s
        print('bench_peers: run %d/%d: shiftlab %.1f ms%s%s' % (
            i + 1, runs, 1e3 * ours[-1],
            ', scipy %.3f s' % sp[-1] if py else '',
            ', octave %.2f s' % oc[-1] if octave and i < oruns else ''), file=sys.stderr)
    shutil.rmtree(tmp, ignore_errors=True)

    t_ours = statistics.median(ours)
    t_sp = statistics.median(sp) if sp else None
    t_oc = statistics.median(oc) if oc else None
    res = {
        'solve_vs_scipy': round(t_sp / t_ours, 2) if t_sp else None,
        'solve_vs_octave': round(t_oc / t_ours, 2) if t_oc else None,
        'peers': {
            'case': a.scenario,
            'method': 'same exported equations and tolerances (rtol, per-state atol, '
                      'max step, BDF order <= 2); CPU time of the solve; median of '
                      'interleaved runs',
            'shiftlab_baseline_cpu_s': round(t_ours, 6),
            'scipy_bdf_cpu_s': round(t_sp, 4) if t_sp else None,
            'octave_ode15s_cpu_s': round(t_oc, 3) if t_oc else None,
            'runs': {'shiftlab': len(ours), 'scipy': len(sp), 'octave': len(oc)},
            'scipy_stats': sp_stats,
            'octave_stats': oc_stats,
            'python': version([py, '-c', 'import sys, scipy, numpy; print("Python %s, '
                               'SciPy %s, NumPy %s" % (sys.version.split()[0], '
                               'scipy.__version__, numpy.__version__))']) if py else None,
            'octave': version([octave, '--version']) if octave else None,
            'machine': machine(),
        },
    }
    print('\n%-28s %12s %10s' % ('solver (baseline case)', 'CPU s', 'ratio'), file=sys.stderr)
    print('%-28s %12.4f %10s' % ('shiftlab (CVODES BDF)', t_ours, '1'), file=sys.stderr)
    if t_sp:
        print('%-28s %12.4f %10.1f' % ('SciPy solve_ivp BDF', t_sp, t_sp / t_ours),
              file=sys.stderr)
    else:
        print('%-28s %12s %10s' % ('SciPy solve_ivp BDF', 'skipped', '-'), file=sys.stderr)
    if t_oc:
        print('%-28s %12.4f %10.1f' % ('Octave ode15s', t_oc, t_oc / t_ours), file=sys.stderr)
    else:
        print('%-28s %12s %10s' % ('Octave ode15s', 'skipped', '-'), file=sys.stderr)
    if a.json:
        with open(a.json + '.tmp', 'w') as fp:
            fp.write(json.dumps(res, indent=2) + '\n')
        os.replace(a.json + '.tmp', a.json)
    print(json.dumps(res))  # one line: bench/run.py merges the last JSON line
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
