"""Config keys: each one defined once, with its default, its allowed values and its doc.

A key is a field of a dataclass made with :func:`key`: its type annotation, its default, its
:class:`Rule` and its doc. The dataclasses compose as OmegaConf structured configs
(:mod:`deeprl.config.composition`), so OmegaConf checks each value's type as it merges; the Rule
adds what a type cannot say (ranges, choices, "auto or an integer") and describes the allowed
values in the one-line error (``<key>: expected ..., got ...``), for a wrong type too. The
dataclasses are next to the code that reads them: an algorithm's in its module, the run's in
:mod:`deeprl.config.run_keys`, the envs' in :mod:`deeprl.config.envs`.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any


class ConfigError(ValueError):
    """A user-facing configuration error: the message is one line naming key, expected and actual."""


@dataclass(frozen=True)
class Rule:
    kind: str  # int | float | bool | str | choice | int_list | str_or_null | float_or_null | int_or_null | int_or_auto | mapping | any
    low: float | None = None
    high: float | None = None
    low_open: bool = False  # True: value must be > low (not >=)
    choices: tuple[str, ...] = ()

    def describe(self) -> str:
        if self.kind == "choice":
            return f"one of {', '.join(self.choices)}"
        what = {"int": "an integer", "float": "a number", "bool": "true or false", "str": "a string",
                "int_list": "a non-empty list of positive integers", "str_or_null": "a path or null",
                "float_or_null": "a number or null", "int_or_null": "an integer or null", "int_or_auto": "auto or an integer",
                "mapping": "a mapping of names to values", "any": "a value"}[self.kind]
        if self.low is not None and self.high is not None:
            left = "(" if self.low_open else "["
            return f"{what} in {left}{_bound(self.low)}, {_bound(self.high)}]"
        if self.low is not None:
            return f"{what} {'>' if self.low_open else '>='} {_bound(self.low)}"
        return what

    def ok(self, value: Any) -> bool:
        if self.kind == "any" or (value is None and self.kind in ("str_or_null", "float_or_null", "int_or_null")):
            return True
        if self.kind == "mapping":
            return isinstance(value, dict) and all(isinstance(k, str) for k in value)
        if self.kind == "int_or_auto" and value == "auto":
            return True
        if self.kind == "choice":
            return value in self.choices
        if self.kind == "bool":
            return isinstance(value, bool)
        if self.kind in ("str", "str_or_null"):
            return isinstance(value, str)
        if self.kind == "int_list":
            return isinstance(value, (list, tuple)) and len(value) > 0 and all(_is_int(v) and v > 0 for v in value)
        numeric = _is_int(value) if self.kind in ("int", "int_or_auto", "int_or_null") else _is_finite_number(value)
        return numeric and self._in_range(value)

    def _in_range(self, value: float) -> bool:
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            return False
        return self.high is None or value <= self.high


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_finite_number(value: Any) -> bool:
    # nan passes every comparison and inf every lower bound: neither is a setting
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _bound(value: float) -> str:
    """A range's end as written: whole numbers in full (2147483647, not 2.14748e+09)."""
    return str(int(value)) if float(value).is_integer() else f"{value:g}"


def INT(low=None, high=None, low_open=False):
    return Rule("int", low, high, low_open)


def FLOAT(low=None, high=None, low_open=False):
    return Rule("float", low, high, low_open)


def CHOICE(*choices):
    return Rule("choice", choices=choices)


BOOL = Rule("bool")
UNIT = FLOAT(0.0, 1.0)  # probabilities, discounts
MAYBE_FLOAT = Rule("float_or_null")


def key(default: Any, rule: Rule, doc: str):
    """One config key of a dataclass: its default, its allowed values and what it does (the field's
    metadata holds the rule and the doc; :func:`key_rules` reads them for validation)."""
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: copy.deepcopy(default), metadata={"rule": rule, "doc": doc})
    return field(default=default, metadata={"rule": rule, "doc": doc})


def _key_metadata(config: type, name: str, prefix: str) -> dict[str, Any]:
    """``{prefix + key: the field's metadata[name]}`` of a :func:`key` dataclass (nested ones as ``name.key``)."""
    out = {}
    for f in dataclasses.fields(config):
        if name in f.metadata:
            out[f"{prefix}{f.name}"] = f.metadata[name]
        else:
            out.update(_key_metadata(f.default_factory, name, f"{prefix}{f.name}."))
    return out


def key_rules(config: type, prefix: str = "") -> dict[str, Rule]:
    """``{prefix + name: rule}`` of a :func:`key` dataclass."""
    return _key_metadata(config, "rule", prefix)


def key_docs(config: type, prefix: str = "") -> dict[str, str]:
    """``{prefix + name: doc}`` of a :func:`key` dataclass."""
    return _key_metadata(config, "doc", prefix)


def key_defaults(config: type) -> dict[str, Any]:
    """The defaults of a :func:`key` dataclass as a plain dict (what Hydra composes)."""
    out = {}
    for f in dataclasses.fields(config):
        value = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        out[f.name] = key_defaults(type(value)) if dataclasses.is_dataclass(value) else value
    return out


def error_line(err: BaseException) -> str:
    """An exception as one line: its type and the first non-empty line of its message."""
    message = next((line.strip() for line in str(err).splitlines() if line.strip()), "")
    return f"{type(err).__name__}: {message}" if message else type(err).__name__


def show_value(value: Any, rule: Rule | None = None) -> str:
    """A refused value as the error line shows it. A float key's typed field holds a whole number
    given as ``-1`` as ``-1.0`` (OmegaConf converts it as it merges): shown as given."""
    if isinstance(value, str):
        return f"{value!r} ({type(value).__name__})"
    if rule is not None and rule.kind in ("float", "float_or_null") and isinstance(value, float) and value.is_integer():
        return _bound(value)
    return repr(value)


# deeprl's MLP's keys, checked before anything is built (other networks check their own keys when built)
MLP_RULES = {"network.hidden_sizes": Rule("int_list"), "network.activation": CHOICE("relu", "tanh", "elu", "gelu", "silu")}
