"""The file fuzzer (tests/fuzz/file_fuzz.py): a short run of hostile plant archives, model
descriptions, --connect maps, --batch lines and numeric options through the Rust master and
`fmu-build hull` finds no failure; and each of its checks fails on a tool that misbehaves that
way (a fake tool, a shell script), so that a clean run cannot be a vacuous one."""

import json
import os
import pathlib
import subprocess
import sys

import pytest

from conftest import REPO
from test_rust_master import cosim  # noqa: F401  (the session fixture)

FUZZ = REPO / "tests" / "fuzz" / "file_fuzz.py"
DIST = pathlib.Path(os.environ.get("UUV_DIST", REPO / "dist"))

# About a minute on two cores (tests/fuzz/README.md: the speed).
INPUTS = 500
SEED = 20261225

sys.path.insert(0, str(REPO / "tests" / "fuzz"))
import file_fuzz  # noqa: E402


@pytest.fixture(scope="session")
def fmu_build() -> pathlib.Path:
    """The release build of fmu-build (cargo says where it is)."""
    cargo = os.environ.get("CARGO", "cargo")
    out = subprocess.run([cargo, "build", "--release", "-p", "fmu-build", "--message-format=json"], cwd=REPO, capture_output=True, text=True)
    if out.returncode != 0:
        pytest.fail(f"cargo build --release -p fmu-build failed:\n{out.stderr[-4000:]}")
    for line in out.stdout.splitlines():
        msg = json.loads(line)
        if msg.get("reason") == "compiler-artifact" and msg["target"]["name"] == "fmu-build" and msg.get("executable"):
            return pathlib.Path(msg["executable"])
    pytest.fail("cargo built no executable fmu-build")


@pytest.fixture(scope="module", autouse=True)
def needs_dist():
    missing = [m for m in file_fuzz.MODELS if not (DIST / f"{m}.fmu").is_file()]
    if missing:
        pytest.fail(f"{DIST} lacks {', '.join(missing)}: run `cargo run --release -p fmu-build` first (or set UUV_DIST)")


def fuzz(tmp: pathlib.Path, *args, timeout=900):
    """file_fuzz.py on the dist, its work and findings below `tmp`: (exit code, output, summary)."""
    report = tmp / "fuzz.json"
    cmd = [sys.executable, str(FUZZ), "--dist", str(DIST), "--work", str(tmp / "work"), "--findings", str(tmp / "findings"), "--json", str(report),
           "--quiet", *map(str, args)]
    run = subprocess.run(cmd, capture_output=True, text=True, errors="replace", timeout=timeout)
    summary = json.loads(report.read_text()) if report.is_file() else None
    return run.returncode, run.stdout + run.stderr, summary


def test_a_short_run_finds_no_failure(cosim, fmu_build, tmp_path):  # noqa: F811
    code, out, summary = fuzz(tmp_path, "--inputs", INPUTS, "--seed", SEED, "--jobs", 2, "--master", cosim, "--fmu-build", fmu_build)
    assert summary is not None, out
    # Not zero work: both tools ran, and refused, many inputs.
    assert summary["inputs"] == INPUTS and summary["refused"] >= INPUTS // 5 and summary["ran"] >= INPUTS // 10, out
    tools = {v["tool"] for v in summary["verdicts"]}
    assert tools == {"cosim", "fmu-build"}, tools
    causes = "\n".join(f"  {c['count']:4d}  {k}  (inputs {c['first'][:5]})" for k, c in list(summary["causes"].items())[:30])
    assert code == 0 and summary["failures"] == 0, f"{summary['failures']} failures, by cause:\n{causes}\n\n{out[-3000:]}"


def test_the_same_seed_gives_the_same_inputs(tmp_path):
    file_fuzz._WORLD = file_fuzz.make_world(DIST, None)
    ws = tmp_path / "ws"
    families = list(file_fuzz.FAMILIES)

    def draw(seed):
        cases = [file_fuzz.make_case(seed, i, ws, DIST, [f for f in families if f not in ("zip-bomb", "md-huge")]) for i in range(60)]
        return [(c.family, c.tool, c.args, c.files, c.expect, c.stdin) for c in cases]

    assert draw(7) == draw(7)
    assert draw(7) != draw(8)


def test_the_bomb_streams_inflate_to_what_their_headers_say():
    import zlib

    for head, byte, mb in [(b"", 0, 3), (b"<fmiModelDescription/>", 0x20, 2)]:
        stream = file_fuzz.repeated_stream(head, byte, mb)
        data = zlib.decompress(stream, -15)
        assert data == head + bytes([byte]) * (mb << 20)
        assert file_fuzz.repeated_crc(head, byte, mb) == zlib.crc32(data)
        assert len(stream) < 2000 * mb


# --- The checks can fail: fake tools that misbehave, one way each. ---------------------------

# Each fake prints the message a clean refusal prints (the tool's prefix), unless it is the
# misbehaviour tested. "$1" is "hull" for fmu-build.
PREFIX = 'if [ "$1" = hull ]; then P="fmu-build: "; else P="cosim: "; fi\n'
FAKES = {
    "panic": ("echo \"thread 'main' panicked at src/cosim/cli.rs:1:1:\" >&2; echo boom >&2; exit 101", "panic", "numeric"),
    "hang": ("sleep 30", "hang", "numeric"),
    "signal": ("kill -SEGV $$", "crash-SIGSEGV", "numeric"),
    "writes-200-mb": ('head -c 200000000 /dev/zero > "$TMPDIR/big"; echo "${P}done" >&2; exit 1', "too-much-written", "numeric"),
    "writes-out-of-tmpdir": ('echo x > "$TMPDIR/../escaped"; echo "${P}refused" >&2; exit 1', "write-outside", "numeric"),
    "writes-its-cwd": ('echo x > core; echo "${P}refused" >&2; exit 1', "write-outside", "numeric"),
    "writes-far-out": ('echo x > "$TMPDIR/../../../../../../escaped"; echo "${P}refused" >&2; exit 1', "write-outside", "numeric"),
    "changes-the-plant": ('while [ $# -gt 0 ]; do [ "$1" = --plant ] && : > "$2"; shift; done; echo "${P}refused" >&2; exit 1', "input-changed",
                          "zip-bytes"),
    "changes-dist": ('while [ $# -gt 0 ]; do [ "$1" = --dist ] && echo x >> "$2/UuvPlant.fmu"; shift; done; echo "${P}refused" >&2; exit 1',
                     "write-outside", "numeric"),
    "leaves-an-extraction": ('mkdir "$TMPDIR/uuv-fmi-plant-1-0"; echo "${P}refused" >&2; exit 1', "leftover-extraction", "numeric"),
    "silent-refusal": ("exit 1", "unclear-error", "numeric"),
    "backtrace": ('echo "${P}refused" >&2; echo "stack backtrace:" >&2; echo "   0: main" >&2; exit 1', "unclear-error", "numeric"),
    "message-not-last": ('echo "${P}refused" >&2; echo "some other text" >&2; exit 1', "unclear-error", "numeric"),
    "accepts-everything": ("echo fine; exit 0", "accepted-invalid", "numeric"),
    "refuses-everything": ('echo "${P}no" >&2; exit 1', "refused-valid", "valid"),
    "floods-stdout": ("yes xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx", "too-much-output", "numeric"),
    "writes-bad-xml": ('while [ $# -gt 0 ]; do [ "$1" = --out ] && O="$2"; shift; done; mkdir -p "$O"; echo "<a" > "$O/OspSystemStructure.xml"; '
                       'echo "$O/OspSystemStructure.xml"; cp "$0" "$O/UuvTracking.ssp"; echo "$O/UuvTracking.ssp"; exit 0', "bad-output-xml", "valid",
                       ["--tools", "fmu-build"]),
}


def fake_tool(tmp_path: pathlib.Path, body: str) -> pathlib.Path:
    path = tmp_path / "fake-tool"
    path.write_text("#!/bin/sh\n" + PREFIX + body + "\n")
    path.chmod(0o755)
    return path


@pytest.mark.parametrize("fake", FAKES)
def test_the_fuzzer_flags_a_tool_that_misbehaves(tmp_path, fake):
    body, kind, family, *extra = FAKES[fake]
    tool = fake_tool(tmp_path, body)
    code, out, summary = fuzz(tmp_path, "--inputs", 6, "--seed", 3, "--jobs", 2, "--timeout", 2, "--no-hull", "--families", family,
                              "--master", tool, "--fmu-build", tool, *(extra[0] if extra else []), timeout=300)
    assert summary is not None, out
    assert code == 1, out[-3000:]
    assert summary["kinds"].get(kind, 0) >= 1, f"{fake}: no {kind} among {summary['kinds']}\n{out[-3000:]}"
    # Each failure is kept with a script that runs it again.
    kept = list((tmp_path / "findings").glob("*/*/command.sh"))
    assert kept, list((tmp_path / "findings").rglob("*"))[:20]


def test_a_tool_that_refuses_cleanly_is_no_failure(tmp_path):
    # The control of the fakes: a clean refusal of inputs that may be refused passes.
    tool = fake_tool(tmp_path, 'echo "${P}refused: not today" >&2; exit 1')
    code, out, summary = fuzz(tmp_path, "--inputs", 20, "--seed", 3, "--jobs", 2, "--no-hull", "--families", "numeric,set,connect,zip-bytes,batch",
                              "--master", tool, "--fmu-build", tool, timeout=300)
    assert code == 0 and summary["failures"] == 0 and summary["refused"] == 20, out[-3000:]
