"""Readers for the two text encodings of X3D scenes: ClassicVRML / VRML97 and X3D XML.

Both produce the same small scene model: ``Node`` objects (type, DEF name, fields, line numbers),
the top-level nodes, the DEF table, the PROTO declarations and the ROUTEs. Field values are kept
as they were written (VRML tokens or the XML attribute text) and are converted on access by the
``Node`` helpers, so an unparsable number is reported with its file and line when it is used.

The ClassicVRML reader is a hand-written tokenizer and recursive-descent parser for the subset
of the grammar that scene files use: nodes, field values (single values, ``[ ... ]`` lists,
nodes, ``NULL``), ``DEF`` / ``USE``, ``PROTO`` declarations and instances (``IS`` in PROTO
bodies), ``EXTERNPROTO``, ``ROUTE``, the X3D header statements (``PROFILE``, ``COMPONENT``,
``META``, ``UNIT``, ``IMPORT``, ``EXPORT``), comments and strings. It needs no field-type tables:
a run of numbers is one value, a string is one value. The XML reader uses ``xml.parsers.expat``
(the parser under ``xml.etree``) to keep line numbers.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from ..errors import ParseError
from ._limits import MAX_DEPTH, gunzip

# ----------------------------------------------------------------------------------------
# Scene model


#: node type of the placeholder a ``USE`` of an undefined name leaves (its ``def_name`` is the
#: name): an error inside a joint hierarchy, skipped with a warning elsewhere (geometry, sites)
UNDEFINED_USE = "(undefined USE)"


def _use(defs: dict, name: str, open_ids: set, path, line: int, undefined: list) -> Node:
    """The node a ``USE name`` names; a placeholder if there is none; an error if it is an
    ancestor of the USE (a cycle)."""
    node = defs.get(name)
    if node is None:
        node = Node(UNDEFINED_USE, line, name, path=path)
        undefined.append(node)
        return node
    if id(node) in open_ids:
        raise ParseError(f"USE {name!r} inside the node it names: a cycle", path, line)
    return node


class IsRef:
    """``field IS protoField`` inside a PROTO body."""

    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = name


@dataclass(eq=False)
class Node:
    """One node of a parsed scene.

    fields: field name -> value. ClassicVRML values are lists of tokens (``float``, ``str`` for
    strings, ``bool``, ``Node``); XML values are the attribute text (``str``) or, for node-valued
    fields, lists of ``Node``.
    """

    type: str
    line: int
    def_name: str | None = None
    fields: dict = field(default_factory=dict)
    field_lines: dict = field(default_factory=dict)
    xml: bool = False
    path: str | None = None

    # ---- typed access ------------------------------------------------------------------
    def has(self, name: str) -> bool:
        return name in self.fields

    def line_of(self, name: str) -> int:
        return self.field_lines.get(name, self.line)

    def error(self, message: str, name: str | None = None) -> ParseError:
        where = f"{self.type}" + (f" {self.def_name!r}" if self.def_name else "")
        line = self.line if name is None else self.line_of(name)
        return ParseError(f"{where}: {message}", self.path, line)

    def nodes(self, name: str) -> list[Node]:
        value = self.fields.get(name)
        if value is None or isinstance(value, str):
            return []
        return [v for v in value if isinstance(v, Node)]

    def floats(self, name: str, default=None) -> list[float] | None:
        """The numbers of a field (any count), or ``default`` when the field is absent."""
        if name not in self.fields:
            return None if default is None else list(default)
        value = self.fields[name]
        if isinstance(value, str):  # XML attribute text
            out = []
            for tok in _XML_NUMBER_SPLIT.split(value.strip()):
                if not tok:
                    continue
                try:
                    out.append(float(tok))
                except ValueError:
                    raise self.error(f"field {name!r}: {tok!r} is not a number", name) from None
            return out
        out = []
        for tok in value:
            if isinstance(tok, bool) or not isinstance(tok, float):
                raise self.error(f"field {name!r}: expected numbers, got {tok!r}", name)
            out.append(tok)
        return out

    def vector(self, name: str, n: int, default) -> list[float]:
        """Exactly ``n`` finite numbers (an SFVec3f, SFRotation ...)."""
        v = self.floats(name, default)
        if len(v) != n:
            raise self.error(f"field {name!r}: expected {n} numbers, got {len(v)}", name)
        if not all(math.isfinite(x) for x in v):
            raise self.error(f"field {name!r}: values must be finite, got {v}", name)
        return v

    def string(self, name: str, default: str = "") -> str:
        if name not in self.fields:
            return default
        value = self.fields[name]
        if isinstance(value, str):
            return value
        strings = [v for v in value if isinstance(v, str)]
        if len(strings) != 1 or len(value) != 1:
            raise self.error(f"field {name!r}: expected one string", name)
        return strings[0]

    def boolean(self, name: str, default: bool = False) -> bool:
        if name not in self.fields:
            return default
        value = self.fields[name]
        if isinstance(value, str):
            v = value.strip().lower()
            if v in ("true", "false"):
                return v == "true"
            raise self.error(f"field {name!r}: expected true or false, got {value!r}", name)
        if len(value) == 1 and isinstance(value[0], bool):
            return value[0]
        raise self.error(f"field {name!r}: expected TRUE or FALSE", name)


_XML_NUMBER_SPLIT = re.compile(r"[\s,]+")


@dataclass
class Route:
    from_node: str
    from_field: str
    to_node: str
    to_field: str
    line: int


@dataclass
class Proto:
    name: str
    line: int
    defaults: dict  # field name -> value tokens (fields with an initial value)
    body: list  # nodes of the body (own DEF scope)


@dataclass
class Scene:
    path: str | None
    encoding: str  # "VRML97", "ClassicVRML" or "XML"
    nodes: list[Node]
    defs: dict[str, Node]
    routes: list[Route]
    protos: dict[str, Proto]
    #: ``UNDEFINED_USE`` placeholders, one per ``USE`` of a name never DEFined before it
    undefined: list = field(default_factory=list)

    def walk(self):
        """Every node reachable from the top level once, depth first (PROTO bodies excluded)."""
        seen: set[int] = set()
        stack = list(reversed(self.nodes))
        while stack:
            n = stack.pop()
            if id(n) in seen:
                continue
            seen.add(id(n))
            yield n
            for value in reversed(list(n.fields.values())):
                if isinstance(value, list):
                    stack.extend(v for v in reversed(value) if isinstance(v, Node))


# ----------------------------------------------------------------------------------------
# ClassicVRML / VRML97

_PUNCT = "{}[]"
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?=[\s,{}\[\]#\"]|\Z)"
# Whitespace and commas are skipped by finditer (every other character starts a token). A run
# of plain decimals becomes one token: most of a file is keyValue numbers, and one match per
# run instead of two per number makes the reader several times faster.
_TOKEN = re.compile(
    rf"""
    (?P<numbers>{_NUM}(?:[\s,]+{_NUM})*)
  | (?P<comment>\#[^\n\r]*)
  | (?P<string>"(?:[^"\\]|\\.)*")
  | (?P<unterminated>"(?:[^"\\]|\\.)*\Z)
  | (?P<punct>[{{}}\[\]])
  | (?P<word>[^\s,"#{{}}\[\]]+)
    """,
    re.VERBOSE | re.DOTALL,
)
_INTERFACE_IN = {"exposedField", "field", "inputOutput", "initializeOnly"}
_INTERFACE_EVENT = {"eventIn", "eventOut", "inputOnly", "outputOnly"}


class _Tok:
    __slots__ = ("kind", "value", "line", "end")

    def __init__(self, kind, value, line, end=None):
        self.kind = kind  # "punct", "string", "number" (value: a list of floats), "word"
        self.value = value
        self.line = line  # where the token starts
        self.end = line if end is None else end  # where it ends (a run of numbers spans lines)


def _number(word: str):
    try:
        return float(word)
    except ValueError:
        pass
    if word[:2].lower() == "0x" or word[:3].lower() in ("-0x", "+0x"):
        try:
            return float(int(word, 16))
        except ValueError:
            return None
        except OverflowError:  # more digits than a double holds: not finite, rejected later
            return -math.inf if word.startswith("-") else math.inf
    return None


def tokenize(text: str, path: str | None = None) -> list[_Tok]:
    toks: list[_Tok] = []
    append = toks.append
    line = 1
    last = 0  # newlines are counted from here
    count = text.count
    for m in _TOKEN.finditer(text):
        start = m.start()
        line += count("\n", last, start)
        last = start
        kind = m.lastgroup
        s = m.group()
        if kind == "numbers":
            nl = s.count("\n")
            append(_Tok("number", [float(x) for x in s.replace(",", " ").split()], line,
                        line + nl))
        elif kind == "word":
            v = _number(s)
            append(_Tok("number", [v], line) if v is not None else _Tok("word", s, line))
        elif kind == "punct":
            append(_Tok("punct", s, line))
        elif kind == "string":
            body = s[1:-1]
            append(_Tok("string", re.sub(r"\\(.)", r"\1", body, flags=re.DOTALL), line,
                        line + s.count("\n")))
        elif kind == "unterminated":
            raise ParseError("unterminated string", path, line)
    return toks


class _ClassicParser:
    def __init__(self, text: str, path: str | None):
        self.path = path
        self.toks = tokenize(text, path)
        self.i = 0
        self.routes: list[Route] = []
        self.protos: dict[str, Proto] = {}
        self.last_line = self.toks[-1].end if self.toks else 1
        self.open: set[int] = set()  # ids of the nodes being parsed (the USE's ancestors)
        self.depth = 0
        self.undefined: list[Node] = []

    def deeper(self, line: int) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ParseError(f"nodes nested more than {MAX_DEPTH} levels deep", self.path, line)

    # ---- token helpers -----------------------------------------------------------------
    def peek(self, k: int = 0) -> _Tok | None:
        j = self.i + k
        return self.toks[j] if j < len(self.toks) else None

    def next(self, what: str) -> _Tok:
        t = self.peek()
        if t is None:
            raise ParseError(f"unexpected end of file: expected {what}", self.path, self.last_line)
        self.i += 1
        return t

    def expect(self, punct: str, context: str) -> _Tok:
        t = self.next(f"{punct!r} {context}")
        if t.kind != "punct" or t.value != punct:
            raise ParseError(f"expected {punct!r} {context}, got {_show(t)}", self.path, t.line)
        return t

    def word(self, what: str) -> _Tok:
        t = self.next(what)
        if t.kind != "word":
            raise ParseError(f"expected {what}, got {_show(t)}", self.path, t.line)
        return t

    # ---- grammar -----------------------------------------------------------------------
    def parse_file(self) -> tuple[list[Node], dict[str, Node]]:
        defs: dict[str, Node] = {}
        nodes = self.statements(defs, until=None)
        return nodes, defs

    def statements(self, defs: dict, until: str | None) -> list[Node]:
        """Top-level statements (or a PROTO body up to ``until``)."""
        nodes: list[Node] = []
        while True:
            t = self.peek()
            if t is None:
                if until is not None:
                    raise ParseError(f"unexpected end of file: expected {until!r}", self.path,
                                     self.last_line)
                return nodes
            if until is not None and t.kind == "punct" and t.value == until:
                self.i += 1
                return nodes
            if t.kind == "word" and t.value in ("PROFILE", "COMPONENT"):
                self.i += 1
                self.word(f"a name after {t.value}")
                continue
            if t.kind == "word" and t.value == "META":
                self.i += 1
                for _ in range(2):
                    s = self.next("a string after META")
                    if s.kind != "string":
                        raise ParseError(f"expected a string after META, got {_show(s)}",
                                         self.path, s.line)
                continue
            if t.kind == "word" and t.value == "UNIT":
                self.i += 3
                continue
            if t.kind == "word" and t.value in ("IMPORT", "EXPORT"):
                self.i += 1
                self.word("a name")
                if self.peek() is not None and self.peek().value == "AS":
                    self.i += 1
                    self.word("a name after AS")
                continue
            if self.statement_other(defs):
                continue
            node = self.node_statement(defs)
            if node is not None:
                nodes.append(node)

    def statement_other(self, defs: dict) -> bool:
        """PROTO, EXTERNPROTO or ROUTE at the current position (consumed); else False."""
        t = self.peek()
        if t is None or t.kind != "word":
            return False
        if t.value == "PROTO":
            self.proto()
            return True
        if t.value == "EXTERNPROTO":
            self.externproto()
            return True
        if t.value == "ROUTE":
            self.route()
            return True
        return False

    def route(self) -> None:
        t = self.next("ROUTE")
        a = self.word("NODE.field after ROUTE")
        to = self.word("TO")
        if to.value != "TO":
            raise ParseError(f"expected TO in ROUTE, got {to.value!r}", self.path, to.line)
        b = self.word("NODE.field after TO")
        parts = []
        for w in (a, b):
            if w.value.count(".") != 1:
                raise ParseError(f"bad ROUTE end {w.value!r}: expected NODE.field", self.path,
                                 w.line)
            parts += w.value.split(".")
        self.routes.append(Route(parts[0], parts[1], parts[2], parts[3], t.line))

    def proto(self) -> None:
        t = self.next("PROTO")
        name = self.word("a PROTO name").value
        defaults = self.interface(name, with_values=True)
        self.expect("{", f"to open the body of PROTO {name}")
        self.deeper(t.line)
        body = self.statements({}, until="}")
        self.depth -= 1
        self.protos[name] = Proto(name, t.line, defaults, body)

    def externproto(self) -> None:
        t = self.next("EXTERNPROTO")
        name = self.word("an EXTERNPROTO name").value
        self.interface(name, with_values=False)
        self.value({}, f"EXTERNPROTO {name} url")
        self.protos[name] = Proto(name, t.line, {}, [])

    def interface(self, proto: str, with_values: bool) -> dict:
        self.expect("[", f"to open the interface of PROTO {proto}")
        defaults = {}
        while True:
            t = self.next(f"']' to close the interface of PROTO {proto}")
            if t.kind == "punct" and t.value == "]":
                return defaults
            if t.kind != "word" or t.value not in _INTERFACE_IN | _INTERFACE_EVENT:
                raise ParseError(f"PROTO {proto}: expected a field declaration, got {_show(t)}",
                                 self.path, t.line)
            self.word("a field type")
            fname = self.word("a field name").value
            if t.value in _INTERFACE_IN and with_values:
                defaults[fname] = self.value({}, f"field {fname} of PROTO {proto}")

    def node_statement(self, defs: dict) -> Node | None:
        """``DEF name Node {}``, ``USE name``, ``Node {}`` or ``NULL`` (None)."""
        t = self.next("a node")
        if t.kind == "word" and t.value == "NULL":
            return None
        if t.kind == "word" and t.value == "USE":
            name = self.word("a DEF name after USE")
            return _use(defs, name.value, self.open, self.path, name.line, self.undefined)
        def_name = None
        if t.kind == "word" and t.value == "DEF":
            def_name = self.word("a name after DEF").value
            t = self.next("a node type after DEF")
        if t.kind != "word" or t.value in ("IS", "TO", "DEF"):
            raise ParseError(f"expected a node, got {_show(t)}", self.path, t.line)
        node = Node(t.value, t.line, def_name, path=self.path)
        if def_name is not None:
            defs[def_name] = node  # before the body: a USE of it inside is a cycle (refused)
        self.expect("{", f"after node type {t.value}")
        self.deeper(t.line)
        self.open.add(id(node))
        self.body(node, t, defs)
        self.open.discard(id(node))
        self.depth -= 1
        proto = self.protos.get(node.type)
        if proto is not None:  # PROTO instance: fill in the interface defaults
            for k, v in proto.defaults.items():
                if k not in node.fields:
                    node.fields[k] = v
                    node.field_lines[k] = node.line
        return node

    def body(self, node: Node, t: _Tok, defs: dict) -> None:
        """The fields of ``node`` up to its closing brace."""
        while True:
            f = self.next(f"'}}' to close node {t.value} (opened at line {t.line})")
            if f.kind == "punct" and f.value == "}":
                break
            if f.kind != "word":
                raise ParseError(f"expected a field name in node {t.value}, got {_show(f)}",
                                 self.path, f.line)
            if f.value in ("ROUTE", "PROTO", "EXTERNPROTO"):
                self.i -= 1
                self.statement_other(defs)
                continue
            if f.value in _INTERFACE_IN | _INTERFACE_EVENT:  # Script / shader declarations
                self.word("a field type")
                fname = self.word("a field name")
                nxt = self.peek()
                if nxt is not None and nxt.kind == "word" and nxt.value == "IS":
                    self.i += 1
                    self.word("a PROTO field name after IS")
                elif f.value in _INTERFACE_IN:
                    node.fields[fname.value] = self.value(defs, f"field {fname.value} of "
                                                                f"{t.value}")
                    node.field_lines[fname.value] = fname.line
                continue
            node.fields[f.value] = self.value(defs, f"field {f.value} of {t.value}")
            node.field_lines[f.value] = f.line

    def value(self, defs: dict, what: str) -> list:
        t = self.peek()
        if t is None:
            raise ParseError(f"unexpected end of file: expected a value for {what}", self.path,
                             self.last_line)
        if t.kind == "punct" and t.value == "[":
            self.i += 1
            out: list = []
            while True:
                t = self.peek()
                if t is None:
                    raise ParseError(f"unexpected end of file: expected ']' to close {what}",
                                     self.path, self.last_line)
                if t.kind == "punct" and t.value == "]":
                    self.i += 1
                    return out
                if t.kind == "number":
                    self.i += 1
                    out.extend(t.value)
                elif t.kind == "string":
                    self.i += 1
                    out.append(t.value)
                elif t.kind == "word" and t.value in ("TRUE", "FALSE"):
                    self.i += 1
                    out.append(t.value == "TRUE")
                elif t.kind == "word" and t.value in ("ROUTE", "PROTO", "EXTERNPROTO"):
                    self.statement_other(defs)
                elif t.kind == "word":
                    node = self.node_statement(defs)
                    if node is not None:
                        out.append(node)
                else:
                    raise ParseError(f"unexpected {_show(t)} in {what}", self.path, t.line)
        if t.kind == "word":
            if t.value == "IS":
                self.i += 1
                return [IsRef(self.word("a PROTO field name after IS").value)]
            if t.value in ("TRUE", "FALSE"):
                self.i += 1
                return [t.value == "TRUE"]
            node = self.node_statement(defs)
            return [] if node is None else [node]
        if t.kind == "string":
            self.i += 1
            return [t.value]
        if t.kind == "number":
            out = []
            while self.peek() is not None and self.peek().kind == "number":
                out.extend(self.next("a number").value)
            return out
        raise ParseError(f"expected a value for {what}, got {_show(t)}", self.path, t.line)


def _show(t: _Tok) -> str:
    if t.kind == "string":
        return f"string {t.value[:30]!r}"
    if t.kind == "number":
        return f"number {t.value[0]:g}"
    return repr(t.value)


def parse_classic(text: str, path: str | None = None) -> Scene:
    """Parse a VRML97 (``#VRML V2.0``) or ClassicVRML (``#X3D V3.x/4.x``) scene."""
    if text.startswith("\ufeff"):
        text = text[1:]
    head = text.lstrip()[:16]
    if head.startswith("#VRML V2.0"):
        encoding = "VRML97"
    elif head.startswith("#X3D V"):
        encoding = "ClassicVRML"
    else:
        raise ParseError("not a VRML97 / ClassicVRML file: it must start with '#VRML V2.0' or "
                         "'#X3D V4.0'", path, 1)
    p = _ClassicParser(text, path)
    nodes, defs = p.parse_file()
    return Scene(path, encoding, nodes, defs, p.routes, p.protos, p.undefined)


# ----------------------------------------------------------------------------------------
# X3D XML

_XML_STRUCTURE = {"X3D", "head", "meta", "component", "unit", "Scene", "IS", "connect",
                  "field", "ProtoInterface", "ProtoBody", "ExternProtoDeclare", "IMPORT",
                  "EXPORT"}


def parse_xml(data: bytes, path: str | None = None) -> Scene:
    """Parse an X3D XML scene (``.x3d``) with line numbers."""
    from xml.parsers import expat

    parser = expat.ParserCreate()
    defs: dict[str, Node] = {}
    routes: list[Route] = []
    protos: dict[str, Proto] = {}
    top: list[Node] = []
    # stack entries: (element name, Node or None, container field for children)
    stack: list[tuple[str, Node | None]] = []
    state = {"root": None, "proto_depth": 0, "proto_defs": None, "scene": False}
    open_ids: set[int] = set()  # the nodes of ``stack`` (a USE of one of them is a cycle)
    undefined: list[Node] = []

    def line() -> int:
        return parser.CurrentLineNumber

    def parent_node() -> Node | None:
        for _, n in reversed(stack):
            if n is not None:
                return n
        return None

    def attach(node: Node, container: str | None):
        parent = parent_node()
        if parent is None:
            if state["proto_depth"] == 0:
                top.append(node)
            return
        key = container or "children"
        parent.fields.setdefault(key, [])
        if isinstance(parent.fields[key], str):
            parent.fields[key] = []
        parent.fields[key].append(node)
        parent.field_lines.setdefault(key, node.line)

    def start(name, attrs):
        if state["root"] is None:
            state["root"] = name
            if name != "X3D":
                raise ParseError(f"not an X3D file: the root element is <{name}>, not <X3D>",
                                 path, line())
        if name == "Scene":
            state["scene"] = True
        if name in ("ProtoDeclare", "ExternProtoDeclare"):
            state["proto_depth"] += 1
            protos[attrs.get("name", "")] = Proto(attrs.get("name", ""), line(), {}, [])
            stack.append((name, None))
            return
        if state["proto_depth"] or name in _XML_STRUCTURE or not state["scene"]:
            stack.append((name, None))
            return
        if name == "ROUTE":
            missing = [k for k in ("fromNode", "fromField", "toNode", "toField") if k not in attrs]
            if missing:
                raise ParseError(f"<ROUTE> lacks attribute(s) {', '.join(missing)}", path, line())
            routes.append(Route(attrs["fromNode"], attrs["fromField"], attrs["toNode"],
                                attrs["toField"], line()))
            stack.append((name, None))
            return
        if name == "fieldValue":  # inside a ProtoInstance
            owner = parent_node()
            if owner is None or "name" not in attrs:
                raise ParseError("<fieldValue> outside a <ProtoInstance> or without a name",
                                 path, line())
            if "value" in attrs:
                owner.fields[attrs["name"]] = attrs["value"]
                owner.field_lines[attrs["name"]] = line()
            stack.append((name, _FieldValue(owner, attrs["name"])))
            return
        if "USE" in attrs:
            node = _use(defs, attrs["USE"], open_ids, path, line(), undefined)
        else:
            ntype = attrs.get("name", "ProtoInstance") if name == "ProtoInstance" else name
            node = Node(ntype, line(), attrs.get("DEF"), xml=True, path=path)
            for k, v in attrs.items():
                if k in ("DEF", "containerField") or (name == "ProtoInstance" and k == "name"):
                    continue
                node.fields[k] = v
                node.field_lines[k] = node.line
            if node.def_name:
                defs[node.def_name] = node
        holder = parent_node()
        if isinstance(holder, _FieldValue):
            holder.owner.fields.setdefault(holder.name, [])
            if isinstance(holder.owner.fields[holder.name], str):
                holder.owner.fields[holder.name] = []
            holder.owner.fields[holder.name].append(node)
            holder.owner.field_lines.setdefault(holder.name, line())
        else:
            attach(node, attrs.get("containerField"))
        stack.append((name, node))
        open_ids.add(id(node))

    def end(name):
        _, node = stack.pop()
        if node is not None:
            open_ids.discard(id(node))
        if name in ("ProtoDeclare", "ExternProtoDeclare"):
            state["proto_depth"] -= 1

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        raise ParseError(f"malformed XML: {expat.errors.messages[exc.code]}", path,
                         exc.lineno) from None
    except ParseError:
        raise
    except (LookupError, ValueError) as exc:  # the encoding declaration names no codec expat has
        raise ParseError(f"unsupported XML encoding: {exc}", path, parser.CurrentLineNumber
                         or 1) from None
    if state["root"] is None:
        raise ParseError("empty file: no <X3D> element", path, 1)
    return Scene(path, "XML", top, defs, routes, protos, undefined)


class _FieldValue(Node):
    """A ``<fieldValue>`` element: collects the nodes it holds into its owner's field."""

    def __init__(self, owner: Node, name: str):
        super().__init__("fieldValue", owner.line, xml=True, path=owner.path)
        self.owner = owner
        self.name = name


def parse_file(path) -> Scene:
    """Parse ``.x3d`` (XML) or ``.x3dv`` / ``.wrl`` (ClassicVRML / VRML97) by content."""
    from pathlib import Path

    p = Path(path)
    data = p.read_bytes()
    if data[:2] == b"\x1f\x8b":  # .x3dz / .wrz
        data = gunzip(data, p)
    stripped = data.lstrip(b"\xef\xbb\xbf \t\r\n")
    if stripped.startswith(b"<"):
        return parse_xml(data, str(p))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ParseError("not UTF-8 text", str(p), line) from None
    return parse_classic(text, str(p))
