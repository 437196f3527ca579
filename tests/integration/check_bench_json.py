#!/usr/bin/env python3
"""Checks what a module benchmark reports (`capsim bench NAME ... --json` and its table).

    check_bench_json.py --driver CAPSIM --bench NAME --threads N [--table] -- ARGS...

Runs `CAPSIM bench NAME ARGS... --json` in the environment it was given (so OMP_NUM_THREADS
reaches the benchmark), parses the JSON object and checks: the references are named (the
fluid step and the in-place copy bound with its traffic model), the lattice is the paper's
70x40x46, the machine block is there, every case has the fields of the report with positive
finite values, every case ran N threads, and each ratio of a single repetition is the ratio of
its medians. With --table it also runs the table form (ARGS without --json) and checks the
header names both references and that there is one line per case of the JSON object. Exit 0
when every check passes, 1 otherwise (each failure printed).
"""
import argparse
import json
import math
import subprocess
import sys

CASE_FIELDS = ["kernel_ms", "fluid_ms", "bound_ms", "kernel_over_fluid", "kernel_over_bound",
               "fluid_over_bound", "bound_gb_per_s"]
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def positive(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--driver", required=True)
    p.add_argument("--bench", required=True)
    p.add_argument("--threads", type=int, required=True)
    p.add_argument("--table", action="store_true")
    p.add_argument("args", nargs="*")
    a = p.parse_args()
    cmd = [a.driver, "bench", a.bench] + a.args + ["--json"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    check(r.returncode == 0, f"{' '.join(cmd)}: exit {r.returncode}\n{r.stdout}{r.stderr}")
    try:
        d = json.loads(r.stdout)
    except json.JSONDecodeError as e:
        check(False, f"not one JSON object ({e}):\n{r.stdout}")
        return 1
    check(d.get("benchmark") == a.bench, f"benchmark: {d.get('benchmark')}")
    check(isinstance(d.get("kernel"), str) and d["kernel"], "kernel named")
    check(isinstance(d.get("fluid_reference"), str) and "lbm_d3q19" in d["fluid_reference"],
          f"fluid_reference: {d.get('fluid_reference')}")
    check("in-place copy" in d.get("bound_reference", "") and "304 B/cell" in d["bound_reference"],
          f"bound_reference states the traffic model: {d.get('bound_reference')}")
    check(d.get("lattice") == [70, 40, 46], f"lattice: {d.get('lattice')}")
    check(d.get("bound_bytes_per_sweep") == 304 * 70 * 40 * 46,
          f"bound_bytes_per_sweep: {d.get('bound_bytes_per_sweep')}")
    check(d.get("statistic") == "median", "statistic: median")
    for k in ("steps", "reps"):
        check(isinstance(d.get(k), int) and d[k] >= 1, f"{k}: {d.get(k)}")
    m = d.get("machine", {})
    for k in ("hardware_threads", "omp_max_threads", "omp_num_threads_env", "compiler"):
        check(k in m, f"machine.{k} present")
    check(isinstance(d.get("setup"), dict), "setup object")
    cases = d.get("cases", [])
    check(len(cases) > 0, "at least one case")
    for c in cases:
        name = c.get("name")
        check(isinstance(name, str) and name, f"case name: {name}")
        check(c.get("threads") == a.threads, f"case {name}: threads {c.get('threads')}, "
              f"expected {a.threads}")
        for f in CASE_FIELDS:
            check(positive(c.get(f)), f"case {name}: {f} = {c.get(f)} (positive, finite)")
        if d.get("reps") == 1 and all(positive(c.get(f)) for f in CASE_FIELDS):
            # One repetition: the median of the ratios is the ratio of the medians.
            for ratio, num, den in (("kernel_over_fluid", "kernel_ms", "fluid_ms"),
                                    ("kernel_over_bound", "kernel_ms", "bound_ms"),
                                    ("fluid_over_bound", "fluid_ms", "bound_ms")):
                want = c[num] / c[den]
                check(abs(c[ratio] - want) <= 1e-4 * want,
                      f"case {name}: {ratio} {c[ratio]} vs {num}/{den} {want}")
    targets = d.get("targets", [])
    check(len(targets) > 0, "a target")
    for t in targets:
        check(isinstance(t.get("met"), bool) and positive(t.get("max_kernel_over_fluid")),
              f"target {t}")

    if a.table:
        cmd = [a.driver, "bench", a.bench] + a.args
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        check(r.returncode == 0, f"{' '.join(cmd)}: exit {r.returncode}\n{r.stdout}{r.stderr}")
        lines = r.stdout.splitlines()
        check(any(l.startswith("# fluid: ") and "lbm_d3q19" in l for l in lines),
              "table header names the fluid reference")
        check(any(l.startswith("# bound: in-place copy, 19 doubles read + 19 written per cell")
                  for l in lines), "table header states the bound's traffic model")
        rows = [l.split() for l in lines if l and not l.startswith("#")]
        check(rows and rows[0][:2] == ["case", "threads"], f"column header: {rows[:1]}")
        body = rows[1:]
        check(sorted(r[0] for r in body) == sorted(c["name"] for c in cases),
              f"one line per case: {[r[0] for r in body]}")
        check(all(r[1] == str(a.threads) for r in body), "table threads")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
