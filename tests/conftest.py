"""Shared pytest helpers for the FMU tests: where the packaged FMUs are."""

import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def dist_dir() -> pathlib.Path:
    """The directory holding <Model>.fmu: $UUV_DIST, or <repo>/dist."""
    path = pathlib.Path(os.environ.get("UUV_DIST", REPO / "dist"))
    if not path.is_dir():
        pytest.fail(f"{path} does not exist: run `cargo run --release -p fmu-build` first (or set UUV_DIST)")
    return path


def fmu_file(dist: pathlib.Path, name: str) -> pathlib.Path:
    """dist/<name>.fmu, failing the test with a clear message when it has not been built."""
    path = dist / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo run --release -p fmu-build` first")
    return path


def all_fmus(dist: pathlib.Path) -> list:
    """Every packaged FMU; at least the one the foundation ships."""
    fmus = sorted(dist.glob("*.fmu"))
    if not any(p.name == "MotherSubmarine.fmu" for p in fmus):
        pytest.fail(f"no MotherSubmarine.fmu in {dist}: run `cargo run --release -p fmu-build` first")
    return fmus
