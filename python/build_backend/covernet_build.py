"""covernet's PEP 517 build backend (pyproject.toml: ``backend-path = ["python/build_backend"]``).

``pip install .`` builds the ``covernet`` package with CMake, offline: this module uses
only the standard library and needs no other package (``requires = []``), so pip's
isolated build environment needs no download either. What it does:

1. configures a build folder (``-DCOVERNET_BUILD_PYTHON=ON``, Release, Ninja when found,
   ``-DCMAKE_DISABLE_FIND_PACKAGE_Torch=ON``: the extension does not link libtorch, and
   ``COVERNET_PYTHON_EXECUTABLE`` = the interpreter running the build, so the extension
   is built for it); a folder configured before (a CMakeCache.txt) is kept as it is,
   only ``COVERNET_BUILD_PYTHON`` is switched on when it was off;
2. builds the target ``_covernet`` and runs ``cmake --install --component python`` into a
   staging folder (python/CMakeLists.txt lists the package's files);
3. checks that the extension loads (every symbol resolved), then zips the staged ``covernet/`` with a ``covernet-<version>.dist-info`` (METADATA from
   pyproject.toml's [project], WHEEL, RECORD with sha256) into
   ``covernet-<version>-<tag>.whl``, tag from the running interpreter (e.g.
   ``cp311-cp311-linux_x86_64``). Entries are sorted and dated SOURCE_DATE_EPOCH (default
   1980-01-01), so the same files give the same wheel.

Settings (``pip install . --config-settings KEY=VALUE``, or the environment):

- ``build-dir`` / ``COVERNET_BUILD_DIR``: the CMake build folder (default
  ``<source>/build-wheel``, kept between installs so a reinstall only rebuilds what
  changed; an existing build folder, e.g. ``build``, makes it seconds);
- ``jobs`` / ``CMAKE_BUILD_PARALLEL_LEVEL``: parallel compile jobs (default: every core);
- ``build-type`` / ``COVERNET_BUILD_TYPE``: CMAKE_BUILD_TYPE of a new folder (Release).

build_sdist is not offered: the source distribution is the repository itself.
"""

from __future__ import annotations

import base64
import hashlib
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
import zipfile
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Tuple

__all__ = [
    "build_wheel",
    "get_requires_for_build_wheel",
    "prepare_metadata_for_build_wheel",
    "wheel_tag",
]

SOURCE = Path(__file__).resolve().parents[2]  # the repository root (pyproject.toml's folder)


# ---- metadata ---------------------------------------------------------------------------


def _project() -> Dict[str, object]:
    """pyproject.toml's [project] table."""
    text = (SOURCE / "pyproject.toml").read_text(encoding="utf-8")
    try:
        import tomllib  # Python >= 3.11
    except ModuleNotFoundError:  # pragma: no cover - Debian 12's interpreter has it
        raise RuntimeError("covernet_build needs Python >= 3.11 (tomllib) to read pyproject.toml") from None
    return tomllib.loads(text)["project"]


def _normalized(name: str) -> str:
    # The wheel file name's escaping of a distribution name (PEP 427 / PEP 503).
    return re.sub(r"[-_.]+", "_", name).lower()


def _metadata(project: Mapping[str, object]) -> str:
    lines = ["Metadata-Version: 2.1", f"Name: {project['name']}", f"Version: {project['version']}"]
    if "description" in project:
        lines.append(f"Summary: {project['description']}")
    if "requires-python" in project:
        lines.append(f"Requires-Python: {project['requires-python']}")
    license_ = project.get("license")
    if isinstance(license_, dict) and "text" in license_:
        lines.append(f"License: {license_['text']}")
    for url_name, url in dict(project.get("urls", {})).items():
        lines.append(f"Project-URL: {url_name}, {url}")
    for requirement in project.get("dependencies", []):
        lines.append(f"Requires-Dist: {requirement}")
    for extra, requirements in dict(project.get("optional-dependencies", {})).items():
        lines.append(f"Provides-Extra: {extra}")
        for requirement in requirements:
            marker = f'extra == "{extra}"'
            joined = f"{requirement} and {marker}" if ";" in requirement else f"{requirement}; {marker}"
            lines.append(f"Requires-Dist: {joined}")
    return "\n".join(lines) + "\n"


def wheel_tag() -> str:
    """The running interpreter's most specific tag, e.g. ``cp311-cp311-linux_x86_64``
    (the extension is built for it and for nothing else)."""
    implementation = {"cpython": "cp", "pypy": "pp"}.get(sys.implementation.name, sys.implementation.name)
    interpreter = f"{implementation}{sys.version_info.major}{sys.version_info.minor}"
    soabi = sysconfig.get_config_var("SOABI") or ""
    match = re.match(r"cpython-(\d+)([a-z]*)", soabi)
    abi = f"cp{match.group(1)}{match.group(2)}" if match else "none"
    platform = re.sub(r"[-.]", "_", sysconfig.get_platform())
    return f"{interpreter}-{abi}-{platform}"


def _wheel_file(tag: str) -> str:
    return f"Wheel-Version: 1.0\nGenerator: covernet_build\nRoot-Is-Purelib: false\nTag: {tag}\n"


def _dist_info_name(project: Mapping[str, object]) -> str:
    return f"{_normalized(str(project['name']))}-{project['version']}.dist-info"


# ---- the CMake build ----------------------------------------------------------------------


def _setting(config_settings: Optional[Mapping[str, object]], key: str, env: str) -> Optional[str]:
    value = (config_settings or {}).get(key)
    if isinstance(value, list):  # a setting given twice
        value = value[-1]
    if value is None or value == "":
        value = os.environ.get(env) or None
    return None if value is None else str(value)


def _run(command: List[str]) -> None:
    print("covernet_build: " + " ".join(command), file=sys.stderr, flush=True)
    done = subprocess.run(command, stdout=sys.stderr)
    if done.returncode != 0:
        raise RuntimeError(f"covernet_build: `{' '.join(command)}` exited {done.returncode}")


def _cache_value(cache: Path, name: str) -> Optional[str]:
    for line in cache.read_text(encoding="utf-8", errors="replace").splitlines():
        if line.startswith(name + ":"):
            return line.split("=", 1)[1]
    return None


def _cmake() -> str:
    cmake = shutil.which("cmake")
    if cmake is None:
        raise RuntimeError("covernet_build: cmake not found (scripts/install-deps installs it)")
    return cmake


def _configure(cmake: str, build_dir: Path, build_type: str) -> None:
    cache = build_dir / "CMakeCache.txt"
    if cache.is_file():
        # An existing folder keeps its choices (torch on or off, its build type, ...).
        if (_cache_value(cache, "COVERNET_BUILD_PYTHON") or "").upper() not in ("ON", "TRUE", "1", "YES"):
            _run([cmake, "-S", str(SOURCE), "-B", str(build_dir), "-DCOVERNET_BUILD_PYTHON=ON"])
        return
    command = [cmake, "-S", str(SOURCE), "-B", str(build_dir), f"-DCMAKE_BUILD_TYPE={build_type}",
               "-DCOVERNET_BUILD_PYTHON=ON", f"-DCOVERNET_PYTHON_EXECUTABLE={sys.executable}",
               "-DCMAKE_DISABLE_FIND_PACKAGE_Torch=ON", "-DCOVERNET_BUILD_TESTS=OFF", "-DCOVERNET_BUILD_BENCH=OFF"]
    if shutil.which("ninja"):
        command[1:1] = ["-G", "Ninja"]
    _run(command)


def _build_and_stage(config_settings: Optional[Mapping[str, object]], staging: Path) -> Path:
    """Builds _covernet and installs the python component under `staging`; returns the
    staged package folder (.../covernet)."""
    cmake = _cmake()
    build_dir = Path(_setting(config_settings, "build-dir", "COVERNET_BUILD_DIR") or SOURCE / "build-wheel")
    build_dir = build_dir.resolve()
    build_type = _setting(config_settings, "build-type", "COVERNET_BUILD_TYPE") or "Release"
    jobs = _setting(config_settings, "jobs", "CMAKE_BUILD_PARALLEL_LEVEL") or str(os.cpu_count() or 1)
    _configure(cmake, build_dir, build_type)
    _run([cmake, "--build", str(build_dir), "--target", "_covernet", "--parallel", jobs])
    _run([cmake, "--install", str(build_dir), "--component", "python", "--prefix", str(staging)])
    found = sorted(p.parent for p in staging.rglob("covernet/__init__.py"))
    if len(found) != 1:
        raise RuntimeError(f"covernet_build: expected one staged covernet package under {staging}, found {found}")
    package = found[0]
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    extensions = [p.name for p in package.glob("_covernet*.so")]
    if extensions != [f"_covernet{suffix}"]:
        raise RuntimeError(
            f"covernet_build: {build_dir} built {extensions}, but {sys.executable} loads _covernet{suffix}: "
            "that build folder is for another interpreter (COVERNET_PYTHON_EXECUTABLE); use another build-dir")
    _check_loads(package / extensions[0])
    return package


def _check_loads(extension: Path) -> None:
    """dlopen()s the extension with every symbol resolved now (RTLD_NOW), as the
    interpreter will: a module is linked with undefined symbols allowed, so a library out of
    step with it (e.g. a source changed while it was built) would otherwise make a wheel
    that fails only at `import covernet`."""
    import ctypes

    try:
        ctypes.CDLL(str(extension), mode=os.RTLD_NOW | os.RTLD_LOCAL)
    except OSError as error:
        raise RuntimeError(f"covernet_build: the built extension does not load: {error} (rebuild the build "
                           "folder; was a source edited during the build?)") from None


# ---- the wheel ----------------------------------------------------------------------------


def _hash(data: bytes) -> str:
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode("ascii")
    return f"sha256={digest}"


def _date() -> Tuple[int, int, int, int, int, int]:
    epoch = int(os.environ.get("SOURCE_DATE_EPOCH", "315532800"))  # 1980-01-01, zip's earliest
    return time.gmtime(max(epoch, 315532800))[:6]


def _write_wheel(path: Path, files: List[Tuple[str, bytes, bool]], dist_info: str) -> None:
    """`files`: (archive name, content, executable). RECORD is added last."""
    date = _date()
    record_lines = []
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as wheel:
        for name, data, executable in files:
            info = zipfile.ZipInfo(name, date_time=date)
            info.external_attr = ((0o755 if executable else 0o644) | 0o100000) << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            wheel.writestr(info, data)
            record_lines.append(f"{name},{_hash(data)},{len(data)}")
        record_name = f"{dist_info}/RECORD"
        record_lines.append(f"{record_name},,")
        info = zipfile.ZipInfo(record_name, date_time=date)
        info.external_attr = (0o644 | 0o100000) << 16
        info.compress_type = zipfile.ZIP_DEFLATED
        wheel.writestr(info, "\n".join(record_lines) + "\n")


# ---- PEP 517 hooks ------------------------------------------------------------------------


def get_requires_for_build_wheel(config_settings: Optional[Mapping[str, object]] = None) -> List[str]:
    """Nothing: the backend needs the standard library, CMake and a compiler only."""
    return []


def prepare_metadata_for_build_wheel(metadata_directory: str,
                                     config_settings: Optional[Mapping[str, object]] = None) -> str:
    """Writes the dist-info folder (METADATA, WHEEL) without building."""
    project = _project()
    dist_info = Path(metadata_directory) / _dist_info_name(project)
    dist_info.mkdir(parents=True, exist_ok=True)
    (dist_info / "METADATA").write_text(_metadata(project), encoding="utf-8")
    (dist_info / "WHEEL").write_text(_wheel_file(wheel_tag()), encoding="utf-8")
    (dist_info / "top_level.txt").write_text("covernet\n", encoding="utf-8")
    return dist_info.name


def build_wheel(wheel_directory: str, config_settings: Optional[Mapping[str, object]] = None,
                metadata_directory: Optional[str] = None) -> str:
    """Builds the extension with CMake and writes covernet-<version>-<tag>.whl into
    `wheel_directory`; returns its file name."""
    project = _project()
    dist_info = _dist_info_name(project)
    tag = wheel_tag()
    with tempfile.TemporaryDirectory(prefix="covernet-wheel-") as staging:
        package = _build_and_stage(config_settings, Path(staging))
        files: List[Tuple[str, bytes, bool]] = []
        for path in sorted(p for p in package.rglob("*") if p.is_file()):
            if "__pycache__" in path.parts or path.suffix == ".pyc":
                continue
            name = "covernet/" + path.relative_to(package).as_posix()
            files.append((name, path.read_bytes(), path.suffix == ".so"))
    files.append((f"{dist_info}/METADATA", _metadata(project).encode("utf-8"), False))
    files.append((f"{dist_info}/WHEEL", _wheel_file(tag).encode("utf-8"), False))
    files.append((f"{dist_info}/top_level.txt", b"covernet\n", False))
    name = f"{_normalized(str(project['name']))}-{project['version']}-{tag}.whl"
    out = Path(wheel_directory)
    out.mkdir(parents=True, exist_ok=True)
    partial = out / (name + ".partial")
    _write_wheel(partial, files, dist_info)
    os.replace(partial, out / name)
    return name
