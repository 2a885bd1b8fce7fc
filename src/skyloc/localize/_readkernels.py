"""The range-log reader's numba kernels (:mod:`skyloc.localize.rangelog` calls them; their references are there,
but the scanner's, :func:`_scan_kernel_reference`, which is here).

One pass each over a block's bytes or a record batch's column buffers: count line ends, scan a
plain block into records (Clinger's fast path for the numbers), check and fill a pyarrow batch,
number a string column, write the node ids. No state; ``nogil`` (the reader's parse threads run
them at once); ``cache=True``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import cast

import numpy as np
from llvmlite import ir  # type: ignore[import-untyped]  # numba's own dependency, no stubs
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

N_ORIENTATIONS = 6  # registers R[0..5] of Tab. 7.1


@njit(cache=True, nogil=True)
def _fill_batch(rec, row0, line0, t, a, b, c, s, geo, alt0, o, ov, q, qv, gd, gdv, gh, ghv):
    """Check and write the records ``rec[row0:row0 + len(t)]`` of one record batch; False at the first failing row.

    The same yes/no as :func:`_usable` (finite values; range, altitude, precisions not negative;
    latitude, longitude in range; orientation a register 0..5 of Tab. 7.1) and the same records as
    :func:`_arrow_parse_reference`: the same IEEE operations (``z = alt - alt0``, ``+ 0.0`` turns
    -0.0 into 0.0), NaN for an absent or empty optional value, orientation -1. ``a, b, c`` are
    x, y, z of a local log, lat, lon, alt of a WGS84 one (``geo``: x, y are left to the caller).
    Optional columns come as (values, validity), empty arrays for an absent column / no empty value.
    """
    # written out per column with the presence tests hoisted: a helper returning (ok, value) per
    # optional value made the loop 10x slower (34 vs 3 ms per 500 000 rows)
    ho, hq, hd, hh = len(o) > 0, len(q) > 0, len(gd) > 0, len(gh) > 0
    for i in range(len(t)):
        ti, ai, bi, si = t[i], a[i], b[i], s[i]
        z = c[i] - alt0 if geo else c[i]
        if not (math.isfinite(ti) and math.isfinite(ai) and math.isfinite(bi) and math.isfinite(c[i])
                and math.isfinite(si)):
            return False
        if si < 0 or z < 0 or (geo and (abs(ai) > 90 or abs(bi) > 180)):
            return False
        oi = -1
        if ho and (len(ov) == 0 or ov[i]):
            x = o[i]
            # an integer (the reference's o == round(o)) register of Tab. 7.1
            if not (math.isfinite(x) and x == math.floor(x) and x >= 0 and x < N_ORIENTATIONS):
                return False
            oi = int(x)
        pq = hq and (len(qv) == 0 or qv[i])
        pd = hd and (len(gdv) == 0 or gdv[i])
        ph = hh and (len(ghv) == 0 or ghv[i])
        vq = q[i] if pq else math.nan
        vd = gd[i] if pd else math.nan
        vh = gh[i] if ph else math.nan
        if ((pq and not math.isfinite(vq)) or (pd and not (math.isfinite(vd) and vd >= 0))
                or (ph and not (math.isfinite(vh) and vh >= 0))):
            return False
        r = rec[row0 + i]
        r["line"] = line0 + row0 + i
        r["time"] = ti + 0.0
        if not geo:
            r["x"] = ai + 0.0
            r["y"] = bi + 0.0
        r["z"] = z + 0.0
        r["range"] = si + 0.0
        r["orientation"] = oi
        r["quality"] = vq + 0.0
        r["gamma_d"] = vd + 0.0
        r["gamma_h"] = vh + 0.0
    return True


@njit(cache=True, nogil=True)
def _key_hash(key, m):
    """SplitMix64's finalizer of a string's first 8 bytes (packed) and its length: its slot's hash."""
    h = key ^ (np.uint64(m) * np.uint64(0x9E3779B97F4A7C15))
    h = (h ^ (h >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    h = (h ^ (h >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return h ^ (h >> np.uint64(31))


@njit(cache=True, nogil=True)
def _rehash(keys, lens, k, size):
    """A table of ``size`` slots (a power of 2) holding the first ``k`` distinct strings (linear probing)."""
    slot = np.full(size, -1, np.int32)
    mask = np.uint64(size - 1)
    for u in range(k):
        s = _key_hash(keys[u], lens[u]) & mask
        while slot[s] >= 0:
            s = (s + np.uint64(1)) & mask
        slot[s] = u
    return slot


def _byte_typing(typingctx, arr, i):
    """``arr[i]`` for an index known to be >= 0 (and < len): without numba's test for a negative one.

    numba indexes with a signed integer as Python does (``arr[-1]`` is the last item): a compare,
    a conditional move and an add per byte read, a quarter of the scanner's time (the test is
    folded away for unsigned indices only, and mixing those with int64 makes float64 in numba).
    """
    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        return builder.load(cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]], wraparound=False))
    return arr.dtype(arr, types.intp), codegen


#: :func:`_byte_typing` as numba's intrinsic ``_byte(arr, i)`` (mypy would see the typing context as an argument)
_byte = cast("Callable[[np.ndarray, int], int]", intrinsic(_byte_typing))


def _word_typing(typingctx, arr, i):
    """The 8 bytes ``arr[i:i + 8]`` of a uint8 array (``i + 8 <= len``) as one uint64, ``arr[i]`` its lowest byte.

    One unaligned load: a node's first 8 bytes, its hash key, read once its end is known instead of
    gathered byte by byte while its end is searched.
    """
    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]], wraparound=False)
        word = builder.load(builder.bitcast(ptr, ir.IntType(64).as_pointer()), align=1)
        return word if sys.byteorder == "little" else builder.bswap(word)
    return types.uint64(arr, types.intp), codegen


#: :func:`_word_typing` as numba's intrinsic ``_word(arr, i)``
_word = cast("Callable[[np.ndarray, int], np.uint64]", intrinsic(_word_typing))


@njit(cache=True, nogil=True)
def _scan_kernel(octets, kinds, rec, line0, codes, spans, p10, max_digits, max_mantissa):
    """Parse, check and write the ``len(rec)`` lines of ``octets``; the number of distinct nodes, or -1.

    ``kinds[f]``: -1 for the node column, else the slot of :data:`_SCAN_SLOTS`. The checks and the
    records are those of :func:`_fill_batch` (z >= 0, range >= 0, precisions >= 0, orientation a
    register of Tab. 7.1; ``+ 0.0`` turns -0.0 into 0.0). Nodes are numbered in order of first
    appearance as :func:`_string_codes_kernel` numbers them (``spans``: each one's first bytes).

    The operations of :func:`_scan_kernel_reference` (the test compares them), less work per byte:
    the block's bytes are read by :func:`_byte` (every index here is >= 0), the byte after a field
    is the one its scan stopped at (not read again), a node's key (its first 8 bytes) is one load
    (:func:`_word`) once its end is found, the previous row's node is kept in registers.
    """
    n, nf, end = len(rec), len(kinds), len(octets)
    vals = np.empty(9)  # by slot of _SCAN_SLOTS
    pres = np.zeros(9, np.bool_)
    size = 1024
    slot = np.full(size, -1, np.int32)
    mask = np.uint64(size - 1)
    keys = np.empty(n, np.uint64)
    lens = np.empty(n, np.int64)
    k = 0
    pos = 0
    if end == 0 or _byte(octets, end - 1) != 10:
        return -1
    # the last byte is a LF: every scan below stops at it, no other bound to test
    prev_key, prev_len, prev_code = np.uint64(0), 0, -1
    for i in range(n):
        if pos >= end:
            return -1
        code = -1
        for f in range(nf):
            stop = 10 if f == nf - 1 else 44  # LF after the last field, else a comma
            kind = kinds[f]
            if kind < 0:  # the node: printable ASCII but '"' and ','
                a = pos
                key = np.uint64(0)
                ch = _byte(octets, pos)
                while ch != stop:
                    if ch == 13 and stop == 10 and _byte(octets, pos + 1) == 10:
                        break  # CR LF
                    if ch < 32 or ch > 126 or ch == 34 or ch == 44:
                        return -1
                    pos += 1
                    ch = _byte(octets, pos)
                m = pos - a
                if a + 8 <= end:  # the key: the name's first 8 bytes, zeros after a shorter one
                    s = np.uint64(4 * min(m, 8))  # two shifts by 4m: one by 64 would be undefined
                    key = _word(octets, a) & (((np.uint64(1) << s) << s) - np.uint64(1))
                else:
                    for j in range(min(m, 8)):
                        key |= np.uint64(_byte(octets, a + j)) << np.uint64(8 * j)
                if m == 0:
                    return -1
                if m <= 8 and key == prev_key and m == prev_len:
                    code = prev_code  # a run of one node's ranges
                else:
                    h = _key_hash(key, m)
                    s = h & mask
                    while True:
                        u = slot[s]
                        if u < 0:
                            slot[s] = k
                            spans[k, 0], spans[k, 1] = a, pos
                            keys[k], lens[k] = key, m
                            code = k
                            k += 1
                            break
                        if keys[u] == key and lens[u] == m:
                            same = True
                            fa = spans[u, 0]
                            for j in range(8, m):
                                if _byte(octets, fa + j) != _byte(octets, a + j):
                                    same = False
                                    break
                            if same:
                                code = u
                                break
                        s = (s + np.uint64(1)) & mask
                    if 2 * k > size:  # grow: reinsert the distinct nodes
                        size *= 2
                        slot = _rehash(keys, lens, k, size)
                        mask = np.uint64(size - 1)
                    prev_key, prev_len, prev_code = key, m, code
            else:  # a number -?digits[.digits], or nothing in an optional column
                neg = _byte(octets, pos) == 45
                if neg:
                    pos += 1
                mant = 0
                digits = 0
                frac = 0
                ch = _byte(octets, pos)
                while 48 <= ch <= 57:
                    mant = mant * 10 + (ch - 48)
                    digits += 1
                    pos += 1
                    ch = _byte(octets, pos)
                if digits and ch == 46:
                    pos += 1
                    ch = _byte(octets, pos)
                    while 48 <= ch <= 57:
                        mant = mant * 10 + (ch - 48)
                        frac += 1
                        pos += 1
                        ch = _byte(octets, pos)
                    if frac == 0:
                        return -1
                    digits += frac
                if ch != stop and not (ch == 13 and stop == 10 and _byte(octets, pos + 1) == 10):
                    return -1  # not the field's end (a CR only as CR LF)
                if digits > max_digits or mant > max_mantissa:
                    return -1
                if digits == 0:
                    if neg or kind < 5:  # '-' alone, or a required value missing
                        return -1
                    pres[kind] = False
                else:
                    v = mant / p10[frac]  # one correctly rounded division (Clinger)
                    vals[kind] = -v if neg else v
                    pres[kind] = True
            pos += 2 if ch == 13 else 1  # the comma or line end (CR LF): ch, where the scan stopped
        t, x, y, z, s_ = vals[0], vals[1], vals[2], vals[3], vals[4]
        if s_ < 0 or z < 0:
            return -1
        oi = -1
        if pres[5]:
            o = vals[5]
            if not (o == math.floor(o) and o >= 0 and o < N_ORIENTATIONS):
                return -1
            oi = int(o)
        if (pres[7] and vals[7] < 0) or (pres[8] and vals[8] < 0):
            return -1
        r = rec[i]
        r["line"] = line0 + i
        r["time"] = t + 0.0
        r["x"] = x + 0.0
        r["y"] = y + 0.0
        r["z"] = z + 0.0
        r["range"] = s_ + 0.0
        r["orientation"] = oi
        r["quality"] = vals[6] + 0.0 if pres[6] else math.nan
        r["gamma_d"] = vals[7] + 0.0 if pres[7] else math.nan
        r["gamma_h"] = vals[8] + 0.0 if pres[8] else math.nan
        codes[i] = code
    return k if pos == end else -1


@njit(cache=True, nogil=True)
def _scan_kernel_reference(octets, kinds, rec, line0, codes, spans, p10, max_digits, max_mantissa):
    """:func:`_scan_kernel` as first written (numpy indexing): its oracle, the same results and refusals.

    Parse, check and write the ``len(rec)`` lines of ``octets``; the number of distinct nodes, or -1.

    ``kinds[f]``: -1 for the node column, else the slot of :data:`_SCAN_SLOTS`. The checks and the
    records are those of :func:`_fill_batch` (z >= 0, range >= 0, precisions >= 0, orientation a
    register of Tab. 7.1; ``+ 0.0`` turns -0.0 into 0.0). Nodes are numbered in order of first
    appearance as :func:`_string_codes_kernel` numbers them (``spans``: each one's first bytes).
    """
    n, nf, end = len(rec), len(kinds), len(octets)
    vals = np.empty(9)  # by slot of _SCAN_SLOTS
    pres = np.zeros(9, np.bool_)
    size = 1024
    slot = np.full(size, -1, np.int32)
    mask = np.uint64(size - 1)
    keys = np.empty(n, np.uint64)
    lens = np.empty(n, np.int64)
    k = 0
    pos = 0
    if end == 0 or octets[end - 1] != 10:
        return -1
    # the last byte is a LF: every scan below stops at it, no other bound to test
    for i in range(n):
        if pos >= end:
            return -1
        code = -1
        for f in range(nf):
            stop = 10 if f == nf - 1 else 44  # LF after the last field, else a comma
            kind = kinds[f]
            if kind < 0:  # the node: printable ASCII but '"' and ','
                a = pos
                key = np.uint64(0)
                ch = octets[pos]
                while ch != stop:
                    if ch == 13 and stop == 10 and octets[pos + 1] == 10:
                        break  # CR LF
                    if ch < 32 or ch > 126 or ch == 34 or ch == 44:
                        return -1
                    if pos - a < 8:
                        key |= np.uint64(ch) << np.uint64(8 * (pos - a))
                    pos += 1
                    ch = octets[pos]
                m = pos - a
                if m == 0:
                    return -1
                if i and m <= 8 and key == keys[codes[i - 1]] and m == lens[codes[i - 1]]:
                    code = codes[i - 1]  # a run of one node's ranges
                else:
                    h = _key_hash(key, m)
                    s = h & mask
                    while True:
                        u = slot[s]
                        if u < 0:
                            slot[s] = k
                            spans[k, 0], spans[k, 1] = a, pos
                            keys[k], lens[k] = key, m
                            code = k
                            k += 1
                            break
                        if keys[u] == key and lens[u] == m:
                            same = True
                            fa = spans[u, 0]
                            for j in range(8, m):
                                if octets[fa + j] != octets[a + j]:
                                    same = False
                                    break
                            if same:
                                code = u
                                break
                        s = (s + np.uint64(1)) & mask
                    if 2 * k > size:  # grow: reinsert the distinct nodes
                        size *= 2
                        slot = _rehash(keys, lens, k, size)
                        mask = np.uint64(size - 1)
            else:  # a number -?digits[.digits], or nothing in an optional column
                neg = octets[pos] == 45
                if neg:
                    pos += 1
                mant = 0
                digits = 0
                frac = 0
                ch = octets[pos]
                while 48 <= ch <= 57:
                    mant = mant * 10 + (ch - 48)
                    digits += 1
                    pos += 1
                    ch = octets[pos]
                if digits and ch == 46:
                    pos += 1
                    ch = octets[pos]
                    while 48 <= ch <= 57:
                        mant = mant * 10 + (ch - 48)
                        frac += 1
                        pos += 1
                        ch = octets[pos]
                    if frac == 0:
                        return -1
                    digits += frac
                if ch != stop and not (ch == 13 and stop == 10 and octets[pos + 1] == 10):
                    return -1  # not the field's end (a CR only as CR LF)
                if digits > max_digits or mant > max_mantissa:
                    return -1
                if digits == 0:
                    if neg or kind < 5:  # '-' alone, or a required value missing
                        return -1
                    pres[kind] = False
                else:
                    v = mant / p10[frac]  # one correctly rounded division (Clinger)
                    vals[kind] = -v if neg else v
                    pres[kind] = True
            pos += 1 + (octets[pos] == 13)  # the comma or line end (CR LF)
        t, x, y, z, s_ = vals[0], vals[1], vals[2], vals[3], vals[4]
        if s_ < 0 or z < 0:
            return -1
        oi = -1
        if pres[5]:
            o = vals[5]
            if not (o == math.floor(o) and o >= 0 and o < N_ORIENTATIONS):
                return -1
            oi = int(o)
        if (pres[7] and vals[7] < 0) or (pres[8] and vals[8] < 0):
            return -1
        r = rec[i]
        r["line"] = line0 + i
        r["time"] = t + 0.0
        r["x"] = x + 0.0
        r["y"] = y + 0.0
        r["z"] = z + 0.0
        r["range"] = s_ + 0.0
        r["orientation"] = oi
        r["quality"] = vals[6] + 0.0 if pres[6] else math.nan
        r["gamma_d"] = vals[7] + 0.0 if pres[7] else math.nan
        r["gamma_h"] = vals[8] + 0.0 if pres[8] else math.nan
        codes[i] = code
    return k if pos == end else -1


@njit(cache=True, nogil=True)
def _string_codes_kernel(offsets, octets, codes):
    """Open addressing on each string's first 8 bytes and length (hashed by the SplitMix64 finalizer).

    Fills ``codes``; returns the first row of each distinct string. A string of at most 8 bytes is
    equal to a distinct one iff its packed bytes and length are (no look-up of the earlier row);
    longer ones are compared byte by byte. The table doubles at half full.
    """
    n = len(offsets) - 1
    size = 1024
    slot = np.full(size, -1, np.int32)
    first = np.empty(n, np.int64)
    keys = np.empty(n, np.uint64)
    lens = np.empty(n, np.int64)
    k = 0
    mask = np.uint64(size - 1)
    for i in range(n):
        a, m = offsets[i], offsets[i + 1] - offsets[i]
        key = np.uint64(0)
        for j in range(min(m, 8)):
            key |= np.uint64(octets[a + j]) << np.uint64(8 * j)
        if m <= 8 and i and key == keys[codes[i - 1]] and m == lens[codes[i - 1]]:
            codes[i] = codes[i - 1]  # a run of one node's ranges: the previous row's string
            continue
        h = _key_hash(key, m)
        s = h & mask
        while True:
            u = slot[s]
            if u < 0:
                slot[s] = k
                first[k] = i
                keys[k] = key
                lens[k] = m
                codes[i] = k
                k += 1
                break
            if keys[u] == key and lens[u] == m:
                same = True
                fa = offsets[first[u]]
                for j in range(8, m):
                    if octets[fa + j] != octets[a + j]:
                        same = False
                        break
                if same:
                    codes[i] = u
                    break
            s = (s + np.uint64(1)) & mask
        if 2 * k > size:  # grow: reinsert the distinct strings
            size *= 2
            slot = _rehash(keys, lens, k, size)
            mask = np.uint64(size - 1)
    return first[:k]


@njit(cache=True, nogil=True)
def _count_newlines(octets) -> int:
    """The LF bytes in ``octets`` (a uint8 array)."""
    n = 0
    for b in octets:
        n += b == 10
    return n


@njit(cache=True, nogil=True)
def _put_nodes(rec, table, codes) -> None:
    """``rec["node"] = table[codes]`` without the gathered temporary and the 77-byte strided write."""
    for i in range(len(codes)):
        rec[i]["node"] = table[codes[i]]
