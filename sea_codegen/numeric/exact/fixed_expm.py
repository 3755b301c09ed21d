"""The matrix exponential in binary fixed point, the same doubles on every machine:
scaling and squaring of the Taylor series of :math:`A` balanced by a power-of-two diagonal
similarity, the numbers int64 limbs (:class:`_Fixed`), the precision raised until an error
bound checked afterwards allows no entry more than 10**-DPS relative error.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import numpy.typing as npt

from sea_codegen.numeric.exact.linalg import (
    _NEG,
    _REL_BITS,
    DPS,
    Array,
    _Ints,
    _Limbs,
    _round,
    _split,
)


class _Fixed:
    """Binary fixed point with ``F = f * B`` fraction bits, held as int64 limbs ``x`` of
    shape (K, ...): the value is :math:`\\sum_l x_l 2^{Bl - F}`. The limbs below the top
    one are within 2**(62-2B) of [0, 2**B) (carried twice: exact, not unique), the top
    one is signed, |top| < 2**(B-1), and f < K <= kmax. ``B`` is the widest limb for which
    the limb products of a product of ``n``-column matrices, summed, stay below 2**62."""

    def __init__(self, n: int, bits: int, extra: int = 8) -> None:
        B = 27
        while (n * (-(-bits // B) + extra)).bit_length() + 2 * B > 62:
            B -= 1
        self.B, self.f = B, -(-bits // B)
        self.F, self.kmax = self.f * B, self.f + extra
        self.coef_bits = 59 - B  # |c * limb| summed 8 times < 2**62

    def carry(self, z: _Limbs) -> _Limbs:
        """Two carries, in place: limbs of any sign below 2**62 to the range above."""
        B, mask = self.B, (1 << self.B) - 1
        for _ in range(2):
            carry = z[:-1] >> B
            z[:-1] &= mask
            z[1:] += carry
        return z

    def norm(self, z: _Limbs, carried: bool = False) -> _Limbs:
        """``z`` (as for :meth:`carry`, or ``carried``) in the form above, fewest limbs."""
        B, mask, half = self.B, (1 << self.B) - 1, 1 << (self.B - 1)
        if not carried:
            self.carry(z)
        while np.abs(z[-1]).max() >= half:
            if len(z) >= self.kmax:
                raise OverflowError("the fixed point's integer part is full")
            z = np.concatenate([z, z[-1:] >> B])
            z[-2] &= mask
        while len(z) > self.f + 1:
            top = z[-2] + (z[-1] << B)
            if np.abs(top).max() >= half:
                break
            z = z[:-1]
            z[-1] = top
        return z

    def mul(self, x: _Limbs, y: _Limbs, add: _Limbs | None = None) -> _Limbs:
        """``x @ y (+ add)``: the exact product (one int64 product of the limbs) to F bits by
        dropping the limbs below (its floor but for a carry left there: within 1 unit)."""
        (K1, n, m), (K2, _, p) = x.shape, y.shape
        T, f = K1 + K2 - 1, self.f
        h = np.zeros((K1, K1 + K2, n, p), dtype=np.int64)
        h[:, :K2] = (x.reshape(K1 * n, m) @ y.transpose(1, 0, 2).reshape(m, K2 * p)
                     ).reshape(K1, n, K2, p).transpose(0, 2, 1, 3)
        # row k shifted by k: z[t] = sum of x_k y_l over k + l = t
        z = h.reshape(-1, n, p)[:K1 * T].reshape(K1, T, n, p).sum(axis=0)
        if add is not None:  # (shorter than the product: terms of _taylor)
            z[f:f + len(add)] += add
        return self.norm(self.carry(z)[f:], carried=True)

    def div(self, x: _Limbs, d: npt.ArrayLike) -> _Limbs:
        """``floor(x / d)`` exactly, for integers ``0 < d < 2**coef_bits`` (broadcast over
        ``x[k]``): long division from the top limb."""
        z = np.empty_like(x)
        r = np.zeros(x.shape[1:], dtype=np.int64)
        for k in range(len(x) - 1, -1, -1):
            z[k], r = np.divmod(x[k] + (r << self.B), d)
        return self.norm(z, carried=True)

    def place(self, mant: _Limbs, pos: _Limbs) -> _Limbs:
        """``floor(mant * 2**pos)`` (``|mant| < 2**53``, in units of 2**-F) as limbs."""
        B, mask = self.B, (1 << self.B) - 1
        w = (mant >> np.clip(-pos, 0, 63)).ravel()  # the floor where pos < 0
        li, sh = np.divmod((np.maximum(pos, 0) * (mant != 0)).ravel(), B)
        K = max(self.f + 1, int(li.max()) + 4)
        if K > self.kmax:
            raise OverflowError("the fixed point's integer part is full")
        z = np.zeros((K, mant.size), dtype=np.int64)
        e = np.arange(mant.size)
        z[li, e] = (w & mask) << sh
        z[li + 1, e] = ((w >> B) & mask) << sh
        z[li + 2, e] = (w >> 2 * B) << sh
        return self.norm(z.reshape(K, *mant.shape))

    def ints(self, z: _Limbs) -> _Ints:
        """The values times 2**F, as Python ints."""
        B, K = self.B, len(z)
        pairs = [z[k] + (z[k + 1] << B) if k + 1 < K else z[k] for k in range(0, K, 2)]
        v: _Ints = pairs[-1].astype(object)
        for pair in reversed(pairs[:-1]):
            v = (v << 2 * B) + pair.astype(object)
        return v

    def bound(self, z: _Limbs) -> int:
        """An upper bound of the inf-norm of the value, in units of 2**-F."""
        top = np.abs((z[-1] << self.B) + z[-2]) + 2
        return int(top.sum(axis=1).max()) << self.B * (len(z) - 2)


def _magnitudes(mant: _Limbs, ex: _Limbs) -> tuple[_Limbs, _Limbs]:
    """(d, est): a power-of-two balancing ``D = diag(2**d)`` bringing the largest entries
    of each row and column of :math:`D^{-1}AD` closer (three Jacobi sweeps of max-plus
    balancing, in integers) and an estimate of log2 of the entries of :math:`e^{D^{-1}AD}`
    from the heaviest path between two indices (``_NEG`` where none leads: exactly 0)."""
    n = len(mant)  # A = mant * 2**ex, |mant| in [2**52, 2**53)
    w = np.where((mant != 0) & ~np.eye(n, dtype=bool), ex + 52, _NEG)  # floor(log2 |A|)
    d = np.zeros(n, dtype=np.int64)
    for _ in range(3):
        row, col = (w + d).max(axis=1), (w - d[:, None]).max(axis=0)
        d = np.where((row > _NEG // 2) & (col > _NEG // 2),
                     np.clip((d + (row - col) // 2) // 2, -512, 512), d)
    wb = w + d - d[:, None]  # < _NEG // 2 where a is 0
    est = np.where(np.eye(n, dtype=bool), 0, wb)
    cur = wb
    for k in range(2, n):  # the heaviest paths of k steps, less log2(k!)
        cur = (cur[:, :, None] + wb[None, :, :]).max(axis=1) - (k - 1).bit_length()
        est = np.maximum(est, cur)
    return d, est


@functools.cache
def _plan(logn: int, bits: int, coef_bits: int) -> tuple[int, int, int]:
    """(s, N, q): squarings, Taylor degree and block size that need the fewest products
    for :math:`\\|A\\|_\\infty < 2^{logn}`, the series' tail below 2**-(bits + 1)."""
    best = (math.inf, 0, 0, 0)
    for s in range(max(0, logn), max(0, logn) + 12):
        j = s - logn  # ||A / 2**s|| < 2**-j
        N, fact = 1, 2
        while fact << (j * (N + 1)) < 1 << (bits + 2):  # fact = (N + 1)!
            N += 1
            fact *= N + 1
        for q in range(1, 9):
            if N**q >= 1 << coef_bits:
                break
            cost = s + min(q, N) - 1 + 1.3 * (N // q)
            if cost < best[0]:
                best = (cost, s, N, q)
    return best[1], best[2], best[3]


@functools.cache
def _horner(N: int, q: int) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """The integer coefficients of the powers :math:`X^0..X^q` in the terms of
    :func:`_taylor`, and the divisors: rows ``B_0..B_m``, then ``U_0..U_{m-1}``."""
    m = N // q
    coef = np.zeros((2 * m + 1, min(q, N) + 1), dtype=np.int64)
    den = np.zeros((2 * m + 1, 1, 1), dtype=np.int64)
    for j in range(m + 1):
        hi = min(j * q + q - 1, N)
        for i in range(hi - j * q + 1):
            coef[j, i] = math.prod(range(j * q + i + 1, hi + 1))
        den[j] = math.prod(range(j * q + 1, hi + 1))
    for j in range(m):
        coef[m + 1 + j, q] = 1
        den[m + 1 + j] = math.prod(range(j * q + 1, j * q + q + 1))
    coef.flags.writeable = den.flags.writeable = False
    return coef, den


def _taylor(fx: _Fixed, x: _Limbs, N: int, q: int) -> _Limbs:
    """:math:`\\sum_{k \\le N} X^k / k!` by Horner's rule in :math:`X^q` over blocks of
    ``q`` terms (Paterson-Stockmeyer): :math:`R_j = B_j + U_j R_{j+1}`, the terms
    :math:`B_j = \\sum_i X^i (jq)!/(jq+i)!` and :math:`U_j = X^q (jq)!/(jq+q)!` each a
    combination with integer coefficients and one integer division, all at once."""
    n = x.shape[1]
    pw = [np.zeros((fx.f + 1, n, n), dtype=np.int64), x]
    pw[0][fx.f] = np.eye(n, dtype=np.int64)
    for _ in range(2, min(q, N) + 1):
        pw.append(fx.mul(pw[-1], x))
    coef, den = _horner(N, q)
    stack = np.zeros((len(pw), max(len(p) for p in pw), n, n), dtype=np.int64)
    for i, p in enumerate(pw):
        stack[i, :len(p)] = p
    comb = (coef @ stack.reshape(len(pw), -1)).reshape(len(coef), *stack.shape[1:])
    terms = fx.div(fx.carry(comb.transpose(1, 0, 2, 3)), den)
    m = N // q
    r = terms[:, m]
    for j in range(m - 1, -1, -1):
        r = fx.mul(terms[:, m + 1 + j], r, add=terms[:, j])
    return r



def _mp_expm(a: Array) -> Array:
    import mpmath  # (pure Python: the same doubles everywhere too)

    with mpmath.workdps(DPS):
        return np.array(mpmath.expm(mpmath.matrix(a.tolist())).tolist(), dtype=np.float64) + 0.0


def expm(a: npt.ArrayLike) -> Array:
    """:math:`e^{A}` of a square matrix ``a``, the same doubles on every machine.

    Parameters
    ----------
    a : array_like
        Finite square matrix.

    Returns
    -------
    numpy.ndarray
        :math:`e^{A}`, each entry within 10**-:data:`DPS` relative of the exact value
        before its rounding to double (so correctly rounded but within 10**-DPS of a tie),
        or exactly 0 where no path of nonzero entries of ``a`` leads; an entry that
        cancels to (nearly) zero gets the fixed point's absolute accuracy only. (If the
        balanced ``a`` has a norm beyond 2**32 or :math:`e^{A}` is far beyond double
        range: mpmath's scaling and squaring at DPS digits, as before.)
    """
    arr = np.asarray(a, dtype=np.float64)
    n = arr.shape[0]
    if not np.any(arr):
        return np.eye(n)
    mant, ex = _split(arr)
    d, est = _magnitudes(mant, ex)
    scale = d[None, :] - d[:, None]
    with np.errstate(over="ignore"):
        norm = max(math.fsum(r) for r in np.abs(np.ldexp(arr, scale)).tolist())
    if not norm < 2.0**32:
        return _mp_expm(arr)
    logn = math.frexp(norm)[1]
    reach = est > _NEG // 2
    # the spread of magnitudes, the error bound's factor and ~1 bit lost per squaring
    bits = (_REL_BITS + int(est.max() - est[reach].min()) + (256 * n).bit_length() + 4
            + max(0, logn + 1))
    extra, tries = 8, 0
    while True:
        try:
            fx = _Fixed(n, bits, extra)
            s, N, q = _plan(logn, fx.F, fx.coef_bits)
            y = _taylor(fx, fx.place(mant, ex + scale + fx.F - s), N, q)
            err = 16 * n * (q + N // q + 2)  # in units of 2**-F, inf-norm (generous)
            for _ in range(s):
                err = ((2 * fx.bound(y) + err) * err >> fx.F) + 2 * n + 1
                y = fx.mul(y, y)
        except OverflowError:  # the integer part needs more limbs
            if extra > 256:
                return _mp_expm(arr)
            extra *= 4
            continue
        v = fx.ints(y)
        need = err << _REL_BITS
        small = [m for m, r in zip(np.abs(v).ravel().tolist(), reach.ravel().tolist(),
                                   strict=True) if r and m < need]
        tries += 1
        if not small or tries == 5 or bits > 2000:
            break  # else more bits: what the smallest lacks (twice as many for a 0)
        least = min(small)
        bits = fx.F + 9 + need.bit_length() - least.bit_length() if least else 2 * fx.F
    return _round(v, -scale - fx.F)
