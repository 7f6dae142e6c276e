"""Builds dlomimic._core with CMake (the only compiled part); everything else is setuptools."""
import os
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


class CMakeExtension(Extension):
    def __init__(self, name: str):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    """Configure and build the CMake project, with the module written where setuptools wants it."""

    def build_extension(self, ext: Extension) -> None:
        out_dir = Path(self.get_ext_fullpath(ext.name)).resolve().parent
        build_dir = Path(os.environ.get("DLOMIMIC_BUILD_DIR", ROOT / "build" / "pip"))
        # Defaults for a plain `pip install .`; DLOMIMIC_CMAKE_ARGS (the Makefile's) may override
        # them; the interpreter and the output directory are always the ones pip builds for.
        args = ["-DCMAKE_BUILD_TYPE=Release", "-DDLOMIMIC_BUILD_TESTS=OFF",
                "-DDLOMIMIC_BUILD_BENCHMARKS=OFF"]
        args += os.environ.get("DLOMIMIC_CMAKE_ARGS", "").split()
        args += [f"-DPython_EXECUTABLE={sys.executable}", f"-DDLOMIMIC_MODULE_DIR={out_dir}"]
        try:  # pybind11 from PyPI knows where its CMake files are; Debian's are found by CMake.
            import pybind11

            args.append(f"-Dpybind11_DIR={pybind11.get_cmake_dir()}")
        except ImportError:
            pass
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 2))
        subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build_dir), *args], check=True)
        subprocess.run(["cmake", "--build", str(build_dir), "--target", "_core", "-j", jobs],
                       check=True)


setup(ext_modules=[CMakeExtension("dlomimic._core")], cmdclass={"build_ext": CMakeBuild})
