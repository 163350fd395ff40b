"""RL Zoo's Python-in-strings (``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``) parsed
with :mod:`ast` into plain values, never evaluated: literals, ``{...}`` and ``dict(k=v)``; a
name or dotted name becomes a :class:`Symbol` for the caller to translate or refuse; anything
else (another call, an operator, a subscript, a lambda) is :class:`NotALiteral`."""

from __future__ import annotations

import ast
from typing import Any

__all__ = ["NotALiteral", "Symbol", "parse_literal"]

#: the longest Python string of a zoo file parsed (the longest in rl_zoo3 2.9.2 is ~130)
_MAX_TEXT = 4000


class Symbol(str):
    """A name in a zoo string that is not a literal (``nn.ReLU``, ``RMSpropTFLike``)."""


class NotALiteral(ValueError):
    """A zoo string that is not a literal; never evaluated."""


def parse_literal(text: str) -> Any:
    """The value of a zoo string such as ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``:
    numbers, strings, booleans, ``None``, lists, tuples (as lists), ``{...}`` and
    ``dict(k=v, ...)`` (as dicts); a name or dotted name (``nn.Tanh``) becomes a marked string
    for the caller to translate or refuse. Anything else (another call, an operator, a
    subscript, a lambda) raises :class:`NotALiteral` (a ``ValueError``); nothing is evaluated.
    """
    if len(text) > _MAX_TEXT:
        raise NotALiteral(f"a string of {len(text)} characters (more than {_MAX_TEXT})")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise NotALiteral(f"not a Python expression: {text!r} ({exc.msg})") from None
    return _value(tree.body, text)


_CONSTANTS = (int, float, str, bool, type(None))


def _value(node: ast.expr, text: str) -> Any:
    if isinstance(node, ast.Constant) and isinstance(node.value, _CONSTANTS):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        operand = _value(node.operand, text)
        if isinstance(operand, (int, float)) and not isinstance(operand, bool):
            return -operand if isinstance(node.op, ast.USub) else operand
    elif isinstance(node, (ast.List, ast.Tuple)):
        return [_value(e, text) for e in node.elts]
    elif isinstance(node, ast.Dict):
        if all(k is not None for k in node.keys):
            pairs = zip(node.keys, node.values, strict=True)
            return {_key(k, text): _value(v, text) for k, v in pairs}
    elif isinstance(node, ast.Call) and _is_dict_call(node):
        return {str(k.arg): _value(k.value, text) for k in node.keywords}
    elif isinstance(node, (ast.Name, ast.Attribute)) and _dotted(node):
        return Symbol(_dotted(node))
    raise NotALiteral(f"{ast.get_source_segment(text, node) or type(node).__name__!r} in {text!r}")


def _key(node: ast.expr | None, text: str) -> str:
    key = _value(node, text) if node is not None else None
    if not isinstance(key, str) or isinstance(key, Symbol):
        raise NotALiteral(f"a table key that is not a string in {text!r}")
    return key


def _is_dict_call(node: ast.Call) -> bool:
    return (
        isinstance(node.func, ast.Name)
        and node.func.id == "dict"
        and not node.args
        and all(k.arg is not None for k in node.keywords)
    )


def _dotted(node: ast.expr) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return f"{base}.{node.attr}" if base else ""
    return ""
