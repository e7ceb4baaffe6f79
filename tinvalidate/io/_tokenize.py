"""Compiled tokenizer: the table readers' fast path at disk speed (``tinvalidate[fast]``).

One numba kernel (``_tables``) passes over the mapped file's bytes, splits each selected
line into fields, checks the record layout (field counts, number syntax, fort.14 node
numbers) and converts the numbers, with no copy of the text; the fort.14 body is two such
tables (nodes, elements) whose corners numpy then checks. The usual field, an unsigned
integer, is read in the kernel's loop itself (a call per field cost 4x the parse). Floats
are converted exactly, so every value equals Python's ``float()`` of its token bit for bit:
Clinger's fast path (integer mantissa below 2**53 and a power of ten within 22) and
otherwise the Eisel-Lemire algorithm (Lemire, "Number parsing at a gigabyte per second",
Software: Practice and Experience 51(8), 2021; the reference implementation is fast_float's
``compute_float``) with a 128-bit table of powers of five built here with Python's exact
integers. The rare token neither handles (more than 19 significant digits, a power of ten
beyond the table, a subnormal or overflowing value) is handed to ``float()``.

Anything the kernel does not accept - a short or blank line, a field that is not a plain
decimal number (``nan``, ``inf``, hex, a stray byte), in integer tables any non-integer field -
makes it answer None, and the caller runs the byte-mask path, which gives the same arrays on
valid input and names the bad line (``file:line: problem``) on invalid input. So the fast path
accepts a subset of what the slow path accepts, with identical values; tests fuzz both.

Without numba, or for small tables (``FAST_MIN_LINES`` in ``_text``), this module is never
compiled, so small meshes pay neither numba's import nor a JIT compile.
"""

from __future__ import annotations

import hashlib
import math
import os
import sys

import numpy as np

from .._fast import HAVE_NUMBA, njit

# With numba's on-disk cache cold, compiling these kernels costs ~3 s CPU once, which a read
# wins back only on large files: smaller ones then take pandas' path (the first run after
# install costs about a warm run; issue 22) and the cache fills on the first large file.
COLD_COMPILE_BYTES = 300 << 20
# Powers of ten the Eisel-Lemire table covers; mesh files use a few dozen around zero.
Q_MIN, Q_MAX = -64, 64
# Most tokens the kernel may hand to Python's float() per table before giving up on it.
MAX_SLOW_FRACTION = 1 / 64


def _powers_of_five() -> np.ndarray:
    """(Q_MAX - Q_MIN + 1, 2) uint64: the 128-bit normalised approximation of 5**q, high and
    low word, as fast_float generates it: truncated for q >= 0, and for q < 0 the quotient
    of a large power of two by 5**-q plus one (an upper bound), truncated to 128 bits."""
    rows = []
    for q in range(Q_MIN, Q_MAX + 1):
        if q >= 0:
            c = 5**q
            while c < (1 << 127):
                c <<= 1
            while c >= (1 << 128):
                c >>= 1
        else:
            p5 = 5**-q
            z = p5.bit_length()
            b = 2 * z + 128
            c = (1 << b) // p5 + 1
            while c >= (1 << 128):
                c >>= 1
        rows.append((c >> 64, c & 0xFFFFFFFFFFFFFFFF))
    return np.array(rows, dtype=np.uint64)


_POW5 = _powers_of_five()
_POW10 = np.array([10.0**k for k in range(23)])  # exact doubles (10**22 < 2**53 * 2**22)


@njit(cache=True, nogil=True)
def _mul128(a, b):  # pragma: no cover - compiled
    """High and low 64-bit words of the 128-bit product of uint64 ``a`` and ``b``."""
    m32 = np.uint64(0xFFFFFFFF)
    s32 = np.uint64(32)
    a0, a1 = a & m32, a >> s32
    b0, b1 = b & m32, b >> s32
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> s32) + (p01 & m32) + (p10 & m32)
    hi = p11 + (p01 >> s32) + (p10 >> s32) + (mid >> s32)
    lo = (mid << s32) | (p00 & m32)
    return hi, lo


@njit(cache=True, nogil=True)
def _eisel_lemire(w, q, pow5):  # pragma: no cover - compiled
    """The double nearest ``w * 10**q`` (w a nonzero uint64), or -1.0 when the algorithm
    cannot decide (the caller then asks Python's float)."""
    one = np.uint64(1)
    lz = 0
    t = w
    while (t & np.uint64(0x8000000000000000)) == 0:
        t <<= one
        lz += 1
    w = t
    idx = q - Q_MIN
    hi, lo = _mul128(w, pow5[idx, 0])
    mask = np.uint64(0x1FF)
    if (hi & mask) == mask:
        hi2, _lo2 = _mul128(w, pow5[idx, 1])
        lo_new = lo + hi2
        if lo_new < lo:
            hi += one
        lo = lo_new
        if (hi & mask) == mask and lo == np.uint64(0xFFFFFFFFFFFFFFFF):
            return -1.0  # cannot decide with 128 bits
    upper = np.int64(hi >> np.uint64(63))
    shift = np.uint64(upper + 9)
    mant = hi >> shift
    power2 = ((152170 + 65536) * q >> 16) + 63 + upper - lz + 1023
    if power2 <= 0:
        return -1.0  # subnormal: rare, left to Python
    if lo <= one and -4 <= q <= 23 and (mant & np.uint64(3)) == one and (mant << shift) == hi:
        mant &= ~one  # exactly halfway: round to even
    mant += mant & one
    mant >>= one
    if mant >= (np.uint64(2) << np.uint64(52)):
        mant = one << np.uint64(52)
        power2 += 1
    if power2 >= 2047:
        return -1.0  # overflow: Python says inf, the reader then names the line
    return math.ldexp(np.float64(mant), power2 - 1075)  # exact: mant < 2**53, normal range


@njit(cache=True, nogil=True)
def _defer(slow, n_slow, r, k, t0, p):  # pragma: no cover - compiled
    """Note token ``t0:p`` of row ``r``, column ``k`` for Python's float(); the new count,
    or -1 when the list is full (too many hard tokens: the caller gives up)."""
    if n_slow >= slow.shape[0]:
        return -1
    slow[n_slow, 0] = r
    slow[n_slow, 1] = k
    slow[n_slow, 2] = t0
    slow[n_slow, 3] = p
    return n_slow + 1


@njit(cache=True, nogil=True)
def _at(buf, p, e):  # pragma: no cover - compiled
    """``buf[p]``, or a blank at and beyond the line's end ``e`` (one load and no branch on
    ``p == e`` in the callers' tests: the form numba compiles to the fastest code)."""
    return buf[p] if p < e else np.uint8(32)


@njit(cache=True, nogil=True, inline="always")
def _digits(buf, p, e, w):  # pragma: no cover - compiled
    """Read the decimal digits from ``buf[p]`` into ``w``: ``(end, byte after, w)``."""
    c = _at(buf, p, e)
    while np.uint8(c - 48) < 10:
        w = w * np.uint64(10) + np.uint64(c - 48)
        p += 1
        c = _at(buf, p, e)
    return p, c, w


@njit(cache=True, nogil=True)
def _number(buf, p, e, is_comment, pow5, pow10):  # pragma: no cover - compiled
    """Parse the field starting at ``buf[p]`` (not blank) up to ``e``: ``(end, code,
    value)`` with code 0 an integer literal whose value is exact (below 2**53), 1 a decimal
    converted exactly, 2 a decimal left to Python's float, -1 not a plain decimal number.

    The usual field (at most 19 digits) is read in one pass with no per-digit bookkeeping;
    a longer one is read again by ``_long_number``, which keeps 19 significant digits."""
    t0 = p
    c = buf[p]
    neg = c == 45  # -
    if neg or c == 43:  # +
        p += 1
    i0 = p
    p, c, w = _digits(buf, p, e, np.uint64(0))
    n_int = p - i0
    if c <= 32 or is_comment[c]:  # an integer literal, the usual field
        if n_int == 0:
            return p, -1, 0.0
        if n_int > 19:
            return _long_number(buf, t0, e, pow5, pow10)
        if w >= np.uint64(1) << np.uint64(53):
            return p, 2, 0.0
        v = np.float64(w)
        return p, 0, -v if neg else v
    n_frac = 0
    if c == 46:  # .
        p += 1
        f0 = p
        p, c, w = _digits(buf, p, e, w)
        n_frac = p - f0
    if n_int + n_frac == 0:
        return p, -1, 0.0
    exp10 = 0
    if c == 101 or c == 69 or c == 100 or c == 68:  # e E d D
        p += 1
        c = _at(buf, p, e)
        eneg = c == 45
        if eneg or c == 43:
            p += 1
            c = _at(buf, p, e)
        e0 = p
        while np.uint8(c - 48) < 10:
            if exp10 < 100000:
                exp10 = exp10 * 10 + (c - 48)
            p += 1
            c = _at(buf, p, e)
        if p == e0:
            return p, -1, 0.0
        if eneg:
            exp10 = -exp10
    if c > 32 and not is_comment[c]:
        return p, -1, 0.0  # a stray byte inside the field
    if n_int + n_frac > 19:
        return _long_number(buf, t0, e, pow5, pow10)
    v = _decimal(w, exp10 - n_frac, neg, pow5, pow10)
    return p, 2 if np.isnan(v) else 1, v


@njit(cache=True, nogil=True, inline="always")
def _decimal(w, q, neg, pow5, pow10):  # pragma: no cover - compiled
    """``(-1)**neg * w * 10**q`` exactly, or NaN when it needs Python's float."""
    if w == 0:
        return -0.0 if neg else 0.0
    if w < (np.uint64(1) << np.uint64(53)) and -22 <= q <= 22:  # Clinger: one exact operation
        v = np.float64(w) * pow10[q] if q >= 0 else np.float64(w) / pow10[-q]
        return -v if neg else v
    if Q_MIN <= q <= Q_MAX:
        v = _eisel_lemire(w, q, pow5)
        if v >= 0:
            return -v if neg else v
    return np.nan


@njit(cache=True, nogil=True, inline="always")
def _long_digits(buf, p, e, w, nd, drop, exp10, frac):  # pragma: no cover - compiled
    """``_long_number``'s digit run from ``buf[p]``: the first 19 significant digits into
    ``w`` (``nd`` of them), the rest counted in ``drop``; ``exp10`` follows the digits after
    the point (``frac``) and the dropped ones before it. Returns (end, w, nd, drop, exp10)."""
    ten = np.uint64(10)
    while p < e and 48 <= buf[p] <= 57:
        d = np.uint64(buf[p] - 48)
        if nd > 0 or d != 0:
            if nd < 19:
                w = w * ten + d
                nd += 1
                if frac:
                    exp10 -= 1
            else:
                drop += 1
                if not frac:
                    exp10 += 1
        elif frac:
            exp10 -= 1
        p += 1
    return p, w, nd, drop, exp10


@njit(cache=True, nogil=True)
def _long_number(buf, p, e, pow5, pow10):  # pragma: no cover - compiled
    """``_number`` for a field of more than 19 digits (leading zeros count): the first 19
    significant digits are kept and the field goes to Python's float when any is dropped."""
    neg = False
    if buf[p] == 45 or buf[p] == 43:
        neg = buf[p] == 45
        p += 1
    w = np.uint64(0)
    nd = 0  # significant digits kept in w (at most 19: w stays below 2**64)
    drop = 0  # significant digits beyond those
    exp10 = 0
    is_int = True
    p, w, nd, drop, exp10 = _long_digits(buf, p, e, w, nd, drop, exp10, False)
    if p < e and buf[p] == 46:
        is_int = False
        p, w, nd, drop, exp10 = _long_digits(buf, p + 1, e, w, nd, drop, exp10, True)
    if p < e and (buf[p] == 101 or buf[p] == 69 or buf[p] == 100 or buf[p] == 68):
        is_int = False
        p += 1
        eneg = False
        if p < e and (buf[p] == 45 or buf[p] == 43):
            eneg = buf[p] == 45
            p += 1
        ev = 0
        while p < e and 48 <= buf[p] <= 57:
            if ev < 100000:
                ev = ev * 10 + (buf[p] - 48)
            p += 1
        exp10 += -ev if eneg else ev
    if drop > 0:
        return p, 2, 0.0
    if is_int:
        if w >= np.uint64(1) << np.uint64(53):
            return p, 2, 0.0
        v = np.float64(w)
        return p, 0, -v if neg else v
    v = _decimal(w, exp10, neg, pow5, pow10)
    return p, 2 if np.isnan(v) else 1, v


@njit(cache=True, nogil=True)
def _tables(buf, starts, ends, lines, min_cols, max_cols, is_comment, skip_first,
            integer, numbered, pow5, pow10, out, pad, counts, slow,
            base):  # pragma: no cover - compiled
    """Parse ``lines`` of ``buf`` into ``out`` (padded with ``pad``) and ``counts``.

    Returns the number of fields left for Python (their row, column, start and end in
    ``slow``), or -1 when a line does not fit: too few fields, a field that is not a
    decimal number (an integer below 2**53 in ``integer`` tables), or too many slow fields.
    ``out`` is float64, or int64 for ``integer`` tables whose values the caller wants as
    integers (no field is then left for Python). In a ``numbered`` table each line's first
    field is an integer literal, ``base[0]`` plus the row, and is not stored: the fields
    after it fill ``out`` and ``counts`` (fort.14 node numbers); ``base[1] == 0`` says the
    first line sets ``base[0]``.
    """
    n_slow = 0
    for r in range(lines.shape[0]):
        li = lines[r]
        p = starts[li]
        e = ends[li]
        k = -1 if numbered else 0
        first = skip_first
        while p < e:
            c = buf[p]
            if c <= 32:
                p += 1
                continue
            if is_comment[c]:
                break
            if first:  # a leading card (ND, E3T): any run of non-blank bytes
                c = _at(buf, p, e)
                while c > 32 and not is_comment[c]:
                    p += 1
                    c = _at(buf, p, e)
                first = False
                continue
            t0 = p
            v = 0  # the usual field, an unsigned integer of at most 15 digits, read here
            while p - t0 < 15 and np.uint8(c - 48) < 10:
                v = v * 10 + (c - 48)
                p += 1
                c = _at(buf, p, e)
            if p > t0 and (c <= 32 or is_comment[c]):
                code, val = 0, np.float64(v)
            else:
                p, code, val = _number(buf, t0, e, is_comment, pow5, pow10)
            if code < 0 or (integer and code != 0):
                return -1
            if k < 0:  # the line's number
                if code != 0:
                    return -1
                if base[1] == 0:
                    base[0] = np.int64(val) - r
                    base[1] = 1
                elif np.int64(val) != base[0] + r:
                    return -1
            elif k < max_cols:
                if code == 2:
                    n_slow = _defer(slow, n_slow, r, k, t0, p)
                    if n_slow < 0:
                        return -1
                    val = np.nan
                out[r, k] = val + 0.0 if integer else val
            k += 1
        if k < min_cols:
            return -1
        counts[r] = k
        for j in range(k, max_cols):
            out[r, j] = pad
    return n_slow


_CACHED: dict[str, bool] = {}


def _cache_index(kernel) -> str | None:
    """Where numba's on-disk cache keeps ``kernel``'s index, found as numba's locators find
    it (``NUMBA_CACHE_DIR``, else ``__pycache__`` beside this file) but without importing
    numba; None when that is not where numba looks (no writable ``__pycache__``)."""
    fn = kernel.py_func
    src = os.path.abspath(fn.__code__.co_filename)
    name = (f"{fn.__module__.rsplit('.', 1)[-1]}.{fn.__qualname__}-"
            f"{fn.__code__.co_firstlineno}.py{sys.version_info[0]}{sys.version_info[1]}.nbi")
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        folder = os.path.dirname(src)
        sub = f"{os.path.basename(folder)}_{hashlib.sha1(folder.encode()).hexdigest()}"
        return os.path.join(user, sub, name)
    tree = os.path.join(os.path.dirname(src), "__pycache__")  # numba's choice when writable
    return os.path.join(tree, name) if os.access(tree, os.W_OK) else None


def ready(kernel, nbytes: int) -> bool:
    """Whether to run ``kernel`` on a file of ``nbytes``: numba is installed and the kernel
    is in numba's on-disk cache or the file is large enough to pay for compiling it
    (``TINVALIDATE_NUMBA=1`` forces the kernels, ``0`` turns them off, as in ``_fast``).
    A kernel whose cache index file is absent is cold without asking numba (whose import
    alone costs 0.2-0.4 s, more than pandas' path saves on a mid-size file)."""
    env = os.environ.get("TINVALIDATE_NUMBA")
    if not HAVE_NUMBA or env == "0":
        return False
    if env == "1" or nbytes >= COLD_COMPILE_BYTES:
        return True
    name = kernel.__name__
    if name not in _CACHED:
        index = _cache_index(kernel)
        if index is not None and not os.path.exists(index):
            _CACHED[name] = False
            return False
        try:  # numba's cache index (private API, as _fast.kernels_cached); doubt = warm
            _CACHED[name] = bool(kernel.compile()._cache._cache_file._load_index())
        except Exception:  # pragma: no cover - another numba layout
            _CACHED[name] = True
    return _CACHED[name]


def _comment_table(comments: bytes) -> np.ndarray:
    is_comment = np.zeros(256, np.bool_)
    for c in comments:
        is_comment[c] = True
    return is_comment


def table(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray, lines: np.ndarray,
          min_cols: int, max_cols: int, comments: bytes, skip_first: bool,
          integer: bool) -> tuple[np.ndarray, np.ndarray] | None:
    """``(values, counts)`` as ``LineFile.table`` returns them, or None when the kernel
    does not accept every line (or numba is not ``ready``): the caller's path then runs."""
    got = _table(buf, starts, ends, lines, min_cols, max_cols, comments, skip_first, integer)
    return None if got is None else got[:2]


def _table(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray, lines: np.ndarray,
           min_cols: int, max_cols: int, comments: bytes, skip_first: bool, integer: bool,
           as_int: bool = False, numbered: int | None = None, out: np.ndarray | None = None,
           counts: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, int] | None:
    """``table`` and the first line's number (``numbered``: None when the lines carry no
    number, else the first line's if known, or -1 for the kernel to take it; see
    ``_tables``); ``as_int`` (integer tables) gives the values as int64, padded with -1.
    ``out`` and ``counts`` may be given (a reused buffer: memory touched again at once
    costs a tenth of fresh pages on these machines)."""
    if len(buf) == 0 or not ready(_tables, len(buf)):
        return None
    n = len(lines)
    if out is None:
        out = np.empty((n, max_cols), np.int64 if as_int else np.float64)
    if counts is None:
        counts = np.empty(n, np.int64)
    pad = np.int64(-1) if as_int else np.nan
    n_slow = 0 if as_int else int(n * max_cols * MAX_SLOW_FRACTION) + 16
    slow = np.empty((n_slow, 4), np.int64)
    base = np.array([-1 if numbered is None else numbered, numbered not in (None, -1)],
                    np.int64)
    got = _tables(buf, starts, ends, np.ascontiguousarray(lines, np.int64), min_cols,
                  max_cols, _comment_table(comments), skip_first, integer or as_int,
                  numbered is not None, _POW5, _POW10, out, pad, counts, slow, base)
    if got < 0 or not _python_floats(buf, slow[:got], out):
        return None
    return out, counts, int(base[0])


# fort.14 body tables are read in blocks of this many lines into reused buffers
BODY_CHUNK = 1 << 20


def _block_ranges(n: int, start: int) -> list[tuple[int, int]]:
    """Runs of whole BODY_CHUNK blocks from line ``start`` to ``n``, one per thread."""
    from .. import _threads

    n_blocks = -(-(n - start) // BODY_CHUNK)
    if n_blocks <= 0:
        return []
    return [(start + a * BODY_CHUNK, min(n, start + b * BODY_CHUNK))
            for a, b in _threads.ranges(n_blocks, _threads.count(n))]


def fort14_body(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray, first: int, n_p: int,
                ne: int) -> tuple[np.ndarray, int, np.ndarray, np.ndarray] | None:
    """``(vertices, first node number, element labels, corner positions)`` of the usual
    fort.14 body (node numbers consecutive, triangles only, every corner defined; ``!`` and
    ``=`` start comments), or None for anything else, which the reader's general path then
    reads and reports. ``vertices`` is ``(x, y, -depth)`` and the corners are written in
    place, block by block: no table of all fields, no copy. Runs of blocks go to threads of
    their own (``_threads``; the kernel releases the GIL), each with its own buffers; the
    first node block goes first, as it gives the node numbering the others check."""
    if len(buf) == 0 or not ready(_tables, len(buf)):
        return None
    from .. import _threads

    verts = np.empty((n_p, 3))
    label0 = -1

    def nodes(lo: int, hi: int) -> int | None:
        """Node lines ``lo:hi`` into ``verts``; the node number of line 0 (the first block
        finds it, the others check theirs against it), None when the path gives up."""
        counts = np.empty(min(hi - lo, BODY_CHUNK), np.int64)
        base = label0
        for c0 in range(lo, hi, BODY_CHUNK):
            c1 = min(c0 + BODY_CHUNK, hi)
            got = _table(buf, starts, ends, np.arange(first + c0, first + c1), 3, 3, b"!=",
                         False, False, numbered=-1 if c0 == 0 else base + c0,
                         out=verts[c0:c1], counts=counts[:c1 - c0])
            if got is None:
                return None
            if c0 == 0:
                base = got[2]
        return base

    if n_p:
        label0 = nodes(0, min(BODY_CHUNK, n_p))
        if label0 is None or None in _threads.run(nodes, _block_ranges(n_p, BODY_CHUNK)):
            return None
    np.negative(verts[:, 2], out=verts[:, 2])  # z = -depth, exact
    elabels = np.empty(ne, np.int64)
    conn = np.empty((ne, 3), np.int64)
    e0 = first + n_p

    def elements(lo: int, hi: int) -> bool:
        block = np.empty((min(hi - lo, BODY_CHUNK), 5), np.int64)
        counts = np.empty(len(block), np.int64)
        for c0 in range(lo, hi, BODY_CHUNK):
            c1 = min(c0 + BODY_CHUNK, hi)
            got = _table(buf, starts, ends, np.arange(e0 + c0, e0 + c1), 5, 5, b"!=", False,
                         True, as_int=True, out=block[:c1 - c0], counts=counts[:c1 - c0])
            if got is None:
                return False
            el = got[0]
            if not (el[:, 1] == 3).all():
                return False
            elabels[c0:c1] = el[:, 0]
            part = conn[c0:c1]
            np.subtract(el[:, 2:5], label0, out=part)
            if not (part.min() >= 0 and part.max() < n_p):
                return False
        return True

    if ne and not all(_threads.run(elements, _block_ranges(ne, 0))):
        return None
    return verts, label0, elabels, conn


def _python_floats(buf: np.ndarray, slow: np.ndarray, out: np.ndarray) -> bool:
    """Convert the fields the kernel left to Python's float; False on a non-finite value
    (an overflow, which the slow path reports at its line)."""
    for r, k, a, b in slow.tolist():
        v = float(bytes(buf[a:b]).replace(b"d", b"e").replace(b"D", b"e"))
        if not np.isfinite(v):
            return False
        out[r, k] = v
    return True


@njit(cache=True, nogil=True)
def _count_lines(buf, lo, hi):  # pragma: no cover - compiled
    """Newlines in ``buf[lo:hi]``."""
    n = 0
    for i in range(lo, hi):
        n += buf[i] == 10
    return n


@njit(cache=True, nogil=True)
def _line_bounds(words, buf, lo, hi, k, starts, ends):  # pragma: no cover - compiled
    """The end (its newline) of every line whose newline is in ``buf[lo:hi]``, from line
    ``k`` on, and the start of each but the first (``line_bounds`` sets that one: it may
    begin in an earlier range). ``lo`` is a multiple of 8; ``words`` is ``buf``'s head
    viewed as uint64, tested eight bytes at a time for a newline (the classic has-zero-byte
    test on the word xor ``0x0A..0A``), so a line costs ~ its length / 8."""
    ones = np.uint64(0x0101010101010101)
    highs = np.uint64(0x8080808080808080)
    newlines = np.uint64(0x0A0A0A0A0A0A0A0A)
    s = -1
    w_hi = min(hi, 8 * words.shape[0]) // 8
    for i in range(lo // 8, w_hi):
        x = words[i] ^ newlines
        if (x - ones) & ~x & highs:
            for j in range(8 * i, 8 * i + 8):
                if buf[j] == 10:
                    starts[k] = s
                    ends[k] = j
                    k += 1
                    s = j + 1
    for j in range(max(lo, 8 * w_hi), hi):
        if buf[j] == 10:
            starts[k] = s
            ends[k] = j
            k += 1
            s = j + 1


def line_bounds(buf: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(starts, ends)`` of the lines of ``buf`` as ``LineFile`` defines them (a last line
    without a newline counts), or None when numba is not ``ready``. Counted and found on
    byte ranges one thread each (``_threads``); a line's start is the byte after the
    newline before it, so the first line of each range is set once all are done."""
    if not ready(_line_bounds, len(buf)):
        return None
    from .. import _threads

    size = len(buf)
    n_words = size // 8  # ranges start on a word: lo is a multiple of 8
    ranges = [(8 * a, 8 * b if b < n_words else size) for a, b in
              _threads.ranges(n_words, _threads.count(size // 64))]  # lines: 40-70 bytes
    per = _threads.run(_count_lines, [(buf, lo, hi) for lo, hi in ranges])
    n_nl = int(sum(per))
    last = size > 0 and buf[size - 1] != 10
    n = n_nl + last
    starts = np.empty(n, np.int64)
    ends = np.empty(n, np.int64)
    first = np.cumsum([0, *per])
    words = buf[:size // 8 * 8].view(np.uint64)
    _threads.run(_line_bounds, [(words, buf, lo, hi, int(first[i]), starts, ends)
                                for i, (lo, hi) in enumerate(ranges)])
    for k in first[:-1]:  # each range's first line (a range may hold no newline: k repeats)
        if k < n:
            starts[k] = 0 if k == 0 else ends[k - 1] + 1
    if last:
        starts[n - 1] = 0 if n == 1 else ends[n - 2] + 1
        ends[n - 1] = size
    return starts, ends
