"""The one strict YAML reader of every input file: robot, gait, variants, thresholds, scenario ranges and
tuned results.

Beyond YAML itself it refuses, each as an :class:`~quadsim.common.errors.InputError` naming the file:
anything but a regular file of at most :data:`MAX_FILE_BYTES`; bytes that are not UTF-8; a key given
twice in one mapping (YAML would keep the last silently); values whose aliases expand to more than
:data:`MAX_NODES` nodes (an alias bomb) or nest deeper than :data:`MAX_DEPTH`; an alias inside its own
anchor; integers that do not fit 64 bits.
"""
from __future__ import annotations

import copy
import functools
import os
import re
import reprlib
import stat
from pathlib import Path

import yaml
from yaml.composer import ComposerError
from yaml.nodes import MappingNode, ScalarNode, SequenceNode

from quadsim.common.errors import InputError

MAX_FILE_BYTES = 1 << 20  # 1 MiB: the largest input file is a few kB
MAX_NODES = 100_000  # values after alias expansion; a grid of variants has a few hundred
MAX_DEPTH = 64  # nesting levels; the deepest input file has 4
MAX_QUOTE_CHARS = 200  # a value quoted in a message is cut to this
INT_LIMIT = 2**63  # an integer must fit a signed 64-bit word
_MERGE_TAG = "tag:yaml.org,2002:merge"

_repr = reprlib.Repr()
_repr.maxlevel, _repr.maxlist, _repr.maxtuple, _repr.maxdict = 3, 8, 8, 8
_repr.maxstring = _repr.maxother = _repr.maxlong = MAX_QUOTE_CHARS


def shown(value) -> str:
    """``repr(value)`` for a message: nested and long values abridged, at most 200 characters."""
    text = _repr.repr(value)
    return text if len(text) <= MAX_QUOTE_CHARS else text[: MAX_QUOTE_CHARS - 3] + "..."


_UNSIGNED_EXPONENT = re.compile(r"^\s*([-+]?[0-9][0-9_]*)(\.[0-9_]*)?[eE]([-+]?)([0-9]+)\s*$")


def number_problem(value) -> str:
    """What is wrong with a value that should be a number (say it when YAML read a number as text)."""
    if isinstance(value, str):
        m = _UNSIGNED_EXPONENT.match(value)
        if m:
            fixed = f"{m[1]}{m[2] if m[2] and len(m[2]) > 1 else '.0'}e{m[3] or '+'}{m[4]}"
            return (f"must be a number; YAML did not parse {shown(value)} as a number (it wants a point and "
                    f"a signed exponent: write {fixed})")
        try:
            float(value)
        except ValueError:
            pass
        else:
            return f"must be a number; YAML read {shown(value)} as text (quoted?)"
    return f"must be a number, got {type(value).__name__} {shown(value)}"


class _Checks:
    """Composer hooks: nesting is limited while composing, and the composed graph is checked (duplicate
    keys, big integers, expansion, recursion) before anything is constructed."""

    def compose_node(self, parent, index):
        self._depth = getattr(self, "_depth", 0) + 1
        try:
            if self._depth > MAX_DEPTH:
                raise ComposerError(None, None, f"values nest deeper than {MAX_DEPTH} levels",
                                    self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None:
            check_graph(node)
        return node


class StrictLoader(_Checks, yaml.SafeLoader):
    """yaml.SafeLoader with the strict checks (pure Python)."""


if getattr(yaml, "__with_libyaml__", False):
    from yaml.cyaml import CParser

    class StrictCLoader(_Checks, yaml.composer.Composer, CParser, yaml.constructor.SafeConstructor,
                        yaml.resolver.Resolver):
        """The same checks over LibYAML's parser (8 times faster; every episode reads a few files), with
        PyYAML's own composer, so the checks see every node."""

        def __init__(self, stream):
            CParser.__init__(self, stream)
            yaml.composer.Composer.__init__(self)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)

    LOADER = StrictCLoader
else:
    LOADER = StrictLoader


class FieldProblem(yaml.YAMLError):
    """A problem with one value, found while checking the composed graph: its dotted field and what."""

    def __init__(self, field: str, problem: str):
        self.field, self.problem = field or "(top level)", problem
        super().__init__(f"{self.field}: {problem}")


_INT_TAG = "tag:yaml.org,2002:int"
_INT_READER = yaml.constructor.SafeConstructor()


def _check_int(node, path: str) -> None:
    """A YAML integer must fit 64 bits (a longer one would overflow a float or a C type later)."""
    text = str(node.value)
    line = node.start_mark.line + 1
    if len(text) > 40:
        raise FieldProblem(path, f"an integer of {len(text)} characters (line {line}) does not fit 64 bits")
    value = _INT_READER.construct_yaml_int(node)
    if not -INT_LIMIT <= value < INT_LIMIT:
        raise FieldProblem(path, f"integer {shown(value)} (line {line}) does not fit 64 bits")


def _children(node, path):
    """(child node, its dotted path) of a node; a mapping's keys and values both."""
    if isinstance(node, SequenceNode):
        return [(c, f"{path}[{i}]") for i, c in enumerate(node.value)]
    if isinstance(node, MappingNode):
        out = []
        seen = {}
        for k, v in node.value:
            name = str(k.value) if isinstance(k, ScalarNode) else "?"
            if isinstance(k, ScalarNode) and k.tag != _MERGE_TAG:
                key = (k.tag, k.value)
                field = f"{path}.{name}" if path else name
                if key in seen:
                    raise FieldProblem(field, f"duplicate key, on line {seen[key] + 1} and again on line "
                                              f"{k.start_mark.line + 1} (YAML would keep the last silently)")
                seen[key] = k.start_mark.line
            out.append((k, path))
            out.append((v, f"{path}.{name}" if path else name))
        return out
    return []


def check_graph(root) -> None:
    """Refuse duplicate keys, integers beyond 64 bits, a graph expanding to more than MAX_NODES nodes, and
    recursive aliases.

    The composed graph shares one node for every alias of an anchor, so it stays small; its expanded
    size is counted without expanding it (each shared node once, memoised)."""
    size: dict[int, int] = {}
    on_path: set[int] = set()
    stack = [(root, "", False)]
    while stack:
        node, path, done = stack.pop()
        key = id(node)
        if done:
            on_path.discard(key)
            if isinstance(node, ScalarNode) and node.tag == _INT_TAG:
                _check_int(node, path)
            total = 1 + sum(size[id(c)] for c, _ in _children(node, path))
            if total > MAX_NODES:
                raise FieldProblem(path, f"aliases expand it (line {node.start_mark.line + 1}) to more than "
                                         f"{MAX_NODES} values (an alias bomb?)")
            size[key] = total
            continue
        if key in size:
            continue
        if key in on_path:
            raise FieldProblem(path, f"an alias inside its own anchor (line {node.start_mark.line + 1}): a value "
                                     "that contains itself")
        on_path.add(key)
        stack.append((node, path, True))
        stack.extend((c, p, False) for c, p in _children(node, path))


def read_limited(path: Path) -> bytes:
    """The bytes of a regular file of at most MAX_FILE_BYTES; anything else is an InputError."""
    src = str(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise InputError(src, "(file)", f"cannot read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = ("a folder" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a file")
        raise InputError(src, "(file)", f"cannot read: {kind}, not a regular file")
    if st.st_size > MAX_FILE_BYTES:
        raise InputError(src, "(file)", f"{st.st_size} bytes; an input file may have at most {MAX_FILE_BYTES}")
    try:
        # O_NONBLOCK: should the path become a FIFO after the stat, the open does not wait for a writer.
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise InputError(src, "(file)", f"cannot read: {exc.strerror or exc}") from None
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
            raise InputError(src, "(file)", "cannot read: not a regular file")
        raw = f.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise InputError(src, "(file)", f"more than {MAX_FILE_BYTES} bytes; an input file may have at most that")
    return raw


def load_yaml_text(raw: bytes, source: str):
    """Parse the bytes of an input file strictly; raises InputError naming ``source``.

    A batch worker reads the same gait files for every episode: the parse of the same bytes is cached,
    and each caller gets its own deep copy (a problem is never cached: it raises anew)."""
    return copy.deepcopy(_parse_cached(raw, source, LOADER))


@functools.lru_cache(maxsize=64)
def _parse_cached(raw: bytes, source: str, loader):
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InputError(source, f"line {line}", f"not UTF-8 text (byte {raw[exc.start]:#04x} at offset "
                                                 f"{exc.start}); save the file as UTF-8") from None
    try:
        return yaml.load(text, Loader=loader)
    except FieldProblem as exc:
        raise InputError(source, exc.field, exc.problem) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "(file)"
        if isinstance(exc, yaml.reader.ReaderError):
            where = f"line {text[: exc.position].count(chr(10)) + 1}"
            char = exc.character if isinstance(exc.character, int) else ord(exc.character)
            problem = f"invalid YAML: control character {char:#04x} is not allowed"
        else:
            problem = getattr(exc, "problem", None) or str(exc)
            if isinstance(exc, ComposerError) and exc.context:
                problem = f"{exc.context}, {problem}"  # "expected a single document ..., but found another"
            problem = f"invalid YAML: {problem}"
        raise InputError(source, where, problem) from None


def read_yaml(path: str | Path):
    """Parse an input YAML file strictly (see the module's doc); raises InputError naming the file."""
    path = Path(path)
    return load_yaml_text(read_limited(path), str(path))
