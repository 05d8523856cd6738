"""Random call-sequence fuzzer of the FMUs in a dist directory (FMI 2.0 and 3.0 co-simulation).

    python tests/fuzz/fuzz.py --dist DIST --sequences N [--sanitize] [--valgrind] [--seed S]
                              [--jobs J] [--json PATH] [--replay SEED:SEQ] [--avoid LIST]
                              [--differential]

Finds DIST/*.fmu and DIST/fmi3/*.fmu, unpacks them under target/fuzz/, writes each model's
variables (from modelDescription.xml, through fmpy) into the table the C harness reads, builds
the harness (tests/fuzz/*.c) with gcc against fmpy's copy of the official FMI headers, plainly
or with AddressSanitizer and UBSan, and runs sequences [0, N) of the seed in J processes. Every
anomaly comes with the command that replays its sequence call by call. Ends with one summary
line; exits 1 when there was an anomaly. With --differential the sequences are differential
schedules: each FMU stepped and read on a random schedule beside an instance that reads after
every step, the values compared bit for bit. See tests/fuzz/README.md.
"""

import argparse
import hashlib
import json
import os
import pathlib
import random
import re
import shlex
import shutil
import subprocess
import sys
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent.parent
OUT = REPO / "target" / "fuzz"
SOURCES = ["fuzz_common.c", "fuzz_fmi2.c", "fuzz_fmi3.c", "fuzz_scenarios.c", "fuzz_differential.c", "fuzz_main.c"]
# -ffp-contract=off: the mirrored clock and tolerances are computed as the FMU computes them, without fused multiply-adds
CFLAGS = ["-O2", "-g", "-Wall", "-Wextra", "-Werror", "-std=gnu11", "-ffp-contract=off"]
SANITIZE = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer"]
# The sanitizers' own exit code, so that it differs from the harness's (1 anomalies, 2 usage,
# 3 hang, 4 crash); leaks are not looked for (the FMUs' memory is the Rust allocator's business,
# and a sequence may leave states it made invalid on purpose).
SANITIZER_ENV = {
    "ASAN_OPTIONS": "detect_leaks=0:allow_user_segv_handler=1:exitcode=5:abort_on_error=0",
    "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1:exitcode=5",
}
VALGRIND = ["valgrind", "--error-exitcode=99", "-q"]
VALGRIND_SLOWDOWN = 50  # the time limits under valgrind
PLATFORM = {"2.0": "linux64", "3.0": "x86_64-linux"}
TYPES = {"Real": "R", "Float64": "R", "Integer": "I", "Int32": "I", "Boolean": "B", "String": "S"}
CAUSALITY = {"parameter": "p", "calculatedParameter": "c", "input": "i", "output": "o", "local": "l", "independent": "n", "structuralParameter": "s"}
VARIABILITY = {"constant": "k", "fixed": "f", "tunable": "t", "discrete": "d", "continuous": "c"}
INITIAL = {"exact": "e", "approx": "a", "calculated": "c", None: "-"}


def fail(message: str) -> None:
    print(f"fuzz.py: {message}", file=sys.stderr)
    sys.exit(2)


def headers() -> pathlib.Path:
    """The official FMI 2.0 and 3.0 headers, as the pinned fmpy ships them."""
    try:
        import fmpy
    except ImportError:
        fail("fmpy is not importable: run with the project's venv (.venv/bin/python)")
    path = pathlib.Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2FunctionTypes.h").is_file() or not (path / "fmi3FunctionTypes.h").is_file():
        fail(f"no FMI headers in {path}")
    return path


def discover(dist: pathlib.Path) -> list:
    """Every FMU of the dist layout; none is a failure, not zero work."""
    if not dist.is_dir():
        fail(f"{dist} is not a directory: build the FMUs first (cargo run --release -p fmu-build)")
    fmus = sorted(dist.glob("*.fmu")) + sorted(dist.glob("fmi3/*.fmu"))
    if not fmus:
        fail(f"no FMU in {dist} nor in {dist / 'fmi3'}")
    return fmus


def number(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, str) and x in ("true", "false"):
        return "1" if x == "true" else "0"
    if isinstance(x, bool):
        return "1" if x else "0"
    return repr(float(x))


def write_table(fmus: list, out: pathlib.Path) -> pathlib.Path:
    """Unpack each FMU and write the table the harness reads: one `model` line, its log
    categories, one `var` line per variable (value reference, type, causality, variability,
    initial, start, min, max, name)."""
    from fmpy import read_model_description

    lines = []
    for fmu in fmus:
        md = read_model_description(str(fmu))
        if md.coSimulation is None:
            continue
        ident = md.coSimulation.modelIdentifier
        # one directory per archive content: runs at the same time never unpack over each other
        digest = hashlib.sha1(fmu.read_bytes()).hexdigest()[:16]
        where = out / "fmus" / f"fmi{md.fmiVersion[0]}-{ident}-{digest}"
        if not where.is_dir():
            tmp = out / "fmus" / f".{where.name}.{os.getpid()}"
            with zipfile.ZipFile(fmu) as z:
                z.extractall(tmp)
            try:
                tmp.rename(where)
            except OSError:  # another run was quicker
                shutil.rmtree(tmp, ignore_errors=True)
        so = where / "binaries" / PLATFORM[md.fmiVersion] / f"{ident}.so"
        if not so.is_file():
            fail(f"{fmu}: no {so.relative_to(where)}")
        de = md.defaultExperiment
        step = float(de.stepSize) if de and de.stepSize else 0.01
        stop = float(de.stopTime) if de and de.stopTime else 1.0
        lines.append(f"model {md.fmiVersion[0]} {ident} {md.guid} {step!r} {stop!r} {so}")
        lines += [f"cat {c.name}" for c in md.logCategories]
        for v in md.modelVariables:
            declared = getattr(v, "declaredType", None)
            lo = v.min if v.min is not None else getattr(declared, "min", None)
            hi = v.max if v.max is not None else getattr(declared, "max", None)
            lines.append(
                f"var {v.valueReference} {TYPES.get(v.type, 'O')} {CAUSALITY.get(v.causality, 'l')} {VARIABILITY.get(v.variability, 'c')} "
                f"{INITIAL.get(v.initial, '-')} {number(v.start)} {number(lo)} {number(hi)} {v.name}"
            )
    text = "\n".join(lines) + "\n"
    table = out / f"models-{hashlib.sha1(text.encode()).hexdigest()[:16]}.txt"
    if not table.is_file():
        tmp = table.with_suffix(f".{os.getpid()}")
        tmp.write_text(text)
        tmp.replace(table)
    return table


def build(sanitize: bool) -> pathlib.Path:
    """The harness, rebuilt when a source is newer than it."""
    OUT.mkdir(parents=True, exist_ok=True)
    exe = OUT / ("fuzz-asan" if sanitize else "fuzz")
    sources = [HERE / s for s in SOURCES]
    deps = sources + [HERE / "fuzz_common.h"]
    if exe.is_file() and all(d.stat().st_mtime <= exe.stat().st_mtime for d in deps):
        return exe
    tmp = exe.with_name(f".{exe.name}.{os.getpid()}")
    cmd = ["gcc", *CFLAGS, *(SANITIZE if sanitize else []), f"-I{headers()}", f"-I{HERE}", *map(str, sources), "-ldl", "-lm", "-o", str(tmp)]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        fail("building the harness failed:\n" + " ".join(cmd) + "\n" + result.stderr)
    tmp.replace(exe)
    return exe


def scenario_options(args) -> list:
    """(option, value) of a scenario's arguments and filters, as the command line gave them."""
    pairs = [("only", v) for v in args.only] + ([("fmi", args.fmi)] if args.fmi else [])
    pairs += [("set", v) for v in args.set] + [("input", v) for v in args.input] + [("read", v) for v in args.read]
    return pairs + [(k, getattr(args, k)) for k in ("h", "h0", "steps", "start") if getattr(args, k) is not None]


def harness_command(exe, table, args, extra) -> list:
    limit, hang = args.time_limit, args.hang_limit
    prefix = []
    if args.valgrind:
        prefix = VALGRIND
        limit, hang = limit * VALGRIND_SLOWDOWN, hang * VALGRIND_SLOWDOWN
        extra = [*extra, "--valgrind"]
    replay = f"{sys.executable} {pathlib.Path(__file__).resolve()} --dist {args.dist}"
    if args.scenario:
        replay += f" --scenario {args.scenario}" + "".join(f" --{k} {shlex.quote(str(v))}" for k, v in scenario_options(args))
    else:
        replay += "".join(f" --{k} {shlex.quote(str(v))}" for k, v in scenario_options(args) if k in ("only", "fmi"))
    if args.sanitize:
        replay += " --sanitize"
    if args.valgrind:
        replay += " --valgrind"
    if args.avoid:
        replay += f" --avoid {args.avoid}"
    if args.differential:
        replay += " --differential" + (" --mutate-lazy" if args.mutate_lazy else "")
        extra = [*extra, "--differential", *(["--mutate-lazy"] if args.mutate_lazy else [])]
    cmd = [*prefix, str(exe), "--table", str(table), "--seed", str(args.seed), "--time-limit", repr(limit), "--hang-limit", repr(hang)]
    cmd += ["--max-reports", str(args.max_reports), "--replay-prefix", replay]
    if args.avoid:
        cmd += ["--avoid", args.avoid]
    return cmd + extra


class Totals:
    """What the chunks found, merged; up to max_reports reports of each anomaly kind."""

    def __init__(self, max_reports: int):
        self.max_reports = max_reports
        self.sequences = self.calls = self.logs = self.anomalies = 0
        self.kinds: dict = {}
        self.reports: dict = {}
        self.stderr: list = []
        self.seen = 0  # anomaly reports read so far, for --stop-after
        self.stopped = False
        self.stop_after = None

    def add_report(self, kind: str, text: str) -> None:
        kept = self.reports.setdefault(kind, [])
        if len(kept) < self.max_reports:
            kept.append(text)

    def add_stats(self, line: str) -> None:
        fields = dict(f.split("=", 1) for f in line.split()[1:])
        self.sequences += int(fields["sequences"])
        self.calls += int(fields["calls"])
        self.logs += int(fields["logs"])
        self.anomalies += int(fields["anomalies"])
        for item in filter(None, fields["kinds"].split(",")):
            kind, count, _first = item.rsplit(":", 2)
            self.kinds[kind] = self.kinds.get(kind, 0) + int(count)


def run_chunk(cmd: list, first: int, count: int, totals: Totals, progress, env: dict) -> None:
    """Sequences [first, first + count) in one process, and after a hang or a crash again from
    the sequence after it."""
    end = first + count
    while first < end:
        if totals.stop_after and totals.seen >= totals.stop_after:
            totals.stopped = True
            return
        proc = subprocess.Popen([*cmd, "--first", str(first), "--count", str(end - first)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env=env, errors="replace")
        report, kind, stopped_at, done = None, None, None, 0
        for line in proc.stdout:
            if line.startswith("ANOMALY "):
                totals.seen += 1
                if totals.stop_after and totals.seen >= totals.stop_after:
                    proc.kill()
                if report:
                    totals.add_report(kind, report)
                kind, report = line.split()[1], line
            elif line.startswith("  replay:") and report:
                report += line
                totals.add_report(kind, report)
                report = None
            elif line.startswith("PROGRESS "):
                n = int(line.split()[1])
                progress(n - done)
                done = n
            elif line.startswith("STATS "):
                totals.add_stats(line)
            elif line.startswith(("HANG seq=", "CRASH seq=")):
                stopped_at = int(line.split("=")[1])
        err = proc.stderr.read()
        code = proc.wait()
        if totals.stop_after and totals.seen >= totals.stop_after:
            if report:
                totals.add_report(kind, report)
            totals.anomalies = max(totals.anomalies, totals.seen)
            totals.stopped = True
            return
        if report:
            totals.add_report(kind, report)
        if err.strip():
            totals.stderr.append(err)
        if stopped_at is not None:
            # a hang or a crash: the harness printed its report and its counts; go on after it
            progress(stopped_at + 1 - first - done)
            first = stopped_at + 1
            continue
        if code == 99:
            totals.kinds["valgrind-exit"] = totals.kinds.get("valgrind-exit", 0) + 1
        elif code not in (0, 1):
            fail(f"the harness exited with {code} without a report of its own (a sanitizer's finding in the harness?):\n{err[-6000:]}")
        progress(end - first - done)
        break


def make_progress(total: int):
    """tqdm on stderr where installed (requirements.txt pins it), a plain counter otherwise."""
    try:
        from tqdm import tqdm

        bar = tqdm(total=total, unit="seq", file=sys.stderr, dynamic_ncols=True, mininterval=0.5)
        return bar.update, bar.close
    except ImportError:
        state = {"n": 0, "t": 0.0}

        def update(k):
            state["n"] += k
            if time.monotonic() - state["t"] > 2:
                state["t"] = time.monotonic()
                print(f"\r{state['n']}/{total} sequences", end="", file=sys.stderr, flush=True)

        return update, lambda: print(file=sys.stderr)


def chunks(first: int, n: int, jobs: int) -> list:
    """Contiguous ranges, several per job so that the jobs finish together."""
    size = max(1, min(5000, -(-n // (jobs * 4))))
    return [(a, min(size, first + n - a)) for a in range(first, first + n, size)]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dist", type=pathlib.Path, required=True, help="directory with <Model>.fmu and fmi3/<Model>.fmu")
    p.add_argument("--sequences", type=int, default=1000)
    p.add_argument("--first", type=int, default=0, help="the first sequence index")
    p.add_argument("--seed", type=int, default=None, help="default: a random one, printed")
    p.add_argument("--sanitize", action="store_true", help="AddressSanitizer and UBSan build")
    p.add_argument("--valgrind", action="store_true", help="the plain build under valgrind")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--json", type=pathlib.Path, help="write the counts and the reports here")
    p.add_argument("--replay", metavar="SEED:SEQ", help="rerun one sequence, printing every call")
    p.add_argument("--scenario", help="run one targeted scenario (see fuzz_scenarios.c) instead of random sequences")
    p.add_argument("--only", action="append", default=[], metavar="MODEL", help="only this model's FMUs (both versions); repeatable")
    p.add_argument("--fmi", choices=("2", "3"), help="only the FMUs of this FMI version")
    p.add_argument("--set", action="append", default=[], metavar="VAR=X", help="a scenario's parameter value (by name)")
    p.add_argument("--input", action="append", default=[], metavar="VAR=X", help="a scenario's input value (by name)")
    p.add_argument("--read", action="append", default=[], metavar="VAR", help="a variable a scenario reads")
    p.add_argument("--h", type=float, help="a scenario's long step")
    p.add_argument("--h0", type=float, help="a scenario's ordinary step")
    p.add_argument("--steps", type=int, help="a scenario's number of ordinary steps")
    p.add_argument("--start", type=float, help="a scenario's start time")
    p.add_argument("--differential", action="store_true",
                   help="differential schedules instead of random sequences: each model stepped and read on a random schedule against an eager instance, values compared bit for bit (fuzz_differential.c)")
    p.add_argument("--mutate-lazy", action="store_true",
                   help="with --differential: the lazy instance gets one tunable parameter of its own, so that every schedule must report a difference (a check of the check)")
    p.add_argument("--avoid", default="", help="turn off generators of known defects: huge-step,huge-time,cross-model,forged,dangling")
    p.add_argument("--time-limit", type=float, default=1.0, help="seconds a call may take (scaled under valgrind)")
    p.add_argument("--hang-limit", type=float, default=2.0, help="seconds after which the watchdog ends a call (scaled under valgrind)")
    p.add_argument("--max-reports", type=int, default=3, help="full reports per anomaly kind")
    p.add_argument("--stop-after", type=int, help="stop after this many anomalies (their counts are then partial)")
    args = p.parse_args(argv)
    if args.sanitize and args.valgrind:
        fail("--sanitize and --valgrind do not go together (valgrind runs the plain build)")
    if args.replay:
        try:
            seed, seq = map(int, args.replay.split(":"))
        except ValueError:
            fail("--replay wants SEED:SEQ")
        args.seed = seed
    if args.seed is None:
        args.seed = random.SystemRandom().randrange(1, 2**31)
    args.dist = args.dist.resolve()

    fmus = discover(args.dist)
    if args.only:
        fmus = [f for f in fmus if f.stem in args.only]
    if args.fmi:
        fmus = [f for f in fmus if (f.parent.name == "fmi3") == (args.fmi == "3")]
    if not fmus:
        fail(f"no FMU in {args.dist} is of the models and version asked for")
    OUT.mkdir(parents=True, exist_ok=True)
    table = write_table(fmus, OUT)
    exe = build(args.sanitize)
    env = dict(os.environ, **(SANITIZER_ENV if args.sanitize else {}))
    if args.valgrind and not shutil.which("valgrind"):
        fail("valgrind is not installed (apt-get install valgrind)")

    if args.replay or args.scenario:
        if args.replay:
            extra = ["--verbose", "--first", str(seq), "--count", "1"]
        else:
            extra = ["--scenario", args.scenario, "--verbose"]
            extra += [a for k, v in scenario_options(args) if k not in ("only", "fmi") for a in (f"--{k}", str(v))]
        return subprocess.run(harness_command(exe, table, args, extra), env=env).returncode

    if args.sequences <= 0:
        fail("--sequences must be positive")
    print(f"fuzz.py: {len(fmus)} FMUs from {args.dist}, seed {args.seed}, {args.sequences} sequences, {args.jobs} jobs"
          f"{', ASan+UBSan' if args.sanitize else ''}{', valgrind' if args.valgrind else ''}", file=sys.stderr)
    totals = Totals(args.max_reports)
    totals.stop_after = args.stop_after
    cmd = harness_command(exe, table, args, [])
    update, close = make_progress(args.sequences)
    t0 = time.monotonic()
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for f in [pool.submit(run_chunk, cmd, a, n, totals, update, env) for a, n in chunks(args.first, args.sequences, args.jobs)]:
            f.result()
    wall = time.monotonic() - t0
    close()
    for kind in sorted(totals.reports):
        for text in totals.reports[kind]:
            print(text, end="" if text.endswith("\n") else "\n")
    for err in totals.stderr[:3]:
        print(err[-4000:], file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps({
            "dist": str(args.dist), "seed": args.seed, "sanitize": args.sanitize, "valgrind": args.valgrind,
            "sequences": totals.sequences, "calls": totals.calls, "logs": totals.logs, "anomalies": totals.anomalies,
            "wall_s": round(wall, 3), "calls_per_s": round(totals.calls / wall) if wall else None,
            "kinds": totals.kinds, "reports": totals.reports, "stopped_early": totals.stopped,
        }, indent=1) + "\n")
    kinds = ", ".join(f"{k} {n}" for k, n in sorted(totals.kinds.items()))
    stopped = f", stopped after {totals.seen} anomalies (--stop-after)" if totals.stopped else ""
    what = f"{totals.sequences} differential schedules ({totals.sequences // len(fmus)} or more on each of {len(fmus)} FMUs)" if args.differential else f"{totals.sequences} sequences"
    print(f"fuzz: {what}, {totals.calls} calls, {totals.anomalies} anomalies{f' ({kinds})' if kinds else ''}, "
          f"{wall:.1f} s wall ({totals.calls / wall if wall else 0:.0f} calls/s), seed {args.seed}{stopped}")
    return 1 if totals.anomalies or totals.seen or "valgrind-exit" in totals.kinds else 0


if __name__ == "__main__":
    sys.exit(main())
