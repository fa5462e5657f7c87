"""Benchmarks of glider_casadi against baselines timed in the same process.

Run ``python -m benchmarks [--quick] [--json FILE]`` from the repository root. Not part of the
test suite (``tests/test_benchmarks.py`` only checks that quick mode runs and writes valid JSON).

BLAS and OpenMP are pinned to one thread here, before any module of the package imports numpy,
so that timings on a shared machine do not depend on how many cores happen to be free.
"""

import os
import sys

THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")
for _name in THREAD_VARIABLES:
    os.environ[_name] = "1"
# True if numpy was loaded before this package (the settings above then may not apply)
NUMPY_PRELOADED = "numpy" in sys.modules
