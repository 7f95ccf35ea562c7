"""Shared fixtures: the repository, the C++ build (for the CLI and the C++ example) and small problems."""
import os
import pathlib
import subprocess
import sys

import pytest

import turboadmm

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="session")
def build_dir() -> pathlib.Path:
    """The normal CMake build (make build); TURBOADMM_BUILD_DIR overrides build/."""
    path = pathlib.Path(os.environ.get("TURBOADMM_BUILD_DIR", REPO / "build"))
    if not path.is_absolute():
        path = REPO / path
    if not (path / "apps" / "turboadmm").exists():
        pytest.skip(f"no C++ build in {path} (run make build)")
    return path


@pytest.fixture(scope="session")
def cli(build_dir) -> pathlib.Path:
    return build_dir / "apps" / "turboadmm"


@pytest.fixture
def crossing4() -> turboadmm.Problem:
    return turboadmm.make_crossing(4, seed=1)


def run(args, **kwargs) -> subprocess.CompletedProcess:
    """Runs a command, output captured as text, never raising on its exit code."""
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, **kwargs)


def run_python(args, **kwargs) -> subprocess.CompletedProcess:
    return run([sys.executable, *args], **kwargs)
