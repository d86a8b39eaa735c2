"""The options layer: frozen dataclasses whose fields carry their range, unit and help.

Each scenario and each study owns one such dataclass (:class:`Options` subclass).  Its fields are
declared with :func:`option`, which records an :class:`OptionSpec`: the kind of value, its valid
range (:class:`~bike_pin.util.ranges.Range`), its unit and one line of help.  Everything that takes
an option goes through the same spec:

* the Python API: ``PropulsionOptions(amplitude=0.5)`` or ``PropulsionOptions.from_mapping(kw)``
  checks every value (type, range) and the class's own cross-checks (:meth:`Options.validate`);
* the command line: flags are built from the fields (:meth:`OptionSpec.argparse_type`, the help
  text of :meth:`OptionSpec.help_text`);
* a sweep's grid and ranges: text is parsed by :meth:`OptionSpec.parse` and each point is an
  instance of the options class, checked before the sweep starts.

So every bound is written once and is the same in the CLI and the API.  Lowest layer: standard
library only.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from ..errors import BikePinError
from .ranges import Range, in_range

#: Key of an option's :class:`OptionSpec` in its dataclass field's metadata.
SPEC_KEY = "bike_pin.option"
#: The kinds of option values.
KINDS = ("float", "int", "bool", "choice", "text")


class OptionError(BikePinError):
    """An unknown option, a value of the wrong type or out of its range, or options that contradict each other."""


@dataclass(frozen=True)
class OptionSpec:
    """What one option accepts.

    Attributes
    ----------
    help : str
        One line, without the unit (the unit is :attr:`unit`).
    unit : str
        SI unit of the value (``"-"`` for none).
    kind : {"float", "int", "bool", "choice", "text"}
    range : Range or None
        Valid values of a ``float`` / ``int`` option.
    choices : tuple of str
        Valid values of a ``choice`` option.
    optional : bool
        ``None`` is a valid value (meaning "not set": no limit, no override...).
    name : str
        The field name (set by :class:`Options`).
    """

    help: str
    unit: str = "-"
    kind: str = "float"
    range: Range | None = None
    choices: tuple[str, ...] = ()
    optional: bool = False
    name: str = ""

    @property
    def flag(self) -> str:
        """The command-line flag: ``--`` + the name with ``-`` for ``_``."""
        return "--" + self.name.replace("_", "-")

    def range_text(self) -> str:
        """The valid values in words (``"> 0 and <= 1000"``, ``"true or false"``, ``"one of a, b"``)."""
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        if self.kind == "text":
            return "a non-empty text"
        return (self.range or Range(integer=self.kind == "int")).text()

    def check(self, value, error=OptionError):
        """``value`` converted to the option's type, else ``error`` naming the flag and the valid values."""
        what = f"{self.flag} (option {self.name})"
        if value is None:
            if self.optional:
                return None
            raise error(f"{what} must be given, got None")
        if self.kind == "bool":
            if not isinstance(value, bool) and type(value).__name__ != "bool_":
                raise error(f"{what} must be true or false, got {value!r}")
            return bool(value)
        if self.kind == "choice":
            if value not in self.choices:
                raise error(f"{what} must be one of {', '.join(self.choices)}; got {value!r}")
            return str(value)
        if self.kind == "text":
            if not isinstance(value, str) or not value or "\x00" in value:
                raise error(f"{what} must be a non-empty text, got {value!r}")
            return value
        if isinstance(value, bool) or type(value).__name__ == "bool_" or not isinstance(value, numbers.Real):
            raise error(f"{what} must be a number, got {value!r}")
        if self.kind == "int":
            if not float(value).is_integer():
                raise error(f"{what} must be an integer, got {value!r}")
            v = int(value)
        else:
            v = float(value)
        rng = self.range or Range()
        if not rng.contains(v):
            raise error(f"{self.flag} must be {rng.requirement(v)} (option {self.name}), got {value!r}")
        return v

    def parse(self, text: str, error=OptionError):
        """A value from its text (a sweep's grid, a TOML or CLI string), checked."""
        t = str(text).strip()
        if self.optional and t.lower() in ("none", "off"):
            return None
        if self.kind == "bool":
            low = t.lower()
            if low in ("1", "true", "yes", "on"):
                return True
            if low in ("0", "false", "no", "off"):
                return False
            raise error(f"option {self.name!r} is on/off: give true or false, got {text!r}")
        if self.kind in ("choice", "text"):
            return self.check(t, error)
        try:
            v = int(t) if self.kind == "int" else float(t)
        except ValueError:
            raise error(f"option {self.name!r} needs {'an integer' if self.kind == 'int' else 'a number'}, "
                        f"got {text!r}") from None
        if not math.isfinite(v):
            raise error(f"option {self.name!r} must be finite, got {text!r}")
        return self.check(v, error)

    def argparse_type(self):
        """An argparse ``type=`` that checks the value with the same words (float, int and text options)."""
        if self.kind == "text":
            def text(value: str) -> str:
                if not value or "\x00" in value:
                    raise argparse.ArgumentTypeError(f"must be {self.range_text()}, got {value!r}")
                return value

            text.range_text = self.range_text()
            return text
        unit = "" if self.unit in ("-", "") else self.unit
        return in_range(self.range or Range(integer=self.kind == "int"), unit=unit)

    def help_text(self, default=None) -> str:
        """``help [unit]; default ...; valid: ...``."""
        unit = "" if self.unit in ("-", "") else f" [{self.unit}]"
        return f"{self.help}{unit}; default {show_value(default, self.kind)}; valid: {self.range_text()}"


def show_value(v, kind: str = "float") -> str:
    """An option value as the help texts and the error messages show it."""
    if v is None:
        return "none"
    if kind == "bool":
        return str(v).lower()
    if kind == "float":
        return f"{v:g}"
    return str(v)


def option(default, help: str, unit: str = "-", *, kind: str = "float", low: float | None = None,
           high: float | None = None, low_open: bool = False, high_open: bool = False, nonzero: bool = False,
           choices: tuple[str, ...] = (), optional: bool = False):
    """A dataclass field that is an option (see :class:`OptionSpec`).

    Parameters
    ----------
    default : object
        The default value (``None`` for an optional option that is off by default).
    help : str
        One line of help, without the unit.
    unit : str
        SI unit (``"-"`` for none).
    kind : {"float", "int", "bool", "choice", "text"}
    low, high, low_open, high_open, nonzero
        The valid range of a numeric option (:class:`~bike_pin.util.ranges.Range`).
    choices : tuple of str
        The valid values of a ``choice`` option.
    optional : bool
        ``None`` is valid (also implied by a ``None`` default).
    """
    if kind not in KINDS:
        raise ValueError(f"unknown option kind {kind!r}")
    rng = None
    if kind in ("float", "int"):
        rng = Range(low, high, low_open=low_open, high_open=high_open, nonzero=nonzero, integer=kind == "int")
    spec = OptionSpec(help=help, unit=unit, kind=kind, range=rng, choices=tuple(choices),
                      optional=optional or default is None)
    return field(default=default, metadata={SPEC_KEY: spec})


class Options:
    """Base of the frozen options dataclasses (``@dataclass(frozen=True) class X(Options)``).

    On construction every field is checked against its spec and converted (an ``int`` given for a
    ``float`` option becomes a float), then :meth:`validate` checks the combination.  Errors are
    of the class's :attr:`error` type (an :class:`OptionError`).
    """

    #: Exception raised for a bad value (subclasses set their layer's error type).
    error: ClassVar[type] = OptionError
    #: Name used in messages ("scenario 'free'", "optimize").
    label: ClassVar[str] = "options"

    def __post_init__(self):
        for name, spec in self.specs().items():
            object.__setattr__(self, name, spec.check(getattr(self, name), self.error))
        self.validate()

    def validate(self) -> None:
        """Cross-checks of the combination (subclasses override; raise :attr:`error`)."""

    @classmethod
    def specs(cls) -> dict[str, OptionSpec]:
        """Option name -> its spec, in field order."""
        cache = cls.__dict__.get("_specs")
        if cache is None:
            cache = {}
            for f in dataclasses.fields(cls):
                spec = f.metadata.get(SPEC_KEY)
                if spec is not None:
                    cache[f.name] = dataclasses.replace(spec, name=f.name)
            cls._specs = cache
        return cache

    @classmethod
    def spec(cls, name: str) -> OptionSpec:
        """The spec of option ``name``; :attr:`error` listing the valid names if there is none."""
        try:
            return cls.specs()[name]
        except KeyError:
            raise cls.error(f"unknown option {name!r} for {cls.label}; valid: {', '.join(cls.specs())}") from None

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        """Option name -> its default."""
        return {f.name: f.default for f in dataclasses.fields(cls) if SPEC_KEY in f.metadata}

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]):
        """An instance from keyword values; ``None`` counts as not given.

        Raises
        ------
        OptionError
            (of :attr:`error`'s type) An unknown name (listing the valid ones), a bad value, a bad combination.
        """
        specs = cls.specs()
        given = {}
        for k, v in values.items():
            if v is None:
                continue
            if k not in specs:
                raise cls.error(f"unknown option {k!r} for {cls.label}; valid: {', '.join(specs)}")
            given[k] = v
        return cls(**given)

    def to_dict(self) -> dict[str, Any]:
        """Option name -> value (the values used)."""
        return {name: getattr(self, name) for name in self.specs()}

    def replace(self, **changes):
        """A copy with some options changed (checked again)."""
        return dataclasses.replace(self, **changes)

    def __getitem__(self, name: str):
        # read like the dict of the values used (summary settings, sweep rows)
        if name not in self.specs():
            raise KeyError(name)
        return getattr(self, name)

    def __contains__(self, name) -> bool:
        return name in self.specs()


__all__ = ["KINDS", "SPEC_KEY", "OptionError", "OptionSpec", "Options", "option", "show_value"]
