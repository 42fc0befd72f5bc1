"""Typed loading of scenario files and `--set path.to.field=value` overrides, with clear errors.

Every user mistake (missing file, YAML syntax, duplicate or unknown key, wrong type, value out
of range or not finite) becomes one `ScenarioError` whose message names where it came from
(the file and YAML line, or the `--set` override as typed) and the field as a dotted path
(`humans.0.height`, the form `--set` takes); the CLI prints it and exits with status 2.

The file is first composed into YAML nodes and checked against the dataclass schema node by
node (so a type error names its field and line), then loaded with pydrake's `yaml_load_typed`.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import operator
import re
import types
import typing
from pathlib import Path
from typing import TypeVar

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from attn_drake.diagrams.scenario import FieldError

T = TypeVar("T")


class ScenarioError(Exception):
    """A user mistake in a scenario file or an override."""


class RunFailed(Exception):
    """A run that failed after it started (a bug or a crash, not a user mistake); the message
    names the `error.txt` that holds the traceback."""


@dataclasses.dataclass
class Source:
    """Where a loaded scenario's values came from: its file (as given), the YAML line of each
    field path, and the `--set` overrides applied on top, in order."""

    file: str
    lines: dict[str, int] = dataclasses.field(default_factory=dict)
    overrides: list[tuple[str, str]] = dataclasses.field(default_factory=list)  # (path, text)

    @property
    def folder(self) -> Path:
        return Path(self.file).parent

    def where(self, path: str) -> str:
        """`file:line` of the nearest recorded ancestor of `path` (or the file alone)."""
        probe = path
        while probe:
            if probe in self.lines:
                return f"{self.file}:{self.lines[probe]}"
            probe = probe.rpartition(".")[0]
        return f"{self.file}:{self.lines['']}" if "" in self.lines else self.file

    def related_override(self, path: str) -> str | None:
        """The last override whose path contains `path` or lies inside it."""
        if not path:
            return None
        for key, text in reversed(self.overrides):
            if _within(path, key) or _within(key, path):
                return text
        return None

    def error(self, error: FieldError, culprit: str | None = None) -> ScenarioError:
        """`error` blamed on its override (`--set ...`) or on the file and line."""
        override = self.related_override(error.path) or culprit
        if override is not None:
            return ScenarioError(f"--set {override}: {error} (scenario {self.file})")
        return ScenarioError(f"{self.where(error.path)}: {error}")


def _within(path: str, ancestor: str) -> bool:
    return path == ancestor or path.startswith(ancestor + ".")


def join(path: str, name) -> str:
    return f"{path}.{name}" if path else str(name)


# Loading schemas. pydrake's `yaml_load_typed` reads each `field.type` as it is, and a module
# with `from __future__ import annotations` leaves a string there. Instead of rewriting other
# modules' classes, the loader gets a twin of every dataclass: the same name (its YAML tag),
# fields and defaults, with the annotations resolved; the loaded twin is then copied into the
# real class as `yaml_load_typed` fills one (a default instance, set field by field).


@functools.cache
def field_types(schema: type) -> dict[str, object]:
    """Field name -> resolved type of a dataclass."""
    hints = typing.get_type_hints(schema)
    return {f.name: hints[f.name] for f in dataclasses.fields(schema)}


@functools.cache
def _twin_type(kind):
    """`kind` with every dataclass in it replaced by its loading twin."""
    if dataclasses.is_dataclass(kind):
        return _twin(kind)
    args = typing.get_args(kind)
    if not args:
        return kind
    twins = tuple(_twin_type(a) for a in args)
    if typing.get_origin(kind) in (typing.Union, types.UnionType):
        return functools.reduce(operator.or_, twins)
    return typing.get_origin(kind)[twins]  # list[...], dict[...]


def _twin(schema: type) -> type:
    """The loading twin of dataclass `schema` (above); `real_schema` names `schema`."""
    specs = []
    for f in dataclasses.fields(schema):
        if f.default is not dataclasses.MISSING:
            spec = dataclasses.field(default=_to_twin(f.default))
        elif f.default_factory is not dataclasses.MISSING:
            spec = dataclasses.field(
                default_factory=lambda make=f.default_factory: _to_twin(make())
            )
        else:
            spec = dataclasses.field()
        specs.append((f.name, _twin_type(field_types(schema)[f.name]), spec))
    twin = dataclasses.make_dataclass(schema.__name__, specs)
    twin.real_schema = schema
    return twin


def _to_twin(value):
    """A copy of `value` (a config tree) made of twins."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        twin = _twin_type(type(value))
        return twin(**{f.name: _to_twin(getattr(value, f.name)) for f in dataclasses.fields(value)})
    if isinstance(value, list):
        return [_to_twin(v) for v in value]
    if isinstance(value, dict):
        return {k: _to_twin(v) for k, v in value.items()}
    return value


def _from_twin(value):
    """The config tree of the real classes that a tree of twins stands for."""
    real = getattr(type(value), "real_schema", None)
    if real is not None:
        out = real()
        for f in dataclasses.fields(value):
            setattr(out, f.name, _from_twin(getattr(value, f.name)))
        return out
    if isinstance(value, list):
        return [_from_twin(v) for v in value]
    if isinstance(value, dict):
        return {k: _from_twin(v) for k, v in value.items()}
    return value


def _load(schema: type[T], text: str, defaults=None) -> T:
    """`yaml_load_typed` of `text` as `schema` (over `defaults`), through the twins."""
    twin = _twin_type(schema)
    if defaults is None:
        return _from_twin(yaml_load_typed(schema=twin, data=text))
    return _from_twin(yaml_load_typed(schema=twin, data=text, defaults=_to_twin(defaults)))


def dump_typed(obj) -> str:
    """`obj` (a config tree) as YAML text that `load_typed` reads back (pydrake's
    `yaml_dump_typed` through the twins: tags for the union variants)."""
    return yaml_dump_typed(_to_twin(obj))


def load_typed(schema: type[T], path: Path | str) -> T:
    """Load `path` as `schema`; every failure is a ScenarioError naming file, line and field."""
    return load_with_source(schema, path)[0]


def load_with_source(schema: type[T], path: Path | str) -> tuple[T, Source]:
    """Load `path` as `schema`; also return its `Source` (the YAML line of every field)."""
    given = str(path)
    path = Path(path)
    if path.is_dir():
        raise ScenarioError(f"{given}: is a folder, not a scenario file")
    if not path.is_file():
        raise ScenarioError(f"{given}: no such scenario file")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(f"{given}: cannot be read as text ({error})") from None
    source = Source(given)
    node = _compose(text, given)
    if node is None:
        raise ScenarioError(
            f"{given}: the file is empty; a scenario is a YAML mapping such as `duration: 10`"
        )
    try:
        _check(node, schema, "", source.lines)
    except FieldError as error:
        raise ScenarioError(f"{source.where(error.path)}: {error}") from None
    try:
        return _load(schema, text), source
    except Exception as error:  # noqa: BLE001  (the node check should have caught it)
        raise ScenarioError(f"{given}: {_describe(error)}") from None


def _compose(text: str, where: str):
    """The YAML node tree of `text`; a syntax error names `where`, its line and column."""
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as error:
        mark, context = error.problem_mark or error.context_mark, error.context_mark
        line = f":{mark.line + 1}:{mark.column + 1}" if mark else ""
        what = error.problem or error.context or "syntax error"
        if error.context and context is not None and error.problem:
            what += f" ({error.context} at {context.line + 1}:{context.column + 1})"
        raise ScenarioError(f"{where}{line}: not valid YAML: {what}") from None
    except yaml.YAMLError as error:
        raise ScenarioError(f"{where}: not valid YAML: {_describe(error)}") from None


# Node check: the schema walk of pydrake's yaml_load_typed, with field paths and lines.

_TAG = "tag:yaml.org,2002:"
_NONE = type(None)


def _kind(node) -> str:
    if isinstance(node, yaml.MappingNode):
        return "a mapping"
    if isinstance(node, yaml.SequenceNode):
        return "a list"
    if node.tag == _TAG + "null":
        return "nothing (null)"
    return repr(node.value)


def _check(node, schema, path: str, lines: dict[str, int]) -> None:
    """Raise FieldError if `node` does not load as `schema`; record each field's line."""
    lines.setdefault(path, node.start_mark.line + 1)
    origin, args = typing.get_origin(schema), typing.get_args(schema)
    if origin in (typing.Union, types.UnionType):
        _check_union(node, args, path, lines)
    elif schema in (bool, int, float, str):
        _check_scalar(node, schema, path)
    elif origin is list:
        if not isinstance(node, yaml.SequenceNode):
            raise FieldError(path, f"expected a list, got {_kind(node)}")
        for i, item in enumerate(node.value):
            _check(item, args[0], join(path, i), lines)
    elif origin is dict:
        for key, value in _mapping(node, path, "a mapping", lines):
            _check(value, args[1], join(path, key), lines)
    elif dataclasses.is_dataclass(schema):
        _check_fields(node, schema, path, lines)


def _mapping(node, path: str, what: str, lines: dict[str, int]) -> list[tuple[str, object]]:
    """The (key, value node) pairs of a mapping node; duplicate keys are an error."""
    if not isinstance(node, yaml.MappingNode):
        raise FieldError(path, f"expected {what}, got {_kind(node)}")
    seen: dict[str, int] = {}
    pairs = []
    for key_node, value in node.value:
        key = key_node.value if isinstance(key_node, yaml.ScalarNode) else None
        if not isinstance(key, str):
            raise FieldError(path, f"line {key_node.start_mark.line + 1}: a key must be a name")
        line = key_node.start_mark.line + 1
        if key in seen:
            lines[join(path, key)] = line
            raise FieldError(join(path, key), f"given twice (lines {seen[key]} and {line})")
        seen[key] = line
        pairs.append((key, value))
    return pairs


def _check_fields(node, schema, path: str, lines: dict[str, int]) -> None:
    what = "a mapping of fields (`key: value`)"
    fields = field_types(schema)
    for key, value in _mapping(node, path, what, lines):
        if key not in fields:
            close = difflib.get_close_matches(key, fields, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            lines.setdefault(join(path, key), value.start_mark.line + 1)
            raise FieldError(join(path, key), f"unknown field{hint}; known: {', '.join(fields)}")
        _check(value, fields[key], join(path, key), lines)


def _check_union(node, args, path: str, lines: dict[str, int]) -> None:
    if _NONE in args and isinstance(node, yaml.ScalarNode) and node.tag == _TAG + "null":
        return
    options = [a for a in args if a is not _NONE]
    classes = [a for a in options if dataclasses.is_dataclass(a)]
    if node.tag.startswith("!"):
        names = {a.__name__: a for a in classes}
        if node.tag[1:] not in names:
            known = ", ".join(f"!{n}" for n in names) or "none"
            raise FieldError(path, f"unknown type tag {node.tag}; allowed: {known}")
        _check_fields(node, names[node.tag[1:]], path, lines)
        return
    if len(classes) > 1 and isinstance(node, yaml.ScalarNode):  # e.g. an old `algorithm: trrt`
        raise FieldError(path, _tag_hint(node, classes))
    if len(options) == 1 or classes:
        _check(node, options[0], path, lines)
        return
    errors = []
    for option in options:  # a union of scalars: any one fits
        try:
            _check(node, option, path, lines)
            return
        except FieldError as error:
            errors.append(error.message)
    raise FieldError(path, " or ".join(errors))


def _tag_hint(node, classes: list[type]) -> str:
    """A plain value where one of several dataclasses is chosen by its YAML tag: name the tags
    (the one whose name the value spells first)."""
    tags = [f"!{a.__name__} {{}}" for a in classes]
    named = [t for t, a in zip(tags, classes) if a.__name__.lower() == str(node.value).lower()]
    hint = f"; write `{named[0]}`" if named else ""
    return f"expected a type tag: {' or '.join(tags)}, got {_kind(node)}{hint}"


_EXPECTED = {bool: "true or false", int: "a whole number", float: "a number", str: "a text"}


def _check_scalar(node, schema, path: str) -> None:
    """Accept what `yaml_load_typed` accepts: exact types, int -> float, whole float -> int,
    text that Python's float()/int() parse, and true/false text for a bool."""
    if not isinstance(node, yaml.ScalarNode) or node.tag.startswith("!"):
        raise FieldError(path, f"expected {_EXPECTED[schema]}, got {_kind(node)}")
    tag, text = node.tag.removeprefix(_TAG), node.value
    ok = {
        bool: tag == "bool" or (tag == "str" and text in ("true", "false")),
        str: tag == "str",
        float: tag in ("int", "float") or (tag == "str" and _parses(float, text)),
        int: tag == "int"
        or (tag == "float" and _whole(text))
        or (tag == "str" and _parses(int, text)),
    }[schema]
    if not ok:
        raise FieldError(path, f"expected {_EXPECTED[schema]}, got {_kind(node)}")


def _parses(kind, text: str) -> bool:
    try:
        kind(text)
    except ValueError:
        return False
    return True


def _whole(text: str) -> bool:
    value = yaml.safe_load(text)
    return isinstance(value, float) and value.is_integer()


# Overrides.


def override_path(assignment: str) -> str:
    """The dotted field path of `path.to.field=value` (normalised: no empty parts)."""
    key = assignment.split("=", 1)[0]
    return ".".join(p for p in key.strip().split(".") if p)


def apply_override(obj, assignment: str, source: str = "--set"):
    """Return `obj` (a dataclass tree) with `path.to.field=value` applied.

    The value is checked and parsed against the type of the field exactly as in a file
    (`yaml_load_typed` on the owning dataclass). List elements are addressed by index
    (`humans.0.height=1.8`). A mistake is a ScenarioError quoting the override.
    """
    if "=" not in assignment:
        raise ScenarioError(f"{source} {assignment}: expected path.to.field=value")
    key, value = assignment.split("=", 1)
    parts = override_path(assignment).split(".") if override_path(assignment) else []
    if not parts:
        raise ScenarioError(f"{source} {assignment}: empty field path")
    try:
        return _set(obj, parts, value.strip(), "")
    except FieldError as error:
        raise ScenarioError(f"{source} {assignment}: {error}") from None
    except ScenarioError as error:
        raise ScenarioError(f"{source} {assignment}: {error}") from None
    except Exception as error:  # noqa: BLE001  (pydrake's loader: RuntimeError, ValueError)
        raise ScenarioError(f"{source} {assignment}: {_describe(error)}") from None


def _set(obj, parts: list[str], value: str, path: str):
    head, rest = parts[0], parts[1:]
    here = join(path, head)
    if isinstance(obj, list):
        if not head.isdigit() or int(head) >= len(obj):
            raise FieldError(here, f"{head!r} is not an index of a list of {len(obj)}")
        if not rest:
            raise FieldError(here, "set a field of the list element, not the element")
        copy = list(obj)
        copy[int(head)] = _set(obj[int(head)], rest, value, here)
        return copy
    if not dataclasses.is_dataclass(obj):
        raise FieldError(here, f"{head!r} is below a value that has no fields")
    names = [f.name for f in dataclasses.fields(obj)]
    if head not in names:
        raise FieldError(here, f"unknown field {head!r}; known: {', '.join(names)}")
    if rest:
        return dataclasses.replace(obj, **{head: _set(getattr(obj, head), rest, value, here)})
    schema = type(obj)
    text = f"{head}: {value}"
    node = _compose(text, "the value")
    if node is None or not isinstance(node, yaml.MappingNode):
        raise FieldError(here, f"cannot read {value!r} as a YAML value")
    _check_fields(node, schema, path, {})
    return _load(schema, text, defaults=obj)


# Checks of a loaded tree.


def check_finite(obj, path: str = "") -> None:
    """Raise FieldError at the first NaN or infinite number of a dataclass tree."""
    if isinstance(obj, float):
        if not math.isfinite(obj):
            raise FieldError(path, f"must be a finite number, got {obj}")
    elif isinstance(obj, list | tuple):
        for i, item in enumerate(obj):
            check_finite(item, join(path, i))
    elif isinstance(obj, dict):
        for key, item in obj.items():
            check_finite(item, join(path, key))
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            check_finite(getattr(obj, f.name), join(path, f.name))


_QUALIFIED = re.compile(r"^(\w+)\.(\w+(?:\.\w+)*)(?=[:\s])[:\s]*")


def validate_tree(obj, path: str = "") -> None:
    """Call every argument-free `validate()` of a dataclass tree, children first, and raise
    its ValueError as a FieldError at the dataclass's path: a message that starts with
    `ClassName.field` (the convention of the config classes) gets `path.field`."""
    if isinstance(obj, list | tuple):
        for i, item in enumerate(obj):
            validate_tree(item, join(path, i))
        return
    if isinstance(obj, dict):
        for key, item in obj.items():
            validate_tree(item, join(path, key))
        return
    if not dataclasses.is_dataclass(obj) or isinstance(obj, type):
        return
    for f in dataclasses.fields(obj):
        validate_tree(getattr(obj, f.name), join(path, f.name))
    method = getattr(obj, "validate", None)
    if method is None or _required_args(method):
        return
    try:
        method()
    except FieldError as error:
        raise FieldError(join(path, error.path) if error.path else path, error.message) from None
    except ValueError as error:
        raise _locate(str(error), obj, path) from None


def _required_args(method) -> bool:
    import inspect

    params = inspect.signature(method).parameters.values()
    return any(p.default is inspect.Parameter.empty for p in params)


def _locate(message: str, obj, path: str) -> FieldError:
    match = _QUALIFIED.match(message)
    names = {f.name for f in dataclasses.fields(obj)}
    if match and match.group(1) == type(obj).__name__ and match.group(2).split(".")[0] in names:
        return FieldError(join(path, match.group(2)), message[match.end() :])
    return FieldError(path, message)


def _describe(error: Exception) -> str:
    text = str(error).strip().splitlines()
    return text[0] if text else type(error).__name__
