"""The shape of the source tree (docs/fmi-layer.md, "The parts"): what may depend on what, no
import circle between the files of the library, no file over 600 lines, and a generic FMI layer
that names no model. Read from the sources, so a change that breaks a rule fails here."""

from __future__ import annotations

import pathlib
import re

import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent
SRC = REPO / "src"
MAX_LINES = 600

# The modules of the library that each part may use (besides itself). A part not listed may
# use anything.
ALLOWED = {
    "fmu": set(),
    "fmi2": {"fmu"},
    "fmi3": {"fmu"},
    "importer": {"fmu", "fmi2", "zip"},
    "zip": set(),
    "system": {"grid"},
    "grid": set(),
    "message": set(),
    "wiring": {"fmu", "models", "system"},
    "numerics": set(),
    "gnc": set(),
    "hull": set(),
    "controller": {"gnc", "hull", "numerics"},
    "models": {"fmu", "controller", "gnc", "hull", "numerics"},
}
# The generic layers: no model, no vehicle.
GENERIC = ("fmu", "fmi2", "fmi3", "importer")
MODEL_WORDS = re.compile(r"MotherSubmarine|UuvPlant|UuvController|UuvFollowController|mother_submarine|uuv_plant|"
                         r"uuv_controller|uuv_follow_controller|vehicle|submarine|hull", re.I)


def code(text: str) -> str:
    """The text without comments (line comments, doc comments, block comments) and strings."""
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r'r#"(?:.|\n)*?"#', '""', text)
    text = re.sub(r'"(?:\\.|[^"\\])*"', '""', text)
    return re.sub(r"//[^\n]*", "", text)


def sources() -> list[pathlib.Path]:
    files = sorted(SRC.rglob("*.rs"))
    assert files, f"no Rust sources under {SRC}"
    return files


def module_of(path: pathlib.Path) -> tuple[str, ...]:
    """src/fmu/instance.rs -> ("fmu", "instance"); src/fmu/mod.rs -> ("fmu",); src/lib.rs -> ()."""
    parts = path.relative_to(SRC).with_suffix("").parts
    if parts[-1] in ("mod", "lib"):
        parts = parts[:-1]
    return tuple(parts)


MODULES = {module_of(p): p for p in sources()}


def reexports(module: tuple[str, ...]) -> dict[str, tuple[str, ...]]:
    """The items a mod.rs re-exports (`pub use sub::{A, B}`), by name, and the module they come from."""
    path = MODULES.get(module)
    if path is None:
        return {}
    out = {}
    for m in re.finditer(r"pub use (\w+)::\{?([\w\s,:]+)\}?;", code(path.read_text(encoding="utf-8"))):
        for name in re.split(r"[\s,]+", m.group(2)):
            if name:
                out[name.split("::")[-1]] = module + (m.group(1),)
    return out


def resolve(current: tuple[str, ...], path: list[str]) -> tuple[str, ...] | None:
    """The file-level module a path (`crate::fmu::Core`, `super::clock::Clock`) names."""
    if path[0] == "crate":
        base, rest = (), path[1:]
    elif path[0] == "super":
        base, rest = current[:-1], path[1:]
        while rest and rest[0] == "super":
            base, rest = base[:-1], rest[1:]
    else:
        return None
    module = base
    for seg in rest:
        if module + (seg,) in MODULES:
            module = module + (seg,)
        else:
            # An item: through a re-export of a mod.rs to the file that defines it.
            return reexports(module).get(seg, module)
    return module


def uses(path: pathlib.Path) -> set[tuple[str, ...]]:
    """Every module of the crate this file names in code: `use` items, with groups, and inline paths."""
    text = code(path.read_text(encoding="utf-8"))
    current = module_of(path)
    found = set()
    for m in re.finditer(r"\b((?:crate|super)(?:::\w+)*)(?:::\{([^;]*?)\})?", text):
        head = m.group(1).split("::")
        groups = [g.strip() for g in re.split(r"[,{}]", m.group(2) or "") if g.strip()] or [None]
        for g in groups:
            segs = head + ([s for s in g.split("::") if s and s != "self"] if g else [])
            target = resolve(current, segs)
            if target is not None and target != current:
                found.add(target)
    return found


def test_every_source_file_is_at_most_600_lines():
    long = {str(p.relative_to(REPO)): n for p in sources() if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert not long, f"files over {MAX_LINES} lines: {long}"


@pytest.mark.parametrize("part", sorted(ALLOWED))
def test_each_part_uses_only_what_it_may(part):
    files = [p for p in sources() if module_of(p)[:1] == (part,)]
    assert files, f"no sources of {part}"
    wrong = {}
    for p in files:
        for target in uses(p):
            if target and target[0] != part and target[0] not in ALLOWED[part]:
                wrong.setdefault(str(p.relative_to(REPO)), set()).add("::".join(target))
    assert not wrong, f"{part} may use only {sorted(ALLOWED[part]) or 'nothing of the crate'}; found {wrong}"


@pytest.mark.parametrize("part", GENERIC)
def test_the_generic_layers_name_no_model(part):
    named = {}
    for p in (SRC / part).rglob("*.rs"):
        # Docs included: a layer that says which model it serves is no longer generic.
        hits = sorted({m.group(0) for m in MODEL_WORDS.finditer(p.read_text(encoding="utf-8"))})
        if hits:
            named[str(p.relative_to(REPO))] = hits
    assert not named, f"{part} names models: {named}"


def test_no_import_circle_between_files():
    graph = {m: {t for t in uses(p) if t in MODULES and MODULES[t].name not in ("mod.rs", "lib.rs")}
             for m, p in MODULES.items() if p.name not in ("mod.rs", "lib.rs")}
    # A cycle through a directory's mod.rs is how Rust declares modules; cycles between files are not.
    cycles = []
    state: dict[tuple, int] = {}

    def visit(node, stack):
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert not cycles, "import circles: " + "; ".join(" -> ".join("::".join(m) for m in c) for c in cycles)


def test_the_checker_sees_what_it_checks():
    """The parser finds the imports it is meant to find (so the tests above cannot pass by seeing nothing)."""
    inst = uses(SRC / "fmu" / "instance.rs")
    assert ("fmu", "clock") in inst and ("fmu", "model") in inst, inst
    abi2 = uses(SRC / "fmi2" / "abi.rs")
    assert any(t[:1] == ("fmu",) for t in abi2), abi2
    master = uses(SRC / "cosim" / "master.rs")
    assert ("cosim", "setup") in master and ("importer",) in master or any(t[:1] == ("importer",) for t in master), master
    # A circle planted in text is seen.
    assert resolve(("fmu", "instance"), ["super", "clock", "Clock"]) == ("fmu", "clock")
    assert resolve(("fmi2", "abi"), ["crate", "fmu", "Core"]) == ("fmu", "instance")
