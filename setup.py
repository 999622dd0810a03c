"""pip's build of the Python package apsolve (pyproject.toml, docs/python.md).

setuptools packages python/apsolve; its build_ext runs the project's CMake with only what the
extension apsolve._apsolve needs (the library and the module: no tests, tools, proofs-check,
AP-AC or MPI engine) and puts the module into the package. The version is CMake's project
version, the one the library's apsolve::kVersion carries.
"""
import os
import pathlib
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = pathlib.Path(__file__).resolve().parent


def project_version():
    text = (ROOT / "CMakeLists.txt").read_text()
    return re.search(r"project\(apsolve VERSION ([0-9][0-9.]*)", text).group(1)


class CMakeBuild(build_ext):
    """Configures and builds the target apsolve_python in build_temp, then copies the module."""

    def build_extension(self, ext):
        build = pathlib.Path(self.build_temp).resolve() / "cmake"
        build.mkdir(parents=True, exist_ok=True)
        config = "Debug" if self.debug else "Release"
        args = [
            f"-DCMAKE_BUILD_TYPE={config}",
            f"-DPython3_EXECUTABLE={sys.executable}",
            "-DAPSOLVE_BUILD_TESTS=OFF", "-DAPSOLVE_BUILD_TOOLS=OFF",
            "-DAPSOLVE_BUILD_PROOFS_CHECK=OFF", "-DAPSOLVE_WITH_APAC=OFF",
            "-DAPSOLVE_WITH_PETSC=OFF", "-DAPSOLVE_WITH_PYTHON=ON",
        ]
        if shutil.which("ccache") and "CMAKE_CXX_COMPILER_LAUNCHER" not in os.environ:
            args.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        args += os.environ.get("APSOLVE_CMAKE_ARGS", "").split()
        subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build), *args], check=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL") or str(self.parallel or os.cpu_count())
        subprocess.run(["cmake", "--build", str(build), "--target", "apsolve_python", "-j", jobs],
                       check=True)
        built = sorted((build / "python" / "apsolve").glob("_apsolve*.so"))
        if not built:
            # The configure summary said why (a missing Debian package, named there).
            raise RuntimeError(f"CMake did not build apsolve._apsolve in {build}: see the "
                               "'Python:' lines of the configure output above")
        target = pathlib.Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(built[0], target)


setup(
    version=project_version(),
    package_dir={"": "python"},
    packages=["apsolve", "apsolve.mdptoolbox"],
    package_data={"apsolve": ["py.typed", "*.pyi"]},
    ext_modules=[Extension("apsolve._apsolve", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
)
