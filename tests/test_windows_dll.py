"""The Windows DLL of every FMU (FMI 2.0: binaries/win64/, FMI 3.0: binaries/x86_64-windows/), read
with pefile: a PE32+ x86-64 DLL that exports every FMI function of its version for co-simulation,
the same functions as the FMU's Linux binary and nothing else, and imports only DLLs that are part
of Windows itself. Not loaded: nothing here runs Windows code (see docs/fmi-layer.md, "Windows
binaries")."""

import pathlib
import re
import subprocess
import tempfile
import zipfile

import fmpy
import pefile
import pytest
from fmpy import read_model_description

from conftest import REPO, all_fmus

DIST = pathlib.Path(__import__("os").environ.get("UUV_DIST", REPO / "dist"))
FMUS = (sorted(DIST.glob("*.fmu")) + sorted(DIST.glob("fmi3/*.fmu"))) if DIST.is_dir() else []

# The official headers, as fmpy (pinned in requirements.txt) ships them.
HEADERS = pathlib.Path(fmpy.__file__).parent / "c-code"

# Where each FMI version puts the binaries (FMI 2.0 section 2.1, FMI 3.0 section 2.5.1).
PLATFORMS = {"2.0": ("win64", "linux64"), "3.0": ("x86_64-windows", "x86_64-linux")}

# The DLLs a binary may import: parts of Windows itself, present on every Windows 10 and later
# (the oldest Windows Rust's x86_64-pc-windows-gnu target supports). They are the system
# libraries Rust's std links for this target (kernel32, ntdll, the C runtime msvcrt, userenv,
# ws2_32, dbghelp, user32, bcryptprimitives for its random numbers; the linker keeps only those
# actually called) and the API set of WaitOnAddress (std's locks, Windows 8 and later). What is
# not here, and is what this test is for: MinGW's runtime DLLs (libgcc_s_seh-1.dll,
# libwinpthread-1.dll, libstdc++-6.dll), the Universal CRT's redistributable api-ms-win-crt-*
# (not on Windows 7/8 without an update), and anything else an importer would have to ship.
SYSTEM_DLLS = {
    "kernel32.dll",
    "ntdll.dll",
    "msvcrt.dll",
    "userenv.dll",
    "ws2_32.dll",
    "dbghelp.dll",
    "user32.dll",
    "bcryptprimitives.dll",
    "api-ms-win-core-synch-l1-2-0.dll",
}


def header_functions(version: str) -> dict:
    """The functions fmi<N>Functions.h declares, by the header's section ('Common Functions',
    '... Co-Simulation', ...): the names of the `FMI<N>_Export <type> <name>;` lines."""
    n = version[0]
    sections: dict = {}
    title = None
    lines = (HEADERS / f"fmi{n}Functions.h").read_text().splitlines()
    for i, line in enumerate(lines):
        if line.startswith("/****") and i + 1 < len(lines):
            title = lines[i + 1].strip()
        m = re.match(rf"\s*FMI{n}_Export\s+\w+TYPE\s+(fmi{n}\w+)\s*;", line)
        if m:
            sections.setdefault(title, set()).add(m.group(1))
    return sections


def cs_functions(version: str) -> set:
    """What a co-simulation FMU must export: the common functions and the co-simulation ones."""
    sections = header_functions(version)
    return sections["Common Functions"] | set().union(*(f for t, f in sections.items() if "Co-Simulation" in t))


def test_the_headers_list_the_functions():
    # The parse above, against the counts of the standards: 26 common + 8 co-simulation functions
    # in FMI 2.0 (the 34 our binaries export), and in FMI 3.0 every co-simulation function.
    assert len(cs_functions("2.0")) == 34
    assert "fmi2DoStep" in cs_functions("2.0") and "fmi2SetTime" not in cs_functions("2.0")
    fmi3 = cs_functions("3.0")
    assert {"fmi3InstantiateCoSimulation", "fmi3EnterStepMode", "fmi3DoStep", "fmi3GetFloat64"} <= fmi3
    assert "fmi3SetTime" not in fmi3 and "fmi3ActivateModelPartition" not in fmi3


def test_every_fmi2_fmu_is_checked(dist_dir):
    assert {p.name for p in all_fmus(dist_dir)} >= {"MotherSubmarine.fmu", "UuvPlant.fmu", "UuvController.fmu"}
    assert {p.name for p in all_fmus(dist_dir)} <= {p.name for p in FMUS}


def binaries(fmu: pathlib.Path):
    """(FMI version, the Windows DLL, the Linux .so) of an FMU, as bytes."""
    md = read_model_description(str(fmu))
    ident = md.coSimulation.modelIdentifier
    windows, linux = PLATFORMS[md.fmiVersion]
    with zipfile.ZipFile(fmu) as z:
        names = set(z.namelist())
        dll_name = f"binaries/{windows}/{ident}.dll"
        assert dll_name in names, f"{fmu.name}: no {dll_name} in {sorted(names)}"
        dlls = [n for n in names if n.startswith(f"binaries/{windows}/")]
        assert dlls == [dll_name], f"{fmu.name}: {dlls}"
        return md.fmiVersion, z.read(dll_name), z.read(f"binaries/{linux}/{ident}.so")


def exports(pe: pefile.PE) -> set:
    symbols = pe.DIRECTORY_ENTRY_EXPORT.symbols
    for s in symbols:
        assert s.name is not None, f"export by ordinal only: {s.ordinal}"
        assert s.forwarder is None, f"{s.name} is forwarded to {s.forwarder}"
    names = [s.name.decode() for s in symbols]
    assert len(names) == len(set(names))
    return set(names)


def elf_exports(so: bytes) -> set:
    """The functions a Linux binary defines and exports (objdump -T, as tests/c_abi.rs reads it)."""
    with tempfile.NamedTemporaryFile(suffix=".so") as f:
        f.write(so)
        f.flush()
        out = subprocess.run(["objdump", "-T", f.name], capture_output=True, text=True, check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if " g " in line and "*UND*" not in line}


def imports(pe: pefile.PE) -> set:
    """Every DLL the loader must find: the import table and the delay-load table."""
    dlls = set()
    for entry in getattr(pe, "DIRECTORY_ENTRY_IMPORT", []) + getattr(pe, "DIRECTORY_ENTRY_DELAY_IMPORT", []):
        dlls.add(entry.dll.decode().lower())
    return dlls


@pytest.mark.parametrize("fmu", FMUS, ids=lambda p: str(p.relative_to(DIST).with_suffix("")))
def test_dll_is_a_pe32plus_x86_64_dll(fmu):
    _, dll, _ = binaries(fmu)
    pe = pefile.PE(data=dll)
    assert pe.FILE_HEADER.Machine == pefile.MACHINE_TYPE["IMAGE_FILE_MACHINE_AMD64"]
    assert pe.OPTIONAL_HEADER.Magic == pefile.OPTIONAL_HEADER_MAGIC_PE_PLUS
    assert pe.FILE_HEADER.Characteristics & pefile.IMAGE_CHARACTERISTICS["IMAGE_FILE_DLL"]
    assert pe.is_dll()


@pytest.mark.parametrize("fmu", FMUS, ids=lambda p: str(p.relative_to(DIST).with_suffix("")))
def test_dll_exports_every_fmi_function_and_those_of_the_linux_binary(fmu):
    version, dll, so = binaries(fmu)
    exported = exports(pefile.PE(data=dll))
    missing = cs_functions(version) - exported
    assert not missing, f"{fmu.name}: missing {sorted(missing)}"
    # Nothing beyond the FMI functions: in FMI 2.0 exactly the co-simulation ones (the 34 of
    # tests/c_abi.rs); in FMI 3.0 functions of the header only.
    every = cs_functions(version) if version == "2.0" else set().union(*header_functions(version).values())
    assert exported <= every, f"{fmu.name}: unexpected exports {sorted(exported - every)}"
    # ...and the Windows and Linux binaries of one FMU export the same ones.
    assert exported == elf_exports(so), fmu.name


@pytest.mark.parametrize("fmu", FMUS, ids=lambda p: str(p.relative_to(DIST).with_suffix("")))
def test_dll_imports_only_system_dlls(fmu):
    _, dll, _ = binaries(fmu)
    imported = imports(pefile.PE(data=dll))
    assert "kernel32.dll" in imported
    assert imported <= SYSTEM_DLLS, f"{fmu.name}: not part of Windows: {sorted(imported - SYSTEM_DLLS)}"
