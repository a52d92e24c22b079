"""The ASCII spelling of the symbols in docstrings and shader comments."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

import reliefkit as rk
from reliefkit.render import gl
from reliefkit.shaders import expand
from reliefkit.shaders.export.ascii import spell, to_ascii


@pytest.mark.parametrize(("symbol", "ascii"), [
    ("γ", "gamma"), ("θ", "theta"), ("Δ", "Delta"), ("τ", "tau"), ("δ", "delta"),
    ("·", "*"), ("−", "-"), ("≤", "<="), ("≥", ">="), ("≠", "!="), ("²", "^2"), ("§", "sec. "),
    ("é", "e"), ("ﬁ", "fi"), ("→", "->"), ("√", "sqrt"),
])
def test_symbols_are_spelled(symbol, ascii):
    assert spell(symbol) == ascii


def test_an_unlisted_symbol_is_spelled_by_its_unicode_name():
    assert spell("♠") == "<black spade suit>"


def test_every_symbol_in_methods_and_shaders_is_spelled_without_a_question_mark():
    text = "".join(expand(f"{m}.glsl") + rk.get(m).summary + rk.get(m).reference
                   + "".join(p.doc for p in rk.get(m).params) for m in gl.shader_methods())
    symbols = {ch for ch in text if not ch.isascii()}
    assert symbols  # the sources do use symbols
    for ch in symbols:
        assert spell(ch).isascii() and "?" not in spell(ch), ch


@given(st.text())
def test_to_ascii_is_ascii_and_adds_no_question_mark(text):
    out = to_ascii(text)
    assert out.isascii()
    assert out.count("?") == text.count("?")
    assert to_ascii(out) == out
