"""Builds the Python module `dsc` with this project's CMake (pyproject.toml).

There is no CMake-aware build backend among Debian 12's packages (scikit-build-core is not
packaged), so this build_ext runs CMake itself: configure the project without the tool's heavy
parts (LibTorch, the simulator, plots, tests, benchmarks: the module needs none of them), build
the target dsc_python, and put the module where setuptools collects extensions. CMAKE_ARGS (space
separated) adds or overrides configure options, e.g. CMAKE_ARGS="-DDSC_WITH_OPEN3D=OFF".
The shipped models and data go to <prefix>/share/dsc, where the module finds them from its own
location (<prefix>/lib/pythonX.Y/site-packages/dsc*.so, include/dsc/resources.hpp).
"""
import os
import shlex
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent
(ROOT / "build-pip").mkdir(exist_ok=True)


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = Path(self.build_temp).resolve() / "cmake"
        options = [
            "-DCMAKE_BUILD_TYPE=Release",
            "-DDSC_BUILD_PYTHON=ON",
            f"-DPython3_EXECUTABLE={sys.executable}",
            "-DDSC_BUILD_TRAINING=OFF",
            "-DDSC_BUILD_SIMULATOR=OFF",
            "-DDSC_BUILD_PLOTS=OFF",
            "-DDSC_BUILD_TESTS=OFF",
            "-DDSC_BUILD_BENCH=OFF",
        ] + shlex.split(os.environ.get("CMAKE_ARGS", ""))
        subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build)] + options, check=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        subprocess.run(["cmake", "--build", str(build), "--target", "dsc_python", "-j", jobs], check=True)
        built = sorted((build / "python").glob("dsc*.so"))
        if len(built) != 1:
            raise RuntimeError(f"expected one module dsc*.so in {build / 'python'}, found {built}")
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        self.copy_file(str(built[0]), str(target))


def shipped(folder, patterns=("*",)):
    """(share/dsc/<folder>/<sub>, [files]) for every folder under ROOT/folder (data_files)."""
    base = ROOT / folder
    groups = {}
    for pattern in patterns:
        for f in base.rglob(pattern):
            if f.is_file():
                groups.setdefault(str(Path("share/dsc", folder, f.parent.relative_to(base))), []).append(
                    str(f.relative_to(ROOT)))
    return sorted((d, sorted(files)) for d, files in groups.items())


setup(
    # Not build/: that is the name of the CMake build tree (Makefile).
    options={"build": {"build_base": "build-pip"}, "egg_info": {"egg_base": "build-pip"}},
    ext_modules=[CMakeExtension("dsc")],
    cmdclass={"build_ext": CMakeBuild},
    # The same files `cmake --install` puts in share/dsc (cmake/install.cmake).
    data_files=shipped("models", ("*.dscm", "*.pt", "*.md", "*.json")) + shipped("data"),
)
