"""Rewrite the build-machine paths baked into the ROS wheels' exported CMake files.

The ros-* wheels export ``*__rosidl_generator_pyExport.cmake`` files that name the Python and
numpy include directories of the machine they were built on. CMake refuses such imported
targets ("includes non-existent path"), so point them at this interpreter's directories.
Idempotent: run it after every install that adds message wheels.
"""
from __future__ import annotations

import pathlib
import re
import sys
import sysconfig

import numpy

BUILD_PYTHON_INCLUDE = re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+")
BUILD_NUMPY_INCLUDE = re.compile(
    r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/(?:_core|core)/include")


def main(prefix: str) -> int:
    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    changed = 0
    for path in pathlib.Path(prefix, "share").glob("*/cmake/*Export*.cmake"):
        text = path.read_text()
        new = BUILD_NUMPY_INCLUDE.sub(numpy_include, text)
        new = BUILD_PYTHON_INCLUDE.sub(python_include, new)
        if new != text:
            path.write_text(new)
            changed += 1
    print(f"fix_wheel_cmake_paths: {changed} file(s) rewritten under {prefix}/share")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else sys.prefix))
