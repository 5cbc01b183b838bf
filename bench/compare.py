#!/usr/bin/env python3
"""soydem against LIGGGHTS 3.8.0 on the same dense soybean pile, side by side, in one command.

  python3 bench/compare.py                       # 4000 J-17 Yan-13B clumps, Hertz-Mindlin + CDT
  python3 bench/compare.py --model sphere        # 4000 spheres r = 3.3 mm
  python3 bench/compare.py --law linear          # linear spring-dashpot (LIGGGHTS hooke/stiffness)
  python3 bench/compare.py --law linear --bed-law hertz --same-state   # linear law on the Hertz-settled bed
  python3 bench/compare.py --clumps 200 --json   # small check; one JSON object on stdout

Steps (see bench/README.md):
 1. checks for `liggghts` and `mpirun` (installs the Debian packages liggghts and openmpi-bin with
    apt-get when they are missing and it runs as root; otherwise it stops and names them);
 2. checks that the LIGGGHTS multisphere template in bench/liggghts/ is soydem's current model;
 3. settles the pile once in LIGGGHTS (bench/liggghts/in.settle) and caches the restart in
    bench/cache/ (reused while N, model, law, protocol and template are unchanged);
 4. times LIGGGHTS from the restart with 1 and 2 MPI ranks (bench/liggghts/in.bench, no output
    inside the timed loop; figures from LIGGGHTS' own "Loop time");
 5. runs soydem's build/bench/bench_pile --json with 1 and 2 threads on the same N/model/law
    (the one-thread run pinned to CPU 0 with taskset, where LIGGGHTS' one rank is bound; with
    more threads, thread t bound to CPU t through OMP_PLACES, as LIGGGHTS' rank r is to core r);
 6. prints both codes' particle-steps/s and sphere-steps/s and the ratios soydem / LIGGGHTS;
 7. with 2 soydem threads, checks what CPUs 0 and 1 give together (cpu_pair_check below): the
    ceiling of any two-thread run on this machine.
With --repeat R, steps 4 and 5 alternate R times (LIGGGHTS, soydem, LIGGGHTS, ...) and the
figures are medians, so that a change in the machine's load hits both codes alike.
Python standard library only. Run from anywhere; paths are relative to the repository.
"""
import argparse
import hashlib
import json
import math
import os
import platform
import resource
import shutil
import subprocess
import sys
import time

BENCH = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(BENCH)
LIGDIR = os.path.join(BENCH, "liggghts")
sys.path.insert(0, LIGDIR)
sys.dont_write_bytecode = True  # no __pycache__ in the source tree
import make_template  # noqa: E402
import parse_log  # noqa: E402
import to_soydem  # noqa: E402

VARIETY = "J-17"
DT = 2e-6
SKIN = 0.0005          # m, the same Verlet skin as bench_pile (rebuild when a sphere moved skin/2)
SPHERE_RADIUS = 0.0033
DENSITY = 1213.0
# Reference speeds on a 2-vCPU machine of the kind this was written on (LIGGGHTS, 1 rank), used
# only to pick a default number of timed steps that takes a few minutes.
REF_SPHERE_STEPS_PER_S = {"clump": 3.1e6, "sphere": 4.7e6}


class Stop(Exception):
    pass


def log(msg):
    print(f"[compare] {msg}", file=sys.stderr, flush=True)


def run(cmd, **kw):
    log(" ".join(cmd))
    return subprocess.run(cmd, **kw)


# ---------------------------------------------------------------------------------------------
def ensure_tools(install):
    missing = [t for t, pkg in (("liggghts", "liggghts"), ("mpirun", "openmpi-bin")) if not shutil.which(t)]
    if not missing:
        return
    pkgs = ["liggghts" if t == "liggghts" else "openmpi-bin" for t in missing]
    if install and shutil.which("apt-get") and os.geteuid() == 0:
        env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
        cmd = ["apt-get", "install", "-y", "--no-install-recommends"] + pkgs
        if run(cmd, env=env).returncode != 0:
            run(["apt-get", "update"], env=env)
            run(cmd, env=env)
    still = [t for t in missing if not shutil.which(t)]
    if still:
        how = "" if not install else ", or run this as root to let it install them"
        raise Stop(f"missing {', '.join(still)}: install the Debian packages {' '.join(pkgs)} "
                   f"(apt-get install {' '.join(pkgs)}){how}")


def soydem_paths(build):
    b = build if os.path.isabs(build) else os.path.join(ROOT, build)
    return os.path.join(b, "soydem"), os.path.join(b, "bench", "bench_pile")


def template_name(model):
    return f"{model}_{VARIETY}"


def check_template(model, soydem):
    """The committed template must be the spheres soydem builds now; returns its sha256."""
    name = template_name(model)
    ms, lig = (os.path.join(LIGDIR, name + ext) for ext in (".multisphere", ".lig"))
    if os.path.exists(soydem):
        _, ms_text, lig_text = make_template.template_texts(make_template.model_json(soydem, model, VARIETY))
        for p, text in ((ms, ms_text), (lig, lig_text)):
            if not os.path.exists(p) or open(p).read() != text:
                raise Stop(f"{os.path.relpath(p, ROOT)} is missing or is not soydem's current {model} model: "
                           f"python3 bench/liggghts/make_template.py --soydem {soydem} --model {model}")
    elif not (os.path.exists(ms) and os.path.exists(lig)):
        raise Stop(f"no template {name} in bench/liggghts/ and no soydem executable at {soydem} to write it")
    else:
        log(f"warning: {soydem} not found, using bench/liggghts/{name}.multisphere unchecked")
    h = hashlib.sha256()
    for p in (ms, lig):
        h.update(open(p, "rb").read())
    return h.hexdigest()


def n_spheres(model):
    if model == "sphere":
        return 1
    for line in open(os.path.join(LIGDIR, template_name(model) + ".lig")):
        if line.startswith("variable NSPH equal"):
            return int(line.split()[-1])
    raise Stop(f"bench/liggghts/{template_name(model)}.lig has no NSPH")


def lig_vars(a, law=None, skin=SKIN):
    shape = "sphere" if a.model == "sphere" else "ms"
    v = {"LIGDIR": LIGDIR, "SHAPE": shape, "TPL": template_name(a.model), "LAW": law or a.law, "DT": repr(DT),
         "SKIN": repr(skin)}
    if shape == "sphere":
        v.update({"RSPH": repr(SPHERE_RADIUS), "RHO": repr(DENSITY)})
    return v


def var_args(v):
    out = []
    for k, val in v.items():
        out += ["-var", k, str(val)]
    return out


def cache_paths(a):
    """The settled bed's files: the bed is settled with a.bed_law (the timed law unless --bed-law)."""
    d = os.path.join(ROOT, "bench", "cache")
    base = os.path.join(d, f"liggghts_{a.model}_{a.bed_law}_{a.clumps}")
    return d, base + ".restart", base + ".json", os.path.join(d, "logs")


def settle_protocol(a, tpl_hash):
    return {"clumps": a.clumps, "model": a.model, "law": a.bed_law, "dt": DT, "skin": SKIN,
            "batch": a.batch, "insert_every": a.insert_every, "settle_steps": a.settle_steps,
            "template_sha256": tpl_hash}


def liggghts_settle(a, tpl_hash):
    """Settle once and cache; returns the settled state recorded with the restart."""
    d, rst, meta, logs = cache_paths(a)
    want = settle_protocol(a, tpl_hash)
    if os.path.exists(rst) and os.path.exists(meta) and not a.resettle:
        have = json.load(open(meta))
        if have.get("protocol") == want:
            log(f"using cached LIGGGHTS settled state {os.path.relpath(rst, ROOT)}")
            return have
        if a.skip_liggghts_settle:
            raise Stop(f"{os.path.relpath(rst, ROOT)} was settled with a different protocol "
                       f"({have.get('protocol')}); drop --skip-liggghts-settle to settle again")
        log("cached LIGGGHTS state is for another protocol or template: settling again")
    elif a.skip_liggghts_settle:
        raise Stop(f"--skip-liggghts-settle: no cached restart {os.path.relpath(rst, ROOT)}")
    os.makedirs(logs, exist_ok=True)
    name = os.path.basename(rst)[:-len(".restart")]
    lg, screen = os.path.join(logs, name + "_settle.log"), os.path.join(logs, name + "_settle.screen")
    v = lig_vars(a, a.bed_law)
    v.update({"N": a.clumps, "BATCH": a.batch, "IEVERY": a.insert_every, "NSETTLE": a.settle_steps,
              "RST": rst + ".tmp"})
    cmd = ["mpirun", "--allow-run-as-root", "--bind-to", "none", "-np", "1", "liggghts",
           "-in", os.path.join(LIGDIR, "in.settle")] + var_args(v) + ["-log", lg]
    log(f"settling {a.clumps} x {a.model} ({a.bed_law}) in LIGGGHTS, once (4000 clumps: about 25 min); "
        f"progress in {os.path.relpath(screen, ROOT)}")
    t0 = time.time()
    with open(screen, "w") as out:
        rc = run(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=ROOT).returncode
    if rc != 0 or not os.path.exists(rst + ".tmp"):
        raise Stop(f"LIGGGHTS settle failed (exit {rc}); see {screen}")
    fig = parse_log.figures(open(lg).read(), "settle")
    if fig.get("bodies") != a.clumps:
        raise Stop(f"LIGGGHTS settle ended with {fig.get('bodies')} particles, not {a.clumps}; see {lg}")
    os.replace(rst + ".tmp", rst)
    info = {"protocol": want, "wall_time_s": time.time() - t0, "state": {
        k: fig.get(k) for k in ("bodies", "atoms", "contacts", "kinetic_energy_J", "zmax_m", "inserted")},
        "liggghts_log": os.path.relpath(lg, ROOT)}
    with open(meta, "w") as f:
        json.dump(info, f, indent=2)
    log(f"settled in {info['wall_time_s']:.0f} s: {info['state']}")
    return info


def children_cpu_s():
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def liggghts_time(a, ranks, rep=0, nbench=None):
    """Times LIGGGHTS from the restart; also the CPU seconds (user + system) of mpirun and its ranks."""
    _, rst, _, logs = cache_paths(a)
    os.makedirs(logs, exist_ok=True)
    bed = "" if a.bed_law == a.law else f"_on_{a.bed_law}_bed"
    name = f"liggghts_{a.model}_{a.law}_{a.clumps}{bed}_bench_np{ranks}" + (f"_rep{rep}" if rep else "")
    lg, screen = os.path.join(logs, name + ".log"), os.path.join(logs, name + ".screen")
    v = lig_vars(a, skin=a.liggghts_skin)  # settled with SKIN; timed with --liggghts-skin
    v.update({"RST": rst, "NBENCH": a.steps if nbench is None else nbench})
    cmd = ["mpirun", "--allow-run-as-root", "--bind-to", "core", "-np", str(ranks), "liggghts",
           "-in", os.path.join(LIGDIR, "in.bench")] + var_args(v) + ["-log", lg]
    if nbench is not None:
        name += f"_{nbench}steps"
        lg, screen = os.path.join(logs, name + ".log"), os.path.join(logs, name + ".screen")
        cmd[-1] = lg
    load_before = load_average()
    cpu0 = children_cpu_s()
    with open(screen, "w") as out:
        rc = run(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=ROOT).returncode
    cpu = children_cpu_s() - cpu0
    if rc != 0:
        raise Stop(f"LIGGGHTS timed run with {ranks} rank(s) failed (exit {rc}); see {screen}")
    fig = parse_log.figures(open(lg).read(), "timed")
    if fig.get("bodies") != a.clumps:
        raise Stop(f"LIGGGHTS timed run has {fig.get('bodies')} particles, not {a.clumps}; see {lg}")
    fig["log"] = os.path.relpath(lg, ROOT)
    fig["cpu_s"] = cpu
    fig["load_average_1min_before"] = load_before
    fig["load_average_1min_after"] = load_average()
    log(f"LIGGGHTS {ranks} rank(s): {fig['steps_per_s']:.1f} steps/s, "
        f"{fig['particle_steps_per_s']:.3g} particle-steps/s, {fig['contacts']} contacts")
    return fig


def shared_state(a, soydem):
    """bench_pile's settled-state file made from LIGGGHTS' restart; returns its --cache folder."""
    d, rst, _, logs = cache_paths(a)
    folder = os.path.join(d, "from_liggghts")
    out = os.path.join(folder, f"pile_{a.model}_{a.bed_law}_{a.clumps}.bin")
    if os.path.exists(out) and os.path.getmtime(out) > os.path.getmtime(rst):
        log(f"using {os.path.relpath(out, ROOT)} (LIGGGHTS' settled state for soydem)")
        return folder
    dump = rst[:-len(".restart")] + ".dump"
    v = lig_vars(a, a.bed_law)
    v.update({"RST": rst, "DUMP": dump})
    cmd = ["mpirun", "--allow-run-as-root", "--bind-to", "none", "-np", "1", "liggghts",
           "-in", os.path.join(LIGDIR, "in.dump")] + var_args(v) + ["-log", "none"]
    with open(os.path.join(logs, os.path.basename(dump) + ".screen"), "w") as o:
        if run(cmd, stdout=o, stderr=subprocess.STDOUT, cwd=ROOT).returncode != 0 or not os.path.exists(dump):
            raise Stop(f"LIGGGHTS could not dump {rst}")
    try:
        offsets, radii = to_soydem.template(a.model, soydem)
        bodies, worst = to_soydem.convert(to_soydem.read_dump(dump), offsets, radii)
    except ValueError as e:
        raise Stop(f"converting LIGGGHTS' settled state: {e}")
    if len(bodies) != a.clumps:
        raise Stop(f"LIGGGHTS' settled state has {len(bodies)} bodies, not {a.clumps}")
    to_soydem.write_cache(bodies, out)
    os.remove(dump)
    log(f"wrote {os.path.relpath(out, ROOT)} from LIGGGHTS' restart (fit residual {worst:.1e} m)")
    return folder


def soydem_command(a, bench_pile, cache, threads, cpu=None):
    if not os.path.exists(bench_pile):
        raise Stop(f"no {bench_pile}: build it first (cmake --build <build dir> --target bench_pile), "
                   f"or give --build-dir")
    cmd = [bench_pile, "--clumps", str(a.clumps), "--model", a.model, "--law", a.law, "--settle-law", a.bed_law,
           "--steps", str(a.soydem_steps), "--threads", ",".join(str(t) for t in threads), "--json",
           "--skin", repr(a.soydem_skin * 1e3)]
    if cache:
        cmd += ["--cache", cache]
    if cpu is not None and shutil.which("taskset"):
        cmd = ["taskset", "-c", str(cpu)] + cmd
    return cmd


def bench_pile_json(p, out):
    if p.returncode != 0:
        raise Stop(f"bench_pile failed (exit {p.returncode})")
    try:
        return json.loads(out)
    except json.JSONDecodeError:
        raise Stop(f"bench_pile --json printed no JSON object: {out[:200]!r}")


def soydem_time(a, bench_pile, cache=None, threads=None):
    threads = threads or a.threads
    # One thread on CPU 0, where mpirun --bind-to core puts LIGGGHTS' one rank: the two one-thread
    # figures then come from the same vCPU (on a VM the two can differ by 1.5x at times).
    # More threads: thread t bound to CPU t, as mpirun --bind-to core binds LIGGGHTS' rank r to
    # core r (unbound, the kernel may move a thread or put both on one CPU for a while).
    cmd = soydem_command(a, bench_pile, cache, threads, 0 if list(threads) == [1] else None)
    env = None
    most = max(threads)
    if most > 1 and (os.cpu_count() or 1) >= most:
        places = ",".join("{%d}" % c for c in range(most))
        env = dict(os.environ, OMP_PLACES=places, OMP_PROC_BIND="close")
        log(f"OMP_PLACES={places} OMP_PROC_BIND=close")
    p = run(cmd, stdout=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    return bench_pile_json(p, p.stdout)


PROBE = "import time\nt = time.perf_counter()\nx = 0\nfor i in range(6000000): x += i * i\nprint(time.perf_counter() - t)"


def at_once(cmds):
    """Starts the commands together; their standard outputs when all have ended."""
    procs = [subprocess.Popen(c, stdout=subprocess.PIPE, text=True, cwd=ROOT) for c in cmds]
    outs = [p.communicate()[0] for p in procs]
    return procs, outs


def cpu_pair_check(a, bench_pile, cache):
    """What the machine's CPUs 0 and 1 give together, whatever the code.

    soydem's one-thread run alone on each CPU, then on both at once (two processes, no sharing):
    the sum of the two together over the faster one alone is the most any two-thread run could
    reach here. And a pure-arithmetic Python loop (no memory traffic) alone and with a copy on the
    other CPU: if it slows down, the two vCPUs share a core on the host, and no code gets 2x.
    """
    if (os.cpu_count() or 1) < 2 or not shutil.which("taskset"):
        return None
    log("CPU pair check: soydem one-thread runs on CPU 0 and CPU 1, alone and together")
    r = {}
    key = "soydem_particle_steps_per_s_1t"
    for cpu in (0, 1):
        p = run(soydem_command(a, bench_pile, cache, [1], cpu), stdout=subprocess.PIPE, text=True, cwd=ROOT)
        r[f"soydem_alone_cpu{cpu}"] = bench_pile_json(p, p.stdout)[key]
    procs, outs = at_once([soydem_command(a, bench_pile, cache, [1], cpu) for cpu in (0, 1)])
    for cpu in (0, 1):
        r[f"soydem_together_cpu{cpu}"] = bench_pile_json(procs[cpu], outs[cpu])[key]
    # Over the faster CPU alone: a vCPU can run at half speed for minutes, and a ceiling over the
    # slow one would flatter any two-thread figure.
    r["two_cpu_ceiling"] = ratio(r["soydem_together_cpu0"] + r["soydem_together_cpu1"],
                                 max(r["soydem_alone_cpu0"], r["soydem_alone_cpu1"]))
    probe = [["taskset", "-c", str(cpu), sys.executable, "-c", PROBE] for cpu in (0, 1)]
    for cpu in (0, 1):
        r[f"probe_alone_s_cpu{cpu}"] = float(subprocess.run(probe[cpu], stdout=subprocess.PIPE, text=True).stdout)
    _, outs = at_once(probe)
    for cpu in (0, 1):
        r[f"probe_together_s_cpu{cpu}"] = float(outs[cpu])
        r[f"probe_slowdown_cpu{cpu}"] = ratio(r[f"probe_together_s_cpu{cpu}"], r[f"probe_alone_s_cpu{cpu}"])
    return r


def load_average():
    try:
        return os.getloadavg()[0]
    except OSError:
        return None


def cpu_model():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def liggghts_version():
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f", "${Version}", "liggghts"], capture_output=True, text=True)
        return out.stdout.strip() or None
    except OSError:
        return None


# ---------------------------------------------------------------------------------------------
def default_steps(a, nsph):
    """Timed steps for about 150 s of LIGGGHTS on one rank at the reference speed (1000..50000)."""
    rate = REF_SPHERE_STEPS_PER_S["sphere" if a.model == "sphere" else "clump"]
    steps = 150 * rate / (a.clumps * nsph)
    return int(min(50000, max(1000, round(steps / 1000) * 1000)))


def ratio(x, y):
    return x / y if x and y else None


def fmt(v):
    if v is None:
        return "-"
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clumps", type=int, default=4000, help="number of particles (default 4000)")
    ap.add_argument("--model", default="yan-13", help="yan-13 (J-17 size; any soydem model with a template) or sphere")
    ap.add_argument("--law", default="hertz", choices=["hertz", "linear"], help="contact law of the timed part")
    ap.add_argument("--bed-law", choices=["hertz", "linear"],
                    help="time on the bed settled with this law (default: --law); both codes then start from "
                         "that bed and run --law from it")
    ap.add_argument("--repeat", type=int, default=1,
                    help="alternate LIGGGHTS and soydem this many times and report medians (default 1)")
    ap.add_argument("--steps", type=int, help="LIGGGHTS timed steps (default: about 150 s on one rank)")
    ap.add_argument("--soydem-steps", type=int, help="soydem timed steps (default: the same as --steps)")
    ap.add_argument("--ranks", default="1,2", help="LIGGGHTS MPI ranks to time (default 1,2)")
    ap.add_argument("--threads", default="1,2", help="soydem threads to time (default 1,2)")
    ap.add_argument("--build-dir", default=os.environ.get("SOYDEM_BUILD_DIR", "build"),
                    help="soydem build folder with soydem and bench/bench_pile (default build, or $SOYDEM_BUILD_DIR as for scripts/setup.sh)")
    ap.add_argument("--skip-liggghts-settle", action="store_true", help="use the cached restart; stop if none")
    ap.add_argument("--resettle", action="store_true", help="settle LIGGGHTS again even if a restart is cached")
    ap.add_argument("--settle-only", action="store_true", help="only settle (and cache) the LIGGGHTS state")
    ap.add_argument("--same-state", action="store_true",
                    help="start soydem from LIGGGHTS' settled state (converted restart) instead of its own")
    ap.add_argument("--skip-soydem", action="store_true", help="time LIGGGHTS only")
    ap.add_argument("--skip-liggghts", action="store_true", help="time soydem only")
    ap.add_argument("--no-install", action="store_true", help="never call apt-get")
    ap.add_argument("--settle-steps", type=int, default=100000, help="LIGGGHTS settling steps after insertion (0.2 s)")
    ap.add_argument("--batch", type=int, default=1000, help="particles requested per insertion event")
    ap.add_argument("--insert-every", type=int, default=5000, help="steps between insertion events")
    ap.add_argument("--no-cpu-pair-check", action="store_true",
                    help="skip the check of what CPUs 0 and 1 give together (run when soydem is timed on 2 threads)")
    ap.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    ap.add_argument("--skin", type=float, metavar="MM",
                    help="neighbour skin of both codes' timed runs in mm (default 0.5; the beds are settled with 0.5)")
    ap.add_argument("--liggghts-skin", type=float, metavar="MM", help="LIGGGHTS' timed skin in mm (overrides --skin)")
    ap.add_argument("--soydem-skin", type=float, metavar="MM", help="soydem's timed skin in mm (overrides --skin)")
    ap.add_argument("--out", metavar="FILE", help="also write the JSON object to FILE (with or without --json)")
    a = ap.parse_args()
    if a.out:
        out_dir = os.path.dirname(os.path.abspath(a.out))
        if not os.path.isdir(out_dir):
            ap.error(f"--out {a.out}: no folder {out_dir}")
        if os.path.isdir(a.out):
            ap.error(f"--out {a.out}: is a folder, give a file name")
    try:
        a.ranks = [int(r) for r in a.ranks.split(",") if r]
        a.threads = [int(t) for t in a.threads.split(",") if t]
    except ValueError:
        ap.error("--ranks and --threads take comma-separated integers, e.g. 1,2")
    if a.clumps < 1:
        ap.error("--clumps must be >= 1")
    for opt, val in (("--skin", a.skin), ("--liggghts-skin", a.liggghts_skin), ("--soydem-skin", a.soydem_skin)):
        if val is not None and not (val > 0 and math.isfinite(val)):
            ap.error(f"{opt} {val}: must be a positive length in mm")
    both = SKIN if a.skin is None else a.skin * 1e-3
    a.liggghts_skin = both if a.liggghts_skin is None else a.liggghts_skin * 1e-3  # metres from here on
    a.soydem_skin = both if a.soydem_skin is None else a.soydem_skin * 1e-3
    if a.repeat < 1:
        ap.error("--repeat must be >= 1")
    if a.bed_law is None:
        a.bed_law = a.law
    if a.model != "sphere" and not os.path.exists(os.path.join(LIGDIR, template_name(a.model) + ".lig")) \
            and not os.path.exists(soydem_paths(a.build_dir)[0]):
        ap.error(f"--model {a.model}: no bench/liggghts/{template_name(a.model)}.lig (write it with make_template.py)")

    try:
        soydem, bench_pile = soydem_paths(a.build_dir)
        res = {"clumps": a.clumps, "model": a.model, "law": a.law, "bed_settled_with": a.bed_law, "dt_s": DT,
               "skin_m": SKIN, "liggghts_skin_m": a.liggghts_skin, "repeats": a.repeat}  # soydem_skin_m: bench_pile's
        lig = {}
        if not a.skip_liggghts:
            ensure_tools(not a.no_install)
            tpl_hash = check_template(a.model, soydem) if a.model != "sphere" else "sphere"
            nsph = n_spheres(a.model)
            if a.steps is None:
                a.steps = default_steps(a, nsph)
            if a.steps < 1:
                raise Stop("--steps must be >= 1")
            settled = liggghts_settle(a, tpl_hash)
            res["liggghts_settled_state"] = settled["state"]
            if a.settle_only:
                print(json.dumps(res, indent=2))
                return 0
        elif a.steps is None:
            a.steps = default_steps(a, 13 if a.model != "sphere" else 1)
        if a.soydem_steps is None:
            a.soydem_steps = a.steps
        res["liggghts_steps"] = a.steps
        res["soydem_steps"] = a.soydem_steps
        res["load_average_1min_before"] = load_average()
        if res["load_average_1min_before"] and res["load_average_1min_before"] > 0.5:
            log(f"warning: load average {res['load_average_1min_before']:.2f}: the machine is busy, "
                f"figures will be low and noisy")
        soy_cache = None
        res["soydem_start_state"] = "own settle (bench_pile)"
        if not a.skip_soydem and a.same_state:
            if a.skip_liggghts:
                ensure_tools(not a.no_install)
                liggghts_settle(a, check_template(a.model, soydem) if a.model != "sphere" else "sphere")
            soy_cache = shared_state(a, soydem)
            res["soydem_start_state"] = "LIGGGHTS' settled state (" + os.path.relpath(soy_cache, ROOT) + ")"
        if a.bed_law != a.law:
            res["soydem_start_state"] += f", settled with the {a.bed_law} law"
        # Alternate the codes: LIGGGHTS r ranks, soydem t threads, for each (r, t) pair, a.repeat times.
        lig_runs = {r: [] for r in a.ranks}
        soy_runs = {t: [] for t in a.threads}
        pairs = list(zip(a.ranks, a.threads)) + [(r, None) for r in a.ranks[len(a.threads):]] \
            + [(None, t) for t in a.threads[len(a.ranks):]]
        # CPU seconds of a 1-step LIGGGHTS run (start, read_restart, set-up, report): subtracted from
        # each timed run's CPU seconds, so that both codes' CPU figures cover the timed steps only.
        lig_setup_cpu = {}
        if not a.skip_liggghts:
            for r in a.ranks:
                lig_setup_cpu[r] = liggghts_time(a, r, nbench=1)["cpu_s"]
        for rep in range(a.repeat):
            for r, t in pairs:
                if r is not None and not a.skip_liggghts:
                    lig_runs[r].append(liggghts_time(a, r, rep if a.repeat > 1 else 0))
                if t is not None and not a.skip_soydem:
                    soy_runs[t].append(soydem_time(a, bench_pile, soy_cache, [t]))

        def med(xs):
            xs = sorted(x for x in xs if x is not None)
            if not xs:
                return None
            n = len(xs)
            return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])

        if not a.skip_liggghts:
            for r in a.ranks:
                runs = lig_runs[r]
                lig[r] = runs[-1]
                for key in ("steps_per_s", "particle_steps_per_s", "sphere_steps_per_s"):
                    res[f"liggghts_{key}_{r}r"] = med([x[key] for x in runs])
                res[f"liggghts_contacts_{r}r"] = runs[-1]["contacts"]
                res[f"liggghts_setup_cpu_s_{r}r"] = lig_setup_cpu[r]
                res[f"liggghts_particle_steps_per_cpu_s_{r}r"] = med(
                    [a.clumps * a.steps / (x["cpu_s"] - lig_setup_cpu[r]) if x["cpu_s"] > lig_setup_cpu[r] else None
                     for x in runs])
                if a.repeat > 1:
                    res[f"liggghts_particle_steps_per_s_{r}r_runs"] = [x["particle_steps_per_s"] for x in runs]
                    res[f"liggghts_load_average_before_{r}r_runs"] = [x["load_average_1min_before"] for x in runs]
            first = lig[a.ranks[0]]
            res["liggghts_timed_state"] = {k: first.get(k) for k in
                                           ("bodies", "atoms", "contacts", "kinetic_energy_J", "zmax_m",
                                            "neighbour_pairs", "neighbour_builds")}
        if not a.skip_soydem:
            for t in a.threads:
                runs = soy_runs[t]
                for k, v in runs[-1].items():
                    if k.startswith("soydem_"):
                        res[k] = v
                for key in ("particle_steps_per_s", "sphere_steps_per_s"):
                    res[f"soydem_{key}_{t}t"] = med([x.get(f"soydem_{key}_{t}t") for x in runs])
                res[f"soydem_particle_steps_per_cpu_s_{t}t"] = med(
                    [a.clumps * a.soydem_steps / (x[f"soydem_cpu_user_s_{t}t"] + x[f"soydem_cpu_sys_s_{t}t"])
                     for x in runs if x.get(f"soydem_cpu_user_s_{t}t")])
                if a.repeat > 1:
                    res[f"soydem_particle_steps_per_s_{t}t_runs"] = [x.get(f"soydem_particle_steps_per_s_{t}t")
                                                                     for x in runs]
                    res[f"soydem_load_average_before_{t}t_runs"] = [x.get(f"soydem_load_average_before_{t}t")
                                                                    for x in runs]
        for t, r in zip(a.threads, a.ranks):
            sp = res.get(f"soydem_particle_steps_per_s_{t}t")
            lp = res.get(f"liggghts_particle_steps_per_s_{r}r")
            res[f"ratio_{t}t"] = ratio(sp, lp)
            res[f"ratio_sphere_{t}t"] = ratio(res.get(f"soydem_sphere_steps_per_s_{t}t"),
                                              res.get(f"liggghts_sphere_steps_per_s_{r}r"))
            res[f"ratio_cpu_{t}t"] = ratio(res.get(f"soydem_particle_steps_per_cpu_s_{t}t"),
                                           res.get(f"liggghts_particle_steps_per_cpu_s_{r}r"))
        if len(a.threads) > 1:
            res[f"soydem_scaling_{a.threads[-1]}t"] = ratio(res.get(f"soydem_particle_steps_per_s_{a.threads[-1]}t"),
                                                            res.get(f"soydem_particle_steps_per_s_{a.threads[0]}t"))
        if 2 in a.threads and not a.skip_soydem and not a.no_cpu_pair_check:
            pair = cpu_pair_check(a, bench_pile, soy_cache)
            if pair:
                res["cpu_pair_check"] = pair
                res["soydem_share_of_two_cpu_ceiling"] = ratio(
                    res.get("soydem_particle_steps_per_s_2t"),
                    pair["soydem_together_cpu0"] + pair["soydem_together_cpu1"])
        res["load_average_1min_after"] = load_average()
        res["machine"] = {"cpu": cpu_model(), "cpus": os.cpu_count(), "liggghts_package": liggghts_version(),
                          "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    except Stop as e:
        print(f"compare: {e}", file=sys.stderr)
        return 2

    if a.out:
        tmp = a.out + ".tmp"
        with open(tmp, "w") as f:
            json.dump(res, f, indent=2)
            f.write("\n")
        os.replace(tmp, a.out)  # whole or not at all
        log(f"figures written to {a.out}")
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    print(f"\n{a.clumps} x {a.model} ({a.law} law, on the {a.bed_law}-settled bed), J-17 material, dt {DT:g} s, "
          f"timed skin LIGGGHTS {a.liggghts_skin * 1e3:g} mm, soydem {a.soydem_skin * 1e3:g} mm (settled with "
          f"{SKIN * 1e3:g}); LIGGGHTS {a.steps} timed steps, soydem {a.soydem_steps}"
          + (f"; medians of {a.repeat} alternating runs" if a.repeat > 1 else ""))
    cols = [(f"soydem {t}t", "soydem", t) for t in a.threads] + [(f"LIGGGHTS {r}r", "liggghts", r) for r in a.ranks]
    print(f"{'':18}" + "".join(f"{c[0]:>14}" for c in cols) + "".join(f"{'ratio ' + str(t) + 't':>10}" for t in a.threads))
    for label, key, rkey in (("particle-steps/s", "particle_steps_per_s", "ratio"),
                             ("sphere-steps/s", "sphere_steps_per_s", "ratio_sphere"),
                             ("p.-steps/CPU s", "particle_steps_per_cpu_s", "ratio_cpu")):
        row = f"{label:18}"
        for _, code, n in cols:
            row += f"{fmt(res.get(f'{code}_{key}_{n}' + ('t' if code == 'soydem' else 'r'))):>14}"
        for t in a.threads:
            row += f"{fmt(res.get(f'{rkey}_{t}t')):>10}"
        print(row)
    print("p.-steps/CPU s: particle-steps per CPU second (user + system) of the timed steps, less sensitive to a busy "
          "machine than the wall-clock figures")
    print("ratio = soydem n threads / LIGGGHTS n ranks; soydem started from: " + res["soydem_start_state"])
    if "liggghts_settled_state" in res:
        s = res["liggghts_settled_state"]
        print(f"LIGGGHTS settled state: {s.get('contacts')} sphere-sphere contacts, KE {fmt(s.get('kinetic_energy_J'))} J, "
              f"highest sphere centre {fmt((s.get('zmax_m') or 0) * 1e3)} mm")
    if "liggghts_timed_state" in res:
        s = res["liggghts_timed_state"]
        print(f"LIGGGHTS after the timed steps: {s.get('contacts')} contacts, KE {fmt(s.get('kinetic_energy_J'))} J, "
              f"{s.get('neighbour_pairs')} neighbour pairs, {s.get('neighbour_builds')} list builds")
    if "cpu_pair_check" in res:
        c = res["cpu_pair_check"]
        print(f"CPUs 0 and 1: soydem one thread alone {fmt(c['soydem_alone_cpu0'])} / {fmt(c['soydem_alone_cpu1'])}, "
              f"both at once {fmt(c['soydem_together_cpu0'])} + {fmt(c['soydem_together_cpu1'])}: "
              f"no two-thread run can beat {fmt(c['two_cpu_ceiling'])}x here; soydem's 2 threads reached "
              f"{fmt(res.get('soydem_share_of_two_cpu_ceiling'))} of that. A pure-arithmetic loop ran "
              f"{fmt(c['probe_slowdown_cpu0'])}x (CPU 0) and {fmt(c['probe_slowdown_cpu1'])}x (CPU 1) slower "
              f"with another on the other CPU")
    la, lb = res.get("load_average_1min_before"), res.get("load_average_1min_after")
    if la is not None:
        print(f"load average (1 min) before/after: {la:.2f} / {lb:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
