"""Helpers shared by the subcommands: output checks, renamed options, method parameters and
progress. Scenes and lights are in :mod:`._scene`, materials in :mod:`._material`."""

from __future__ import annotations

import argparse
import contextlib
import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from .. import _progress
from .. import methods as registry
from . import CLIError, say

# ---------------------------------------------------------------- renamed options

class _DeprecatedAlias(argparse.Action):
    """An old spelling of an option: it sets the new one's value and warns once."""

    def __init__(self, option_strings, dest, *, new: str, **kwargs) -> None:
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        say("warning", f"{option_string} is deprecated here; use {self.new}")
        setattr(namespace, self.dest, values)


def add_deprecated_alias(parser, old: str, new: str, dest: str, **kwargs) -> None:
    """Accept ``old`` as an undocumented, deprecated spelling of the option ``new``."""
    parser.add_argument(old, dest=dest, action=_DeprecatedAlias, new=new,
                        default=argparse.SUPPRESS, help=argparse.SUPPRESS, **kwargs)


# ---------------------------------------------------------------- output files

def check_output(path: str | os.PathLike[str], *, force: bool,
                 suffixes: Sequence[str] = (".png",)) -> Path:
    """``path`` if a file can be written there: its folder exists and is writable, and the
    file does not exist unless ``force``; a :class:`CLIError` saying what is wrong otherwise."""
    target = Path(path)
    if suffixes and target.suffix.lower() not in suffixes:
        raise CLIError(f"output {str(target)!r} must end in {' or '.join(suffixes)}")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.exists():
        raise CLIError(f"output folder {str(parent)!r} does not exist")
    if not parent.is_dir():
        raise CLIError(f"output folder {str(parent)!r} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CLIError(f"output folder {str(parent)!r} is not writable")
    if target.is_dir():
        raise CLIError(f"output {str(target)!r} is a folder")
    if target.exists() and not force:
        raise CLIError(f"output {str(target)!r} exists (use --force to overwrite)")
    return target


def check_output_dir(path: str | os.PathLike[str]) -> Path:
    """A folder that outputs go into: created if missing (its parent must exist), writable."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise CLIError(f"output folder {str(folder)!r} is not a folder")
    if not folder.exists():
        parent = folder.parent if str(folder.parent) else Path(".")
        if not parent.is_dir():
            raise CLIError(f"output folder {str(parent)!r} does not exist")
        folder.mkdir()
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CLIError(f"output folder {str(folder)!r} is not writable")
    return folder


# ---------------------------------------------------------------- method parameters

def _param_flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_method_options(parser: argparse.ArgumentParser, *, default: str = "iterative") -> None:
    """``--method``, ``--param NAME=VALUE`` and one flag per parameter name in the registry."""
    parser.add_argument("--method", default=default, metavar="NAME",
                        help=f"displacement method: {', '.join(registry.names())} "
                        f"(default {default})")
    add_param_options(parser)


def add_param_options(parser: argparse.ArgumentParser) -> None:
    """``--param NAME=VALUE`` and one flag per parameter name in the registry."""
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="a method parameter (repeatable); see `reliefkit methods`")
    group = parser.add_argument_group("method parameters (each applies to the methods named)")
    taken = {option for action in parser._actions for option in action.option_strings}
    for pname, text in param_help().items():
        flag = _param_flag(pname)
        if flag in taken:  # a scene option already uses the name: --param still sets it
            continue
        group.add_argument(flag, dest=f"param__{pname}", default=argparse.SUPPRESS,
                           metavar="VALUE", help=text)


def param_help() -> dict[str, str]:
    """The help of each parameter name, from the registry's docs: one text per meaning (a name
    may mean different things in different methods), with each method's default."""
    docs: dict[str, dict[str, dict[str, list[str]]]] = {}
    for name in registry.names():
        for param in registry.get(name).params:
            defaults = docs.setdefault(param.name, {}).setdefault(param.doc, {})
            defaults.setdefault(repr(param.default), []).append(name)
    out = {}
    for pname, by_doc in docs.items():
        parts = []
        for doc, defaults in by_doc.items():
            owners = [m for methods in defaults.values() for m in methods]
            lead = "" if len(by_doc) == 1 else f"{', '.join(owners)}: "
            values = ", ".join(value if lead and len(defaults) == 1
                               else f"{value} ({', '.join(methods)})"
                               for value, methods in defaults.items())
            parts.append(f"{lead}{doc}; default {values}")
        out[pname] = ". ".join(parts)
    curved_on = [name for name in registry.names() if registry.get(name).curved_silhouettes]
    if curved_on and "silhouettes" in out:
        out["silhouettes"] += f"; on a curved surface, default True for {', '.join(curved_on)}"
    return out


def given_params(args: argparse.Namespace) -> dict[str, str]:
    """Every method parameter given on the command line, by name (values still text)."""
    params: dict[str, str] = {}
    for item in args.param:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise CLIError(f"--param takes NAME=VALUE, got {item!r}")
        params[name.strip().replace("-", "_")] = value.strip()
    for key, value in vars(args).items():
        if key.startswith("param__"):
            params[key[len("param__"):]] = value
    return params


def method_params(args: argparse.Namespace, method: str, *,
                  curved: bool = False) -> dict[str, Any]:
    """The parameters given on the command line for ``method``, validated by the registry;
    the rest at their defaults for a ``curved`` surface or not (``Method.resolve``)."""
    return registry.get(method).resolve(given_params(args), curved=curved)


def params_by_method(args: argparse.Namespace, methods: Sequence[str], *,
                     curved: bool = False) -> dict[str, dict]:
    """Each given parameter applied to every method in ``methods`` that has it (the rest at
    their defaults for a ``curved`` surface or not); a parameter that none of them has is an
    error."""
    given = given_params(args)
    out: dict[str, dict] = {}
    used: set[str] = set()
    for name in methods:
        own = {p.name for p in registry.get(name).params}
        mine = {k: v for k, v in given.items() if k in own}
        used |= set(mine)
        out[name] = registry.get(name).resolve(mine, curved=curved)
    unused = sorted(set(given) - used)
    if unused:
        raise CLIError(f"no method among {', '.join(methods)} has a parameter {unused[0]!r}")
    return out


def check_method(name: str) -> str:
    registry.get(name)  # a ValueError with the valid names
    return name


# ---------------------------------------------------------------- progress

@contextlib.contextmanager
def progress_bar(description: str, total: int, *, enabled: bool | None = None
                 ) -> Iterator[Any]:
    """A progress bar on stderr (by default only when stderr is a terminal); yields
    ``advance(label=None)``."""
    with _progress.progress(description, total, enabled=enabled) as advance:
        yield advance


def prepare_method(method: str, material, params: dict[str, Any], *,
                   enabled: bool | None = None) -> None:
    """Build ``method``'s precomputed data (cone map, pyramid) for ``material`` before it is
    rendered, under a spinner on stderr saying so: on a large map that can take minutes."""
    field = getattr(material, "height", material)
    if registry.is_prepared(method, field, **params):
        return
    rows, cols = field.shape
    with _progress.status(f"{method}: precomputing its data for the {cols}x{rows} map "
                          "(once per map; cached on disk where it can be)", enabled=enabled):
        registry.prepare(method, field, **params)
