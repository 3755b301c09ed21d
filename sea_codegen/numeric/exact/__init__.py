"""Machine-independent numbers for what the generated C bakes in (a package of three
modules: :mod:`.linalg` the exact integer linear algebra, :mod:`.fixed_expm` the
fixed-point matrix exponential, :mod:`.dare` the Riccati refinement).

LAPACK and BLAS (OpenBLAS picks its kernels by CPU) return the matrix exponential and the
Riccati solution to about 1e-13 relative, with last digits that differ from one CPU to
another; the generated C prints those numbers, so ``make generate`` would write other
bytes on another machine (and the C would not be the one the NumPy reference checks).
The functions here give the same doubles on every machine: from the inputs' exact values
they compute in integers only (Python ints, and NumPy int64 arrays whose sums stay below
2**63: exact in any order, no BLAS) and round once to double (Python's int to float
conversions round correctly): the correctly rounded exact value, but for an error below
10**-:data:`DPS` relative in :func:`expm` and :func:`refine_filter_dare` (checked).

* :func:`matmul`, :func:`symmetric_product`: exact integer products; :func:`solve`:
  :math:`A^{-1}B` exactly (fraction-free Gaussian elimination, Bareiss).
* :func:`expm`: scaling and squaring of the Taylor series in binary fixed point, of
  :math:`A` balanced by a power-of-two diagonal similarity (exact); the precision comes
  from the spread of the entries' magnitudes, raised if an error bound checked afterwards
  allows an entry more than 10**-DPS relative error; the numbers are int64 limbs of up to
  27 bits, so that a matrix product is one int64 matrix product of the limbs.
* :func:`refine_filter_dare`: the stabilising solution of the filter DARE from a LAPACK
  solution by Newton steps whose residuals are evaluated in fixed point (Python ints);
  the Stein equation of each correction is solved in double, which is enough: the
  correction is ~1e-8..1e-13 of the solution, and each step gains ~15 digits.

This module computed in mpmath at 34 digits before, 10-20 times slower, with the same
doubles (``benchmarks/bench_exact.py`` compares the two). SI units are the callers'.
"""

from sea_codegen.numeric.exact.dare import refine_filter_dare
from sea_codegen.numeric.exact.fixed_expm import expm
from sea_codegen.numeric.exact.linalg import DPS, matmul, solve, symmetric_product

__all__ = ["DPS", "expm", "matmul", "refine_filter_dare", "solve", "symmetric_product"]
