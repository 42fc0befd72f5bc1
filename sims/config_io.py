"""Typed loading of scenario files and `--set path.to.field=value` overrides, with clear errors.

Every user mistake (missing file, YAML syntax, unknown key, wrong type, value out of range)
becomes a `ScenarioError` whose message names the file and the field; the CLI prints it and
exits non-zero without a traceback.
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from pathlib import Path
from typing import TypeVar

from pydrake.common.yaml import yaml_load_typed

T = TypeVar("T")


class ScenarioError(Exception):
    """A user mistake in a scenario file or an override."""


@functools.cache
def resolve_annotations(schema: type) -> type:
    """Replace postponed (string) field annotations in a dataclass tree by their types.

    pydrake's `yaml_load_typed` reads `field.type` as it is; a module with
    `from __future__ import annotations` leaves strings there. Resolved once per class.
    """
    for arg in typing.get_args(schema):
        resolve_annotations(arg)
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        for f in dataclasses.fields(schema):
            f.type = hints[f.name]
            resolve_annotations(f.type)
    return schema


def load_typed(schema: type[T], path: Path) -> T:
    """Load `path` as `schema`, turning every failure into a ScenarioError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: no such scenario file")
    try:
        return yaml_load_typed(schema=resolve_annotations(schema), filename=str(path))
    except Exception as error:  # yaml and Drake raise RuntimeError, ValueError, yaml.YAMLError
        raise ScenarioError(f"{path}: {_describe(error)}") from None


def apply_override(obj, assignment: str, source: str = "--set"):
    """Return `obj` (a dataclass tree) with `path.to.field=value` applied.

    The value is parsed by `yaml_load_typed` against the type of the dataclass that owns the
    field, so types are checked exactly as in a file. List elements are addressed by index
    (`humans.0.height=1.8`).
    """
    if "=" not in assignment:
        raise ScenarioError(f"{source} {assignment!r}: expected path.to.field=value")
    key, value = assignment.split("=", 1)
    parts = [p for p in key.strip().split(".") if p]
    if not parts:
        raise ScenarioError(f"{source} {assignment!r}: empty field path")
    try:
        return _set(obj, parts, value.strip(), key)
    except ScenarioError:
        raise
    except Exception as error:
        raise ScenarioError(f"{source} {key}: {_describe(error)}") from None


def _set(obj, parts: list[str], value: str, key: str):
    head, rest = parts[0], parts[1:]
    if isinstance(obj, list):
        if not head.isdigit() or int(head) >= len(obj):
            raise ScenarioError(f"--set {key}: {head!r} is not an index of a list of {len(obj)}")
        index = int(head)
        copy = list(obj)
        if not rest:
            raise ScenarioError(f"--set {key}: set a field of the list element, not the element")
        copy[index] = _set(obj[index], rest, value, key)
        return copy
    if not dataclasses.is_dataclass(obj):
        raise ScenarioError(f"--set {key}: {head!r} is below a value that has no fields")
    names = [f.name for f in dataclasses.fields(obj)]
    if head not in names:
        raise ScenarioError(f"--set {key}: unknown field {head!r}; known: {', '.join(names)}")
    if rest:
        return dataclasses.replace(obj, **{head: _set(getattr(obj, head), rest, value, key)})
    schema = resolve_annotations(type(obj))
    return yaml_load_typed(schema=schema, data=f"{head}: {value}", defaults=obj)


def _describe(error: Exception) -> str:
    text = str(error).strip().splitlines()
    return text[0] if text else type(error).__name__
