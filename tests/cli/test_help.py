"""Every ``--help`` reads as plain text, documents its options and their defaults, and takes
what it says about a method parameter from the registry, so it cannot drift."""

from __future__ import annotations

import argparse
import re

import pytest

from reliefkit import methods as registry
from reliefkit.cli import SUBCOMMANDS, build_parser, main
from reliefkit.scene import DEFAULT_VIEW

COMMANDS = [name.replace("_", "-") for name in SUBCOMMANDS]


def _help(capsys, *argv: str) -> str:
    with pytest.raises(SystemExit) as done:
        main([*argv, "--help"])
    assert done.value.code == 0
    return " ".join(capsys.readouterr().out.split())  # argparse's wrapping undone


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


@pytest.mark.parametrize("command", COMMANDS)
def test_help_has_no_markup(capsys, command):
    assert "``" not in _help(capsys, command)


@pytest.mark.parametrize("command", sorted(set(COMMANDS) - {"survey", "export-shader"}))
def test_help_documents_every_option(command):
    parser = _subparsers(build_parser())[command]
    for action in parser._actions:
        if action.help == argparse.SUPPRESS or isinstance(action, argparse._HelpAction):
            continue
        assert action.help, f"{command}: {action.option_strings or action.dest} has no help"


@pytest.mark.parametrize("command", ["results", "turntable", "sweep", "claims"])
def test_options_with_a_default_say_it(capsys, command):
    parser = _subparsers(build_parser())[command]
    for action in parser._actions:
        if (action.help in (None, argparse.SUPPRESS) or action.default in (None, [], False)
                or action.default is argparse.SUPPRESS or not action.option_strings):
            continue
        assert "default" in action.help, f"{command} {action.option_strings[0]}: {action.help}"


def test_results_help_documents_the_filters_and_the_database(capsys):
    text = _help(capsys, "results")
    for words in ("--method NAME a method name", "--material NAME a material",
                  "--theta DEG a view angle", "--format {csv,json} csv", "DB the results "
                  "database"):
        assert words in text, words


def test_parameter_help_is_the_registry_doc_of_each_method(capsys):
    text = _help(capsys, "render")
    docs = {}
    for name in registry.names():
        for param in registry.get(name).params:
            docs.setdefault(param.name, set()).add(param.doc)
            assert param.doc in text, f"{name}.{param.name}"
    # a name that means different things says whose meaning is whose
    assert len(docs["max_iterations"]) >= 2
    flat = " ".join(text.split())
    assert re.search(r"--max-iterations VALUE iterative: loop steps at most[^.]*\. qdm: descent "
                     r"steps at most[^.]*\. maxmip: steps at most", flat)


@pytest.mark.parametrize("command", ["render", "compare", "view", "materials", "turntable"])
def test_one_default_view_for_every_command(command):
    parser = _subparsers(build_parser())[command]
    view = next(a for a in parser._actions if "--view" in a.option_strings)
    assert view.default == DEFAULT_VIEW
