"""`pip install .`: the in-tree PEP 517 backend (python/build_backend/covernet_build.py)
builds a wheel by pip's own front end, reusing the test's build folder (COVERNET_BUILD_DIR,
set by CTest: the build is up to date, so it costs seconds); the wheel's RECORD, contents
and metadata are checked, and it is installed into a temporary folder and imported from
outside the source tree."""

import base64
import csv
import hashlib
import io
import os
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BACKEND = ROOT / "python" / "build_backend"


@pytest.fixture(scope="module")
def build_dir() -> Path:
    value = os.environ.get("COVERNET_BUILD_DIR")
    if not value or not (Path(value) / "CMakeCache.txt").is_file():
        pytest.skip("COVERNET_BUILD_DIR (a configured build folder, set by CTest) is not set: wheel test skipped")
    return Path(value)


def _env(build_dir: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(COVERNET_BUILD_DIR=str(build_dir), CMAKE_BUILD_PARALLEL_LEVEL="1", PIP_NO_INDEX="1",
               PIP_DISABLE_PIP_VERSION_CHECK="1", PYTHONDONTWRITEBYTECODE="1")
    return env


@pytest.fixture(scope="module")
def wheel(build_dir, tmp_path_factory) -> Path:
    """`pip wheel .` (build isolation on: requires = [] needs no download)."""
    out = tmp_path_factory.mktemp("wheel")
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(out), str(ROOT)],
                          capture_output=True, text=True, env=_env(build_dir), cwd=out)
    assert done.returncode == 0, done.stdout + done.stderr
    wheels = list(out.glob("*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def _backend():
    sys.path.insert(0, str(BACKEND))
    try:
        import covernet_build
    finally:
        sys.path.remove(str(BACKEND))
    return covernet_build


def _package_files() -> list:
    """The package's files as python/CMakeLists.txt lists them (covernet_python_files)."""
    text = (ROOT / "python" / "CMakeLists.txt").read_text()
    block = re.search(r"set\(covernet_python_files(.*?)\)", text, re.S).group(1)
    return sorted(block.split())


def test_wheel_record_and_contents(wheel):
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    backend = _backend()
    tag = backend.wheel_tag()
    assert re.fullmatch(r"cp3\d+-cp3\d+[a-z]*-\w+", tag), tag
    assert wheel.name == f"covernet-{project['version']}-{tag}.whl"
    dist_info = f"covernet-{project['version']}.dist-info"
    with zipfile.ZipFile(wheel) as z:
        assert z.testzip() is None
        names = z.namelist()
        assert len(names) == len(set(names))
        record = list(csv.reader(io.StringIO(z.read(f"{dist_info}/RECORD").decode())))
        assert names[-1] == f"{dist_info}/RECORD"
        assert sorted(row[0] for row in record) == sorted(names)
        for name, digest, size in record:
            if name == f"{dist_info}/RECORD":
                assert digest == size == ""
                continue
            data = z.read(name)
            expected = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
            assert digest == f"sha256={expected}", name
            assert int(size) == len(data), name
        wheel_file = z.read(f"{dist_info}/WHEEL").decode()
        assert "Root-Is-Purelib: false" in wheel_file and f"Tag: {tag}\n" in wheel_file
        metadata = z.read(f"{dist_info}/METADATA").decode()
        assert f"Name: {project['name']}\n" in metadata and f"Version: {project['version']}\n" in metadata
        assert "Requires-Dist: numpy\n" in metadata
        package = sorted(n[len("covernet/"):] for n in names if n.startswith("covernet/"))
        extension = [n for n in package if n.startswith("_covernet")]
        assert extension == ["_covernet" + __import__("sysconfig").get_config_var("EXT_SUFFIX")]
        assert sorted(set(package) - set(extension)) == _package_files()
        # The package's Python files are the source tree's, byte for byte.
        for name in _package_files():
            assert z.read("covernet/" + name) == (ROOT / "python" / "covernet" / name).read_bytes(), name
        assert z.getinfo("covernet/" + extension[0]).external_attr >> 16 & 0o111


def test_metadata_hooks(tmp_path):
    backend = _backend()
    assert backend.get_requires_for_build_wheel() == []
    name = backend.prepare_metadata_for_build_wheel(str(tmp_path))
    assert (tmp_path / name / "METADATA").read_text().startswith("Metadata-Version: 2.1\nName: covernet\n")


def test_installed_wheel_imports_outside_the_tree(build_dir, wheel, tmp_path):
    site = tmp_path / "site"
    done = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--target", str(site), str(wheel)],
                          capture_output=True, text=True, env=_env(build_dir), cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    code = (
        "import covernet, numpy as np, sys\n"
        "from covernet import metrics, trajset\n"
        f"assert covernet.__file__.startswith({str(site)!r}), covernet.__file__\n"
        "c = np.zeros((3, 4, 2), np.float32); c[1, :, 0] = 5; c[2, :, 0] = 5.5\n"
        "assert trajset.fixed_cover(c, 1.0).tolist() == [1, 0]\n"
        "assert metrics.min_ade_k(c[:2].astype(float), c[1].astype(float), [0.5, 0.5]).tolist() == [[0.0, 0.0]]\n"
        "print(covernet.__version__)\n"
    )
    env = _env(build_dir)
    env["PYTHONPATH"] = str(site)
    done = subprocess.run([sys.executable, "-s", "-c", code], capture_output=True, text=True, env=env,
                          cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.strip() == "0.1.0"
