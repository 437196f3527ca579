#!/usr/bin/env python3
"""What a new user meets first, end to end on the driver (one CTest test per --case):

help       every verb has --help listing its options; --version and `capsim version` work;
           `capsim help VERB`; an unknown option exits 2; `modules NAME --markdown`.
helpers    the plot helpers: a driver without its helpers beside it and none on PATH names the
           helper and where it looked; a helper that fails under the python3 on PATH names
           CAPSIM_PYTHON.
units      a time-compressed study prints one physical value per quantity (study block and
           groups agree, the implied temperature does not depend on s) and timeseries.csv's
           time column ends at the run's physical duration (s = 1).
warnings   check warns of bodies in a fluid with no coupling (a study is refused), of scales
           far outside anything physical; a radius in metres names the body's radius key;
           did-you-mean for model names, module names and --set paths.
overwrite  a run refuses a non-empty output folder; --overwrite removes the earlier run's
           outputs (no stale snapshots) and keeps other files; --restart of a folder without
           a checkpoint says so.
check_sweep  `capsim check SWEEP.yaml` validates and shows every point; compressed intervals
           below 10 steps are warned about; observables are checked against every point.
vtp        body .vtp files overlay the periodic fluid: shifted into the box, with an image
           where the body sticks out.
bench      `capsim bench lbm` honours --threads and OMP_NUM_THREADS.
slurm      the Slurm script: `cd ... || exit 1`, placeholders, no array throttle by default.
small      summary.json "final_units"; scene.yaml numbers as written; plot titles.
regime     a sweep whose runs are all undetermined labels its points undetermined.
from       a contact preparation (study.prepare) stops when converged and writes its
           checkpoint; `run SCENE --from DIR` starts a new run from it in another folder and
           prints the regime label; --from into the checkpoint's own folder, a scene that does
           not fit, a missing checkpoint and --from with --restart are refused (exit 2); a
           run started so, split and restarted, writes the rows of the run straight through.
readme     the README's install, snapshot and demo statements hold.
"""
import argparse
import csv
import json
import os
import re
import shutil
import stat
import struct
import subprocess
import sys

p = argparse.ArgumentParser()
p.add_argument("--driver", required=True)
p.add_argument("--source", required=True)
p.add_argument("--work", required=True)
p.add_argument("--case", required=True)
p.add_argument("--python", help="a python3 with matplotlib (plot-title checks)")
a = p.parse_args()
a.driver = os.path.abspath(a.driver)
a.source = os.path.abspath(a.source)
DEMO = os.path.join(a.source, "examples", "paper", "demo.yaml")

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what, flush=True)


def run(*args, env=None, driver=None):
    r = subprocess.run([driver or a.driver, *args], cwd=a.work, capture_output=True, text=True,
                       env=env, timeout=300)
    return r.returncode, r.stdout + r.stderr


def write(name, text):
    path = os.path.join(a.work, name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)
    return path


FLUID = """run: {steps: 40, seed: 1, threads: 1, check_interval: 10}
output: {timeseries_interval: 10, snapshot_interval: 10, progress: false}
fluid: {model: lbm_d3q19, nx: 8, ny: 8, nz: 8, tau: 0.8, top_wall_velocity: 1.0e-4}
"""

shutil.rmtree(a.work, ignore_errors=True)
os.makedirs(a.work)


def case_help():
    verbs = {"run": ["--out", "--set", "--steps", "--threads", "--restart", "--overwrite",
                     "--quiet"],
             "check": ["--set", "FILE"], "inspect": ["CHECKPOINT"],
             "modules": ["NAME", "--markdown"], "bench": ["NAME", "--threads"],
             "sweep": ["--workers", "--only", "--aggregate", "--slurm", "--plot", "--throttle"],
             "version": []}
    for verb, options in verbs.items():
        rc, out = run(verb, "--help")
        check(rc == 0, f"capsim {verb} --help exits {rc}\n{out}")
        for o in options:
            check(o in out, f"capsim {verb} --help does not list {o}\n{out}")
        rc2, out2 = run("help", verb)
        check(rc2 == 0 and out2 == out, f"capsim help {verb} differs from capsim {verb} --help")
    rc, out = run("--help")
    check(rc == 0 and all(v in out for v in verbs), f"capsim --help lists the verbs\n{out}")
    rc, v1 = run("--version")
    rc2, v2 = run("version")
    check(rc == 0 and rc2 == 0 and re.search(r"\d+\.\d+", v1) and v1.split()[-1] == v2.split()[-1],
          f"capsim --version / capsim version: {v1!r} {v2!r}")
    rc, out = run("run", "--bogus")
    check(rc == 2 and "error in input" in out and "--help" in out,
          f"an unknown option exits 2 naming --help: {rc}\n{out}")
    rc, out = run("run", "x.yaml", "--steps", "abc")
    check(rc == 2 and "error in input" in out, f"a bad number exits 2: {rc}\n{out}")
    rc, out = run()
    check(rc == 2, f"no verb exits 2: {rc}")
    rc, out = run("modules", "lbm_d3q19", "--markdown")
    lines = out.splitlines()
    check(rc == 0 and lines[0].startswith("| key | type | default |") and
          lines[1].startswith("|---") and any(l.startswith("| `nx` | integer |") for l in lines),
          f"modules lbm_d3q19 --markdown prints a Markdown table\n{out}")
    # --set takes one value per occurrence and repeats.
    write("fluid.yaml", FLUID)
    rc, out = run("check", "fluid.yaml", "--set", "run.steps=7", "--set", "fluid.tau=0.9")
    check(rc == 0 and "run.steps 7" in out, f"repeated --set: {rc}\n{out}")


def case_helpers():
    # A driver alone in a folder (no helpers beside it) with nothing on PATH.
    lone = os.path.join(a.work, "lone")
    os.makedirs(lone)
    shutil.copy2(a.driver, os.path.join(lone, "capsim"))
    write("fluid.yaml", FLUID)
    write("sweep.yaml", "scene: fluid.yaml\nout: sw\ngrid: {fluid.tau: [0.8]}\n")
    env = dict(os.environ, PATH="/nonexistent")
    env.pop("CAPSIM_PYTHON", None)
    rc, out = run("sweep", "sweep.yaml", "--aggregate", "--plot", env=env,
                  driver=os.path.join(lone, "capsim"))
    check(rc == 0, f"aggregate without helpers still exits 0: {rc}\n{out}")
    check("capsim-plot-sweep" in out and "beside" in out and "PATH" in out,
          f"the missing helper is named with where it was looked for\n{out}")
    # The build tree's driver has its helpers beside it; a python3 on PATH without what the
    # helper needs makes it fail: the message names CAPSIM_PYTHON.
    helper = os.path.join(os.path.dirname(a.driver), "capsim-plot-sweep")
    check(os.path.exists(helper), f"{helper} is beside the driver")
    fake = os.path.join(a.work, "fakebin")
    os.makedirs(fake)
    py = write("fakebin/python3", "#!/bin/sh\necho 'no module named matplotlib' >&2\nexit 1\n")
    os.chmod(py, os.stat(py).st_mode | stat.S_IEXEC)
    env = dict(os.environ, PATH=fake + ":/usr/bin:/bin")
    env.pop("CAPSIM_PYTHON", None)
    rc, out = run("sweep", "sweep.yaml", "--aggregate", "--plot", env=env)
    check(rc == 0 and "CAPSIM_PYTHON" in out, f"a failing helper names CAPSIM_PYTHON\n{out}")


def number(out, name):
    m = re.search(r"^\s*" + re.escape(name) + r"\s+(\S+)", out, re.M)
    return float(m.group(1)) if m else None


def case_units():
    vals = {}
    for s in (100, 400):
        rc, out = run("check", DEMO, "--set", f"study.time_compression={s}")
        check(rc == 0, f"check demo at s = {s}: {rc}\n{out}")
        vals[s] = out
        # The study block and the groups block give one physical modulus and off-rate.
        study_e, group_e = number(out, "E_cap [Pa]"), re.search(r"= ([0-9.e+-]+) Pa", out)
        check(study_e is not None and group_e and
              abs(float(group_e.group(1)) / study_e - 1) < 1e-3,
              f"s = {s}: E_cap [Pa] of the study block and the groups differ\n{out}")
        koff = [float(m) for m in re.findall(r"^\s*k_off \[1/s\]\s+(\S+)", out, re.M)]
        check(len(koff) == 2 and abs(koff[0] / koff[1] - 1) < 1e-3,
              f"s = {s}: k_off [1/s] of the study block and the groups differ: {koff}")
        check("s = 1" in out, f"s = {s}: physical figures are not labelled s = 1\n{out}")
    t100, t400 = number(vals[100], "T_implied"), number(vals[400], "T_implied")
    check(t100 and t400 and abs(t100 / t400 - 1) < 1e-3 and 100 < t100 < 1000,
          f"implied temperature depends on s: {t100} {t400}")
    # A short compressed run: the time column ends at the physical duration check prints.
    sets = ["--set", "run.steps=10000", "--set", "output.timeseries_interval=5000",
            "--set", "output.plots=false"]
    rc, out = run("check", DEMO, *sets)
    duration = number(out, "duration [s]")
    rc, out = run("run", DEMO, *sets, "--out", "units-run", "--quiet")
    check(rc == 0, f"short demo run: {rc}\n{out}")
    with open(os.path.join(a.work, "units-run", "timeseries.csv")) as f:
        rows = [l.split(",") for l in f.read().splitlines()]
    col = rows[0].index("time [s]")
    last = float(rows[-1][col])
    check(duration and abs(last / duration - 1) < 1e-4,  # check prints 5 digits
          f"timeseries time ends at {last} s, check says the run lasts {duration} s")
    with open(os.path.join(a.work, "units-run", "summary.json")) as f:
        summary = json.load(f)
    check(summary["units"].get("time_compression") == 100, "summary.json units.time_compression")


def case_warnings():
    body = ("bodies:\n  - {name: capsule, model: lsm_shell, center: [4, 4, 4], radius: 2.5, "
            "layers: 1, subdivisions: 1}\n")
    write("nocoupling.yaml", FLUID + body)
    rc, out = run("check", "nocoupling.yaml")
    check(rc == 0 and "warning:" in out and "no coupling" in out,
          f"bodies in a fluid without coupling are warned about\n{out}")
    with open(DEMO) as f:
        demo = f.read()
    write("study_nocoupling.yaml", demo.replace("coupling: {model: bounce_back}\n", ""))
    rc, out = run("check", "study_nocoupling.yaml")
    check(rc == 2 and "coupling" in out, f"a study without coupling is refused: {rc}\n{out}")
    write("fluid.yaml", FLUID)
    rc, out = run("check", "fluid.yaml", "--set", "units.dx=0.8")
    check(rc == 0 and "warning:" in out and "units.dx" in out,
          f"units.dx = 0.8 (m) is warned about\n{out}")
    rc, out = run("check", DEMO, "--set", "bodies.capsule.radius=1.0e-5")
    check(rc == 2 and "bodies[0].radius" in out and "metres" in out,
          f"a radius in metres names bodies[0].radius\n{out}")
    rc, out = run("check", DEMO, "--set", "adhesion.bonds.model=Bell")
    check(rc == 2 and "did you mean 'bell'" in out, f"model: Bell suggests bell\n{out}")
    rc, out = run("modules", "belll")
    check(rc == 2 and "did you mean 'bell'" in out, f"modules belll suggests bell\n{out}")
    rc, out = run("check", DEMO, "--set", "study.shear=0.5")
    check(rc == 2 and "did you mean 'shear_rate'" in out,
          f"--set study.shear suggests shear_rate\n{out}")


def vti_count(d):
    snaps = os.path.join(a.work, d, "snapshots")
    return len([f for f in os.listdir(snaps) if f.endswith(".vti")])


def case_overwrite():
    write("fluid.yaml", FLUID)
    rc, out = run("run", "fluid.yaml", "--out", "o", "--quiet")
    check(rc == 0 and vti_count("o") == 5, f"first run: {rc}, {out}")
    write("o/notes.txt", "mine\n")
    rc, out = run("run", "fluid.yaml", "--out", "o", "--steps", "10", "--quiet")
    check(rc == 2 and "not empty" in out and "--overwrite" in out,
          f"a non-empty output folder is refused: {rc}\n{out}")
    check(vti_count("o") == 5, "a refused run wrote nothing")
    rc, out = run("run", "fluid.yaml", "--out", "o", "--steps", "10", "--overwrite", "--quiet")
    check(rc == 0, f"--overwrite runs: {rc}\n{out}")
    with open(os.path.join(a.work, "o", "snapshots.pvd")) as f:
        listed = f.read().count(".vti")
    check(vti_count("o") == listed == 2, f"stale snapshots left: {vti_count('o')} .vti, "
          f"{listed} listed")
    check(os.path.exists(os.path.join(a.work, "o", "notes.txt")), "--overwrite kept other files")
    # --overwrite never removes the scene file being run.
    write("here/scene.yaml", FLUID)
    rc, out = run("run", "here/scene.yaml", "--out", "here", "--overwrite", "--quiet")
    check(rc == 2 and os.path.exists(os.path.join(a.work, "here", "scene.yaml")),
          f"--overwrite of the scene's own folder is refused: {rc}\n{out}")
    # A sweep's run folder is not taken over by a plain run.
    write("sweep.yaml", "scene: fluid.yaml\nout: sw\ngrid: {fluid.tau: [0.8, 0.9]}\n")
    rc, out = run("sweep", "sweep.yaml", "--workers", "1")
    check(rc == 0, f"sweep: {rc}\n{out}")
    rc, out = run("run", "fluid.yaml", "--out", "sw/runs/0001", "--quiet")
    check(rc == 2, f"a sweep's run folder is refused: {rc}\n{out}")
    rc, out = run("sweep", "sweep.yaml")
    check(rc == 0 and "0 to do" in out, f"the sweep re-run does nothing: {out}")
    # --restart of a folder without a checkpoint says so before anything else.
    rc, out = run("run", "--restart", "o")
    check(rc == 2 and "no checkpoint" in out, f"--restart without checkpoint: {rc}\n{out}")


def demo_sweep(verb, name, body):
    """`capsim VERB` of a sweep file over the demo scene; its exit code must be 0."""
    rc, out = run(verb, write(name + ".yaml", f"scene: {DEMO}\nout: sw-{name}\n" + body))
    check(rc == 0, f"capsim {verb} {name}.yaml: {rc}\n{out}")
    return out


def case_check_sweep():
    out = demo_sweep("check", "demo", "set: [\"output.snapshot_interval=1000\", "
                     "\"study.time_compression=400\"]\ngrid: {study.shear_rate: [0.1, 0.6]}\n")
    check(out.count(": valid") >= 3 and "point 0" in out and "point 1" in out,
          f"every point is shown\n{out}")
    check("after time compression s = 400" in out and "output.snapshot_interval 3" in out,
          f"the effective intervals are shown\n{out}")
    check("warning: output.snapshot_interval is 3 steps" in out,
          f"an interval below 10 steps is warned about\n{out}")
    rc, out = run("check", DEMO, "--set", "study.time_compression=400", "--set",
                  "output.snapshot_interval=1000")
    check(rc == 0 and "warning: output.snapshot_interval is 3 steps" in out,
          f"check SCENE warns too\n{out}")
    # An observable one point's models do not report is refused, naming the point.
    sweep = write("bm_sweep.yaml", f"scene: {DEMO}\nout: sw-bm\nobservables: [bonds.bonds]\n"
                  "grid: {adhesion.bonds.model: [bell, morse]}\n")
    rc, out = run("check", sweep)
    if rc == 0:  # both models report it: then the table has it for both
        check("point 1" in out, f"bell/morse sweep checked\n{out}")
    else:
        check(rc == 2 and "sweep point 1" in out and "bonds.bonds" in out,
              f"an observable missing at point 1 is named: {rc}\n{out}")


def vtp_points(path):
    """The point coordinates and `image` flags of a .vtp written appended-raw, UInt64 headers."""
    with open(path, "rb") as f:
        data = f.read()
    head, raw = data.split(b"<AppendedData encoding=\"raw\">", 1)
    raw = raw[raw.index(b"_") + 1:]
    head = head.decode()
    n = int(re.search(r'NumberOfPoints="(\d+)"', head).group(1))

    def block(offset, fmt):
        size = struct.unpack_from("<Q", raw, offset)[0]
        count = size // struct.calcsize(fmt)
        return struct.unpack_from("<" + fmt * count, raw, offset + 8)

    po = int(re.search(r'<Points>\s*<DataArray[^>]*offset="(\d+)"', head).group(1))
    io = int(re.search(r'Name="image"[^>]*offset="(\d+)"', head).group(1))
    pts = block(po, "d")
    return [pts[3 * i:3 * i + 3] for i in range(n)], block(io, "B")


def case_vtp():
    # A shell across the x boundary (centre 14.5 in a 16-wide box) and one a period out.
    scene = ("run: {steps: 1, seed: 1, threads: 1}\n"
             "output: {timeseries_interval: 1, snapshot_interval: 1, progress: false}\n"
             "fluid: {model: lbm_d3q19, nx: 16, ny: 12, nz: 10, tau: 0.8}\n"
             "bodies:\n"
             "  - {name: a, model: lsm_shell, center: [14.5, 6, 5], radius: 3, layers: 1, "
             "subdivisions: 1}\n"
             "  - {name: b, model: lsm_shell, center: [40.0, 6, 5], radius: 3, layers: 1, "
             "subdivisions: 1}\n")
    write("vtp.yaml", scene)
    rc, out = run("run", "vtp.yaml", "--out", "vtp-out", "--quiet")
    check(rc == 0, f"vtp scene: {rc}\n{out}")
    snaps = os.path.join(a.work, "vtp-out", "snapshots")
    for name, img_expected in (("a", True), ("b", False)):
        f = sorted(x for x in os.listdir(snaps) if x.startswith(name + "_") and
                   x.endswith(".vtp"))[-1]
        pts, image = vtp_points(os.path.join(snaps, f))
        own = [p for p, i in zip(pts, image) if i == 0]
        imgs = [p for p, i in zip(pts, image) if i == 1]
        cx = sum(p[0] for p in own) / len(own)
        check(-0.5 <= cx < 15.5, f"body {name}: centroid x {cx} outside the periodic box")
        check(bool(imgs) == img_expected,
              f"body {name}: {len(imgs)} image points, expected {'some' if img_expected else 0}")
        if a.python and imgs:  # tools that read a body from its .vtp skip the images
            r = subprocess.run([a.python, os.path.join(a.source, "tools", "capsim-shell-modes"),
                                os.path.join(snaps, f), "--layers", "1"],
                               capture_output=True, text=True)
            check(r.returncode == 0 and f"{len(own)} nodes" in r.stdout,
                  f"capsim-shell-modes counts the images\n{r.stdout}{r.stderr}")
        if imgs:
            check(len(imgs) == len(own) and
                  abs(sum(p[0] for p in imgs) / len(imgs) - (cx - 16)) < 1e-9,
                  f"body {name}: the image is not one period over")


def case_bench():
    env = dict(os.environ, OMP_NUM_THREADS="1")
    base = ["bench", "lbm", "--json", "--size", "12x10x8", "--steps", "2", "--reps", "1"]
    rc, out = run(*base, env=env)
    check(rc == 0, f"bench lbm under OMP_NUM_THREADS=1: {rc}\n{out}")
    if rc == 0:
        threads = [c["threads"] for c in json.loads(out)["cases"]]
        check(threads == [1], f"OMP_NUM_THREADS=1 gives only 1-thread rows: {threads}")
    env.pop("OMP_NUM_THREADS")
    rc, out = run(*base, "--threads", "2", env=env)
    if rc == 0:
        threads = [c["threads"] for c in json.loads(out)["cases"]]
        check(threads == [2], f"--threads 2 gives only 2-thread rows: {threads}")
    else:
        check(False, f"bench lbm --threads 2: {rc}\n{out}")
    rc, out = run("bench", "solids", "--reps", "5", "--json",
                  env=dict(os.environ, OMP_NUM_THREADS="1"))
    rows = [c["threads"] for c in json.loads(out)["cases"]] if rc == 0 else []
    check(rc == 0 and rows and set(rows) == {1},
          f"bench solids under OMP_NUM_THREADS=1 runs only 1-thread rows: {rows}\n{out}")
    rc, out = run("bench", "lbm", "--help")
    check(rc == 0 and "--threads" in out, f"bench lbm --help: {rc}\n{out}")


def case_slurm():
    write("fluid.yaml", FLUID)
    write("sweep.yaml", "scene: fluid.yaml\nout: sw\nworkers: 1\ngrid: {fluid.tau: [0.8, 0.9]}\n")
    rc, out = run("sweep", "sweep.yaml", "--slurm")
    check(rc == 0, f"--slurm: {rc}\n{out}")
    with open(os.path.join(a.work, "sw", "sweep.slurm")) as f:
        t = f.read()
    check(re.search(r"^cd .* \|\| exit 1$", t, re.M), "cd without || exit")
    check("#SBATCH --array=0-1\n" in t, "the array is throttled to the sweep's workers")
    for k in ("--mem", "--partition", "--account"):
        check(f"##SBATCH {k}=" in t, f"no placeholder for {k}")
    rc, out = run("sweep", "sweep.yaml", "--slurm", "--throttle", "2")
    with open(os.path.join(a.work, "sw", "sweep.slurm")) as f:
        check("#SBATCH --array=0-1%2\n" in f.read(), "--throttle 2")


def case_small():
    write("fluid.yaml", FLUID)
    rc, out = run("run", "fluid.yaml", "--out", "s", "--set", "fluid.tau=0.7",
                  "--set", "fluid.top_wall_velocity=0.0003", "--quiet")
    check(rc == 0, f"run: {rc}\n{out}")
    with open(os.path.join(a.work, "s", "summary.json")) as f:
        summary = json.load(f)
    units = summary.get("final_units", {})
    check(units.get("step") == "dt" and units.get("time") == "s" and
          set(units) == set(summary["final"]), f"summary.json final_units: {units}")
    with open(os.path.join(a.work, "s", "scene.yaml")) as f:
        text = f.read()
    for line in ("tau: 0.7\n", "top_wall_velocity: 0.0003\n"):
        check(line in text, f"scene.yaml does not print {line.strip()} as written\n{text}")
    # Study numbers as written: shear_rate 0.1 at s = 100 (rates x s then / s).
    rc, out = run("run", DEMO, "--set", "run.steps=200", "--set", "study.shear_rate=0.1",
                  "--set", "output.plots=false", "--out", "s-study", "--quiet")
    check(rc == 0, f"study run: {rc}\n{out}")
    with open(os.path.join(a.work, "s-study", "summary.json")) as f:
        text = f.read()
    q = json.loads(text)["study"]["quantities"]
    for name, value in (("shear_rate", "0.1"), ("E", "0.073"), ("Phi", "0.62"), ("k_off", "7.6")):
        m = re.search(r'"' + re.escape(name) + r'": \{[^}]*"value": ([^,\n]+)', text)
        check(m and m.group(1) == value,
              f"summary.json study {name} prints {m.group(1) if m else '?'}, written {value}")
    check(q["shear_rate"]["value"] == 0.1, "study shear_rate")
    if a.python:
        # The figures' titles (tools/capsim-plot-run): the run's controls, and a map's title
        # clear of its colour bar.
        code = f"""
import importlib.machinery, importlib.util, json
loader = importlib.machinery.SourceFileLoader("plotrun", {os.path.join(a.source, "tools", "capsim-plot-run")!r})
spec = importlib.util.spec_from_loader("plotrun", loader)
m = importlib.util.module_from_spec(spec)
loader.exec_module(m)
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
d = {os.path.join(a.work, "s-study")!r}
with open(d + "/summary.json") as f:
    summary = json.load(f)
t = m.run_title(d, summary)
print("TITLE", t.replace(chr(10), " | "))
fig, ax, bar = m.draw_map(plt, [[0.0, 1.0], [1.0, 0.5]], 4.0, "$w_r$ per step (s = 1)",
                          t + chr(10) + "1234 bonds at step 11000, mean $w_r$ by position")
fig.canvas.draw()
r = fig.canvas.get_renderer()
print("OVERLAP", fig._suptitle.get_window_extent(r).overlaps(bar.ax.get_tightbbox(r)))
"""
        r = subprocess.run([a.python, "-c", code], capture_output=True, text=True)
        out = r.stdout + r.stderr
        check(r.returncode == 0 and "shear_rate 0.1" in out and "s 100" in out,
              f"figure titles show the run's parameters\n{out}")
        check("OVERLAP False" in out, f"the map's title runs into its colour bar\n{out}")


def case_readme():
    with open(os.path.join(a.source, "README.md")) as f:
        readme = f.read()
    check("cmake --install" in readme and
          readme.index("cmake --install") < readme.index("find_package"),
          "README: install comes before find_package")
    with open(DEMO) as f:
        demo = f.read()
    fluid = re.search(r"nx: (\d+)\s+ny: (\d+)\s+nz: (\d+)", demo)
    sub = re.search(r"model: lsm_substrate\s+nx: (\d+)\s+ny: (\d+)\s+nz: (\d+)", demo)
    for what, m in (("box", fluid), ("substrate", sub)):
        check(m and " x ".join(m.groups()) in readme,
              f"README: the demo's {what} {m.groups() if m else '?'} is not described as it is")
    # The default writes no snapshots, and the README's way turns them on.
    flat = " ".join(readme.split())
    check("snapshots for ParaView are off by default (`output.snapshot_interval: 0`)" in flat and
          "--set output.snapshot_interval=1000" in flat, "README: snapshots off, how to turn on")
    write("plain.yaml", FLUID.replace(", snapshot_interval: 10", ""))
    rc, out = run("check", "plain.yaml")
    check("output.snapshot_interval 0 (off)" in out, f"default snapshots are off\n{out}")
    rc, out = run("run", "plain.yaml", "--out", "snap", "--set", "output.snapshot_interval=20",
                  "--quiet")
    check(rc == 0 and vti_count("snap") == 3, f"snapshots on: {rc}\n{out}")


def case_regime():
    # Runs far too short for the regime rule: every run is undetermined, so is every point.
    demo_sweep("sweep", "regime", "workers: 2\nset: [\"run.steps=2000\", \"output.plots=false\"]\n"
               "grid: {adhesion.bonds.model: [bell, morse]}\n")
    with open(os.path.join(a.work, "sw-regime", "sweep.csv")) as f:
        runs = list(csv.DictReader(f))
    with open(os.path.join(a.work, "sw-regime", "summary.csv")) as f:
        points = list(csv.DictReader(f))
    check([r["regime"] for r in runs] == ["undetermined"] * 2, f"runs: {runs}")
    check([p["regime"] for p in points] == ["undetermined"] * 2,
          f"summary.csv labels undetermined points {[p['regime'] for p in points]}")


TINY_STUDY = os.path.join(a.source, "tests", "integration", "tiny_study.yaml")
TINY_SETS = ["--set", "run.steps=400", "--set", "run.threads=1", "--set",
             "output.timeseries_interval=10", "--set", "output.progress=false", "--set",
             "output.plots=false", "--set", "fluid.top_wall_start_step=0", "--set",
             "study.shear_rate=50", "--set", "study.regime_window=50"]


def case_from():
    shutil.copy(TINY_STUDY, os.path.join(a.work, "tiny.yaml"))
    rc, out = run("run", "tiny.yaml", *TINY_SETS, "--out", "prep", "--quiet", "--set",
                  "study.prepare=true",
                  "--set", "study.prepare_window=100", "--set", "study.prepare_tolerance=1e6")
    check(rc == 0 and "contact converged at step 100" in out and "--from prep" in out,
          f"preparation: {rc}\n{out}")
    check(os.path.exists(os.path.join(a.work, "prep", "checkpoint.ckpt")),
          "the preparation wrote its checkpoint")
    rc, out = run("run", "tiny.yaml", *TINY_SETS, "--from", "prep", "--out", "flow", "--quiet")
    check(rc == 0 and "regime: " in out and "gamma_dot R" in out, f"--from: {rc}\n{out}")
    with open(os.path.join(a.work, "flow", "summary.json")) as f:
        j = json.load(f)
    check(j["started_from"]["step"] == 100 and j["steps"] == 400 and j["first_step"] == 100,
          f"summary of the run started from the checkpoint: {j.get('started_from')}")
    with open(os.path.join(a.work, "flow", "timeseries.csv")) as f:
        rows = list(csv.reader(f))
    check(rows[1][0] == "100" and rows[-1][0] == "400", f"rows {rows[1][0]} ... {rows[-1][0]}")
    # A run started from a checkpoint checkpoints and restarts like any other: split at step
    # 300 and restarted to 400, it writes the same rows as the run straight to 400.
    rc, out = run("run", "tiny.yaml", *TINY_SETS, "--from", "prep", "--out", "split", "--quiet",
                  "--steps",
                  "300", "--set", "output.checkpoint_interval=100")
    check(rc == 0, f"--from to step 300: {rc}\n{out}")
    rc, out = run("run", "--restart", "split", "--steps", "400", "--quiet")
    check(rc == 0, f"--restart of a run started --from: {rc}\n{out}")
    with open(os.path.join(a.work, "split", "timeseries.csv")) as f:
        check(f.read() == open(os.path.join(a.work, "flow", "timeseries.csv")).read(),
              "the restarted run's timeseries equals the run straight to step 400")
    rc, out = run("run", "tiny.yaml", *TINY_SETS, "--from", "prep", "--out", "prep", "--quiet")
    check(rc == 2 and "folder of the checkpoint" in out, f"--from into its own folder: {out}")
    rc, out = run("run", "tiny.yaml", *TINY_SETS, "--from", "prep/checkpoint.ckpt", "--out",
                  "f2", "--quiet",
                  "--set", "fluid.nx=26", "--set", "bodies.substrate.nx=28")
    check(rc == 2 and "does not fit" in out and "fluid box: checkpoint 24 x 24 x 20" in out,
          f"a scene that does not fit: {rc}\n{out}")
    rc, out = run("run", "tiny.yaml", *TINY_SETS, "--from", "nowhere", "--out", "f3", "--quiet")
    check(rc == 2 and "no such checkpoint" in out, f"a missing checkpoint: {rc}\n{out}")
    rc, out = run("run", "--restart", "prep", "--from", "prep", "--quiet")
    check(rc == 2 and "exclude each other" in out, f"--from with --restart: {rc}\n{out}")


cases = {"regime": case_regime, "from": case_from, "readme": case_readme, "help": case_help, "helpers": case_helpers, "units": case_units,
         "warnings": case_warnings, "overwrite": case_overwrite,
         "check_sweep": case_check_sweep, "vtp": case_vtp, "bench": case_bench,
         "slurm": case_slurm, "small": case_small}
cases[a.case]()
if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print(f"case {a.case}: all checks passed")
