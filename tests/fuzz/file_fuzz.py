#!/usr/bin/env python3
"""The file fuzzer: hostile inputs through the two command-line tools, the Rust master
(`target/release/examples/cosim`) and `fmu-build hull` (`target/release/fmu-build`).

Every input is a function of (seed, index) alone: a family, a tool and its command line, and the
files it reads (a plant FMU mutated from a valid one: dist/UuvPlant.fmu or the PythonFMU hull of
tests/hull/ThirdPartyHull.py; a --batch file). Each runs in a private workspace (its own TMPDIR,
output folder, working directory and a sentinel directory), with a wall-clock limit, a limit on
what it may write, and the checks of tests/fuzz/README.md ("The file fuzzer"). A failure is kept
with its reproducer in the findings folder.

    .venv/bin/python tests/fuzz/file_fuzz.py --inputs 1000 --seed 1
    .venv/bin/python tests/fuzz/file_fuzz.py --replay 1:17        # one input again, verbose
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import io
import json
import math
import os
import pathlib
import random
import re
import resource
import shlex
import shutil
import signal
import struct
import subprocess
import sys
import sysconfig
import tempfile
import time
import unicodedata
import xml.etree.ElementTree as ET
import zipfile
import zlib
from functools import lru_cache

REPO = pathlib.Path(__file__).resolve().parents[2]

TIMEOUT = 10.0                      # s of wall-clock time per input
BUDGET = 100 * 2**20                # bytes an input may leave in its output folder and TMPDIR
OUTPUT_CAP = 100 * 2**20            # bytes of standard output plus standard error
MEMORY_MB = 4096                    # RLIMIT_AS of the tool
FSIZE = 2**30                       # RLIMIT_FSIZE of the tool: no single file beyond 1 GiB
MODELS = ["MotherSubmarine", "UuvPlant", "UuvController", "UuvFollowController"]
PLANT_TOOLS = {"cosim": "cosim: ", "fmu-build": "fmu-build: "}

# The hull's names of the UuvPlant variables the loops and scenarios use (tests/test_own_hull.py).
HULL_MAP = [("north", "x"), ("east", "y"), ("yaw", "psi"), ("surge", "u"), ("sway", "v"), ("yawRate", "r"),
            ("surgeForce", "tau_u"), ("yawMoment", "tau_r"), ("hydroScale", "scale"), ("currentOn", "fc_on"),
            ("north0", "x0"), ("east0", "y0"), ("yaw0", "psi0"), ("surge0", "u0"), ("sway0", "v0"), ("yawRate0", "r0")]

# Where a workspace sits below its job's directory: an entry that climbs out of its extraction
# folder (TMPDIR/uuv-fmi-.../) by up to DEPTH "../" still lands inside the job's directory,
# which is checked.
NEST = ("n1", "n2", "n3", "n4")
DEPTH = len(NEST) + 3


# ---------------------------------------------------------------------------------------------
# ZIP archives, written by hand so that they can lie


@dataclasses.dataclass
class Local:
    """One local header and its data, as written."""
    name: bytes
    data: bytes                      # the bytes stored (compressed if method 8)
    size: int                        # the uncompressed size
    crc: int
    method: int = 0
    flags: int = 0


@dataclasses.dataclass
class Central:
    """One central-directory record: the local entry it points at, and what it says."""
    local: int
    name: bytes | None = None        # None: the local entry's
    external: int = 0o100644 << 16
    fields: dict = dataclasses.field(default_factory=dict)  # overrides: crc, csize, size, method, flags, offset


def stored(name: bytes, data: bytes) -> Local:
    return Local(name, data, len(data), zlib.crc32(data))


def deflate(data: bytes) -> bytes:
    c = zlib.compressobj(6 if len(data) < 2**20 else 1, zlib.DEFLATED, -15)
    return c.compress(data) + c.flush()


def deflated(name: bytes, data: bytes, packed: bytes | None = None) -> Local:
    return Local(name, deflate(data) if packed is None else packed, len(data), zlib.crc32(data), method=8)


@dataclasses.dataclass
class Archive:
    locals: list
    centrals: list
    eocd: dict = dataclasses.field(default_factory=dict)    # overrides: count, cd_size, cd_offset, comment_len
    comment: bytes = b""
    prefix: bytes = b""

    @staticmethod
    def of(entries) -> "Archive":
        return Archive(list(entries), [Central(i) for i in range(len(entries))])

    def bytes(self) -> bytes:
        out = bytearray(self.prefix)
        offsets = []
        for e in self.locals:
            offsets.append(len(out))
            out += struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, e.flags, e.method, 0, 0x21, e.crc & 0xFFFFFFFF,
                               len(e.data) & 0xFFFFFFFF, e.size & 0xFFFFFFFF, len(e.name), 0) + e.name + e.data
        cd_offset = len(out)
        for c in self.centrals:
            e = self.locals[c.local]
            f = c.fields
            name = e.name if c.name is None else c.name
            out += struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 0x0314, 20, f.get("flags", e.flags), f.get("method", e.method), 0, 0x21,
                               f.get("crc", e.crc) & 0xFFFFFFFF, f.get("csize", len(e.data)) & 0xFFFFFFFF, f.get("size", e.size) & 0xFFFFFFFF,
                               len(name), 0, 0, 0, 0, c.external & 0xFFFFFFFF, f.get("offset", offsets[c.local] if offsets else 0) & 0xFFFFFFFF) + name
        cd_size = len(out) - cd_offset
        g = self.eocd
        count = g.get("count", len(self.centrals)) & 0xFFFF
        out += struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, count, count, g.get("cd_size", cd_size) & 0xFFFFFFFF,
                           g.get("cd_offset", cd_offset) & 0xFFFFFFFF, g.get("comment_len", len(self.comment)) & 0xFFFF) + self.comment
        return bytes(out)


# ---------------------------------------------------------------------------------------------
# The valid inputs the mutations start from


@dataclasses.dataclass
class Base:
    """A valid plant FMU: its entries (name, content) in order, its description, and how a tool
    is told about its names."""
    key: str                          # "uuvplant" or "hull"
    entries: list
    md: str
    connect: list                     # [(theirs, ours)] a run needs
    python: bool                      # the master needs libpython preloaded

    def own(self, ours: str) -> str:
        return dict((o, t) for t, o in self.connect).get(ours, ours)

    def archive_bytes(self) -> bytes:
        return Archive.of([stored(n.encode(), d) for n, d in self.entries]).bytes()


def read_entries(path: pathlib.Path) -> list:
    with zipfile.ZipFile(path) as z:
        return [(i.filename, z.read(i)) for i in z.infolist()]


def build_hull(work: pathlib.Path) -> pathlib.Path:
    """tests/hull/ThirdPartyHull.py built with PythonFMU (as tests/test_own_hull.py builds it),
    rewritten with fixed dates and GUID so that the same seed gives the same bytes."""
    path = work / "hull" / "ThirdPartyHull.fmu"
    script = REPO / "tests" / "hull" / "ThirdPartyHull.py"
    stamp = work / "hull" / "source.sha256"
    digest = hashlib.sha256(script.read_bytes()).hexdigest()
    if path.is_file() and stamp.is_file() and stamp.read_text() == digest:
        return path
    from pythonfmu import FmuBuilder

    raw = work / "hull" / "raw"
    shutil.rmtree(raw, ignore_errors=True)
    raw.mkdir(parents=True)
    built = pathlib.Path(FmuBuilder.build_FMU(script, dest=raw))
    entries = read_entries(built)
    fixed = []
    for name, data in sorted(entries, key=lambda e: e[0]):
        if name == "modelDescription.xml":
            text = data.decode()
            text = re.sub(r'generationDateAndTime="[^"]*"', 'generationDateAndTime="2000-01-01T00:00:00+00:00"', text)
            text = re.sub(r'guid="[^"]*"', 'guid="{00000000-0000-0000-0000-000000000001}"', text)
            data = text.encode()
        fixed.append((name, data))
    path.write_bytes(Archive.of([stored(n.encode(), d) for n, d in fixed]).bytes())
    stamp.write_text(digest)
    shutil.rmtree(raw, ignore_errors=True)
    return path


def load_base(key: str, path: pathlib.Path) -> Base:
    entries = read_entries(path)
    md = dict(entries)["modelDescription.xml"].decode()
    if key == "hull":
        return Base(key, entries, md, list(HULL_MAP), True)
    return Base(key, entries, md, [], False)


def model_variables(model: str) -> dict:
    """{name: (type, causality)} of one of the project's models (modelDescription/<Model>.xml)."""
    root = ET.parse(REPO / "modelDescription" / f"{model}.xml").getroot()
    out = {}
    for v in root.iter("ScalarVariable"):
        ty = next((c.tag for c in v if c.tag in ("Real", "Integer", "Boolean")), "Real")
        out[v.get("name")] = (ty, v.get("causality", "local"))
    return out


@dataclasses.dataclass
class World:
    """What every worker knows: the bases, the models' variables, the scenarios."""
    bases: dict
    variables: dict
    scenarios: dict
    loops: dict
    hull_ok: bool

    def plant_needs(self, loop: str, scenario: str | None) -> set:
        """UuvPlant's names a run of that loop (and scenario) reads or sets."""
        names = set()
        for a, b in self.loops[loop]["connections"]:
            for end in (a, b):
                role, name = end.split(".", 1)
                if role == "plant":
                    names.add(name)
        if scenario:
            sc = self.scenarios[scenario]
            names |= set(self.loops[sc["loop"]].get("start", {}).get("plant", {}))
            names |= set(sc.get("plant", {}))
        return names


_WORLD: World | None = None


def world() -> World:
    return _WORLD


def make_world(dist: pathlib.Path, hull: pathlib.Path | None) -> World:
    decl = json.loads((REPO / "examples" / "scenarios.json").read_text())
    bases = {"uuvplant": load_base("uuvplant", dist / "UuvPlant.fmu")}
    if hull is not None:
        bases["hull"] = load_base("hull", hull)
    return World(bases, {m: model_variables(m) for m in MODELS}, decl["scenarios"], decl["loops"], hull is not None)


# ---------------------------------------------------------------------------------------------
# Inputs


@dataclasses.dataclass
class Case:
    """One input: the tool, its arguments (absolute paths), the files it reads and what a tool
    must do with it: "refuse" (exit non-zero with a clean error), "accept" (exit 0) or "any"."""
    index: int
    family: str
    tool: str
    args: list
    files: dict                       # path relative to the workspace -> bytes
    expect: str = "any"
    note: str = ""
    python: bool = False
    stdin: bytes | None = None
    plant: str | None = None          # the plant file, relative to the workspace
    model_name: str | None = None     # the plant's modelName, for fmu-build's output check
    plant_vars: list | None = None    # the plant's variable names, for fmu-build's output check
    seed: int = 0


class Ctx:
    """What a generator needs: the random source, the workspace and dist paths."""

    def __init__(self, seed: int, index: int, ws: pathlib.Path, dist: pathlib.Path):
        self.rng = random.Random(f"file-fuzz:{seed}:{index}")
        self.index, self.ws, self.dist = index, ws, dist

    def choice(self, seq):
        return self.rng.choice(list(seq))

    def chance(self, p: float) -> bool:
        return self.rng.random() < p


NUMBERS = ["0", "-0", "-1", "1", "0.5", "0.01", "0.1", "10", "300", "1e-300", "5e-324", "1e-9", "1e7", "1e15", "1e300", "1e308",
           "1.7976931348623157e308", "1.8e308", "inf", "-inf", "infinity", "+inf", "NaN", "nan", "-nan", "1e", "", " 1", "1 ", "0x10",
           "1_000", "+1", "\uff11", "1e-7", "3.0000000001", "299.99999999999", "9007199254740993", "1" + "0" * 400,
           "0." + "0" * 400 + "1", "-1e308", "2.5", "1e5", "1e-5", "4.9e-324", "0.010000000000000002"]
WEIRD = ["", " ", "a=b", "=", "==", "a==b", "\"", "&amp;", "<x>", "x\ny", "x\ty", "x\x01y", "x\x1b[31mred", "\u202etxt", "é", "💥",
         "a" * 5000, "../x", "/etc/passwd", "x.y", "x.", ".x", "-", "--", "--stop", "\\", "%s%n", "{}", "null"]


def master_args(ctx: Ctx, base: Base, plant: pathlib.Path, connect: list | None = None, scenario: str | None = "pick") -> list:
    args = ["--dist", str(ctx.dist), "--plant", str(plant)]
    for t, o in base.connect if connect is None else connect:
        args += ["--connect", f"{t}={o}"]
    if scenario == "pick":
        scenario = ctx.choice([None, None, "paper", "practical"])
    if scenario:
        args += ["--scenario", scenario]
    stop = ctx.choice(["0.1", "0.5", "1"])
    args += ["--stop", stop]
    if ctx.chance(0.6):
        args.append("--quiet")
    if ctx.chance(0.2):
        # The default window, 100-300 s, holds no point of so short a run.
        args += ["--metrics", "--rms-window", f"0,{stop}"]
    if ctx.chance(0.1):
        args += ["--csv", str(ctx.ws / "out" / "run.csv")]
    return args


def hull_args(ctx: Ctx, base: Base, plant: pathlib.Path, connect: list | None = None) -> list:
    args = ["hull", "--plant", str(plant)]
    for t, o in base.connect if connect is None else connect:
        args += ["--connect", f"{t}={o}"]
    args += ["--loop", ctx.choice(["paper", "follow"]), "--dist", str(ctx.dist)]
    args += ["--out", str(ctx.ws / "out" / ctx.choice(["", "hull", "a/b"]))]
    return args


def plant_case(ctx: Ctx, family: str, data: bytes, base: Base, expect_master="any", expect_build="any", note="", md: str | None = None,
               connect: list | None = None, tool: str | None = None, name: str | None = None) -> Case:
    """A case that hands `data` as the plant to one of the two tools."""
    tool = tool or ctx.choice(["cosim", "fmu-build"])
    name = name or "plant.fmu"
    rel = f"in/{name}"
    plant = ctx.ws / rel
    if tool == "cosim":
        args = master_args(ctx, base, plant, connect)
        expect = expect_master
    else:
        args = hull_args(ctx, base, plant, connect)
        expect = expect_build
    return Case(ctx.index, family, tool, args, {rel: data}, expect=expect, note=note, python=base.python and tool == "cosim",
                plant=rel, **described(base.md if md is None else md))


def described(md) -> dict:
    """The modelName and the variable names a tool reads from `md` (as Case fields), None
    where Python's parser cannot tell."""
    try:
        root = ET.fromstring(md.encode() if isinstance(md, str) else md)
    except ET.ParseError:
        return {"model_name": None, "plant_vars": None}
    return {"model_name": root.get("modelName"), "plant_vars": [v.get("name") for v in root.iter("ScalarVariable")]}


def pick_base(ctx: Ctx, p_hull: float = 0.5) -> Base:
    w = world()
    if w.hull_ok and ctx.chance(p_hull):
        return w.bases["hull"]
    return w.bases["uuvplant"]


def archive_of(ctx: Ctx, base: Base, entries=None, p_deflate: float = 0.3) -> Archive:
    """The base's entries (or `entries`) rebuilt, each stored or (sometimes) deflated."""
    out = []
    deflate_all = ctx.chance(p_deflate)
    for name, data in base.entries if entries is None else entries:
        nb = name if isinstance(name, bytes) else name.encode()
        if deflate_all or len(data) > 2**20 and name == "modelDescription.xml":
            out.append(Local(nb, cached_deflate(data), len(data), zlib.crc32(data), method=8))
        else:
            out.append(stored(nb, data))
    return Archive.of(out)


_DEFLATED: dict = {}


def cached_deflate(data: bytes) -> bytes:
    key = (len(data), hashlib.sha1(data).digest())
    if key not in _DEFLATED:
        if len(_DEFLATED) > 64:
            _DEFLATED.clear()
        _DEFLATED[key] = deflate(data)
    return _DEFLATED[key]


def repeated_stream(head: bytes, byte: int, mb: int) -> bytes:
    """A raw deflate stream of `head` then `mb` MiB of `byte`, built in no time: after a full
    flush the compressor starts afresh, so every MiB after it compresses to the same block."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    first = c.compress(head) + c.flush(zlib.Z_FULL_FLUSH)
    block = c.compress(bytes([byte]) * 2**20) + c.flush(zlib.Z_FULL_FLUSH)
    return first + block * mb + c.flush()


def _gf2_times(mat: list, vec: int) -> int:
    out, i = 0, 0
    while vec:
        if vec & 1:
            out ^= mat[i]
        vec >>= 1
        i += 1
    return out


def _gf2_square(mat: list) -> list:
    return [_gf2_times(mat, mat[n]) for n in range(32)]


def crc32_combine(crc1: int, crc2: int, len2: int) -> int:
    """The CRC-32 of A + B from those of A and B and B's length (zlib's crc32_combine)."""
    if len2 <= 0:
        return crc1
    odd = [0xEDB88320] + [1 << n for n in range(31)]   # the operator of one zero bit
    even = _gf2_square(odd)                            # two zero bits
    odd = _gf2_square(even)                            # four
    while True:
        even = _gf2_square(odd)
        if len2 & 1:
            crc1 = _gf2_times(even, crc1)
        len2 >>= 1
        if not len2:
            break
        odd = _gf2_square(even)
        if len2 & 1:
            crc1 = _gf2_times(odd, crc1)
        len2 >>= 1
        if not len2:
            break
    return crc1 ^ crc2


@lru_cache(maxsize=None)
def repeated_crc(head: bytes, byte: int, mb: int) -> int:
    """The CRC-32 of `head` and `mb` MiB of `byte`, by doubling one MiB's."""
    block, size = zlib.crc32(bytes([byte]) * 2**20), 2**20
    crc, n = zlib.crc32(head), mb
    while n:
        if n & 1:
            crc = crc32_combine(crc, block, size)
        block, size = crc32_combine(block, block, size), 2 * size
        n >>= 1
    return crc


def zeros_stream(mb: int):
    """`mb` MiB of zeros deflated, and their CRC."""
    return repeated_stream(b"", 0, mb), repeated_crc(b"", 0, mb)


# --- families ---------------------------------------------------------------------------------


def fam_valid(ctx: Ctx) -> Case:
    """The bases themselves, stored or deflated: both tools must take them (a control)."""
    base = pick_base(ctx)
    a = archive_of(ctx, base, p_deflate=0.5)
    return plant_case(ctx, "valid", a.bytes(), base, "accept", "accept", note="a valid plant", name="plant.fmu")


def fam_zip_bytes(ctx: Ctx) -> Case:
    base = pick_base(ctx)
    data = bytearray(archive_of(ctx, base).bytes())
    n = len(data)
    cd = data.rfind(b"PK\x01\x02", 0, n)
    first_cd = data.find(b"PK\x01\x02")
    op = ctx.choice(["flip", "flip-cd", "truncate", "truncate-cd", "append", "prepend", "zero", "field", "field-cd"])
    if op == "flip":
        for _ in range(ctx.rng.randint(1, 8)):
            data[ctx.rng.randrange(n)] ^= 1 << ctx.rng.randrange(8)
    elif op == "flip-cd":
        for _ in range(ctx.rng.randint(1, 4)):
            data[ctx.rng.randrange(first_cd, n)] ^= 1 << ctx.rng.randrange(8)
    elif op == "truncate":
        data = data[:ctx.rng.randrange(n)]
    elif op == "truncate-cd":
        data = data[:ctx.rng.randrange(first_cd, n)]
    elif op == "append":
        data += bytes(ctx.rng.randrange(256) for _ in range(ctx.rng.randint(1, 3000)))
    elif op == "prepend":
        data = bytearray(b"MZ" + bytes(ctx.rng.randrange(256) for _ in range(ctx.rng.randint(0, 3000)))) + data
    elif op == "zero":
        at, k = ctx.rng.randrange(n), ctx.rng.randint(1, 64)
        data[at:at + k] = bytes(len(data[at:at + k]))
    else:
        lo = first_cd if op == "field-cd" else 0
        at = ctx.rng.randrange(lo, max(lo + 1, n - 4))
        value = ctx.choice([0, 1, 0xFFFF, 0xFFFFFFFF, 0x7FFFFFFF, 0x80000000, n, n + 1, n - 1, 2**31 - 1, 46, 30])
        width = ctx.choice([2, 4])
        data[at:at + width] = (value & (256 ** width - 1)).to_bytes(width, "little")
    note = f"zip bytes: {op}"
    return plant_case(ctx, "zip-bytes", bytes(data), base, note=note)


def fam_zip_duplicate(ctx: Ctx) -> Case:
    base = pick_base(ctx)
    entries = list(base.entries)
    names = [n for n, _ in entries]
    op = ctx.choice(["same", "other-content", "md-twice", "binary-twice", "dir-and-file", "case"])
    if op == "same":
        i = ctx.rng.randrange(len(entries))
        entries.insert(ctx.rng.randrange(len(entries) + 1), entries[i])
    elif op == "other-content":
        i = ctx.rng.randrange(len(entries))
        entries.append((entries[i][0], b"a different content of " + entries[i][0].encode()))
        if entries[i][0] == "modelDescription.xml":
            op = "md-other-content"
    elif op == "md-twice":
        # A second description that names another binary and no variables.
        md2 = re.sub(r'modelIdentifier="[^"]*"', 'modelIdentifier="Other"', base.md)
        entries.insert(ctx.choice([0, len(entries)]), ("modelDescription.xml", md2.encode()))
    elif op == "binary-twice":
        binary = next(n for n in names if n.startswith("binaries/linux64/"))
        entries.append((binary, b"\x7fELF not a library"))
    elif op == "dir-and-file":
        entries.append(("modelDescription.xml/", b""))
    else:
        entries.append(("ModelDescription.xml", b"<x/>"))
    a = archive_of(ctx, base, entries)
    # The master extracts every entry: a name twice is an archive it must refuse. fmu-build
    # reads the description alone: two different ones are what it must refuse.
    return plant_case(ctx, "zip-duplicate", a.bytes(), base, "any" if op == "case" else "refuse",
                      "refuse" if op in ("md-twice", "md-other-content") else "any", note=f"duplicated entries: {op}")


def fam_zip_overlap(ctx: Ctx) -> Case:
    """Several central-directory records pointing at one local header."""
    base = pick_base(ctx)
    a = archive_of(ctx, base)
    names = [e.name for e in a.locals]
    md = names.index(b"modelDescription.xml")
    op = ctx.choice(["md-as-binary", "extra-names", "binary-as-md", "same-name"])
    if op == "md-as-binary":
        # The description's local header also read as another entry.
        a.centrals.append(Central(md, name=b"resources/also-the-description.xml"))
    elif op == "binary-as-md":
        binary = next(i for i, n in enumerate(names) if n.startswith(b"binaries/linux64/"))
        a.centrals.append(Central(binary, name=b"resources/copy.so"))
    elif op == "extra-names":
        for k in range(ctx.rng.randint(2, 40)):
            a.centrals.append(Central(ctx.rng.randrange(len(a.locals)), name=f"resources/overlap{k}".encode()))
    else:
        a.centrals.append(Central(md))
    return plant_case(ctx, "zip-overlap", a.bytes(), base, "refuse", "any", note=f"overlapping entries: {op}")


def fam_zip_bomb(ctx: Ctx) -> Case:
    base = pick_base(ctx)
    a = archive_of(ctx, base, p_deflate=0.0)
    op = ctx.choice(["entry", "entry", "shared", "shared", "md"])
    if op == "entry":
        mb = ctx.choice([150, 300, 600])
        packed, crc = zeros_stream(mb)
        a.locals.append(Local(b"resources/bomb.bin", packed, mb * 2**20, crc, method=8))
        a.centrals.append(Central(len(a.locals) - 1))
        note = "zip bomb: one entry of 150-600 MiB"
        em, eb = "refuse", "any"
    elif op == "shared":
        mb, k = ctx.choice([8, 16, 32]), ctx.rng.randint(10, 120)
        packed, crc = zeros_stream(mb)
        a.locals.append(Local(b"resources/bomb0.bin", packed, mb * 2**20, crc, method=8))
        for j in range(1, k):
            a.centrals.append(Central(len(a.locals) - 1, name=f"resources/bomb{j}.bin".encode()))
        a.centrals.append(Central(len(a.locals) - 1))
        note = "zip bomb: one stream of 8-32 MiB shared by 10-120 entries"
        em, eb = "refuse", "any"
    else:
        # The description itself followed by some hundred MiB of blanks, deflated.
        mb = ctx.choice([120, 300])
        packed, crc, size = blank_stream(base.md.encode(), mb)
        i = next(k for k, e in enumerate(a.locals) if e.name == b"modelDescription.xml")
        a.locals[i] = Local(b"modelDescription.xml", packed, size, crc, method=8)
        note = "zip bomb: modelDescription.xml of 120-300 MiB"
        em, eb = "refuse", "any"
    return plant_case(ctx, "zip-bomb", a.bytes(), base, em, eb, note=note)


def blank_stream(head: bytes, mb: int):
    """`head` and `mb` MiB of blanks as one raw deflate stream: (stream, CRC, size)."""
    return repeated_stream(head, 0x20, mb), repeated_crc(head, 0x20, mb), len(head) + mb * 2**20


ESCAPES = ["../{e}", "../../{e}", "../../../{e}", "a/../../../{e}", "./../../{e}", "{deep}{e}", "{abs}/sentinel/{e}", "{abs}/{e}",
           "..\\..\\{e}", "binaries\\linux64\\{e}", "C:\\{e}", "//{e}", "../../{e}/", "a/\x00/../../{e}", "sentinel/../../{e}"]


def fam_zip_path(ctx: Ctx) -> Case:
    base = pick_base(ctx)
    entries = [(n.encode(), d) for n, d in base.entries]
    e = f"escape-{ctx.index}"
    tmpl = ctx.choice(ESCAPES + ["non-utf8", "empty", "long", "deep-dirs", "symlink", "dot", "drive"])
    refuse = True
    if tmpl == "non-utf8":
        name = b"resources/\xff\xfe" + e.encode()
    elif tmpl == "empty":
        name = b""
    elif tmpl == "long":
        name = ("resources/" + "n" * ctx.choice([255, 256, 5000, 65000])).encode()
        refuse = False
    elif tmpl == "deep-dirs":
        name = ("resources/" + "d/" * ctx.choice([100, 1000, 10000]) + "f").encode()[:65535]
        refuse = False
    elif tmpl == "drive":
        # A drive letter: a plain relative name on Linux, where this importer runs.
        name = f"C:/{e}".encode()
        refuse = False
    elif tmpl == "dot":
        name = ctx.choice([b"./modelDescription.xml.copy", b"resources/./x", b"resources//x"])
        refuse = False
    elif tmpl == "symlink":
        # A symbolic link (by its mode) out of the folder, then a file through it.
        link = Local(b"resources/link", b"../../../", 9, zlib.crc32(b"../../../"))
        through = stored(b"resources/link/" + e.encode(), b"written through a link\n")
        a = archive_of(ctx, base)
        a.locals += [link, through]
        a.centrals += [Central(len(a.locals) - 2, external=0o120777 << 16), Central(len(a.locals) - 1)]
        return plant_case(ctx, "zip-path", a.bytes(), base, "any", "any", note="entry names: a symbolic link out of the folder")
    else:
        deep = "../" * DEPTH
        name = tmpl.format(e=e, abs=str(ctx.ws), deep=deep).encode()
    where = ctx.choice(["add", "add", "rename-md", "rename-doc"])
    data = f"written by input {ctx.index}\n".encode()
    target = b"modelDescription.xml" if where == "rename-md" else b"documentation/index.html"
    if where == "add" or target not in [n for n, _ in entries]:
        where = "add"
        entries.insert(ctx.rng.randrange(len(entries) + 1), (name, data))
    else:
        entries = [(name if n == target else n, d) for n, d in entries]
        if target == b"modelDescription.xml":
            refuse = True
    a = archive_of(ctx, base, entries)
    return plant_case(ctx, "zip-path", a.bytes(), base, "refuse" if refuse else "any", "any", note=f"entry names: {tmpl.replace('{e}', 'E')} ({where})")


def fam_zip_sizes(ctx: Ctx) -> Case:
    op = ctx.choice(["csize+", "csize-", "size+", "size-", "size-huge", "crc", "offset-past", "offset-into", "count+", "count-",
                     "count-ffff", "cd-offset", "cd-size", "comment-len", "local-name-len", "method", "encrypted", "stored-sizes"])
    # Fewer entries than there are: only on UuvPlant, whose binary needs no other entry
    # (PythonFMU's crashes in fmi2Instantiate when its resources/ are missing).
    base = world().bases["uuvplant"] if op == "count-" else pick_base(ctx)
    a = archive_of(ctx, base, p_deflate=0.5)
    i = ctx.rng.randrange(len(a.locals))
    e = a.locals[i]
    expect = "refuse"
    c = a.centrals[i]
    if op == "csize+":
        more = ctx.choice([1, 100, 2**20, 2**31])
        c.fields["csize"] = len(e.data) + more
        if e.method == 8 and more < 2**20:
            # The stream still ends where it does, within the archive: the data read is right.
            expect = "any"
    elif op == "csize-":
        c.fields["csize"] = max(0, len(e.data) - ctx.choice([1, 100, len(e.data)]))
        if len(e.data) == 0:
            expect = "any"
    elif op == "size+":
        c.fields["size"] = e.size + ctx.choice([1, 1000, 2**31])
    elif op == "size-":
        c.fields["size"] = max(0, e.size - ctx.choice([1, e.size]))
        if e.size == 0:
            expect = "any"
    elif op == "size-huge":
        c.fields["size"] = 0xFFFFFFFE
    elif op == "crc":
        c.fields["crc"] = e.crc ^ (1 << ctx.rng.randrange(32))
    elif op == "offset-past":
        c.fields["offset"] = ctx.choice([10**8, 0xFFFFFFF0, 0x7FFFFFFF])
    elif op == "offset-into":
        c.fields["offset"] = ctx.rng.randrange(1, 1 << 16)
    elif op == "count+":
        a.eocd["count"] = len(a.centrals) + ctx.choice([1, 100, 0xFFFE - len(a.centrals)])
    elif op == "count-":
        a.eocd["count"] = ctx.rng.randrange(len(a.centrals))
        expect = "any"
    elif op == "count-ffff":
        a.eocd["count"] = 0xFFFF
    elif op == "cd-offset":
        a.eocd["cd_offset"] = ctx.choice([0, 1, 0xFFFFFFFF, 0xFFFFFFFE, 10**9])
    elif op == "cd-size":
        a.eocd["cd_size"] = ctx.choice([0, 1, 0xFFFFFFFF])
        expect = "any"
    elif op == "comment-len":
        a.eocd["comment_len"] = ctx.choice([1, 100, 0xFFFF])
        expect = "any"
    elif op == "local-name-len":
        # The local header's name (and its length) differs from the central one's.
        c.name = e.name
        e.name = e.name + b"XYZ"
        expect = "any"
    elif op == "method":
        c.fields["method"] = ctx.choice([1, 9, 12, 14, 99, 0xFFFF])
    elif op == "encrypted":
        c.fields["flags"] = 1
    else:
        if e.method == 0:
            c.fields["size"] = e.size + 1
        else:
            c.fields["method"] = 0
    # Which entries a tool reads: fmu-build only modelDescription.xml.
    md = e.name == b"modelDescription.xml"
    expect_build = expect if (md or op.startswith("count") or op.startswith("cd-") or op == "comment-len") else "any"
    if op in ("count+", "count-ffff", "cd-offset") :
        expect_build = "refuse"
    return plant_case(ctx, "zip-sizes", a.bytes(), base, expect, expect_build, note=f"lying sizes: {op}")


# --- model descriptions -------------------------------------------------------------------------


def md_tree(base: Base):
    return ET.fromstring(base.md.encode())


def md_text(root) -> str:
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode")


def with_md(ctx: Ctx, base: Base, md: bytes | str) -> bytes:
    data = md.encode() if isinstance(md, str) else md
    entries = [(n, data if n == "modelDescription.xml" else d) for n, d in base.entries]
    return archive_of(ctx, base, entries).bytes()


def variables(root):
    mv = root.find("ModelVariables")
    return mv, ([] if mv is None else list(mv))


def needed(base: Base, loop_scenario=("paper", None)) -> set:
    """The base's own names of the variables any run connects or reads."""
    w = world()
    return {base.own(n) for n in w.plant_needs(*loop_scenario)}


def fam_md_attr(ctx: Ctx) -> Case:
    base = pick_base(ctx)
    root = md_tree(base)
    mv, vs = variables(root)
    cs = root.find("CoSimulation")
    need = needed(base)
    target = ctx.choice(["var", "var", "var", "root", "cosim", "unknown"])
    expect_m = expect_b = "any"
    if target == "var":
        v = ctx.choice(vs)
        attr = ctx.choice(["valueReference", "causality", "variability", "name", "initial", "start", "drop-vr", "drop-name"])
        name = v.get("name")
        if attr == "valueReference":
            new = ctx.choice(["-1", "4294967295", "4294967296", "", "0x1", "1e3", " 1", "99999", vs[0].get("valueReference")])
            v.set("valueReference", new)
            if new in ("-1", "4294967296", "", "0x1", "1e3"):
                expect_m = expect_b = "refuse"
        elif attr == "causality":
            new = ctx.choice(["input", "output", "parameter", "local", "calculatedParameter", "independent", "", "bogus"])
            old = v.get("causality", "local")
            v.set("causality", new)
            if new not in ("input", "output", "parameter", "local", "calculatedParameter"):
                expect_m = expect_b = "refuse"
            elif name in need and new != old and (old in ("input", "output") or new in ("input", "output")):
                expect_m = expect_b = "refuse"
        elif attr == "variability":
            v.set("variability", ctx.choice(["constant", "fixed", "tunable", "discrete", "continuous", "", "bogus"]))
        elif attr == "name":
            new = ctx.choice(WEIRD[:16] + [vs[0].get("name"), name.upper()])
            v.set("name", new)
            if name in need and new != name:
                expect_m = expect_b = "refuse"
        elif attr == "initial":
            v.set("initial", ctx.choice(["exact", "approx", "calculated", "bogus"]))
        elif attr == "start":
            child = next(iter(v), None)
            if child is not None:
                child.set("start", ctx.choice(["nan", "NaN", "INF", "-INF", "1e999", "", "true", "2", "99999999999", "0x10", " 1 ", "1,5"]))
        elif attr == "drop-vr":
            v.attrib.pop("valueReference", None)
            expect_m = expect_b = "refuse"
        else:
            v.attrib.pop("name", None)
            expect_m = expect_b = "refuse"
        note = f"attribute: ScalarVariable/@{attr}"
    elif target == "root":
        attr = ctx.choice(["fmiVersion", "guid", "modelName", "drop-guid", "drop-fmiVersion"])
        if attr == "fmiVersion":
            new = ctx.choice(["1.0", "3.0", "", "2.0 ", "2", "2.0.1"])
            root.set("fmiVersion", new)
            expect_m = expect_b = "refuse"
        elif attr == "guid":
            root.set("guid", ctx.choice(["", "{x}", "g" * 10000, "{00000000-0000-0000-0000-000000000000}"]))
            if base.key == "uuvplant":
                expect_m = "refuse"
        elif attr == "modelName":
            root.set("modelName", ctx.choice(WEIRD[:16] + ["MotherSubmarine", "UuvController", "UuvFollowController"]))
        else:
            root.attrib.pop(attr[5:], None)
            expect_m = expect_b = "refuse"
        note = f"attribute: fmiModelDescription/@{attr}"
    elif target == "cosim":
        new = ctx.choice(["", "../x", "a/b", "x" * 300, "Other", "UuvPlant.so", " ThirdPartyHull", "\\x"])
        cs.set("modelIdentifier", new)
        expect_m = "refuse"
        note = "attribute: CoSimulation/@modelIdentifier"
    else:
        el = ctx.choice([root, cs] + vs[:5])
        el.set(ctx.choice(["bogus", "xmlns:q", "q-x"]), ctx.choice(WEIRD[:8]))
        note = "attribute: an unknown one"
    return plant_case(ctx, "md-attr", with_md(ctx, base, md_text(root)), base, expect_m, expect_b, note=note, md=md_text(root))


def fam_md_elements(ctx: Ctx) -> Case:
    base = pick_base(ctx)
    root = md_tree(base)
    mv, vs = variables(root)
    need = needed(base)
    op = ctx.choice(["drop-var", "drop-var", "type", "type", "two-types", "no-type", "drop-cosim", "me-only", "drop-variables",
                     "unknown-index", "bad-deps", "dup-name", "extra-elements", "string-var"])
    expect = "any"
    if op == "drop-var":
        v = ctx.choice(vs)
        mv.remove(v)
        if v.get("name") in need:
            expect = "refuse"
        note = "elements: a variable removed" + (" (a connected one)" if expect == "refuse" else "")
    elif op in ("type", "two-types", "no-type", "string-var"):
        v = ctx.choice(vs)
        child = next(iter(v))
        if op == "type":
            old = child.tag
            child.tag = ctx.choice(["Real", "Integer", "Boolean", "String", "Enumeration"])
            changed = child.tag != old
            if child.tag in ("String", "Enumeration") or (changed and v.get("name") in need):
                expect = "refuse"
            if changed and child.tag in ("Integer", "Boolean"):
                child.attrib.pop("start", None)
        elif op == "two-types":
            v.append(ET.Element("Integer"))
            expect = "refuse"
        elif op == "no-type":
            v.remove(child)
            expect = "refuse"
        else:
            v.remove(child)
            v.append(ET.Element("String", start="x"))
            expect = "refuse"
        note = f"elements: {op}" + (" of a connected variable" if v.get("name") in need else "")
    elif op == "drop-cosim":
        root.remove(root.find("CoSimulation"))
        expect, note = "refuse", "elements: no CoSimulation"
    elif op == "me-only":
        cs = root.find("CoSimulation")
        cs.tag = "ModelExchange"
        expect, note = "refuse", "elements: ModelExchange only"
    elif op == "drop-variables":
        root.remove(mv)
        expect, note = "refuse", "elements: no ModelVariables"
    elif op == "unknown-index":
        ms = root.find("ModelStructure")
        outs = ms.find("Outputs") if ms is not None else None
        if outs is None or not len(outs):
            ms = ms if ms is not None else ET.SubElement(root, "ModelStructure")
            outs = ET.SubElement(ms, "Outputs")
            ET.SubElement(outs, "Unknown", index="1")
        ctx.choice(list(outs)).set("index", ctx.choice(["0", "-1", "99999", "18446744073709551616", "", "x", str(len(vs) + 1)]))
        expect, note = "refuse", "elements: ModelStructure names a missing index"
    elif op == "bad-deps":
        ms = root.find("ModelStructure")
        outs = ms.find("Outputs") if ms is not None else None
        if outs is not None and len(outs):
            ctx.choice(list(outs)).set("dependencies", ctx.choice(["a b", "0", "-1", "99999", "1 1 1 1", " ", "18446744073709551616", "1" * 100]))
        note = "elements: odd ModelStructure dependencies"
    elif op == "dup-name":
        a, b = ctx.rng.sample(vs, 2)
        b.set("name", a.get("name"))
        expect = "any"
        note = "elements: two variables of one name"
    elif op == "extra-elements":
        for el in ctx.rng.sample([root, root.find("CoSimulation"), mv] + vs, 3):
            ET.SubElement(el, ctx.choice(["Annotations", "VendorAnnotations", "Bogus", "ScalarVariable"]))
        expect, note = "any", "elements: extra elements"
    return plant_case(ctx, "md-elements", with_md(ctx, base, md_text(root)), base, expect, expect, note=note, md=md_text(root))


def fam_md_xml(ctx: Ctx) -> Case:
    base = pick_base(ctx)
    md = base.md
    op = ctx.choice(["entity", "laughs", "external", "undefined-entity", "charref", "bad-charref", "cdata", "bom", "utf16", "latin1",
                     "invalid-utf8", "truncate", "mismatch", "two-roots", "empty", "blank", "flip", "pi", "comment", "crlf", "nul"])
    expect = "any"
    note = f"XML: {op}"
    decl_end = md.index("?>") + 2 if md.startswith("<?xml") else 0
    root_at = md.index("<fmiModelDescription")
    if op == "entity":
        md = md[:decl_end] + '\n<!DOCTYPE fmiModelDescription [<!ENTITY e "fmi">]>' + md[decl_end:]
        md = md.replace('author="', 'author="&e;', 1) if 'author="' in md else md.replace("<fmiModelDescription", '<fmiModelDescription author="&e;"', 1)
    elif op == "laughs":
        ents = '<!ENTITY l0 "lol">' + "".join(f'<!ENTITY l{i} "{("&l%d;" % (i - 1)) * 10}">' for i in range(1, 10))
        md = md[:decl_end] + f"\n<!DOCTYPE fmiModelDescription [{ents}]>" + md[decl_end:]
        md = md.replace("<fmiModelDescription", '<fmiModelDescription author="&l9;"', 1)
    elif op == "external":
        md = md[:decl_end] + '\n<!DOCTYPE fmiModelDescription [<!ENTITY x SYSTEM "file:///etc/hostname">]>' + md[decl_end:]
        md = md.replace("<fmiModelDescription", '<fmiModelDescription author="&x;"', 1)
    elif op == "undefined-entity":
        md = md.replace("<fmiModelDescription", '<fmiModelDescription author="&nope;"', 1)
    elif op == "charref":
        md = md.replace('modelName="', 'modelName="&#65;&#x42;', 1)
    elif op == "bad-charref":
        md = md.replace('modelName="', 'modelName="' + ctx.choice(["&#0;", "&#1;", "&#xD800;", "&#x110000;", "&#;", "&#x;", "&#99999999999;"]), 1)
    elif op == "cdata":
        md = md.replace("<ModelVariables>", "<ModelVariables><![CDATA[ <ScalarVariable> ]]>", 1)
    elif op == "bom":
        md = "\ufeff" + md
    elif op == "utf16":
        return plant_case(ctx, "md-xml", with_md(ctx, base, md.replace('encoding="UTF-8"', 'encoding="UTF-16"').encode("utf-16")), base,
                          note=note, md=b"")
    elif op == "latin1":
        data = md.replace('encoding="UTF-8"', 'encoding="ISO-8859-1"').replace('modelName="', 'modelName="\u00e9', 1).encode("latin-1", "replace")
        return plant_case(ctx, "md-xml", with_md(ctx, base, data), base, note=note, md=data)
    elif op == "invalid-utf8":
        data = md.encode()
        at = ctx.choice([data.index(b'modelName="') + 11, data.index(b"<ModelVariables>"), len(data) - 2])
        data = data[:at] + ctx.choice([b"\xff", b"\xc3", b"\xed\xa0\x80", b"\xc0\xaf", b"\xf8\x88\x80\x80\x80"]) + data[at:]
        return plant_case(ctx, "md-xml", with_md(ctx, base, data), base, "refuse", "refuse", note=note, md=b"")
    elif op == "truncate":
        end = md.rindex("</fmiModelDescription>")
        cut = ctx.rng.randrange(0, end + 1)
        md = md[:cut]
        expect = "refuse"
    elif op == "mismatch":
        md = md.replace("</ModelVariables>", "</ModelVariable>", 1)
        expect = "refuse"
    elif op == "two-roots":
        md = md + "\n<fmiModelDescription/>"
    elif op == "empty":
        md = ""
        expect = "refuse"
    elif op == "blank":
        md = " \n\t" * ctx.rng.randint(1, 1000)
        expect = "refuse"
    elif op == "flip":
        data = bytearray(md.encode())
        for _ in range(ctx.rng.randint(1, 4)):
            data[ctx.rng.randrange(root_at, len(data))] ^= 1 << ctx.rng.randrange(7)
        return plant_case(ctx, "md-xml", with_md(ctx, base, bytes(data)), base, note=note, md=bytes(data))
    elif op == "pi":
        md = md.replace("<ModelVariables>", "<ModelVariables><?pi x?>", 1)
    elif op == "comment":
        md = md.replace("<ModelVariables>", "<ModelVariables><!-- a -- b --->", 1)
    elif op == "crlf":
        md = md.replace("\n", "\r\n")
    elif op == "nul":
        return plant_case(ctx, "md-xml", with_md(ctx, base, md.encode().replace(b"<ModelVariables>", b"<ModelVariables>\x00", 1)), base,
                          "any", "any", note=note, md=b"")
    return plant_case(ctx, "md-xml", with_md(ctx, base, md), base, expect, expect, note=note, md=md)


def fam_md_huge(ctx: Ctx) -> Case:
    base = pick_base(ctx)
    root = md_tree(base)
    mv, vs = variables(root)
    op = ctx.choice(["many-vars", "long-attr", "long-name", "blanks", "deep", "deep", "many-unknowns", "many-attrs"])
    if op == "many-vars":
        n = ctx.choice([10_000, 100_000, 250_000])
        text = md_text(root)
        extra = "".join(f'<ScalarVariable name="extra{i}" valueReference="{100000 + i}" causality="local"><Real/></ScalarVariable>' for i in range(n))
        md = text.replace("</ModelVariables>", extra + "</ModelVariables>", 1)
        note = f"huge: {n} extra variables"
    elif op == "long-attr":
        mb = ctx.choice([1, 8, 30])
        root.set("description", "d" * (mb * 2**20))
        md = md_text(root)
        note = f"huge: a description of {mb} MiB"
    elif op == "long-name":
        v = ctx.choice(vs)
        v.set("name", "n" * ctx.choice([10_000, 1_000_000]))
        md = md_text(root)
        note = "huge: a variable name of many characters"
    elif op == "blanks":
        md = md_text(root).replace("<ModelVariables>", "<ModelVariables>" + " " * (ctx.choice([10, 30]) * 2**20), 1)
        note = "huge: tens of MiB of blanks"
    elif op == "deep":
        d = ctx.choice([100, 1000, 10_000, 100_000, 1_000_000])
        where = ctx.choice(["<ModelVariables>", "<CoSimulation", "<fmiModelDescription"])
        text = md_text(root)
        if where == "<ModelVariables>":
            md = text.replace(where, where + "<a>" * d + "</a>" * d, 1)
        else:
            # As the first child of the root, before CoSimulation.
            at = text.index(">", text.index("<fmiModelDescription")) + 1
            md = text[:at] + "<a>" * d + "</a>" * d + text[at:]
        note = f"deep: {d} nested elements"
    elif op == "many-unknowns":
        n = ctx.choice([10_000, 200_000])
        deps = " ".join(str(i + 1) for i in range(min(len(vs), 50)))
        md = md_text(root).replace("<Outputs>", "<Outputs>" + f'<Unknown index="1" dependencies="{deps}"/>' * n, 1)
        note = f"huge: {n} ModelStructure unknowns"
    else:
        v = ctx.choice(vs)
        for i in range(ctx.choice([1000, 50_000])):
            v.set(f"a{i}", "v")
        md = md_text(root)
        note = "huge: many attributes"
    return plant_case(ctx, "md-huge", with_md(ctx, base, md), base, note=note, md=None)


NAME_CHARS = ['"', "&", "<", ">", "'", "=", " ", ".", "é", "💥", "\u202e", "\t", "\n", "\x01", "\x1b", "--", "]]>", "&amp;", "%s", "\\"]


def fam_md_names(ctx: Ctx) -> Case:
    """Variable and model names with characters XML, command lines and messages must escape,
    the map renamed to match: a tool must take the FMU, and fmu-build write files that read back."""
    base = pick_base(ctx, p_hull=0.7)
    root = md_tree(base)
    mv, vs = variables(root)
    bad_chars = set()
    renamed = {}
    own = {t: o for t, o in base.connect} if base.connect else {}
    pool = [t for t, _ in base.connect] if base.connect else sorted(needed(base))
    for old in ctx.rng.sample(pool, ctx.rng.randint(1, min(4, len(pool)))):
        chars = ctx.rng.sample(NAME_CHARS, ctx.rng.randint(1, 3))
        new = old + "".join(chars)
        if ctx.chance(0.3):
            new = "".join(chars) + old
        renamed[old] = new
        bad_chars |= set(chars)
    model = None
    if ctx.chance(0.5):
        chars = ctx.rng.sample(NAME_CHARS, ctx.rng.randint(1, 3))
        model = root.get("modelName") + "".join(chars)
        root.set("modelName", model)
        bad_chars |= set(chars)
    for v in vs:
        if v.get("name") in renamed:
            v.set("name", renamed[v.get("name")])
    connect = []
    if base.connect:
        connect = [(renamed.get(t, t), o) for t, o in base.connect]
    else:
        connect = [(new, old) for old, new in renamed.items()]
    md = md_text(root)
    # XML 1.0 has no control characters but tab, newline and carriage return: such a name is not
    # legal in any description, and a refusal is right; "=" cannot be given in THEIRS of --connect.
    illegal = {"\x01", "\x1b"} & bad_chars
    eq = any("=" in t for t, _ in connect)
    expect = "any" if illegal or eq else "accept"
    note = "names with XML/control characters" if not (illegal or eq) else "names that cannot be legal (control character or '=' in THEIRS)"
    return plant_case(ctx, "md-names", with_md(ctx, base, md), base, expect, expect, note=note, md=md, connect=connect)


def fam_file_name(ctx: Ctx) -> Case:
    """A valid plant under an odd file name."""
    base = pick_base(ctx)
    name = ctx.choice(["we\"ird&<name>.fmu", "sp ace.fmu", "quote'.fmu", "é💥.fmu", "-dash.fmu", "a=b.fmu", "x.FMU", "noext",
                       "tab\tname.fmu", "new\nline.fmu", "amp&amp;.fmu", "lt<gt>.fmu", "a" * 200 + ".fmu", "--stop.fmu", ".hidden.fmu"])
    build = "accept" if plain_fmu_name(name) else "refuse"
    return plant_case(ctx, "file-name", base.archive_bytes(), base, "accept", build, note="a valid plant under an odd file name", name=name)


FORBIDDEN = set('/\\:*?"<>|#%')
DEVICES = {"CON", "PRN", "AUX", "NUL"} | {f"{d}{n}" for d in ("COM", "LPT") for n in "0123456789¹²³"}


def plain_fmu_name(name: str) -> bool:
    """Whether fmu-build hull takes `name` as a plant's file name (docs/using-your-own-hull.md,
    "File names"): a plain name, no control character nor one of / \\ : * ? " < > | # %, no final
    dot or space, no Windows device name, ending in .fmu (any case) with a name before it."""
    if name in ("", ".", "..") or any(c in FORBIDDEN or unicodedata.category(c) == "Cc" for c in name):
        return False
    if name.endswith((".", " ")) or name.split(".")[0].rstrip().upper() in DEVICES:
        return False
    return len(name) > 4 and name[-4:].lower() == ".fmu"


# --- maps, options, batches ----------------------------------------------------------------------


def fam_connect(ctx: Ctx) -> Case:
    base = pick_base(ctx, p_hull=0.8)
    pairs = [f"{t}={o}" for t, o in base.connect]
    ours_all = sorted(world().variables["UuvPlant"])
    theirs_all = [v.get("name") for v in variables(md_tree(base))[1]]
    op = ctx.choice(["drop", "unknown-theirs", "unknown-ours", "dup-same", "dup-conflict", "many-to-one", "no-eq", "many-eq", "empty-side",
                     "garbage", "spaces", "swap", "huge", "many"])
    expect = "refuse"
    if op == "drop" and pairs:
        pairs.pop(ctx.rng.randrange(len(pairs)))
        expect = "any"
        note = "--connect: one pair left out"
    elif op == "unknown-theirs" or (op == "drop" and not pairs):
        pairs.insert(ctx.rng.randrange(len(pairs) + 1), f"{ctx.choice(['nosuch', 'North', 'north ', 'x_'])}={ctx.choice(ours_all)}")
        note = "--connect: a name the plant does not have (THEIRS)"
    elif op == "unknown-ours":
        pairs.insert(ctx.rng.randrange(len(pairs) + 1), f"{ctx.choice(theirs_all)}={ctx.choice(['nosuch', 'X', 'x ', 'tau'])}")
        note = "--connect: a name UuvPlant does not have (OURS)"
    elif op == "dup-same" and pairs:
        pairs.append(ctx.choice(pairs))
        expect = "any"
        note = "--connect: the same pair twice"
    elif op in ("dup-conflict", "dup-same"):
        t, o = (ctx.choice(base.connect) if base.connect else ("x", "x"))
        pairs.append(f"{ctx.choice([n for n in theirs_all if n != t])}={o}")
        note = "--connect: one of ours mapped twice"
    elif op == "many-to-one":
        t = ctx.choice(theirs_all)
        pairs += [f"{t}={o}" for o in ctx.rng.sample(["tau_u", "tau_r", "x", "y"], 2)]
        note = "--connect: one of theirs for two of ours"
    elif op == "no-eq":
        pairs.append(ctx.choice(["north", "", "northx", "north:x", "north x"]))
        note = "--connect: no ="
    elif op == "many-eq":
        pairs.append(ctx.choice(["north=x=y", "=north=x", "north==x", "a=b=c=d", "north=x="]))
        note = "--connect: several ="
    elif op == "empty-side":
        pairs.append(ctx.choice(["=x", "north=", "="]))
        note = "--connect: an empty side"
    elif op == "garbage":
        pairs.append(ctx.choice(WEIRD) + "=" + ctx.choice(WEIRD))
        note = "--connect: garbage names"
    elif op == "spaces":
        pairs.append(ctx.choice([" north=x", "north =x", "north= x"]))
        note = "--connect: names with blanks"
    elif op == "swap":
        if base.connect:
            t, o = ctx.choice(base.connect)
            pairs = [p for p in pairs if p != f"{t}={o}"] + [f"{o}={t}"]
            note = "--connect: a pair the wrong way round"
        else:
            pairs.append("tau_u=x")
            note = "--connect: one of the plant's inputs as the loop's output x"
    elif op == "huge":
        pairs.append("n" * ctx.choice([10_000, 100_000]) + "=x")
        note = "--connect: a very long name"
    else:
        pairs += [f"nosuch{i}=x" for i in range(ctx.choice([100, 2000]))]
        note = "--connect: thousands of pairs"
    if not base.connect and op == "drop":
        expect = "any"
    tool = ctx.choice(["cosim", "fmu-build"])
    if tool == "cosim" and ctx.chance(0.05):
        args = ["--dist", str(ctx.dist), "--stop", "0.1", "--quiet"] + [a for p in pairs for a in ("--connect", p)]
        return Case(ctx.index, "connect", "cosim", args, {}, expect="refuse", note="--connect without --plant")
    rel = "in/plant.fmu"
    plant = ctx.ws / rel
    if tool == "cosim":
        args = ["--dist", str(ctx.dist), "--plant", str(plant)] + [a for p in pairs for a in ("--connect", p)] + ["--stop", "0.1", "--quiet"]
        if ctx.chance(0.3):
            args += ["--scenario", ctx.choice(["paper", "practical"])]
    else:
        args = ["hull", "--plant", str(plant)] + [a for p in pairs for a in ("--connect", p)]
        args += ["--loop", ctx.choice(["paper", "follow"]), "--dist", str(ctx.dist), "--out", str(ctx.ws / "out")]
    return Case(ctx.index, "connect", tool, args, {rel: base.archive_bytes()}, expect=expect, note=note, python=base.python and tool == "cosim",
                plant=rel, **described(base.md))


def steps(stop: float, step: float):
    """The master's number of steps on the grid of `step` up to `stop` (master::steps), None
    when `stop` is off that grid."""
    if not (step > 0 and math.isfinite(step)):
        return None
    n = stop / step
    if math.isfinite(n):
        n = float(round(n))           # ties to even, as round_ties_even
    if not n >= 1:
        return None
    if not abs(n * step - stop) <= 1e-9 * max(abs(n * step), abs(stop)):
        return None
    return n


F64 = re.compile(r"[+-]?(inf|infinity|nan|(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?)", re.I)


def number(text: str):
    """`text` as Rust's str::parse::<f64> reads it; None if it does not."""
    return float(text) if F64.fullmatch(text) else None


def start_parses(ty: str, text: str) -> bool:
    """Does the master take `text` as a value of a variable of type `ty` (Start::parse)?"""
    if ty == "Real":
        return text in ("INF", "-INF") or number(text) is not None
    if ty == "Integer":
        return bool(re.fullmatch(r"[+-]?\d+", text)) and -2**31 <= int(text) < 2**31
    return text in ("true", "false")


# Runs longer than this many steps are legitimate long runs, not hangs: the numeric family
# does not generate them, but for the absurd ones beyond LONG_MAX that a tool must refuse.
SHORT_MAX, LONG_MAX = 300_000, 1e12


def fam_numeric(ctx: Ctx) -> Case:
    w = world()
    args = ["--dist", str(ctx.dist)]
    scenario = ctx.choice([None, None, "paper", "practical", "smoke"])
    if scenario:
        args += ["--scenario", scenario]
    default_stop = w.scenarios[scenario]["stop_time"] if scenario else 300.0
    default_step = w.scenarios[scenario]["step"] if scenario else 0.01
    metrics = ctx.chance(0.5)
    rows_kept = False
    plain = ctx.chance(0.5)
    for _ in range(50):
        if plain:
            stop_t = ctx.choice(["0.1", "1", "10", "30", "300", "0.5", "2.5", "1e3", None])
            step_t = ctx.choice([None, None, "0.01", "0.1", "0.001", "1", "0.05", "0.3", "0.02"])
        else:
            stop_t = ctx.choice(NUMBERS) if ctx.chance(0.8) else None
            step_t = ctx.choice(NUMBERS + ["0.01", "0.001", "0.1", "1", "7"]) if ctx.chance(0.5) else None
        stop = number(stop_t) if stop_t is not None else default_stop
        step = number(step_t) if step_t is not None else default_step
        n = steps(stop, step) if stop is not None and step is not None else None
        if n is None or n <= SHORT_MAX or n >= LONG_MAX:
            break
        if not metrics and n >= 1e8 and ctx.chance(0.3):
            rows_kept = True
            break
    else:
        stop_t, step_t, stop, step, n = "1", None, 1.0, default_step, steps(1.0, default_step)
    if stop is None or step is None:
        expect, note = "refuse", "numeric options: --stop or --step not a number"
    elif n is None:
        expect, note = "refuse", "numeric options: --stop off the grid of --step (or --step not positive)"
    elif n >= LONG_MAX:
        expect, note = "refuse", "numeric options: a grid of 1e12 steps or more"
    elif rows_kept:
        expect, note = "refuse", "numeric options: a grid of 1e8-1e12 steps with every row kept (more memory than there is)"
    else:
        expect, note = "any", "numeric options: a short grid"
    if stop_t is not None:
        args += ["--stop", stop_t] if ctx.chance(0.8) else [f"--stop={stop_t}"]
    if step_t is not None:
        args += ["--step", step_t] if ctx.chance(0.8) else [f"--step={step_t}"]
    if metrics:
        args.append("--metrics")
        extra = []
        if ctx.chance(0.5):
            args += ["--diverge-at", ctx.choice(NUMBERS)]
            extra.append("--diverge-at")
        if ctx.chance(0.5):
            a, b = ctx.choice(NUMBERS), ctx.choice(NUMBERS)
            args += ["--rms-window", ctx.choice([f"{a},{b}", a, f"{a},{b},{a}", f",{b}", f"{a},"])]
            extra.append("--rms-window")
        if ctx.chance(0.5):
            args += ["--tau-r-limit", ctx.choice(NUMBERS)]
            extra.append("--tau-r-limit")
        if ctx.chance(0.5):
            args += ["--envelope-bin", ctx.choice(NUMBERS)]
            extra.append("--envelope-bin")
        if ctx.chance(0.3):
            col = ctx.choice(["r", "x", "tau_u", "nosuch", "", "time", "x_t"])
            args += ["--max-abs-after", ctx.choice([f"{col},{ctx.choice(NUMBERS)}", col, f",{ctx.choice(NUMBERS)}"])]
            extra.append("--max-abs-after")
        if ctx.chance(0.3):
            args += ["--rms-distance", ctx.choice(["x_t,y_t", "x,y", "x_r,y_r", "nosuch,y", ",", "x,", ",y", "x,y,z", "time,time"])]
            extra.append("--rms-distance")
        if extra and expect == "any":
            note = "numeric options: a short grid, " + ", ".join(extra)
    if ctx.chance(0.7):
        args.append("--quiet")
    if ctx.chance(0.2):
        args.append("--profile")
    return Case(ctx.index, "numeric", "cosim", args, {}, expect=expect, note=note)


def fam_set(ctx: Ctx) -> Case:
    w = world()
    if ctx.chance(0.2):
        return fam_hull_options(ctx)
    args = ["--dist", str(ctx.dist), "--stop", ctx.choice(["0.1", "1"]), "--quiet"]
    scenario = ctx.choice([None, None] + list(w.scenarios)[:6] + (WEIRD if ctx.chance(0.2) else []))
    loop_name = ctx.choice([None] * 6 + list(w.loops) + ["nope", "", "paper "])
    refuse = []
    if scenario is not None:
        args += ["--scenario", scenario]
        if scenario not in w.scenarios:
            refuse.append("an unknown --scenario")
    if loop_name is not None:
        args += ["--loop", loop_name]
        if loop_name not in w.loops:
            refuse.append("an unknown --loop")
    lp = loop_name if loop_name in w.loops else (w.scenarios[scenario]["loop"] if scenario in w.scenarios else "paper")
    units = w.loops[lp]["units"]
    clean = ctx.chance(0.6)
    for _ in range(ctx.rng.randint(1, 4)):
        if clean:
            # A known unit, one of its model's variables, a value of its type (extremes among them).
            role = ctx.choice(["target", "plant", "controller"])
            vars_ = w.variables[units[role]]
            name = ctx.choice(sorted(vars_))
            ty = vars_[name][0]
            value = ctx.choice({"Real": ["0", "1", "-1", "0.5", "200", "1e-300", "5e-324", "1e308", "-1e308", "INF", "-INF", "NaN", "-0", "1e-9"],
                                "Integer": ["0", "1", "-1", "2", "2147483647", "-2147483648", "+1", "100"],
                                "Boolean": ["true", "false"]}[ty])
            form = "ok"
        else:
            role = ctx.choice(["target", "plant", "controller"] * 6 + ["", "rudder", "Plant", " plant"])
            model = units.get(role) or ctx.choice(MODELS)
            vars_ = w.variables[model]
            name = ctx.choice(sorted(vars_)) if ctx.chance(0.8) else ctx.choice(WEIRD + ["m", "M", "x0 ", "time"])
            ty = vars_.get(name, ("Real", ""))[0]
            value = ctx.choice({"Real": NUMBERS, "Integer": ["0", "1", "-1", "2147483647", "2147483648", "-2147483649", "1.5", "1e3", "", "0x1",
                                                            "99999999999999999999", "+1"],
                                "Boolean": ["true", "false", "1", "0", "TRUE", "yes", "", "true "]}[ty] + WEIRD[:6])
            form = ctx.choice(["ok", "ok", "ok", "no-eq", "no-dot", "many-eq"])
        text = {"ok": f"{role}.{name}={value}", "no-eq": f"{role}.{name}", "no-dot": f"{role}{name}={value}",
                "many-eq": f"{role}.{name}={value}={value}"}[form]
        args += ["--set", text] if ctx.chance(0.85) else [f"--set={text}"]
        # What the master makes of it: UNIT.NAME=VALUE split at the first = and the first dot.
        target, eq, v = text.partition("=")
        unit, dot, nm = target.partition(".")
        if not eq or not dot:
            refuse.append("--set without = or .")
        elif unit not in ("target", "plant", "controller"):
            refuse.append("--set of an unknown unit")
        elif nm not in w.variables[units[unit]]:
            refuse.append("--set of an unknown variable")
        elif not start_parses(w.variables[units[unit]][nm][0], v):
            refuse.append("--set of a value not of the variable's type")
    note = "--set/--scenario/--loop: " + (refuse[0] if refuse else "known names")
    return Case(ctx.index, "set", "cosim", args, {}, expect="refuse" if refuse else "any", note=note)


def fam_hull_options(ctx: Ctx) -> Case:
    """fmu-build hull's own options: --loop, --scenario, missing and unknown ones."""
    w = world()
    base = pick_base(ctx)
    rel = "in/plant.fmu"
    connect = [a for t, o in base.connect for a in ("--connect", f"{t}={o}")]
    plant = ["--plant", str(ctx.ws / rel)]
    dist = ["--dist", str(ctx.dist)]
    out = ["--out", str(ctx.ws / "out")]
    op = ctx.choice(["loop", "scenario", "both", "unknown-option", "no-value", "no-out", "no-plant", "missing-dist"])
    expect = "refuse"
    if op == "loop":
        name = ctx.choice(list(w.loops) + WEIRD)
        args = plant + connect + ["--loop", name] + dist + out
        expect = "any" if name in w.loops else "refuse"
    elif op == "scenario":
        name = ctx.choice(list(w.scenarios) + WEIRD)
        args = plant + connect + ["--scenario", name] + dist + out
        expect = "any" if name in w.scenarios else "refuse"
    elif op == "both":
        args = plant + connect + ["--loop", "paper", "--scenario", "paper"] + dist + out
    elif op == "unknown-option":
        args = plant + connect + [ctx.choice(["--frobnicate", "-x", "--out=x", "--plant=x", "", "--"])] + dist + out
    elif op == "no-value":
        args = plant + connect + dist + out + [ctx.choice(["--loop", "--scenario", "--connect", "--out", "--dist", "--plant"])]
    elif op == "no-out":
        args = plant + connect + dist
    elif op == "no-plant":
        args = connect + dist + out
    else:
        args = plant + connect + ["--dist", str(ctx.ws / "in" / "nodist")] + out
    return Case(ctx.index, "set", "fmu-build", ["hull"] + args, {rel: base.archive_bytes()}, expect=expect, note=f"fmu-build hull: {op}",
                plant=rel, **described(base.md))


def json_garbage(rng: random.Random, depth: int = 0):
    k = rng.randrange(8 if depth < 4 else 4)
    if k == 0:
        return rng.choice([0, -1, 1e308, -1e308, 2**64, 10**30, 0.1, 5e-324])
    if k == 1:
        return rng.choice(["", "--stop", "x", "\u0000", "é", "a" * 1000])
    if k == 2:
        return rng.choice([None, True, False])
    if k == 3:
        return rng.choice(["--quiet", "--metrics", "[]"])
    if k in (4, 5):
        return [json_garbage(rng, depth + 1) for _ in range(rng.randrange(4))]
    return {rng.choice(["a", "--set", ""]): json_garbage(rng, depth + 1) for _ in range(rng.randrange(3))}


def batch_line(ctx: Ctx) -> tuple:
    """One line of a batch: (bytes, must it fail)."""
    rng = ctx.rng
    k = ctx.choice(["valid", "valid", "random-args", "random-args", "json", "deep", "long", "huge-numbers", "nan", "unknown", "batch",
                    "invalid-utf8", "empty", "crlf", "csv", "dist"])
    w = world()
    if k == "valid":
        v = ctx.choice([[], ["--set", "plant.m=201.5"], ["--scenario", "practical"], ["--stop", "0.5"], ["--set", "controller.rbf_on=false"]])
        return json.dumps(v).encode(), None
    if k == "random-args":
        opts = ["--stop", "--step", "--set", "--scenario", "--loop", "--diverge-at", "--rms-window", "--tau-r-limit", "--envelope-bin",
                "--rms-distance", "--max-abs-after", "--quiet", "--profile", "--metrics", "--connect", "--plant"]
        out = []
        for _ in range(rng.randrange(1, 6)):
            o = ctx.choice(opts)
            out.append(o)
            if o in ("--quiet", "--profile", "--metrics"):
                continue
            if o == "--set":
                model = ctx.choice(MODELS)
                out.append(f"{ctx.choice(['plant', 'target', 'controller'])}.{ctx.choice(sorted(w.variables[model]))}={ctx.choice(NUMBERS)}")
            elif o in ("--scenario", "--loop"):
                out.append(ctx.choice(list(w.scenarios) + list(w.loops) + WEIRD[:5]))
            elif o == "--plant":
                out.append(str(ctx.ws / "in" / "missing.fmu"))
            elif o == "--stop":
                v = ctx.choice(NUMBERS)
                f = number(v)
                n = steps(f, 0.01) if f is not None else None
                out.append(v if n is None or n <= SHORT_MAX or n >= LONG_MAX else "1")
            elif o == "--step":
                out.append(ctx.choice(["0.01", "0.1", "1", "0", "-1", "nan", "1e308", "5e-324"]))
            else:
                out.append(ctx.choice(NUMBERS + ["1,2", "x,y", "r,30"]))
        # The last --stop wins: a run stays short whatever its --set made of the models' steps
        # (MotherSubmarine at h_max = 1e-6 takes 0.2 s per simulated second).
        return json.dumps(out + ["--stop", "1"]).encode(), None
    if k == "json":
        return json.dumps(json_garbage(rng)).encode(), None
    if k == "deep":
        d = ctx.choice([127, 128, 129, 1000, 100_000, 1_000_000])
        return (b"[" * d + b"]" * d), True
    if k == "long":
        n = ctx.choice([10_000, 1_000_000, 8_000_000])
        return json.dumps(["--set", "plant.m=" + "9" * n]).encode(), True
    if k == "huge-numbers":
        return json.dumps(["--stop", ctx.choice(["1e308", "1e300", "1e15", "1.8e308"]), "--step", ctx.choice(["1", "0.01", "1e-300", "1e308"])]).encode(), None
    if k == "nan":
        return ctx.choice([b'["--stop", NaN]', b'["--stop", Infinity]', b"[NaN]", b"[1e999]", b'["--step", -0]']), True
    if k == "unknown":
        return json.dumps([ctx.choice(["--frobnicate", "-x", "--", "--stop=", "--set=", "--csv"])]).encode(), True
    if k == "batch":
        return json.dumps(["--batch", ctx.choice(["-", "x", str(ctx.ws / "in" / "batch.txt")])]).encode(), True
    if k == "invalid-utf8":
        return b'["--set", "plant.m=\xff\xfe"]', True
    if k == "empty":
        return ctx.choice([b"", b" ", b"\t"]), True
    if k == "crlf":
        return b'["--stop", "0.5"]\r', None
    if k == "csv":
        return json.dumps(["--csv", str(ctx.ws / "out" / f"run{rng.randrange(5)}.csv")]).encode(), None
    return json.dumps(["--dist", str(ctx.ws / "in" / "nodist")]).encode(), True


def fam_batch(ctx: Ctx) -> Case:
    lines = [batch_line(ctx)[0] for _ in range(ctx.choice([1, 2, 5, 10, 30]))]
    text = b"\n".join(lines) + (b"\n" if ctx.chance(0.8) else b"")
    args = ["--dist", str(ctx.dist), "--stop", ctx.choice(["0.1", "1"])]
    if ctx.chance(0.7):
        args.append("--quiet")
    if ctx.chance(0.7):
        args.append("--metrics")
    if ctx.chance(0.2):
        args += ["--scenario", ctx.choice(["practical", "paper"])]
    stdin = None
    files = {}
    if ctx.chance(0.3):
        args += ["--batch", "-"]
        stdin = text
    else:
        files["in/batch.txt"] = text
        args += ["--batch", str(ctx.ws / "in" / "batch.txt")]
    if ctx.chance(0.1):
        args += ["--csv", str(ctx.ws / "out" / "common.csv")]
    return Case(ctx.index, "batch", "cosim", args, files, expect="any", note="--batch lines", stdin=stdin)


def fam_out_dir(ctx: Ctx) -> Case:
    """fmu-build hull's --out: the plant's own folder (named as it is, through "..", or with the
    plant given relative to the working directory), a file, a folder to create, a name too long."""
    base = pick_base(ctx)
    op = ctx.choice(["plant-folder", "plant-folder-dotdot", "plant-folder-relative", "existing-file", "nested", "long", "dot"])
    expect = "any"
    plant_rel = "in/plant.fmu"
    files = {}
    plant_arg = None
    if op.startswith("plant-folder"):
        plant_rel = "out/plant.fmu"
        out = ctx.ws / "out"
        note = "--out: the plant's own folder"
        if op == "plant-folder-dotdot":
            files["out/sub/keep"] = b""
            out = pathlib.Path(str(ctx.ws / "out" / "sub") + "/..")
            note = "--out: the plant's own folder, through .."
        elif op == "plant-folder-relative":
            plant_arg = "../out/plant.fmu"        # from the working directory, W/cwd
            note = "--out: the plant's own folder, the plant given relative to the working directory"
    elif op == "existing-file":
        files["out/file"] = b"a file, not a folder\n"
        out = ctx.ws / "out" / "file"
        expect = "refuse"
        note = "--out: an existing file"
    elif op == "nested":
        out = ctx.ws / "out" / "a" / "b" / "c"
        note = "--out: a folder to create"
    elif op == "long":
        out = ctx.ws / "out" / ("l" * 300)
        expect = "refuse"
        note = "--out: a name too long for the file system"
    else:
        out = pathlib.Path(str(ctx.ws / "out") + "/./x/..")
        note = "--out: a path with . and .."
    files[plant_rel] = base.archive_bytes()
    args = ["hull", "--plant", plant_arg or str(ctx.ws / plant_rel)] + [a for t, o in base.connect for a in ("--connect", f"{t}={o}")]
    args += ["--loop", "paper", "--dist", str(ctx.dist), "--out", str(out)]
    return Case(ctx.index, "out-dir", "fmu-build", args, files, expect=expect, note=note, plant=plant_rel, **described(base.md))


FAMILIES = {
    "valid": (fam_valid, 2),
    "zip-bytes": (fam_zip_bytes, 10),
    "zip-duplicate": (fam_zip_duplicate, 5),
    "zip-overlap": (fam_zip_overlap, 4),
    "zip-bomb": (fam_zip_bomb, 3),
    "zip-path": (fam_zip_path, 6),
    "zip-sizes": (fam_zip_sizes, 8),
    "md-attr": (fam_md_attr, 8),
    "md-elements": (fam_md_elements, 8),
    "md-xml": (fam_md_xml, 8),
    "md-huge": (fam_md_huge, 3),
    "md-names": (fam_md_names, 5),
    "file-name": (fam_file_name, 2),
    "connect": (fam_connect, 8),
    "set": (fam_set, 8),
    "numeric": (fam_numeric, 10),
    "batch": (fam_batch, 6),
    "out-dir": (fam_out_dir, 2),
}


def make_case(seed: int, index: int, ws: pathlib.Path, dist: pathlib.Path, families: list) -> Case:
    ctx = Ctx(seed, index, ws, dist)
    names = [f for f in FAMILIES if f in families]
    weights = [FAMILIES[f][1] for f in names]
    family = ctx.rng.choices(names, weights)[0]
    case = FAMILIES[family][0](ctx)
    case.seed = seed
    return case


# ---------------------------------------------------------------------------------------------
# Running one input and judging it


@dataclasses.dataclass
class Verdict:
    index: int
    family: str
    tool: str
    note: str
    outcome: str                      # "refused", "ran", "failed"
    failures: list                    # [(kind, detail)]
    code: int | None
    seconds: float
    written: int
    stderr_tail: str
    noted: list = dataclasses.field(default_factory=list)   # [(kind, detail)] not counted as failures


def tree_size(path: pathlib.Path) -> int:
    total = 0
    stack = [str(path)]
    while stack:
        top = stack.pop()
        try:
            with os.scandir(top) as it:
                for e in it:
                    try:
                        st = e.stat(follow_symlinks=False)
                    except OSError:
                        continue
                    total += st.st_size
                    if e.is_dir(follow_symlinks=False):
                        stack.append(e.path)
        except OSError:
            pass
    return total


def snapshot(path: pathlib.Path, skip=()) -> dict:
    """{relative path: (kind, size, mtime_ns)} of everything below `path` but `skip`."""
    out = {}
    stack = [path]
    while stack:
        top = stack.pop()
        try:
            entries = list(os.scandir(top))
        except OSError:
            continue
        for e in entries:
            p = pathlib.Path(e.path)
            if p in skip:
                continue
            try:
                st = e.stat(follow_symlinks=False)
            except OSError:
                continue
            kind = "d" if e.is_dir(follow_symlinks=False) else ("l" if e.is_symlink() else "f")
            out[str(p.relative_to(path))] = (kind, st.st_size if kind != "d" else 0, st.st_mtime_ns if kind != "d" else 0)
            if kind == "d":
                stack.append(p)
    return out


def digest(path: pathlib.Path):
    try:
        h = hashlib.sha1()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(2**20), b""):
                h.update(block)
        return h.hexdigest()
    except OSError as e:
        return f"unreadable: {e}"


def python_preload() -> str:
    lib = pathlib.Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("LDLIBRARY") or "")
    return str(lib) if lib.is_file() else ""


class Job:
    """One worker's private directory: its copy of dist/ and the workspace of the input it runs."""

    def __init__(self, root: pathlib.Path, dist: pathlib.Path, tools: dict, limits: dict):
        self.root = root
        self.tools = tools
        self.limits = limits
        self.dist = root / "dist"
        if not self.dist.is_dir():
            self.dist.mkdir(parents=True)
            for m in MODELS:
                shutil.copy2(dist / f"{m}.fmu", self.dist / f"{m}.fmu")
        self.dist_state = snapshot(self.dist)
        self.dist_digests = {m: digest(self.dist / f"{m}.fmu") for m in MODELS}
        self.ws = root.joinpath(*NEST) / "w"
        self.source_dist = dist

    def fresh(self):
        if self.ws.exists():
            shutil.rmtree(self.ws, ignore_errors=True)
        for d in ("in", "out", "tmp", "cwd", "sentinel"):
            (self.ws / d).mkdir(parents=True, exist_ok=True)
        (self.ws / "sentinel" / "keep.txt").write_text("the fuzzer's sentinel: nothing may change it\n")

    def restore_dist(self):
        shutil.rmtree(self.dist, ignore_errors=True)
        self.dist.mkdir(parents=True)
        for m in MODELS:
            shutil.copy2(self.source_dist / f"{m}.fmu", self.dist / f"{m}.fmu")
        self.dist_state = snapshot(self.dist)

    def run(self, case: Case, keep: pathlib.Path | None = None, keep_per_kind: int = 5, verbose: bool = False) -> Verdict:
        ws = self.ws
        for rel, data in case.files.items():
            p = ws / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)
        inputs = {rel: (digest(ws / rel), (ws / rel).stat().st_size) for rel in case.files}
        before_ws = snapshot(ws, skip={ws / "out", ws / "tmp"})
        before_root = self._outer()
        env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"), "HOME": str(ws / "cwd"), "TMPDIR": str(ws / "tmp"), "LANG": "C.UTF-8"}
        if case.python:
            env["LD_PRELOAD"] = python_preload()
        argv = [self.tools[case.tool]] + case.args
        timeout, budget = self.limits["timeout"], self.limits["budget"]
        out_path, err_path = self.root / "stdout", self.root / "stderr"
        failures, noted = [], []
        memory = self.limits["memory_mb"] * 2**20

        def limits():
            resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
            resource.setrlimit(resource.RLIMIT_FSIZE, (FSIZE, FSIZE))
            if memory:
                resource.setrlimit(resource.RLIMIT_AS, (memory, memory))

        t0 = time.monotonic()
        with open(out_path, "wb") as out_f, open(err_path, "wb") as err_f:
            stdin = subprocess.PIPE if case.stdin is not None else subprocess.DEVNULL
            proc = subprocess.Popen(argv, cwd=ws / "cwd", env=env, stdin=stdin, stdout=out_f, stderr=err_f, start_new_session=True,
                                    preexec_fn=limits)
            if case.stdin is not None:
                feed_stdin(proc, case.stdin)
            killed = None
            peak = 0
            interval = 0.005
            while True:
                try:
                    proc.wait(timeout=interval)
                    break
                except subprocess.TimeoutExpired:
                    pass
                interval = min(interval * 2, 0.05)
                written = tree_size(ws / "out") + tree_size(ws / "tmp")
                peak = max(peak, written)
                output = os.path.getsize(out_path) + os.path.getsize(err_path)
                if time.monotonic() - t0 > timeout:
                    killed = "hang"
                elif written > budget:
                    killed = "too-much-written"
                elif output > OUTPUT_CAP:
                    killed = "too-much-output"
                if killed:
                    kill_group(proc.pid)
                    proc.wait()
                    break
            kill_group(proc.pid)
        seconds = time.monotonic() - t0
        code = proc.returncode
        written = tree_size(ws / "out") + tree_size(ws / "tmp")
        peak = max(peak, written)
        stdout = read_capped(out_path)
        stderr = read_capped(err_path)
        if killed == "hang":
            failures.append(("hang", f"still running after {timeout:g} s"))
        elif killed == "too-much-written":
            failures.append(("too-much-written", f"{peak / 2**20:.0f} MiB in the output folder and TMPDIR (killed)"))
        elif killed == "too-much-output":
            failures.append(("too-much-output", "more than 100 MiB on standard output and error (killed)"))
        elif code is not None and code < 0:
            sig = signal.Signals(-code).name if -code in signal.Signals._value2member_map_ else str(-code)
            kind = "too-much-written" if sig == "SIGXFSZ" else f"crash-{sig}"
            detail = first_line(stderr, ("memory allocation", "overflowed its stack", "fatal runtime error")) or f"killed by {sig}"
            site = crash_site(argv, env, ws / "cwd") if case.python and sig in ("SIGSEGV", "SIGBUS", "SIGILL", "SIGFPE") else None
            if site is not None and "ThirdPartyHull.so" in site:
                # PythonFMU's own binary, on an archive the importer took: not the tool's crash.
                noted.append(("crash-in-hull", f"{sig} in the PythonFMU hull's binary: {site.splitlines()[0][:200]}"))
            else:
                failures.append((kind, detail))
        if code == 101 or "panicked at" in stderr:
            failures.append(("panic", first_line(stderr, ("panicked at",)) or "exit code 101"))
        if not killed and peak > budget:
            failures.append(("too-much-written", f"{peak / 2**20:.0f} MiB in the output folder and TMPDIR"))
        # The inputs are as they were; nothing changes outside the output folder and TMPDIR.
        for rel, (h, size) in inputs.items():
            if not (ws / rel).is_file() or digest(ws / rel) != h:
                failures.append(("input-changed", f"{rel} ({size} bytes before) was changed or removed"))
        after_ws = snapshot(ws, skip={ws / "out", ws / "tmp"})
        outside = sorted(set(after_ws.items()) ^ set(before_ws.items()))
        changed = sorted({p for p, _ in outside} - set(case.files))
        if changed:
            failures.append(("write-outside", "changed: " + ", ".join(changed[:5])))
        after_root = self._outer()
        if after_root != before_root:
            diff = sorted(set(after_root) ^ set(before_root))
            failures.append(("write-outside", "changed: " + ", ".join(diff[:5])))
        if snapshot(self.dist) != self.dist_state:
            failures.append(("write-outside", "the dist folder changed"))
            self.restore_dist()
        # Leftovers in TMPDIR after a process that ended by itself.
        if not killed and code is not None and code >= 0:
            left = sorted(os.listdir(ws / "tmp"))
            ext = [n for n in left if n.startswith("uuv-fmi-")]
            if ext:
                failures.append(("leftover-extraction", ", ".join(ext[:3])))
            elif left:
                failures.append(("leftover-tmp", ", ".join(left[:3])))
        refused = not killed and code is not None and code > 0
        if refused and code != 101:
            problem = unclear(stderr, PLANT_TOOLS[case.tool])
            if problem:
                failures.append(("unclear-error", problem))
        if not killed and code == 0:
            if case.expect == "refuse":
                failures.append(("accepted-invalid", case.note))
            problem = check_output(case, ws, stdout)
            if problem:
                failures.append(problem)
        if refused and case.expect == "accept":
            failures.append(("refused-valid", last_line(stderr)[:300]))
        outcome = "failed" if failures else ("noted" if noted else ("refused" if refused else "ran"))
        tail = stderr[-3000:]
        v = Verdict(case.index, case.family, case.tool, case.note, outcome, failures, code, seconds, peak, tail, noted)
        if verbose:
            print(f"$ {' '.join(shlex.quote(a) for a in argv)}")
            print(f"exit {code} after {seconds:.2f} s, {peak} bytes written\n--- stdout ---\n{stdout[-3000:]}\n--- stderr ---\n{stderr[-6000:]}")
        if (failures or noted) and keep is not None:
            key = re.sub(r"[^A-Za-z0-9]+", "_", f"{(failures or noted)[0][0]} {case.family} {case.tool} {case.note}")[:150]
            if claim_slot(keep, key, keep_per_kind, case.index):
                save_finding(keep, case, v, argv, env, ws, stdout, stderr, {str(self.dist): str(self.source_dist)})
        return v

    def _outer(self) -> dict:
        """What lies around the workspace: the job's directory and its nest, but dist/ and the
        workspace itself."""
        skip = {self.ws, self.dist, self.root / "stdout", self.root / "stderr"}
        return {k: v[0] for k, v in snapshot(self.root, skip=skip).items()}


def crash_site(argv, env, cwd) -> str | None:
    """The frames of a crash, the run again under gdb, down to the first of the tool's own
    (uuv_fmi::, cosim::, fmu_build::); None without gdb or when the crash does not come again."""
    gdb = shutil.which("gdb")
    if not gdb:
        return None
    cmd = [gdb, "-batch", "-nx", "-ex", "run", "-ex", "bt", "--args", "env", *[f"{k}={v}" for k, v in env.items()], *argv]
    try:
        out = subprocess.run(cmd, cwd=cwd, env={"PATH": env["PATH"]}, stdin=subprocess.DEVNULL, capture_output=True, text=True,
                             errors="replace", timeout=60, start_new_session=True).stdout
    except subprocess.TimeoutExpired:
        return None
    if "received signal" not in out:
        return None
    frames = []
    for line in out[out.index("received signal"):].splitlines():
        if line.startswith("#"):
            if any(own in line for own in ("uuv_fmi::", "cosim::", "fmu_build::")):
                break
            frames.append(line)
    return "\n".join(frames) or None


def feed_stdin(proc, data: bytes):
    import threading

    def write():
        try:
            proc.stdin.write(data)
        except (BrokenPipeError, OSError):
            pass
        finally:
            try:
                proc.stdin.close()
            except OSError:
                pass

    threading.Thread(target=write, daemon=True).start()


def kill_group(pid: int):
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def read_capped(path: pathlib.Path, cap: int = 4 * 2**20) -> str:
    size = path.stat().st_size
    with open(path, "rb") as f:
        if size <= cap:
            data = f.read()
        else:
            head = f.read(cap // 2)
            f.seek(size - cap // 2)
            data = head + b"\n[...]\n" + f.read()
    return data.decode("utf-8", "replace")


def first_line(text: str, needles) -> str:
    for line in text.splitlines():
        if any(n in line for n in needles):
            return line.strip()[:300]
    return ""


def last_line(text: str) -> str:
    lines = [l for l in text.split("\n") if l.strip()]
    return lines[-1] if lines else ""


def unclear(stderr: str, prefix: str) -> str:
    """Why a refusal's standard error is not a clear one-line message, or ""."""
    if not stderr.strip():
        return "no message on standard error"
    if "RUST_BACKTRACE" in stderr or "stack backtrace:" in stderr:
        return "a Rust backtrace"
    # Lines as a terminal shows them: str.splitlines would also break at \x1c-\x1e, \x85, ...
    lines = [l for l in stderr.replace("\r", "").split("\n") if l.strip()]
    last = lines[-1]
    if last.startswith("usage: ") and len(lines) > 1:
        last = lines[-2]
    if not last.startswith(prefix):
        return f"the last line is not the tool's message: {last[:200]!r}"
    return ""


def check_output(case: Case, ws: pathlib.Path, stdout: str):
    """What an accepted run must have written; None if it did."""
    if case.tool == "cosim":
        if not stdout.strip():
            return ("bad-output", "exit 0 and nothing on standard output")
        return None
    outs = [pathlib.Path(line) for line in stdout.splitlines() if line.strip()]
    xmls = [p for p in outs if p.suffix == ".xml"]
    ssps = [p for p in outs if p.suffix == ".ssp"]
    if not xmls or not ssps:
        return ("bad-output", f"fmu-build hull listed no system files: {stdout[:200]!r}")
    for p in xmls:
        try:
            ET.parse(p)
        except (ET.ParseError, OSError) as e:
            return ("bad-output-xml", f"{p.name}: {e}")
    structure = next((p for p in xmls if p.name == "OspSystemStructure.xml"), None)
    try:
        with zipfile.ZipFile(ssps[0]) as z:
            bad = z.testzip()
            if bad:
                return ("bad-output", f"{ssps[0].name}: entry {bad} is corrupt")
            for name in z.namelist():
                if name.endswith((".ssd", ".ssv")):
                    ET.fromstring(z.read(name))
            ssd = ET.fromstring(z.read("SystemStructure.ssd"))
    except (zipfile.BadZipFile, ET.ParseError, KeyError, OSError) as e:
        return ("bad-output-xml", f"{ssps[0].name}: {e}")
    if structure is not None and case.model_name is not None:
        ns = {"osp": "http://opensimulationplatform.com/MSMI/OSPSystemStructure"}
        sims = {s.get("name"): s.get("source") for s in ET.parse(structure).getroot().findall("osp:Simulators/osp:Simulator", ns)}
        if case.model_name not in sims:
            return ("bad-output-names", f"OspSystemStructure.xml has no simulator {case.model_name!r} (has {sorted(sims)!r})")
        plant_name = pathlib.Path(case.plant).name if case.plant else None
        if plant_name and sims[case.model_name] != plant_name:
            return ("bad-output-names", f"the plant's source reads back as {sims[case.model_name]!r}, not {plant_name!r}")
        sd = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
        comps = {c.get("name") for c in ssd.iter(f"{sd}Component")}
        if case.model_name not in comps:
            return ("bad-output-names", f"SystemStructure.ssd has no component {case.model_name!r}")
        if case.plant_vars is not None:
            known = set(case.plant_vars)
            for var in ET.parse(structure).getroot().iter("{http://opensimulationplatform.com/MSMI/OSPSystemStructure}Variable"):
                if var.get("simulator") == case.model_name and var.get("name") not in known:
                    return ("bad-output-names", f"OspSystemStructure.xml connects {var.get('name')!r}, which the plant does not have")
    return None


def shell_word(arg: str, ws: str) -> str:
    """`arg` for sh, the workspace's path in it as "$W"."""
    return '"$W"'.join(shlex.quote(part) if part else "" for part in arg.split(ws)) or "''"


def save_finding(keep: pathlib.Path, case: Case, v: Verdict, argv, env, ws, stdout, stderr, paths: dict):
    """The input's files, its command (a script that runs it again on them, in a workspace of its
    own), the verdict and what the tool printed: keep/<kind>/<index>-<family>/."""
    kind = v.failures[0][0] if v.failures else "noted-" + v.noted[0][0]
    d = keep / kind / f"{case.index:06d}-{case.family}"
    d.mkdir(parents=True, exist_ok=True)
    for rel, data in case.files.items():
        p = d / "files" / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    if case.stdin is not None:
        (d / "stdin").write_bytes(case.stdin)
    words = []
    for a in argv:
        for old, new in paths.items():
            a = a.replace(old, new)
        words.append(shell_word(a, str(ws)))
    preload = f"LD_PRELOAD={shlex.quote(env['LD_PRELOAD'])} " if "LD_PRELOAD" in env else ""
    script = [
        "#!/bin/sh",
        f"# {case.family} ({case.tool}): {case.note}; expected: {case.expect}",
        *[f"# {k}: {detail}".replace("\n", " ") for k, detail in v.failures + v.noted],
        f"# Entries with absolute names named the workspace {ws}; --replay {case.seed}:{case.index} rebuilds the input exactly.",
        'HERE=$(cd "$(dirname "$0")" && pwd)',
        'W=$(mktemp -d)',
        'mkdir -p "$W/in" "$W/out" "$W/tmp" "$W/cwd" "$W/sentinel"',
        '[ -d "$HERE/files" ] && cp -r "$HERE/files/." "$W/"',
        f'cd "$W/cwd" && env -i PATH="$PATH" HOME="$W/cwd" TMPDIR="$W/tmp" {preload}' + " ".join(words)
        + (' < "$HERE/stdin"' if case.stdin is not None else ""),
        'echo "exit $? (workspace $W)" >&2',
    ]
    (d / "command.sh").write_text("\n".join(script) + "\n")
    (d / "command.sh").chmod(0o755)
    (d / "report.json").write_text(json.dumps({"index": case.index, "family": case.family, "tool": case.tool, "note": case.note, "expect": case.expect,
                                                "failures": v.failures, "noted": v.noted, "exit": v.code, "seconds": round(v.seconds, 3), "written": v.written,
                                                "argv": argv, "workspace": str(ws)}, indent=1, ensure_ascii=False))
    (d / "stderr.txt").write_text(stderr[-20000:])
    (d / "stdout.txt").write_text(stdout[-20000:])


# ---------------------------------------------------------------------------------------------
# Workers


_JOB: Job | None = None
_CONF: dict = {}


def init_worker(conf: dict, slot_queue):
    global _WORLD, _JOB, _CONF
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _CONF = conf
    _WORLD = make_world(pathlib.Path(conf["dist"]), pathlib.Path(conf["hull"]) if conf["hull"] else None)
    slot = slot_queue.get()
    _JOB = Job(pathlib.Path(conf["work"]) / f"job-{slot}", pathlib.Path(conf["dist"]), conf["tools"], conf["limits"])


def run_index(index: int) -> Verdict:
    _JOB.fresh()
    case = make_case(_CONF["seed"], index, _JOB.ws, _JOB.dist, _CONF["families"])
    keep = pathlib.Path(_CONF["findings"]) if _CONF["findings"] else None
    try:
        return _JOB.run(case, keep=keep, keep_per_kind=_CONF["keep_per_kind"])
    except Exception as e:  # the fuzzer's own error: one failed input, not the end of the run
        import traceback
        detail = f"{type(e).__name__}: {e}"
        return Verdict(index, case.family, case.tool, case.note, "failed", [("fuzzer-error", detail)], None, 0.0, 0, traceback.format_exc()[-3000:])
    finally:
        shutil.rmtree(_JOB.ws, ignore_errors=True)


def claim_slot(keep: pathlib.Path, key: str, limit: int, index: int) -> bool:
    """One of the `limit` places for the reproducers of `key`, shared by the workers (a file
    per reproducer, created exclusively)."""
    d = keep / ".kept"
    d.mkdir(parents=True, exist_ok=True)
    for k in range(limit):
        try:
            fd = os.open(d / f"{key}.{k}", os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            continue
        os.write(fd, str(index).encode())
        os.close(fd)
        return True
    return False


# ---------------------------------------------------------------------------------------------
# The command line


def find_tool(given, default: pathlib.Path, build: str) -> str:
    path = pathlib.Path(given) if given else default
    if not path.is_file():
        sys.exit(f"file_fuzz: {path} is missing: {build}")
    return str(path.resolve())


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="Hostile files, names and options through the Rust master and fmu-build hull.")
    p.add_argument("--inputs", "--sequences", type=int, default=500, dest="inputs", help="how many inputs (default 500)")
    p.add_argument("--seed", type=int, default=None, help="the seed (default: a random one, printed)")
    p.add_argument("--dist", default=os.environ.get("UUV_DIST", str(REPO / "dist")), help="the packaged FMUs (default dist/)")
    p.add_argument("--master", default=None, help="the Rust master (default target/release/examples/cosim)")
    p.add_argument("--fmu-build", default=None, help="fmu-build (default target/release/fmu-build)")
    p.add_argument("--jobs", type=int, default=2, help="inputs run at once (default 2)")
    p.add_argument("--timeout", type=float, default=TIMEOUT, help="wall-clock seconds per input (default 10)")
    p.add_argument("--budget-mb", type=float, default=BUDGET / 2**20, help="MiB an input may write (default 100)")
    p.add_argument("--memory-mb", type=int, default=MEMORY_MB, help="the tool's address-space limit in MiB, 0 for none (default 4096)")
    p.add_argument("--families", default=",".join(FAMILIES), help="a comma-separated subset of: " + ", ".join(FAMILIES))
    p.add_argument("--tools", default="cosim,fmu-build", help="run only the inputs of these tools (default both)")
    p.add_argument("--work", default=None, help="the workspaces (default target/file-fuzz/work)")
    p.add_argument("--findings", default=None, help="where failures are kept (default target/file-fuzz/findings-SEED)")
    p.add_argument("--keep-per-kind", type=int, default=5, help="reproducers kept per family and cause (default 5)")
    p.add_argument("--json", default=None, help="write every verdict and the counts here")
    p.add_argument("--replay", default=None, metavar="SEED:INDEX", help="run one input again and print everything")
    p.add_argument("--no-hull", action="store_true", help="do not build the PythonFMU hull (uses UuvPlant alone)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)

    dist = pathlib.Path(a.dist).resolve()
    if not dist.is_dir():
        print(f"file_fuzz: {dist} is not a directory: run `cargo run --release -p fmu-build` first (or give --dist)", file=sys.stderr)
        return 2
    missing = [m for m in MODELS if not (dist / f"{m}.fmu").is_file()]
    if missing:
        print(f"file_fuzz: {dist} lacks {', '.join(m + '.fmu' for m in missing)}: run `cargo run --release -p fmu-build` first", file=sys.stderr)
        return 2
    tools = {"cosim": find_tool(a.master, REPO / "target" / "release" / "examples" / "cosim", "cargo build --release --example cosim"),
             "fmu-build": find_tool(a.fmu_build, REPO / "target" / "release" / "fmu-build", "cargo build --release -p fmu-build")}
    families = [f.strip() for f in a.families.split(",") if f.strip()]
    unknown = [f for f in families if f not in FAMILIES]
    if unknown or not families:
        print(f"file_fuzz: unknown families {unknown}; the families are {', '.join(FAMILIES)}", file=sys.stderr)
        return 2
    work = pathlib.Path(a.work or REPO / "target" / "file-fuzz" / "work").resolve()
    work.mkdir(parents=True, exist_ok=True)
    hull = None if a.no_hull else str(build_hull(work.parent))
    seed = a.seed if a.seed is not None else random.SystemRandom().randrange(2**31)
    limits = {"timeout": a.timeout, "budget": a.budget_mb * 2**20, "memory_mb": a.memory_mb}
    conf = {"dist": str(dist), "hull": hull, "work": str(work), "tools": tools, "limits": limits, "seed": seed, "families": families,
            "findings": None, "keep_per_kind": a.keep_per_kind}

    if a.replay:
        s, i = a.replay.split(":")
        conf["seed"] = int(s)
        global _WORLD, _JOB, _CONF
        _CONF = conf
        _WORLD = make_world(dist, pathlib.Path(hull) if hull else None)
        _JOB = Job(work / "replay", dist, tools, limits)
        _JOB.fresh()
        case = make_case(int(s), int(i), _JOB.ws, _JOB.dist, families)
        print(f"input {i} of seed {s}: {case.family} ({case.tool}): {case.note}; expected: {case.expect}")
        v = _JOB.run(case, verbose=True)
        print(f"verdict: {v.outcome}" + "".join(f"\n  {k}: {d}" for k, d in v.failures + v.noted))
        return 1 if v.failures else 0

    findings = pathlib.Path(a.findings or REPO / "target" / "file-fuzz" / f"findings-{seed}").resolve()
    if findings.exists():
        shutil.rmtree(findings)
    findings.mkdir(parents=True)
    conf["findings"] = str(findings)
    tool_set = {t.strip() for t in a.tools.split(",")}
    for stale in work.glob("job-*"):
        shutil.rmtree(stale, ignore_errors=True)

    import multiprocessing as mp
    from tqdm import tqdm

    ctx = mp.get_context("fork")
    slots = ctx.Queue()
    for k in range(a.jobs):
        slots.put(k)
    # The inputs of a tool left out are drawn (an index is the same input whatever --tools
    # says) and passed over, until N of the tools asked for.
    indices = list(range(a.inputs))
    if tool_set != {"cosim", "fmu-build"}:
        globals()["_WORLD"] = make_world(dist, pathlib.Path(hull) if hull else None)
        indices, i = [], 0
        while len(indices) < a.inputs and i < 100 * a.inputs:
            if make_case(seed, i, work / "draw", dist, families).tool in tool_set:
                indices.append(i)
            i += 1
    verdicts = []
    t0 = time.monotonic()
    with ctx.Pool(a.jobs, initializer=init_worker, initargs=(conf, slots)) as pool:
        bar = tqdm(total=len(indices), unit="input", file=sys.stderr, disable=a.quiet, smoothing=0.05)
        try:
            for v in pool.imap_unordered(run_index, indices, chunksize=1):
                verdicts.append(v)
                bar.update(1)
                if v.failures:
                    bar.set_postfix_str(f"{sum(1 for x in verdicts if x.failures)} failures", refresh=False)
        finally:
            bar.close()
    wall = time.monotonic() - t0
    verdicts.sort(key=lambda v: v.index)
    kinds: dict = {}
    for v in verdicts:
        for k in sorted({k for k, _ in v.failures}):
            kinds[k] = kinds.get(k, 0) + 1
    failed = [v for v in verdicts if v.failures]
    noted = [v for v in verdicts if v.noted]
    refused = sum(1 for v in verdicts if v.outcome == "refused")
    ran = sum(1 for v in verdicts if v.outcome == "ran")
    if a.json:
        causes: dict = {}
        for v in verdicts:
            for k, d in v.failures + v.noted:
                causes.setdefault(f"{k} | {v.family} | {v.tool} | {v.note}", []).append(v.index)
        pathlib.Path(a.json).write_text(json.dumps({
            "seed": seed, "inputs": len(verdicts), "refused": refused, "ran": ran, "failures": len(failed), "kinds": kinds, "noted": len(noted),
            "wall_s": round(wall, 1),
            "causes": {k: {"count": len(ix), "first": ix[:10]} for k, ix in sorted(causes.items(), key=lambda kv: -len(kv[1]))},
            "verdicts": [dataclasses.asdict(v) | {"stderr_tail": v.stderr_tail[-500:]} for v in verdicts]}, indent=1, ensure_ascii=False))
    if failed:
        print(f"file_fuzz: failures kept in {findings} (replay one with --replay {seed}:INDEX)", file=sys.stderr)
        for v in failed[:10]:
            print(f"  #{v.index} {v.family} ({v.tool}): {v.note}: " + "; ".join(f"{k}: {d}" for k, d in v.failures)[:300], file=sys.stderr)
    summary = ", ".join(f"{k} {n}" for k, n in sorted(kinds.items(), key=lambda kv: (-kv[1], kv[0])))
    print(f"{len(verdicts)} inputs, {refused} refused cleanly, {ran} ran, {len(failed)} failures ({summary or 'none'}); "
          + (f"{len(noted)} crashes inside the PythonFMU hull's own binary (not counted); " if noted else "")
          + f"seed {seed}, {wall:.0f} s, {len(verdicts) / max(wall, 1e-9):.1f} inputs/s")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
