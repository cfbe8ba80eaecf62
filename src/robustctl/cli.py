"""The ``robustctl`` command line: list, run, reproduce, report, sweep, codegen."""
from __future__ import annotations

import argparse
import re
import sys
import tomllib

from .errors import RobustCtlError


BARE = re.compile(r"[A-Za-z_][A-Za-z0-9_+\-]*")


def _parse_set(items: list[str]) -> dict:
    """``KEY=VALUE`` pairs; VALUE is TOML (a bare word is a string). A value that is neither, such as
    an unclosed list, is refused with TOML's reason."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise RobustCtlError(f"`--set {item}`: expected KEY=VALUE. Fix: e.g. --set k=2.0 or --set x0=[1,0]")
        key, value = item.split("=", 1)
        key = key.strip()
        if not key or any(not part for part in key.split(".")):
            raise RobustCtlError(f"`--set {item}`: the key is empty. Fix: e.g. --set k=2.0 or --set rise.beta=2.0")
        try:
            out[key] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError as e:
            if not BARE.fullmatch(value.strip()):
                raise RobustCtlError(f"`--set {item}`: {value!r} is not a TOML value ({e}). Fix: e.g. x0=[1.0, 0.0], "
                                     "switching=\"sat\", known_sign={b=3.0}") from None
            out[key] = value.strip()          # a bare word is a string
    return out


def cmd_list(args) -> int:
    from .studies import registry
    for sc in registry.all_scenarios():
        where = f"ch{sc.chapter}" if sc.chapter else "   "
        print(f"{sc.name:28s} {registry.package_of(sc.name):8s} {where}  {sc.summary}")
    return 0


def _report(path, summary) -> None:
    status = "all claims hold" if summary["passed"] else "SOME CLAIMS FAIL"
    print(f"{summary['scenario']}: {status} ({summary['elapsed_s']:.1f} s) -> {path}")
    for c in summary["claims"]:
        v = c.get("verdict", "pass" if c["passed"] else "fail")
        tag = {"pass": "ok", "fail": "FAIL", "not reproduced": "not reproduced", "not judged": "not judged"}[v]
        kind = " (design check)" if c.get("kind") == "design check" else ""
        crit = f" [criterion: {c['criterion']}]" if c.get("checks") else ""
        print(f"  [{tag}]{kind} {c['name']}: {c['measured']}{crit}")


def cmd_run(args) -> int:
    from .output import check_run_folder, run_and_write
    from .studies import registry
    from ._fs import check_out
    from ._validate import seed
    sc = registry.get(args.name)
    overrides = _parse_set(args.set)
    if args.dry_run:
        seed("--seed", args.seed)
        sc.resolve(overrides)
        check_run_folder(check_out(args.out), sc.name)
        print(f"{sc.name}: parameters valid; nothing run or written (--dry-run)")
        return 0
    path, summary = run_and_write(sc, overrides, args.seed, args.out)
    _report(path, summary)
    return 1 if args.check and not summary["passed"] else 0


def _reproduce_one(name: str, quick: bool, seed: int, out: str) -> tuple:
    """One scenario of ``reproduce`` (in a worker process when --jobs > 1): (path, summary, wall s)."""
    import time

    from .analysis import montecarlo
    from .output import run_and_write
    from .studies import registry
    sc = registry.get(name)
    t = time.perf_counter()
    said = [t]

    def progress(done, total):                  # a long study says how far it is, every 30 s at most
        now = time.perf_counter()
        if now - said[0] >= 30.0:
            said[0] = now
            print(f"  {name}: {done}/{total} samples of a study, {now - t:.0f} s", flush=True)

    montecarlo.PROGRESS = progress
    try:
        path, summary = run_and_write(sc, dict(sc.quick) if quick else {}, seed, out)
    finally:
        montecarlo.PROGRESS = None
    return path, summary, time.perf_counter() - t


def _jobs(value) -> int:
    import os
    if value is None:
        return max(1, os.cpu_count() or 1)
    if value < 1:
        raise RobustCtlError(f"`--jobs {value}`: needs at least 1 process. Fix: e.g. --jobs 2, or leave it out "
                             f"(one per CPU)")
    return value


def cmd_reproduce(args) -> int:
    from .studies import registry
    from ._fs import check_out
    from ._validate import seed
    chosen = [registry.get(n) for n in args.only] if args.only else registry.all_scenarios(args.package)
    seed("--seed", args.seed)
    check_out(args.out)
    jobs = min(_jobs(args.jobs), len(chosen))
    from .output import check_run_folder
    for sc in chosen:                                      # every parameter set valid, every folder ours, before any runs
        sc.resolve(dict(sc.quick) if args.quick else {})
        check_run_folder(args.out, sc.name)
    package = registry.package_of(chosen[0].name) if args.only else args.package
    build_report = registry.report_builder(package)
    if build_report is not None and hasattr(build_report, "preflight"):
        build_report.preflight(args.out)
    import time
    failed = []
    start = time.perf_counter()
    # the costliest first (Scenario.cost; then the large studies, those with a smaller `quick` set), so that
    # no long one starts last and the processes finish together
    todo = sorted(chosen, key=lambda sc: (-sc.cost, not sc.quick)) if jobs > 1 else chosen
    print(f"reproducing {len(chosen)} scenarios into {args.out} with {jobs} process{'es' if jobs > 1 else ''}",
          flush=True)

    def done(i, sc, path, summary, wall):
        print(f"[{i}/{len(chosen)}, {time.perf_counter() - start:.0f} s] {sc.name} in {wall:.1f} s", flush=True)
        _report(path, summary)
        if not summary["passed"]:
            failed.append(sc.name)

    if jobs == 1:
        for i, sc in enumerate(todo, 1):
            print(f"[{i}/{len(chosen)}, {time.perf_counter() - start:.0f} s] {sc.name} ...", flush=True)
            done(i, sc, *_reproduce_one(sc.name, args.quick, args.seed, args.out))
    else:
        import multiprocessing
        from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
        import os

        from ._fs import die_with_parent
        # fresh interpreters (spawn): numba's thread pool is not safe to fork; the kernel cache's folder
        # locks make a kernel two processes need compile once, the other loading it. Each worker ends
        # when this process ends, even killed: none is left writing or holding a scenario's lock
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"),
                                 initializer=die_with_parent, initargs=(os.getpid(),)) as pool:
            running = {pool.submit(_reproduce_one, sc.name, args.quick, args.seed, args.out): sc for sc in todo}
            i = 0
            while running:
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for f in finished:
                    sc = running.pop(f)
                    i += 1
                    done(i, sc, *f.result())
    report = build_report(args.out, order=[sc.name for sc in chosen],
                          subtitle=" (quick: the test suite's smaller studies)" if args.quick else "") \
        if build_report is not None else f"none (package {package!r} registers no report)"
    print(f"reproduced {len(chosen)} scenarios into {args.out} in {time.perf_counter() - start:.1f} s; "
          + ("every claim holds" if not failed else f"claims fail in: {', '.join(failed)}"))
    print(f"report: {report}")
    return 1 if failed else 0


def cmd_report(args) -> int:
    from pathlib import Path

    from .studies import registry
    build_report = registry.report_builder()
    if build_report is None:
        raise RobustCtlError("no installed package registers a report (entry point group robustctl.reports). "
                             "Fix: install robustctl (pip install .), which registers the dissertation's report")
    found = [p for p in Path(args.results).glob("*/summary.json") if not p.parent.name.startswith(".")]
    if not found:
        raise RobustCtlError(f"`{args.results}` holds no scenario results (no */summary.json). "
                             "Fix: give the folder `robustctl reproduce --out` wrote")
    print(f"report: {build_report(args.results, order=registry.names())}")
    return 0


def cmd_sweep(args) -> int:
    from pathlib import Path

    from .sweeps import load_sweep, run_sweep, summarize
    from ._fs import check_out
    spec = load_sweep(args.file)                        # every error here comes before anything is written
    out = check_out(Path(args.out) if args.out else Path("results") / "sweeps" / Path(args.file).stem)
    if args.dry_run:
        print(f"sweep {spec.source}: valid; {spec.scenario}, {spec.n_rows} samples in {spec.n_chunks} chunks of "
              f"{spec.chunk} -> {out}; nothing run or written (--dry-run)")
        return 0
    where = f"on {args.scheduler}" if args.scheduler else "here"
    print(f"sweep {spec.source}: {spec.scenario}, {spec.n_rows} samples in {spec.n_chunks} chunks of {spec.chunk}, "
          f"{where} -> {out}", flush=True)
    o = run_sweep(spec, out, scheduler=args.scheduler, progress=not args.no_progress)
    if o.interrupted:
        done = len(o.store.done())
        print(f"interrupted: {done} of {spec.n_chunks} chunks are stored in {out}; rerun the same command to "
              "resume (no stored sample is recomputed)", file=sys.stderr)
        return 130
    counts = ", ".join(f"{k} {v}" for k, v in o.store.manifest["status_counts"].items())
    print(f"done in {o.wall_s:.1f} s ({o.computed} chunks computed, {o.kept} kept from earlier runs): "
          f"{len(o.table)} rows, status: {counts}")
    print(summarize(o.table, spec).to_string())
    print(f"table: {out / 'samples.parquet'}   manifest: {out / 'manifest.json'}")
    return 0


def cmd_tune(args) -> int:
    from pathlib import Path

    from .tuning import load_tuning, tune
    from .tuning.run import check_folder
    spec = load_tuning(args.file)                       # every error here comes before anything is written
    out = check_folder(Path(args.out) if args.out else Path("results") / "tunings" / Path(args.file).stem, spec)
    g = ", ".join(x.name for x in spec.gains)
    head = (f"tune {spec.source}: {len(spec.gains)} gain(s) ({g}), {spec.generations} generations x {spec.popsize} "
            f"candidates x {spec.train.samples} draws; held out: {spec.heldout.samples} draws -> {out}")
    if args.dry_run:
        print(head + "; nothing run or written (--dry-run)")
        return 0
    print(head, flush=True)
    client = None
    if args.scheduler:
        from .sweeps.runner import _connect
        client = _connect(args.scheduler)
    try:
        res = tune(spec, out, client=client, resume=not args.restart, progress=not args.no_progress)
    except KeyboardInterrupt:
        print(f"interrupted: every finished generation is stored in {out}; rerun the same command to resume",
              file=sys.stderr)
        return 130
    finally:
        if client is not None:
            client.close()
    print(res.summary())
    print(f"gains: {out / 'tuned.toml'} (each line a --set KEY=VALUE)   figures: {out / 'result.json'}, "
          f"{out / 'convergence.png'}")
    return 0


def cmd_codegen(args) -> int:
    from .codegen import generate
    from .output import atomic_text
    from .codegen.targets import c_name, law_from_path, target
    from ._fs import check_out
    from ._validate import positive
    if args.c_name is not None and not C_IDENTIFIER.fullmatch(args.c_name):
        raise RobustCtlError(f"`--name` = {args.c_name!r}: is not a C identifier (letters, digits and _, not first a "
                             "digit); it names the files in --out and every symbol. Fix: e.g. --name my_law")
    if ":" in args.name:                                 # MODULE:Class, a law of your own
        if args.Ts is None:
            raise RobustCtlError(f"codegen {args.name}: the controller period is missing. Fix: give --Ts SECONDS, "
                                 "e.g. --Ts 0.001")
        ctrl, ny, nr = law_from_path(args.name, _parse_set(args.set), ny=args.ny, nr=args.nr)
        Ts = positive("--Ts", args.Ts)
    else:
        if args.ny is not None or args.nr is not None:
            raise RobustCtlError(f"codegen {args.name}: --ny / --nr are for a law named by MODULE:Class; a scenario's "
                                 "law has its own sizes. Fix: leave them out")
        ctrl, Ts, ny, nr = target(args.name, _parse_set(args.set))
        Ts = Ts if args.Ts is None else positive("--Ts", args.Ts)
    base = args.c_name or c_name(args.name)
    h, c = generate(ctrl, Ts=Ts, ny=ny, nr=nr, precision=args.precision, name=base)
    from .output import _missing_parents
    out = check_out(args.out)
    for fname in (f"{base}.h", f"{base}.c"):
        _check_generated(out / fname, out)
    created = _missing_parents(out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        for fname, text in ((f"{base}.h", h), (f"{base}.c", c)):      # each file written whole, then renamed
            atomic_text(out / fname, text)
    except BaseException:
        for d in created:                                             # a folder made for nothing goes again
            try:
                d.rmdir()
            except OSError:
                break
        raise
    print(f"wrote {out / (base + '.h')} and {out / (base + '.c')} ({args.precision}, Ts = {Ts:g} s, "
          f"{ctrl.nu} outputs, {ctrl.nz} states, {ny} measurements, {nr} references)")
    return 0


C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
#: the first line of every file codegen writes (how a file robustctl may replace is recognised)
BANNER = "/* Generated by robustctl "


def _check_generated(path, out) -> None:
    """``path`` is absent or a file codegen wrote (its first line is :data:`BANNER`), so it may be replaced."""
    if not path.exists() and not path.is_symlink():
        return
    try:
        with open(path, errors="replace") as f:
            ours = path.is_file() and not path.is_symlink() and f.readline().startswith(BANNER)
    except OSError:
        ours = False
    if not ours:
        raise RobustCtlError(f"`--out` = {str(out)!r}: {str(path)!r} exists and robustctl did not write it (it does "
                             f"not begin with {BANNER.strip()!r}); writing would replace it. Fix: move it away, or "
                             "give another --name or --out")


def cmd_cache(args) -> int:
    import time

    from .engine.kernels import cache_info, clear_cache
    if args.action == "clear":
        n, left = clear_cache()
        print(f"removed {n} cached kernels from {cache_info()['folder']}"
              + (f"; left {len(left)} {'entry' if len(left) == 1 else 'entries'}:" if left else ""))
        for entry in left:
            print(f"  left {entry}")
        return 0
    info = cache_info()
    ours = [k for k in info["kernels"] if not k["foreign"] and not k["name"].startswith("engine-")]
    nc = sum(1 for k in ours if k["name"].startswith(("cloop-", "cblocked-")))
    print(f"kernel cache: {info['folder']} ({len(ours)} kernels, {nc} of them C builds, "
          f"{info['bytes'] / 2**20:.1f} MiB; ROBUSTCTL_CACHE_DIR moves it)")
    for k in info["kernels"]:
        slots = k["label"] or ", ".join(v.rsplit(".", 2)[-2] + "." + v.rsplit(".", 1)[-1] for v in k["slots"].values())
        state = (f"not robustctl's: {k['foreign']}; `cache clear` leaves it" if k["foreign"] else
                 f"DAMAGED ({k['damaged']}), rebuilt on next use" if k["damaged"] else "ok")
        used = time.strftime("%Y-%m-%d %H:%M", time.localtime(k["last_used"]))
        print(f"  {k['name']}  {k['bytes'] / 2**20:6.1f} MiB  {used}  {state}  [{slots}]")
    return 0


def _file_run_args(p, file_help: str, folder: str) -> None:
    """The arguments ``sweep`` and ``tune`` share: the file, --out, --scheduler, --no-progress, --dry-run."""
    kind = file_help.split(" ", 1)[0]
    p.add_argument("file", help=file_help)
    p.add_argument("--out", help=f"result folder (default: results/{folder}/<file name>)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="address of a running Dask distributed scheduler (tcp://host:8786); default: run here")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--dry-run", action="store_true", help=f"validate the {kind} file and --out, run and write nothing")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="robustctl", description="Robust nonlinear control: scenarios from Ton (2013).")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the registered scenarios").set_defaults(fn=cmd_list)
    r = sub.add_parser("run", help="run one scenario and write its figures, data and summary")
    r.add_argument("name", help="scenario name (see `robustctl list`)")
    r.add_argument("--set", action="append", metavar="KEY=VALUE",
                   help="override a parameter (TOML value syntax; dotted keys for tables); repeatable")
    r.add_argument("--out", default="results", help="output folder (default: results)")
    r.add_argument("--seed", type=int, default=0, help="root seed of every random draw (default 0)")
    r.add_argument("--dry-run", action="store_true", help="validate the parameters and --out, run and write nothing")
    r.add_argument("--check", action="store_true",
                   help="exit with status 1 when a claim fails (as reproduce does); the files are written either way")
    r.set_defaults(fn=cmd_run)
    rp = sub.add_parser("reproduce", help="run every scenario and check the dissertation's claims")
    rp.add_argument("--out", default="results", help="output folder (default: results)")
    rp.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    rp.add_argument("--only", action="append", metavar="NAME", help="only this scenario (repeatable)")
    rp.add_argument("--package", default="ton", metavar="NAME",
                    help="the scenario package to run (default ton, the dissertation; `robustctl list` shows each "
                         "scenario's package, e.g. gallery)")
    rp.add_argument("--quick", action="store_true",
                    help="each study with the test suite's smaller sample counts (same code; for a quick look)")
    rp.add_argument("--jobs", type=int, default=None, metavar="N",
                    help="scenarios run in N processes at once (default: one per CPU; 1: one after another, "
                         "in this process; each ends when this process ends, even killed); results do not depend on it")
    rp.set_defaults(fn=cmd_reproduce)
    rr = sub.add_parser("report", help="(re)build report/index.html from a results folder")
    rr.add_argument("results", nargs="?", default="results", help="folder `reproduce` wrote (default: results)")
    rr.set_defaults(fn=cmd_report)
    sw = sub.add_parser("sweep", help="run a sweep file (TOML) in chunks, here or on a Dask cluster",
                        description="Run the samples of a sweep file through the batch engine in chunks; write a "
                                    "Parquet table (one row per sample) and a manifest. Rerunning the same command "
                                    "resumes an interrupted sweep without recomputing a stored chunk.")
    _file_run_args(sw, "sweep file (see sweeps/*.toml)", "sweeps")
    sw.set_defaults(fn=cmd_sweep)
    tu = sub.add_parser("tune", help="tune a law's gains over a Monte Carlo (CMA-ES), checked on held-out draws",
                        description="Optimise the gains of a tuning file's [tune] table with CMA-ES, every candidate "
                                    "on the same draws of the sweep it describes, then judge the start and the tuned "
                                    "gains on held-out draws. Rerunning the same command resumes a killed tuning "
                                    "from its last stored generation.")
    _file_run_args(tu, "tuning file (a sweep file with a [tune] table; see tunings/*.toml)", "tunings")
    tu.add_argument("--restart", action="store_true", help="start again instead of resuming a stored tuning")
    tu.set_defaults(fn=cmd_tune)
    cg = sub.add_parser("codegen", help="write C99 init/step code for any law (MODULE:Class) or a chapter's law",
                        description="Generate a self-contained C99 header and source (no dynamic memory, only "
                                    "math.h) for a controller class named by import path (mypkg.laws:SuperTwisting, "
                                    "built from its defaults and --set; give --Ts) or for the law of a scenario that "
                                    "declares one (quadrotor-rise, ...; an unknown name lists them).")
    cg.add_argument("name", help="MODULE:Class of a controller, or a scenario whose law to generate")
    cg.add_argument("--precision", choices=("float64", "float32"), default="float64")
    cg.add_argument("--set", action="append", metavar="KEY=VALUE",
                    help="a field of the law (dotted keys reach nested parameters: nominal.m=0.5) or, for a "
                         "scenario, one of its parameters; repeatable")
    cg.add_argument("--Ts", "--ts", dest="Ts", type=float, metavar="SECONDS",
                    help="controller period (required for MODULE:Class; default for a scenario: its Ts)")
    cg.add_argument("--ny", type=int, help="measurement length, for a law that does not declare ny")
    cg.add_argument("--nr", type=int, help="reference length, for a law that does not declare nr (0: none)")
    cg.add_argument("--name", dest="c_name", metavar="PREFIX",
                    help="C prefix of the files and symbols (default: the scenario name, or the class in snake case)")
    cg.add_argument("--out", default="codegen", help="output folder (default: codegen)")
    cg.set_defaults(fn=cmd_codegen)
    ca = sub.add_parser("cache", help="show or clear the compiled-kernel cache",
                        description="Compiled kernels are cached on disk, keyed by the source of every function "
                                    "they call, the compile-time globals and the library versions; an edit "
                                    "anywhere gives a new kernel. `info` lists them; `clear` deletes those robustctl "
                                    "wrote (each holds its .robustctl marker) and says what it left: anything "
                                    "else in the folder, and a kernel another process is compiling.")
    ca.add_argument("action", choices=("info", "clear"))
    ca.set_defaults(fn=cmd_cache)
    return p


def _one_line(msg: str) -> str:
    """The message on one line: control characters of echoed input (newlines, CR) shown escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in msg)


def main(argv: list[str] | None = None) -> int:
    """Exit status: 0 done, 1 a claim fails (``reproduce``, ``run --check``), 2 the command could not do what was asked
    (bad input, an unwritable or full disk, a fault of the run: one line on stderr, nothing partial
    written), 130 interrupted (Ctrl-C)."""
    for stream in (sys.stdout, sys.stderr):       # a path or name this terminal cannot show is escaped, not fatal
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):
            pass
    args = build_parser().parse_args(argv)
    import matplotlib
    matplotlib.use("Agg")                # the command line alone picks a backend: figures are written, never shown
    try:
        return args.fn(args)
    except RobustCtlError as e:          # bad input: a clear message and exit status 2
        print(f"robustctl: error: {_one_line(str(e))}", file=sys.stderr)
        return 2
    except OSError as e:                 # the disk or the path: one line, what and the fix
        from ._fs import describe_os_error
        print(f"robustctl: error: {_one_line(describe_os_error(e))}", file=sys.stderr)
        return 2
    except MemoryError:
        print("robustctl: error: out of memory. Fix: use fewer samples (or a smaller chunk), a shorter t_final or "
              "a coarser record_every", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("robustctl: interrupted; outputs already complete are kept, nothing partial is written",
              file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
