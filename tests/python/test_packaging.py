"""The installed package: one version everywhere, the same solver pins everywhere, relocatable libraries."""
import importlib.metadata
import importlib.util
import pathlib
import re
import shutil

import pytest

import turboadmm

from conftest import run

SOLVER_WHEELS = ["cmeel-qpoases", "libproxsuite", "casadi"]


def project_version(repo: pathlib.Path) -> str:
    """The one place the version is written: CMakeLists.txt's project()."""
    match = re.search(r"project\(turboadmm VERSION ([0-9.]+)", (repo / "CMakeLists.txt").read_text())
    assert match, "no project(turboadmm VERSION …) in CMakeLists.txt"
    return match.group(1)


def test_python_version_is_the_cmake_project_version(repo):
    version = project_version(repo)
    assert re.fullmatch(r"\d+\.\d+\.\d+", version)
    assert turboadmm.__version__ == version
    assert importlib.metadata.version("turboadmm") == version


def test_cli_version_is_the_cmake_project_version(repo, cli):
    out = run([cli, "--version"])
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == project_version(repo)


def pins(lines) -> dict:
    """{name: version} of every `name==version` requirement (comments and markers dropped)."""
    found = {}
    for line in lines:
        match = re.match(r"\s*([A-Za-z0-9_.-]+)\s*==\s*([^\s;#]+)", line.split("#")[0])
        if match:
            found[match.group(1).lower()] = match.group(2)
    return found


def test_solver_pins_agree_with_requirements(repo):
    """The extension is built against the pinned wheels and runs against them: one pin each."""
    tomllib = pytest.importorskip("tomllib")
    pyproject = tomllib.loads((repo / "pyproject.toml").read_text())
    dev = pins((repo / "requirements.txt").read_text().splitlines())
    build = pins(pyproject["build-system"]["requires"])
    runtime = pins(pyproject["project"]["dependencies"])
    extra = pins(pyproject["project"]["optional-dependencies"]["mosek"])
    for wheel in SOLVER_WHEELS + ["pybind11"]:
        assert build[wheel] == dev[wheel], wheel
    for wheel in ["cmeel-qpoases", "casadi"]:  # the linked ones (ProxQP is header-only)
        assert runtime[wheel] == dev[wheel], wheel
    assert extra["mosek"] == dev["mosek"]


def test_installed_libraries_find_their_solvers_relative_to_origin():
    """No RUNPATH entry points into the environment that built the wheel."""
    readelf = shutil.which("readelf")
    if not readelf:
        pytest.skip("readelf not found")
    package = pathlib.Path(turboadmm.__file__).parent
    libraries = sorted(package.glob("_core*.so")) + [package / "libturboadmm.so"]
    for library in libraries:
        dynamic = run([readelf, "-d", library]).stdout
        paths = re.findall(r"\((?:RUNPATH|RPATH)\).*\[(.*)\]", dynamic)
        assert paths, f"{library.name} has no RUNPATH"
        for entry in paths[0].split(":"):
            assert entry.startswith("$ORIGIN"), f"{library.name}: {entry}"


@pytest.mark.skipif(importlib.util.find_spec("mosek") is None, reason="the Mosek wheel is not installed")
def test_mosek_library_found_next_to_the_package(crossing4):
    """With the [mosek] extra installed, libmosek64 loads (only the licence may be missing)."""
    solver = turboadmm.Solver("mosek")
    try:
        solver.setup(crossing4)
    except turboadmm.SolverUnavailableError as e:
        assert "licence" in str(e) and "cannot load" not in str(e), str(e)
