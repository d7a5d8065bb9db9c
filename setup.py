"""Build the Cython extensions: every meshtool/**/*.pyx becomes a native module beside it.

MESHTOOL_PYX=meshtool/ops/_x.pyx (a glob) limits an in-place rebuild to some modules. A module's
`include`d .pxi files (beside it) are its dependencies: editing one rebuilds the module.
Cython translates and the C compiler compiles on every core (MESHTOOL_JOBS=N to choose): on 2
cores that halves `make install`'s build.
"""

import os
from pathlib import Path

import numpy
from Cython.Build import cythonize
from setuptools import Extension, setup

here = Path(__file__).parent
jobs = int(os.environ.get("MESHTOOL_JOBS") or os.cpu_count() or 1)
extensions = [
    Extension(
        ".".join(pyx.with_suffix("").relative_to(here).parts),
        [str(pyx.relative_to(here))],
        depends=[str(pxi.relative_to(here)) for pxi in sorted(pyx.parent.glob("*.pxi"))],
        include_dirs=[numpy.get_include()],
        define_macros=[("NPY_NO_DEPRECATED_API", "NPY_1_7_API_VERSION")],
        # -g0: Python's own CFLAGS ask for debug info (-g), which costs a quarter of the compile
        # time and is no use in a release build
        extra_compile_args=["-O3", "-g0"],
    )
    for pyx in sorted(here.glob(os.environ.get("MESHTOOL_PYX", "meshtool/**/*.pyx")))
]

setup(
    ext_modules=cythonize(
        extensions,
        language_level=3,
        compiler_directives={"boundscheck": False, "wraparound": False, "cdivision": True,
                             "initializedcheck": False},
        nthreads=jobs if jobs > 1 else 0,
    ),
    options={"build_ext": {"parallel": jobs}},
)
