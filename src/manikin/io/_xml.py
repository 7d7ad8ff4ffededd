"""The expat setup of the XML readers (URDF, MJCF): a tree of nodes with line numbers.

expat expands no external entities and fetches nothing; the readers bound what they build
through ``check``. Every failure is a ``ParseError`` naming the file and the line.
"""

from __future__ import annotations

from collections.abc import Callable
from xml.parsers import expat

from ..errors import ManikinError, ParseError


def parse_tree(data: bytes | str, source: str, node: Callable, *,
               check: Callable[[int, int], None] | None = None,
               no_doctype: str | None = None):
    """The root of ``data``'s element tree, built by ``node(tag, attrib, line)`` (an object
    with a ``children`` list).

    check: called as ``check(line, depth)`` before each element (raise ``ParseError`` to
    refuse it); no_doctype: the message of the ``ParseError`` a ``<!DOCTYPE>`` raises
    (``None``: a DTD is allowed; expat never loads an external one).
    """
    parser = expat.ParserCreate()
    stack: list = []
    root: list = []

    def start(tag, attrib):
        line = parser.CurrentLineNumber
        if check is not None:
            check(line, len(stack))
        n = node(tag, dict(attrib), line)
        (stack[-1].children if stack else root).append(n)
        stack.append(n)

    def end(tag):
        stack.pop()

    def doctype(*_):
        raise ParseError(no_doctype, source, parser.CurrentLineNumber)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    if no_doctype is not None:
        parser.StartDoctypeDeclHandler = doctype
    try:
        parser.Parse(data, True)
    except ManikinError:
        raise
    except expat.ExpatError as exc:
        raise ParseError(f"malformed XML: {expat.ErrorString(exc.code)}", source,
                         exc.lineno) from None
    except (LookupError, ValueError) as exc:  # an encoding declaration expat has no codec for
        raise ParseError(f"unsupported XML encoding: {exc}", source,
                         parser.CurrentLineNumber or 1) from None
    if not root:  # pragma: no cover - expat rejects documents without an element
        raise ParseError("no XML element found", source)
    return root[0]
