"""Compiled loops over the faces and cells of a :class:`cellnet.tissues.geometry.CellComplex`.

The complex keeps its walls as flat arrays: wall ``w`` has the vertices
``flat[ptr[w]:ptr[w + 1]]`` with the image offsets ``flat_offset[ptr[w]:ptr[w + 1]]`` (in its
first cell's frame). A cell's wall occurrences (wall, side) are listed in the same way, in
increasing wall order (``occ_ptr``, ``occ_wall``, ``occ_side``). Every kernel is a loop the
pure-Python version ran face by face; the results are the same numbers in the same order.
"""
from __future__ import annotations

import numpy as np
from numba import njit

# error codes of the cell-building kernels (the caller words the message)
OK = 0
NO_WALLS = 1
TWO_LEAVING = 2
NOT_CLOSED = 3
NOT_ONE_CYCLE = 4
OPEN_SURFACE = 5


@njit(cache=True)
def _same_key(v1, o1, v2, o2):
    if v1 != v2:
        return False
    for d in range(o1.shape[0]):
        if o1[d] != o2[d]:
            return False
    return True


@njit(cache=True)
def _ends_2d(w, s, wv, wvo, wall_offset, out_o0, out_o1):
    """Start and end vertex of 2D wall ``w`` counter-clockwise around its cell on side ``s``;
    their offsets in that cell's frame are written to ``out_o0``, ``out_o1``."""
    if s == 0:
        for d in range(2):
            out_o0[d] = wvo[w, 0, d]
            out_o1[d] = wvo[w, 1, d]
        return wv[w, 0], wv[w, 1]
    for d in range(2):
        out_o0[d] = wvo[w, 1, d] - wall_offset[w, d]
        out_o1[d] = wvo[w, 0, d] - wall_offset[w, d]
    return wv[w, 1], wv[w, 0]


@njit(cache=True)
def chain_cells_2d(occ_ptr, occ_wall, occ_side, wv, wvo, wall_offset):
    """Each 2D cell's walls chained into its counter-clockwise vertex cycle, starting with its
    first wall occurrence.

    Returns ``(code, cell, vertex, cell_vertices, cell_vertex_offset, cell_walls,
    cell_side)``: the cycles in the layout of ``occ_ptr``, or an error code with the cell
    (and, for ``TWO_LEAVING``, the vertex) where it happened.
    """
    n = occ_ptr.shape[0] - 1
    total = occ_ptr[n]
    cv = np.empty(total, np.int64)
    cvo = np.empty((total, 2), np.int64)
    cw = np.empty(total, np.int64)
    cs = np.empty(total, np.int64)
    o0 = np.empty(2, np.int64)
    o1 = np.empty(2, np.int64)
    for c in range(n):
        lo, hi = occ_ptr[c], occ_ptr[c + 1]
        k = hi - lo
        if k == 0:
            return NO_WALLS, c, -1, cv, cvo, cw, cs
        sv = np.empty(k, np.int64)
        so = np.empty((k, 2), np.int64)
        ev = np.empty(k, np.int64)
        eo = np.empty((k, 2), np.int64)
        for q in range(k):
            a, b = _ends_2d(occ_wall[lo + q], occ_side[lo + q], wv, wvo, wall_offset, o0, o1)
            sv[q] = a
            ev[q] = b
            so[q, 0], so[q, 1] = o0[0], o0[1]
            eo[q, 0], eo[q, 1] = o1[0], o1[1]
            for r in range(q):
                if _same_key(sv[r], so[r], a, o0):
                    return TWO_LEAVING, c, a, cv, cvo, cw, cs
        used = np.zeros(k, np.bool_)
        cur = 0
        for step in range(k):
            if used[cur]:
                return NOT_ONE_CYCLE, c, -1, cv, cvo, cw, cs
            used[cur] = True
            cv[lo + step] = sv[cur]
            cvo[lo + step, 0], cvo[lo + step, 1] = so[cur, 0], so[cur, 1]
            cw[lo + step] = occ_wall[lo + cur]
            cs[lo + step] = occ_side[lo + cur]
            nxt = -1
            for r in range(k):
                if _same_key(sv[r], so[r], ev[cur], eo[cur]):
                    nxt = r
                    break
            if nxt < 0:
                if step == k - 1:
                    return NOT_ONE_CYCLE, c, -1, cv, cvo, cw, cs
                return NOT_CLOSED, c, -1, cv, cvo, cw, cs
            cur = nxt
        if cur != 0:
            return NOT_ONE_CYCLE, c, -1, cv, cvo, cw, cs
    return OK, -1, -1, cv, cvo, cw, cs


@njit(cache=True)
def _face_in_frame(w, s, ptr, flat, flat_offset, wall_offset, v, o):
    """Vertices and offsets of face ``w`` in the frame of its cell on side ``s``, oriented
    outward for that cell, written to ``v``, ``o``; returns their number."""
    lo, hi = ptr[w], ptr[w + 1]
    k = hi - lo
    dim = flat_offset.shape[1]
    for q in range(k):
        src = lo + q if s == 0 else hi - 1 - q
        v[q] = flat[src]
        for d in range(dim):
            o[q, d] = flat_offset[src, d] - (wall_offset[w, d] if s == 1 else 0)
    return k


@njit(cache=True)
def check_closed_3d(occ_ptr, occ_wall, occ_side, ptr, flat, flat_offset, wall_offset):
    """Check that every directed edge of each 3D cell's faces occurs once, and its reverse
    once. Returns ``(code, cell, p, q)`` with the first offending edge ``p -> q``."""
    n = occ_ptr.shape[0] - 1
    maxk = 0
    for w in range(ptr.shape[0] - 1):
        maxk = max(maxk, ptr[w + 1] - ptr[w])
    v = np.empty(maxk, np.int64)
    o = np.empty((maxk, 3), np.int64)
    for c in range(n):
        lo, hi = occ_ptr[c], occ_ptr[c + 1]
        if hi == lo:
            return NO_WALLS, c, -1, -1
        ne = 0
        for q in range(lo, hi):
            ne += ptr[occ_wall[q] + 1] - ptr[occ_wall[q]]
        ea = np.empty(ne, np.int64)
        eb = np.empty(ne, np.int64)
        oa = np.empty((ne, 3), np.int64)
        ob = np.empty((ne, 3), np.int64)
        e = 0
        for q in range(lo, hi):
            k = _face_in_frame(occ_wall[q], occ_side[q], ptr, flat, flat_offset, wall_offset,
                               v, o)
            for a in range(k):
                b = (a + 1) % k
                ea[e] = v[a]
                eb[e] = v[b]
                for d in range(3):
                    oa[e, d] = o[a, d]
                    ob[e, d] = o[b, d]
                e += 1
        for x in range(ne):
            fwd = 0
            rev = 0
            for y in range(ne):
                if _same_key(ea[y], oa[y], ea[x], oa[x]) and _same_key(eb[y], ob[y], eb[x],
                                                                        ob[x]):
                    fwd += 1
                if _same_key(ea[y], oa[y], eb[x], ob[x]) and _same_key(eb[y], ob[y], ea[x],
                                                                        oa[x]):
                    rev += 1
            if fwd != 1 or rev != 1:
                return OPEN_SURFACE, c, ea[x], eb[x]
    return OK, -1, -1, -1


@njit(cache=True)
def wall_areas(ptr, flat, flat_offset, vertices, box):
    """Length (2D) or vector-area norm (3D) of each wall in its first cell's frame."""
    nw = ptr.shape[0] - 1
    dim = vertices.shape[1]
    out = np.empty(nw)
    for w in range(nw):
        lo, hi = ptr[w], ptr[w + 1]
        if dim == 2:
            s = 0.0
            for d in range(2):
                x0 = vertices[flat[lo], d] + flat_offset[lo, d] * box[d]
                x1 = vertices[flat[lo + 1], d] + flat_offset[lo + 1, d] * box[d]
                s += (x1 - x0) ** 2
            out[w] = np.sqrt(s)
        else:
            x0 = np.empty(3)
            for d in range(3):
                x0[d] = vertices[flat[lo], d] + flat_offset[lo, d] * box[d]
            acc = np.zeros(3)
            prev = np.empty(3)
            cur = np.empty(3)
            for d in range(3):
                prev[d] = vertices[flat[lo + 1], d] + flat_offset[lo + 1, d] * box[d] - x0[d]
            for q in range(lo + 2, hi):
                for d in range(3):
                    cur[d] = vertices[flat[q], d] + flat_offset[q, d] * box[d] - x0[d]
                acc[0] += prev[1] * cur[2] - prev[2] * cur[1]
                acc[1] += prev[2] * cur[0] - prev[0] * cur[2]
                acc[2] += prev[0] * cur[1] - prev[1] * cur[0]
                for d in range(3):
                    prev[d] = cur[d]
            out[w] = np.sqrt((0.5 * acc[0]) ** 2 + (0.5 * acc[1]) ** 2 + (0.5 * acc[2]) ** 2)
    return out


@njit(cache=True)
def cell_moments_2d(cptr, cverts, cvoff, vertices, box):
    """Area and first moment of each 2D cell's polygon (shoelace about its vertex mean)."""
    n = cptr.shape[0] - 1
    vol = np.zeros(n)
    mom = np.zeros((n, 2))
    for c in range(n):
        lo, hi = cptr[c], cptr[c + 1]
        k = hi - lo
        x = np.empty((k, 2))
        ref = np.zeros(2)
        for q in range(k):
            for d in range(2):
                x[q, d] = vertices[cverts[lo + q], d] + cvoff[lo + q, d] * box[d]
                ref[d] += x[q, d]
        ref /= k
        a = 0.0
        m0 = 0.0
        m1 = 0.0
        for q in range(k):
            r = (q + 1) % k
            y0, y1 = x[q, 0] - ref[0], x[q, 1] - ref[1]
            z0, z1 = x[r, 0] - ref[0], x[r, 1] - ref[1]
            cr = y0 * z1 - y1 * z0
            a += cr
            m0 += (y0 + z0) * cr
            m1 += (y1 + z1) * cr
        a *= 0.5
        vol[c] = a
        mom[c, 0] = ref[0] * a + m0 / 6.0
        mom[c, 1] = ref[1] * a + m1 / 6.0
    return vol, mom


@njit(cache=True)
def cell_moments_3d(occ_ptr, occ_wall, occ_side, ptr, flat, flat_offset, wall_offset,
                    vertices, box):
    """Volume and first moment of each 3D cell: signed tetrahedra of a fan of each outward
    face about the mean of the cell's face vertices."""
    n = occ_ptr.shape[0] - 1
    vol = np.zeros(n)
    mom = np.zeros((n, 3))
    maxk = 0
    for w in range(ptr.shape[0] - 1):
        maxk = max(maxk, ptr[w + 1] - ptr[w])
    v = np.empty(maxk, np.int64)
    o = np.empty((maxk, 3), np.int64)
    y = np.empty((maxk, 3))
    for c in range(n):
        lo, hi = occ_ptr[c], occ_ptr[c + 1]
        ref = np.zeros(3)
        cnt = 0
        for q in range(lo, hi):
            w = occ_wall[q]
            for p in range(ptr[w], ptr[w + 1]):
                for d in range(3):
                    off = flat_offset[p, d] - (wall_offset[w, d] if occ_side[q] == 1 else 0)
                    ref[d] += vertices[flat[p], d] + off * box[d]
                cnt += 1
        ref /= cnt
        vt = 0.0
        mt = np.zeros(3)
        for q in range(lo, hi):
            k = _face_in_frame(occ_wall[q], occ_side[q], ptr, flat, flat_offset, wall_offset,
                               v, o)
            for p in range(k):
                for d in range(3):
                    y[p, d] = vertices[v[p], d] + o[p, d] * box[d] - ref[d]
            for p in range(1, k - 1):
                b0, b1, b2 = y[p, 0], y[p, 1], y[p, 2]
                c0, c1, c2 = y[p + 1, 0], y[p + 1, 1], y[p + 1, 2]
                tv = (y[0, 0] * (b1 * c2 - b2 * c1) + y[0, 1] * (b2 * c0 - b0 * c2)
                      + y[0, 2] * (b0 * c1 - b1 * c0)) / 6.0
                vt += tv
                mt[0] += (y[0, 0] + b0 + c0) / 4.0 * tv
                mt[1] += (y[0, 1] + b1 + c1) / 4.0 * tv
                mt[2] += (y[0, 2] + b2 + c2) / 4.0 * tv
        vol[c] = vt
        for d in range(3):
            mom[c, d] = ref[d] * vt + mt[d]
    return vol, mom


@njit(cache=True)
def order_faces(ptr, vid, voff, coords, normal):
    """Order each convex planar polygon counter-clockwise around its ``normal`` (angles from
    its vertex farthest from the mean) and drop repeated consecutive vertices.

    Returns ``(new_ptr, take, keep)``: ``take`` indexes the rows of ``vid``/``voff``/
    ``coords`` in the new order, ``keep[f]`` is False for polygons left with fewer than
    three vertices (dropped from ``new_ptr``/``take``).
    """
    nf = ptr.shape[0] - 1
    take = np.empty(ptr[nf], np.int64)
    new_ptr = np.zeros(nf + 1, np.int64)
    keep = np.zeros(nf, np.bool_)
    dim = voff.shape[1]
    e = 0
    for f in range(nf):
        lo, hi = ptr[f], ptr[f + 1]
        k = hi - lo
        m = np.zeros(3)
        for q in range(lo, hi):
            for d in range(3):
                m[d] += coords[q, d]
        m /= k
        nn = np.sqrt(normal[f, 0] ** 2 + normal[f, 1] ** 2 + normal[f, 2] ** 2)
        nv = normal[f] / nn
        best = -1.0
        ib = lo
        for q in range(lo, hi):
            r = 0.0
            for d in range(3):
                r += (coords[q, d] - m[d]) ** 2
            r = np.sqrt(r)
            if r > best:
                best = r
                ib = q
        e1 = coords[ib] - m
        e1 = e1 - nv * (e1[0] * nv[0] + e1[1] * nv[1] + e1[2] * nv[2])
        e1 = e1 / np.sqrt(e1[0] ** 2 + e1[1] ** 2 + e1[2] ** 2)
        e2 = np.array([nv[1] * e1[2] - nv[2] * e1[1], nv[2] * e1[0] - nv[0] * e1[2],
                       nv[0] * e1[1] - nv[1] * e1[0]])
        ang = np.empty(k)
        idx = np.empty(k, np.int64)
        for q in range(k):
            y0 = coords[lo + q, 0] - m[0]
            y1 = coords[lo + q, 1] - m[1]
            y2 = coords[lo + q, 2] - m[2]
            ang[q] = np.arctan2(y0 * e2[0] + y1 * e2[1] + y2 * e2[2],
                                y0 * e1[0] + y1 * e1[1] + y2 * e1[2])
            idx[q] = q
        for q in range(1, k):  # stable insertion sort (k is small)
            t = idx[q]
            r = q - 1
            while r >= 0 and ang[idx[r]] > ang[t]:
                idx[r + 1] = idx[r]
                r -= 1
            idx[r + 1] = t
        start = e
        for q in range(k):
            a = lo + idx[q]
            b = lo + idx[(q + 1) % k]
            same = vid[a] == vid[b]
            for d in range(dim):
                same = same and voff[a, d] == voff[b, d]
            if not same:
                take[e] = a
                e += 1
        if e - start < 3:
            e = start
        else:
            keep[f] = True
        new_ptr[f + 1] = e
    out = np.empty(nf + 1, np.int64)
    out[0] = 0
    j = 0
    for f in range(nf):
        if keep[f]:
            out[j + 1] = new_ptr[f + 1]
            j += 1
    return out[:j + 1], take[:e], keep
