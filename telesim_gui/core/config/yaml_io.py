"""YAML in and out: safe loading within a file's limits (yaml_limits.py) that refuses duplicate
keys, stable and readable dumping, and rewriting only the changed values of a YAML text, so a
person's comments and layout survive a save."""

from __future__ import annotations

from pathlib import Path

import yaml

from telesim_gui.core.config.yaml_limits import (
    EventParser,
    YamlLimits,
    YamlSyntaxError,
    check_shape,
    read_bounded_bytes,
)

__all__ = ["YamlLimits", "YamlSyntaxError", "dump_yaml", "patch_yaml_text", "plain_data", "read_yaml",
           "read_yaml_text"]


class _StrictLoader(EventParser):
    """safe_load, except that a key written twice is an error instead of the last one winning."""


def _mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen: set = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"key '{key}' appears twice in one mapping", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)


def read_yaml(path: Path, limits: YamlLimits):
    """The data of one YAML file, read only within `limits`: every file the app reads comes here.
    Raises YamlSyntaxError (YamlOverLimit past a limit) with one line to show, or OSError."""
    return read_yaml_text(path, limits)[1]


def read_yaml_text(path: Path, limits: YamlLimits) -> tuple[str, object]:
    """(the text, its data) from one read of the file, within `limits` (see read_yaml)."""
    data = read_bounded_bytes(path, limits)  # the size, before anything is decoded or parsed
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise YamlSyntaxError("is not UTF-8 text", None) from None
    try:
        check_shape(text, limits)  # depth and value count, before the (recursive) tree is built
        return text, yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        raise YamlSyntaxError(f"YAML syntax error: {exc.problem or exc.context}", line) from None
    except yaml.YAMLError as exc:
        raise YamlSyntaxError(f"YAML syntax error: {exc}", None) from None


class _Dumper(yaml.SafeDumper):
    pass


def _short_lists(dumper: yaml.SafeDumper, data: list):
    # Vectors and joint lists read best on one line: [0.0, 0.25, -0.08].
    flow = all(isinstance(v, int | float | str | bool) for v in data) and len(data) <= 8
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _short_lists)
_Dumper.add_representer(tuple, _short_lists)


def plain_data(data):
    """numpy scalars and tuples as the plain Python values YAML knows."""
    if isinstance(data, dict):
        return {k: plain_data(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [plain_data(v) for v in data]
    if hasattr(data, "item") and callable(data.item):  # numpy scalar
        return data.item()
    return data


def dump_yaml(data, header: str = "") -> str:
    body = yaml.dump(plain_data(data), Dumper=_Dumper, sort_keys=False, allow_unicode=True, width=100)
    return header + body


# --- rewriting only the changed values of a YAML text --------------------------------------------


def patch_yaml_text(text: str, old: dict, new: dict) -> str | None:
    """`text` (which reads as `old`) with only the values that differ in `new` rewritten.

    Scalars and flow collections (`[0, 0, 1]`, `{name: table, ...}`) are replaced in place; keys
    new to a block mapping are inserted before its first key; block lists of flow items grow or
    shrink at the end. Anything else returns None, as does a result that does not read back as
    `new`: the caller then dumps the file whole.
    """
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError:
        return None
    edits = _Edits(text)
    if root is None or not _patch(root, plain_data(old), plain_data(new), edits):
        return None
    out = text
    for start, end, replacement in sorted(edits, key=lambda e: (e[0], e[1]), reverse=True):
        out = out[:start] + replacement + out[end:]
    try:
        same = plain_data(yaml.safe_load(out)) == plain_data(new)
    except yaml.YAMLError:
        same = False
    return out if same else None


class _Edits(list):
    """(start, end, replacement) spans of one text, and the text, to look around a node."""

    def __init__(self, text: str):
        super().__init__()
        self.text = text


def _flow(value) -> str:
    # Dumped as a list member so strings get the quoting a flow context needs ("a, b" → 'a, b').
    text = yaml.safe_dump([value], default_flow_style=True, width=10**9, sort_keys=False, allow_unicode=True)
    return text.strip()[1:-1]


def _exact_end(node: yaml.Node) -> bool:
    """Whether a node's end mark is where its text ends (a block collection's runs into what follows)."""
    if isinstance(node, yaml.ScalarNode):
        return node.style not in ("|", ">")
    return bool(node.flow_style)


def _replace(node: yaml.Node, value, edits: _Edits) -> bool:
    if not _exact_end(node):
        return False
    edits.append((node.start_mark.index, node.end_mark.index, _flow(value)))
    return True


def _patch(node: yaml.Node, old, new, edits: _Edits) -> bool:
    if type(old) is type(new) and old == new:
        return True
    if isinstance(node, yaml.MappingNode) and isinstance(old, dict) and isinstance(new, dict):
        return _patch_mapping(node, old, new, edits)
    if isinstance(node, yaml.SequenceNode) and isinstance(old, list) and isinstance(new, list):
        return _patch_sequence(node, old, new, edits)
    return _replace(node, new, edits)


def _patch_mapping(node: yaml.MappingNode, old: dict, new: dict, edits: _Edits) -> bool:
    values = {k.value: v for k, v in node.value if isinstance(k, yaml.ScalarNode)}
    if set(values) != set(old) or not set(old) <= set(new):
        return _replace(node, new, edits)
    added = [key for key in new if key not in old]
    if added and node.flow_style:
        return _replace(node, new, edits)
    if not all(_patch(values[key], old[key], new[key], edits) for key in old):
        return False
    if added:
        first_key = node.value[0][0].start_mark
        indent = " " * first_key.column
        block = dump_yaml({key: new[key] for key in added}).splitlines()
        edits.append((first_key.index, first_key.index, "".join(line + "\n" + indent for line in block)))
    return True


def _patch_sequence(node: yaml.SequenceNode, old: list, new: list, edits: _Edits) -> bool:
    if len(old) == len(new):
        return all(_patch(n, o, v, edits) for n, o, v in zip(node.value, old, new, strict=True))
    if node.flow_style or not node.value or not all(_exact_end(n) for n in node.value):
        return _replace(node, new, edits)
    common = min(len(old), len(new))
    if not all(_patch(n, o, v, edits) for n, o, v in zip(node.value[:common], old[:common], new[:common], strict=True)):
        return False
    last_end = node.value[-1].end_mark.index
    if len(new) > len(old):
        indent = " " * node.start_mark.column
        edits.append((last_end, last_end, "".join(f"\n{indent}- {_flow(item)}" for item in new[common:])))
    elif common == 0:
        # `planes: []` on the key's line rather than a lone `[]` on the next one.
        key_line = edits.text[:node.start_mark.index].rstrip(" \n")
        if key_line.endswith(":"):
            edits.append((len(key_line), last_end, " []"))
        else:
            edits.append((node.start_mark.index, last_end, "[]"))
    else:
        edits.append((node.value[common - 1].end_mark.index, last_end, ""))
    return True
