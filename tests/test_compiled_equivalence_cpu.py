"""tests/test_compiled_equivalence.py where NumPy runs its AVX-512 kernels: in a process with them off
(their exp, pow and hypot differ from the C library's, which the compiled functions call, by an ulp)."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from test_compiled_equivalence import NUMPY_AVX512, NUMPY_SIMD_OFF


def test_the_compiled_functions_are_numpys_arithmetic_with_its_avx512_kernels_off():
    if not NUMPY_AVX512:
        pytest.skip("NumPy runs no AVX-512 kernels here: tests/test_compiled_equivalence.py ran in this process")
    module = Path(__file__).with_name("test_compiled_equivalence.py")
    command = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-o", "addopts=", "-q", str(module)]
    done = subprocess.run(command, env={**os.environ, **NUMPY_SIMD_OFF}, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert " passed" in done.stdout and " skipped" not in done.stdout, done.stdout[-500:]
