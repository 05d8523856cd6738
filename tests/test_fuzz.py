"""The call-sequence fuzzer (tests/fuzz/) on the packaged FMUs: random sequences under
AddressSanitizer and UBSan find no anomaly, and one targeted scenario for each known way to break
the FMUs finds nothing either, in each FMI version it applies to. The C harness is built with gcc
under target/fuzz/ (see tests/fuzz/README.md)."""

import json
import os
import pathlib
import re
import shutil
import subprocess
import sys

import pytest

from conftest import REPO

FUZZ = REPO / "tests" / "fuzz" / "fuzz.py"
# $UUV_DIST, or <repo>/dist (as conftest's dist_dir): <Model>.fmu (FMI 2.0) and fmi3/<Model>.fmu.
DIST = pathlib.Path(os.environ.get("UUV_DIST", REPO / "dist"))
MODELS = ["MotherSubmarine", "UuvPlant", "UuvController"]

# 650,000 calls of the ASan build: 33 s on two quiet cores (20,000 calls/s, 43.5 calls a
# sequence), 55 s while the machine's other jobs take half of it.
SEQUENCES = 15000
SEED = 20261217


def fuzz(*args, timeout=600):
    """fuzz.py on the dist; (exit code, stdout + stderr)."""
    run = subprocess.run([sys.executable, str(FUZZ), "--dist", str(DIST), *map(str, args)], capture_output=True, text=True, errors="replace", timeout=timeout)
    return run.returncode, run.stdout + run.stderr


def anomalies(out: str) -> list:
    return [line for line in out.splitlines() if line.startswith("ANOMALY ")]


def assert_clean(code: int, out: str) -> None:
    found = anomalies(out)
    kinds = sorted({line.split()[1] for line in found})
    assert code == 0 and not found, f"{len(found)} anomalies ({', '.join(kinds)}), first:\n" + "\n".join(found[:5]) + "\n\n" + out[-3000:]


@pytest.fixture(scope="module", autouse=True)
def needs_dist():
    """Every model in both FMI versions: a dist that lacks one would let its tests pass on no work."""
    if not DIST.is_dir():
        pytest.fail(f"{DIST} does not exist: run `cargo run --release -p fmu-build` first (or set UUV_DIST)")
    missing = [str(p.relative_to(DIST)) for m in MODELS for p in (DIST / f"{m}.fmu", DIST / "fmi3" / f"{m}.fmu") if not p.is_file()]
    if missing:
        pytest.fail(f"{DIST} lacks {', '.join(missing)}: run `cargo run --release -p fmu-build` first (or set UUV_DIST)")
    if not shutil.which("gcc"):
        pytest.fail("gcc is missing (the harness is C)")


def test_an_empty_dist_is_a_failure_not_zero_work(tmp_path):
    run = subprocess.run([sys.executable, str(FUZZ), "--dist", str(tmp_path), "--sequences", "1"], capture_output=True, text=True)
    assert run.returncode == 2 and "no FMU" in run.stderr, run.stderr


def test_a_missing_dist_is_a_failure_not_zero_work(tmp_path):
    run = subprocess.run([sys.executable, str(FUZZ), "--dist", str(tmp_path / "nothing"), "--sequences", "1"], capture_output=True, text=True)
    assert run.returncode == 2 and "is not a directory" in run.stderr, run.stderr


def test_random_sequences_under_asan_find_no_anomaly(tmp_path):
    report = tmp_path / "fuzz.json"
    code, out = fuzz("--sanitize", "--sequences", SEQUENCES, "--seed", SEED, "--jobs", 2, "--json", report, "--stop-after", 50)
    summary = json.loads(report.read_text())
    assert summary["sequences"] > 0 and summary["calls"] > 0, out
    kinds = ", ".join(f"{k} {n}" for k, n in sorted(summary["kinds"].items()))
    first = [r for reports in summary["reports"].values() for r in reports[:1]]
    assert code == 0 and summary["anomalies"] == 0, f"{summary['anomalies']} anomalies ({kinds}):\n" + "".join(first)


# Differential schedules of every FMU in the short run: 8,000, 1,000 on each FMU (about a minute under ASan).
DIFFERENTIAL_SCHEDULES = 8000


def test_every_model_reads_the_same_whatever_its_read_schedule(tmp_path):
    # MotherSubmarine's heading, read once at the end of 30,000 steps of 10 ms (h_max 10 s, w_x 0.2,
    # w_y 0.4), was 2 pi x 2 away from the heading read after every step: the steps merged without
    # a read were unwrapped on another grid. Every FMU, both versions, stepped and read on random
    # schedules beside an instance that reads after every step: the same bits.
    report = tmp_path / "differential.json"
    code, out = fuzz("--differential", "--sanitize", "--sequences", DIFFERENTIAL_SCHEDULES, "--seed", SEED, "--jobs", 2, "--json", report, "--stop-after", 50)
    summary = json.loads(report.read_text())
    assert summary["sequences"] == DIFFERENTIAL_SCHEDULES and summary["calls"] > 50 * DIFFERENTIAL_SCHEDULES, out
    kinds = ", ".join(f"{k} {n}" for k, n in sorted(summary["kinds"].items()))
    first = [r for reports in summary["reports"].values() for r in reports[:1]]
    assert code == 0 and summary["anomalies"] == 0, f"{summary['anomalies']} anomalies ({kinds}):\n" + "".join(first)


def test_the_differential_mode_sees_a_difference_where_there_is_one():
    # The check itself can fail: with --mutate-lazy the lazy instance gets one tunable parameter
    # of its own (1.5 times the eager one's), and its reads must be reported as differences.
    code, out = fuzz("--differential", "--mutate-lazy", "--only", "MotherSubmarine", "--sequences", 200, "--seed", SEED, "--jobs", 1)
    assert code == 1 and re.search(r"differential-value \d+", out), out[-3000:]


def test_a_replay_prints_every_call_of_its_sequence():
    code, out = fuzz("--replay", f"{SEED}:3")
    assert code in (0, 1), out
    assert re.search(r"^  #0 \[", out, re.M) and "sequence 3 of seed" in out, out[-2000:]


# --- One scenario per known way to break the FMUs (tests/fuzz/fuzz_scenarios.c). ---


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_step_of_a_billion_seconds_returns(fmi):
    # The internal sub-steps were h / h_max without a bound: UuvPlant's DoStep(0, 1e9) never returned.
    assert_clean(*fuzz("--scenario", "long-step", "--fmi", fmi, "--only", "UuvPlant", "--h", "1e9"))


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_long_step_at_the_smallest_h_max_returns_in_time(fmi):
    # MotherSubmarine at h_max = 1e-6 took 13 s for DoStep(0, 100).
    assert_clean(*fuzz("--scenario", "long-step", "--fmi", fmi, "--only", "MotherSubmarine", "--set", "h_max=1e-6", "--h", "100"))


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_a_huge_input_never_gives_a_non_finite_output_with_ok(fmi):
    # UuvFollowController, r = DBL_MAX: GetReal(r_d_dot) was Error, Terminate then OK, and
    # GetReal(r_d_dot) OK with -inf.
    code, out = fuzz("--scenario", "extreme-input", "--fmi", fmi, "--only", "UuvFollowController", "--input", "r=1.7976931348623157e308",
                     "--read", "r_d_dot")
    assert_clean(code, out)


def test_another_models_instance_or_state_is_refused_without_reading_out_of_bounds():
    # FMI 2.0: a foreign fmi2Component or FMU state was read at the offset of this model's tag,
    # past the end of a smaller object. valgrind sees the invalid read in the uninstrumented
    # binaries; the scenario also runs every FMI 3.0 model's functions with FMI 2.0 pointers.
    if not shutil.which("valgrind"):
        pytest.fail("valgrind is missing (./run.sh test installs it)")
    assert_clean(*fuzz("--scenario", "cross-model", "--valgrind"))


def test_another_models_instance_or_state_does_not_crash_under_asan():
    assert_clean(*fuzz("--scenario", "cross-model", "--sanitize"))


@pytest.mark.parametrize("fmi", ["2", "3"])
@pytest.mark.parametrize("model", ["MotherSubmarine", "UuvPlant", "UuvController", "UuvFollowController"])
def test_a_forged_fmu_state_is_refused_or_harmless(fmi, model):
    # A serialisation with a mutated body and a recomputed checksum was taken as it was:
    # h_max = 0 (the next step hung), NaN outputs with OK, a state fmi2Reset could not leave.
    assert_clean(*fuzz("--scenario", "forged-state", "--fmi", fmi, "--only", model, timeout=900))


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_an_initialisation_at_a_late_start_returns_in_time(fmi):
    # MotherSubmarine's initialisation took in every fix within 1e-9 |t0| of a start t0: at
    # t0 = 4.5e12 with fix_period = 0.001, 9e6 fixes and about 1 s of CPU.
    assert_clean(*fuzz("--scenario", "late-start", "--fmi", fmi, "--only", "MotherSubmarine", "--set", "fix_period=0.001", "--start", "4.5e12"))


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_after_a_discard_the_outputs_are_those_of_the_last_successful_time(fmi):
    # The plant at its largest thrust with h_max = 1 blows up inside a 40 s step; after the
    # Discard the outputs were put back to the step's start while lastSuccessfulTime said later.
    code, out = fuzz("--scenario", "discard", "--fmi", fmi, "--only", "UuvPlant", "--set", "h_max=1", "--input", "tau_u=8000", "--steps", "200",
                     "--h0", "0.1", "--h", "40")
    m = re.search(r"^NOTE discards=(\d+)", out, re.M)
    assert m and int(m.group(1)) > 0, "the scenario no longer reaches a Discard:\n" + out[-2000:]
    assert_clean(code, out)
