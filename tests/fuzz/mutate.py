"""Seeded mutations of a seed file: byte flips, truncations, line drops and repeats, huge
numbers, NaN, deep nesting, BOM, CRLF, other encodings, and (for JSON) typed value swaps.

``mutate(reader, data, rng)`` returns new bytes; the same ``random.Random`` state gives the same
output, so an input is reproduced from ``(seed, index)``.
"""

from __future__ import annotations

import copy
import gzip
import itertools
import json
import random
import re
import struct

_NUMBER = re.compile(rb"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")
HUGE = [b"1e308", b"-1e308", b"1e400", b"nan", b"NaN", b"inf", b"-inf", b"Infinity", b"0",
        b"-0", b"4294967296", b"4e9", b"99999999999999999999999", b"1e-320", b"-1", b"2147483647",
        b"0.0000000001", b"1e30", b"18446744073709551616", b"3"]
JSON_VALUES = [None, True, False, 0, -1, 1, 2, 3, 0.5, -0.0, 1e308, -1e308, 4e9, 4294967295,
               2**53, "", "x", "0", [], {}, [0], [0, 0, 0], [0, 0, 0, 0], [1, 2, 3, 4, 5],
               {"a": 1}, [[]], float("nan"), float("inf"), "data:,", "../x.bin", "/etc/passwd",
               "LINEAR", "CUBICSPLINE", "STEP", "rotation", "translation", "scale", "weights",
               "SCALAR", "VEC3", "VEC4", "MAT4", 5126, 5121, 5123, 5125, 5120]


def _nest(reader: str, depth: int) -> bytes:
    if reader in ("gltf", "glb", "project"):
        return b"[" * depth + b"]" * depth
    if reader in ("x3d", "urdf"):
        return b"<Group>" * depth + b"</Group>" * depth
    if reader == "bvh":
        return (b"JOINT j\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n" * depth
                + b"End Site\n{\nOFFSET 0 0 1\n}\n" + b"}\n" * depth)
    return b"Transform { children [ " * depth + b"] } " * depth


def _lines(data: bytes, rng: random.Random) -> bytes:
    lines = data.split(b"\n")
    if len(lines) < 2:
        return data
    i = rng.randrange(len(lines))
    op = rng.randrange(4)
    if op == 0:
        del lines[i: i + rng.randint(1, 4)]
    elif op == 1:
        lines[i:i] = [lines[i]] * rng.randint(1, 50)
    elif op == 2:
        j = rng.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    else:
        lines.insert(i, lines[rng.randrange(len(lines))])
    return b"\n".join(lines)


def _number(data: bytes, rng: random.Random) -> bytes:
    start = rng.randrange(max(1, len(data)))
    spans = [m.span() for m in itertools.islice(_NUMBER.finditer(data, start), 200)]
    if not spans:
        spans = [m.span() for m in itertools.islice(_NUMBER.finditer(data), 200)]
    if not spans:
        return data
    for _ in range(rng.randint(1, 3)):
        a, b = rng.choice(spans)
        data = data[:a] + rng.choice(HUGE) + data[b:]
        spans = [s for s in spans if s[1] <= a]
        if not spans:
            break
    return data


def _json_paths(doc) -> list[tuple]:
    """Every path into ``doc`` but the root, depth first (lists: their first 64 items)."""
    paths = []
    stack = [((), doc)]
    while stack:
        path, node = stack.pop()
        if path:
            paths.append(path)
        if isinstance(node, dict):
            items = list(node.items())
        elif isinstance(node, list):
            items = list(enumerate(node[:64]))
        else:
            continue
        stack.extend((path + (k,), v) for k, v in reversed(items))
    return paths


_PATHS: dict[bytes, list[tuple]] = {}  # the paths of each seed document, listed once


def _paths_of(data: bytes, doc) -> list[tuple]:
    if data not in _PATHS:
        if len(_PATHS) > 64:
            _PATHS.clear()
        _PATHS[data] = _json_paths(doc)
    return list(_PATHS[data])


def _typed(doc, rng: random.Random, paths: list[tuple] | None = None):
    """The JSON document with one to three values replaced by values of other types.
    ``paths``: ``_json_paths(doc)`` if known (kept up to date here, in the same order)."""
    if paths is None:
        paths = _json_paths(doc)
    for _ in range(rng.randint(1, 3)):
        if not paths:
            break
        path = rng.choice(paths)
        node = doc
        for k in path[:-1]:
            node = node[k]
        op = rng.randrange(6)
        at = paths.index(path)
        n = len(path)
        end = at + 1
        while end < len(paths) and paths[end][:n] == path:  # the paths below ``path``
            end += 1
        if op == 0 and isinstance(node, dict):
            del node[path[-1]]
            del paths[at:end]
            continue
        v = node[path[-1]]
        if op == 1 and isinstance(v, (int, float)) and not isinstance(v, bool):
            node[path[-1]] = rng.choice([v + 1, v - 1, -v, v * 1000, v + 0.5, 2**32 + v])
            continue
        # a copy: the same list or dict placed twice could later be put inside itself
        node[path[-1]] = new = copy.deepcopy(rng.choice(JSON_VALUES))
        paths[at + 1:end] = [path + q for q in _json_paths(new)]
    return doc


def _glb_parts(data: bytes):
    try:
        n = struct.unpack_from("<I", data, 12)[0]
        js = data[20:20 + n]
        rest = data[20 + n:]
        return json.loads(js), rest
    except (struct.error, ValueError, RecursionError):
        return None, None


def _glb(doc, rest: bytes) -> bytes:
    js = json.dumps(doc).encode()
    js += b" " * ((-len(js)) % 4)
    body = struct.pack("<I4s", len(js), b"JSON") + js + rest
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


_GUNZIPPED: dict[bytes, bytes] = {}


def _gunzip(data: bytes) -> bytes:
    if data not in _GUNZIPPED:
        if len(_GUNZIPPED) > 64:
            _GUNZIPPED.clear()
        _GUNZIPPED[data] = gzip.decompress(data)
    return _GUNZIPPED[data]


def mutate(reader: str, data: bytes, rng: random.Random) -> bytes:
    """One mutation (sometimes two stacked) of ``data`` for ``reader``."""
    gz = reader == "wrz"
    if gz:
        data = _gunzip(data)
    out = _one(reader, data, rng)
    if rng.random() < 0.15:
        out = _one(reader, out, rng)
    if gz and rng.random() < 0.9:
        out = gzip.compress(out, compresslevel=1, mtime=0)  # level 9 costs more than the read
        if rng.random() < 0.1:
            out = out[: rng.randrange(len(out))]
    return out


def _one(reader: str, data: bytes, rng: random.Random) -> bytes:
    op = rng.randrange(13)
    if reader in ("gltf", "glb", "project") and op < 5:  # structured JSON mutation
        if reader == "glb":
            doc, rest = _glb_parts(data)
            try:
                if doc is not None:
                    return _glb(_typed(doc, rng, _paths_of(data, doc)), rest)
            except RecursionError:
                pass
        else:
            try:
                doc = json.loads(data)
                return json.dumps(_typed(doc, rng, _paths_of(data, doc))).encode()
            except (ValueError, RecursionError):
                pass
    if op == 0 or op == 1:
        b = bytearray(data)
        for _ in range(rng.randint(1, 8)):
            if b:
                b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        return bytes(b)
    if op == 2:
        return data[: rng.randrange(len(data) + 1)]
    if op in (3, 4):
        return _lines(data, rng)
    if op in (5, 6):
        return _number(data, rng)
    if op == 7:
        at = rng.randrange(len(data) + 1)
        depth = rng.choice([50, 500, 1000, 3000])
        return data[:at] + _nest(reader, depth) + data[at:]
    if op == 8:
        return rng.choice([b"\xef\xbb\xbf", b"\xff\xfe", b"\xfe\xff", b"\0"]) + data
    if op == 9:
        return data.replace(b"\n", rng.choice([b"\r\n", b"\r", b"\n\n", b"\x85", b"\t"]))
    if op == 10:
        enc = rng.choice(["utf-16", "utf-16-be", "latin-1", "utf-32", "cp1252"])
        try:
            out = data.decode("utf-8", "replace").encode(enc, "replace")
        except LookupError:
            out = data
        if reader in ("x3d", "urdf") and rng.random() < 0.6:
            decl = rng.choice([b"bogus-1", b"utf-16", b"ebcdic", b"x-mac-roman", b"utf-7",
                               b"ISO-8859-1", b"", b"UTF-32"])
            out = re.sub(rb'encoding="[^"]*"', b'encoding="' + decl + b'"', data, count=1)
            if not out.startswith(b"<?xml"):
                out = b'<?xml version="1.0" encoding="' + decl + b'"?>\n' + data
        return out
    if op == 11:  # splice a chunk of the file elsewhere
        if len(data) < 4:
            return data + data
        a = rng.randrange(len(data))
        b = min(len(data), a + rng.randint(1, 400))
        at = rng.randrange(len(data))
        return data[:at] + data[a:b] * rng.randint(1, 3) + data[at:]
    # random tokens
    soup = [b"{", b"}", b"[", b"]", b"DEF", b"USE", b"x", b"JOINT", b"ROOT", b"OFFSET",
            b"CHANNELS", b"Frames:", b"Frame Time:", b"End Site", b"MOTION", b"HIERARCHY", b"<",
            b">", b"/>", b'"', b"'", b"&", b"\0", b"\xff", b"#", b"ROUTE", b"TO", b"IS", b"PROTO",
            b"EXTERNPROTO", b"1e308", b"nan", b"-1", b",", b":", b"null"]
    at = rng.randrange(len(data) + 1)
    ins = b" ".join(rng.choice(soup) for _ in range(rng.randint(1, 12)))
    return data[:at] + ins + data[at:]
