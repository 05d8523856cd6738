"""`fmu-build hull` with hulls whose names are hostile (docs/using-your-own-hull.md, "File names,
and what `fmu-build hull` refuses"): dist/UuvPlant.fmu under another file name, model name and
variable names (its binary knows its variables by value reference, so it still runs).

- a hull in the folder `--out` names (however spelt, or through a link), `--out` the hull itself,
  or `--out` equal to `--dist` is refused and left byte for byte as it was;
- a hull file named like one of the project's other FMUs, in any case, is refused;
- a file name that is not a plain one (a path, a drive, a Windows device, what Windows or a URI
  reference cannot hold) is refused, and nothing is written;
- a model name with a character XML 1.0 cannot carry is refused;
- names full of markup come out escaped: every file parses, validates against its schema (SSP
  1.0, libcosim's OspSystemStructure, OSP-IS), gives the names back as they were, the package's
  entries are unique, and libcosim runs the result as the shipped loop.
"""

import os
import pathlib
import shutil
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from lxml import etree

import fmpy.ssp

from conftest import REPO, fmu_file
from test_osp import libcosim_schema, osp_is_schema

sys.path.insert(0, str(REPO / "examples"))
import uuv_osp  # noqa: E402

SSP_SCHEMA = os.path.join(os.path.dirname(fmpy.ssp.__file__), "schema")
NS_OSP = {"osp": "http://opensimulationplatform.com/MSMI/OSPSystemStructure"}
NS_SSP = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
LOOP_FMUS = ["MotherSubmarine", "UuvPlant", "UuvController", "UuvFollowController"]

# Markup in every name the hull brings: its model name, its variables' names, its file name.
MODEL = "Hull\" evil=\"1 & <R&D> 'v2'"
RENAME = {"x": "n<o>&\"r'th", "y": "east side", "psi": "yaw 'ψ'"}
FILE = "R&D 'v2'.fmu"


def fmu_build_hull(*args):
    cmd = ["cargo", "run", "-q", "--release", "-p", "fmu-build", "--", "hull", *map(str, args)]
    return subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=900)


def make_hull(dist_dir, path, model=None, rename=None, raw_model=None) -> bytes:
    """dist/UuvPlant.fmu at `path` with its modelName and the variables of `rename` (UuvPlant's
    name -> the hull's) changed, written by lxml; `raw_model` goes into the XML text as it is."""
    with zipfile.ZipFile(fmu_file(dist_dir, "UuvPlant")) as src:
        entries = [(i.filename, src.read(i)) for i in src.infolist()]
    md = etree.fromstring(dict(entries)["modelDescription.xml"])
    if model is not None:
        md.set("modelName", model)
    for v in md.iter("ScalarVariable"):
        v.set("name", (rename or {}).get(v.get("name"), v.get("name")))
    text = etree.tostring(md, xml_declaration=True, encoding="UTF-8")
    if raw_model is not None:
        text = text.replace(b'modelName="UuvPlant"', b'modelName="' + raw_model.encode() + b'"')
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w") as dst:
        for name, data in entries:
            dst.writestr(name, text if name == "modelDescription.xml" else data)
    return path.read_bytes()


@pytest.fixture
def own_dist(dist_dir, tmp_path) -> pathlib.Path:
    """A copy of the loops' FMUs, so a run that wrongly writes into --dist spoils no real dist/."""
    d = tmp_path / "dist"
    d.mkdir()
    for m in LOOP_FMUS:
        shutil.copy(fmu_file(dist_dir, m), d)
    return d


def assert_refused(done, *words):
    assert done.returncode != 0, done.stdout
    assert "panicked" not in done.stderr and done.stderr.splitlines()[-1].startswith("fmu-build: "), done.stderr
    for w in words:
        assert w in done.stderr, done.stderr


def test_an_out_that_holds_the_plant_is_refused_and_the_plant_kept(dist_dir, own_dist, tmp_path):
    same = tmp_path / "same"
    plant = same / "MyHull.fmu"
    before = make_hull(dist_dir, plant, model="MyHull")
    (tmp_path / "link").symlink_to(same)
    for out in (same, same / ".." / "same", tmp_path / "link", plant):
        done = fmu_build_hull("--plant", plant, "--dist", own_dist, "--out", out)
        assert_refused(done, "MyHull.fmu", "never writes onto its inputs")
        assert plant.read_bytes() == before, out
        assert sorted(os.listdir(same)) == ["MyHull.fmu"], out
    dist_before = {m: fmu_file(own_dist, m).read_bytes() for m in LOOP_FMUS}
    assert_refused(fmu_build_hull("--plant", plant, "--dist", own_dist, "--out", own_dist), "never writes onto its inputs")
    assert {m: fmu_file(own_dist, m).read_bytes() for m in LOOP_FMUS} == dist_before
    assert sorted(os.listdir(own_dist)) == sorted(f"{m}.fmu" for m in LOOP_FMUS)


@pytest.mark.parametrize("name", ["UuvFollowController.fmu", "uuvfollowcontroller.fmu", "MotherSubmarine.FMU", "UUVCONTROLLER.fmu"])
def test_a_plant_named_like_one_of_the_projects_fmus_is_refused(dist_dir, own_dist, tmp_path, name):
    plant = tmp_path / "theirs" / name
    before = make_hull(dist_dir, plant, model="OtherHull")
    out = tmp_path / "out"
    assert_refused(fmu_build_hull("--plant", plant, "--loop", "follow", "--dist", own_dist, "--out", out), f'"{name}"', "rename the file")
    assert plant.read_bytes() == before
    assert not out.exists()


@pytest.mark.parametrize("name", [r"..\..\..\evil.fmu", "C:evil.fmu", "CON.fmu", "nul.fmu", "com1.fmu", "lpt9.v2.fmu",
                                  "R&D <v2>.fmu", "a|b.fmu", "hull#2.fmu", "100%.fmu", "hull.zip"])
def test_a_file_name_that_is_not_plain_is_refused(dist_dir, own_dist, tmp_path, name):
    plant = tmp_path / "theirs" / name
    before = make_hull(dist_dir, plant, model="OtherHull")
    out = tmp_path / "out"
    done = fmu_build_hull("--plant", plant, "--dist", own_dist, "--out", out)
    assert_refused(done, "cannot name", "rename the file")
    assert plant.read_bytes() == before
    assert not out.exists()


@pytest.mark.parametrize("raw", ["Hull&#1;", "Hull&#27;[0m"])
def test_a_name_xml_cannot_carry_is_refused(dist_dir, own_dist, tmp_path, raw):
    plant = tmp_path / "theirs" / "Hull.fmu"
    make_hull(dist_dir, plant, raw_model=raw)
    out = tmp_path / "out"
    assert_refused(fmu_build_hull("--plant", plant, "--dist", own_dist, "--out", out), "XML 1.0")
    assert not out.exists()


@pytest.fixture
def escaped(dist_dir, own_dist, tmp_path):
    """The paper loop's files for the hull of MODEL, RENAME and FILE."""
    plant = tmp_path / "theirs" / FILE
    make_hull(dist_dir, plant, model=MODEL, rename=RENAME)
    out = tmp_path / "out"
    connect = [a for ours, theirs in RENAME.items() for a in ("--connect", f"{theirs}={ours}")]
    done = fmu_build_hull("--plant", plant, *connect, "--loop", "paper", "--dist", own_dist, "--out", out)
    assert done.returncode == 0, done.stderr
    return out


def _no_injected_attribute(doc):
    assert not [e for e in doc.iter() if "evil" in e.attrib], "an attribute came from a name"


def test_osp_files_escape_the_names_and_validate(escaped, tmp_path_factory):
    doc = etree.parse(str(escaped / "OspSystemStructure.xml"))
    schema = libcosim_schema()
    assert schema.validate(doc), schema.error_log
    _no_injected_attribute(doc)
    sims = doc.findall("osp:Simulators/osp:Simulator", NS_OSP)
    assert [(s.get("name"), s.get("source")) for s in sims][1] == (MODEL, FILE)
    assert (escaped / sims[1].get("source")).is_file()
    ends = {(v.get("simulator"), v.get("name")) for v in doc.iterfind(".//osp:Variable", NS_OSP)}
    assert {(MODEL, n) for n in RENAME.values()} <= ends
    is_schema = osp_is_schema(tmp_path_factory)
    mds = sorted(p.name for p in escaped.glob("*_OspModelDescription.xml"))
    assert mds == ["MotherSubmarine_OspModelDescription.xml", "UuvController_OspModelDescription.xml"]
    for name in mds:
        assert is_schema.validate(etree.parse(str(escaped / name))), name


def test_ssp_package_escapes_the_names_validates_and_has_unique_entries(escaped):
    with zipfile.ZipFile(escaped / "UuvTracking.ssp") as z:
        names = z.namelist()
        ssd, ssv = etree.fromstring(z.read("SystemStructure.ssd")), etree.fromstring(z.read("resources/paper.ssv"))
        assert z.read(f"resources/{FILE}") == (escaped / FILE).read_bytes()
    assert len({n.lower() for n in names}) == len(names), names
    assert sorted(names) == sorted(["SystemStructure.ssd", "resources/paper.ssv", f"resources/{FILE}",
                                    "resources/MotherSubmarine.fmu", "resources/UuvController.fmu"])
    for doc, xsd in ((ssd, "SystemStructureDescription.xsd"), (ssv, "SystemStructureParameterValues.xsd")):
        schema = etree.XMLSchema(file=os.path.join(SSP_SCHEMA, xsd))
        assert schema.validate(doc), schema.error_log
        _no_injected_attribute(doc)
    (hull,) = [c for c in ssd.iterfind(".//ssd:Component", NS_SSP) if c.get("name") == MODEL]
    assert hull.get("source") == f"resources/{FILE}"
    assert set(RENAME.values()) <= {c.get("name") for c in hull.iterfind("ssd:Connectors/ssd:Connector", NS_SSP)}
    assert f"{MODEL}.scale" in {p.get("name") for p in ssv.iterfind(".//ssv:Parameter", NS_SSP)}


def test_libcosim_runs_the_escaped_configuration_as_the_shipped_loop(escaped, dist_dir):
    ours = uuv_osp.run(dist_dir / "osp" / "paper", stop_time=5.0, progress=False)
    theirs = uuv_osp.run(escaped, stop_time=5.0, progress=False)
    for var, col in (("x", RENAME["x"]), ("y", RENAME["y"]), ("psi", RENAME["psi"]), ("u", "u")):
        np.testing.assert_array_equal(theirs[f"{MODEL}.{col}"], ours[f"UuvPlant.{var}"])
