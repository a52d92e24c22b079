"""Comments spelled in ASCII: shader compilers and engines' editors are not all Unicode-clean.

GLSL ES 1.00 drivers reject any byte outside ASCII, even in comments, and several engines' shader
editors show mojibake, so every exported file is pure ASCII. Symbols reliefkit's docstrings and
shader comments use are spelled out (``γ`` → ``gamma``, ``≤`` → ``<=``); a character nobody listed
is spelled from its Unicode data (Greek letters by their names, accented letters without their
accents, anything else by its Unicode name), never replaced by ``?``.
"""

from __future__ import annotations

import unicodedata

#: symbols spelled the way a programmer writes them in code
SYMBOLS: dict[str, str] = {
    "·": "*", "×": "x", "−": "-", "–": "-", "—": "-", "±": "+/-", "≤": "<=", "≥": ">=",
    "≠": "!=", "≈": "~", "∝": "~", "→": "->", "←": "<-", "⇒": "=>", "²": "^2", "³": "^3",
    "⁴": "^4", "½": "1/2", "√": "sqrt", "∞": "inf", "∂": "d", "∈": "in", "∑": "sum", "‖": "||",
    "°": " deg", "§": "sec. ", "…": "...", "‘": "'", "’": "'", "“": '"', "”": '"', "\u00a0": " ",
}


def spell(ch: str) -> str:
    """``ch`` in ASCII (itself if it already is)."""
    if ch.isascii():
        return ch
    if ch in SYMBOLS:
        return SYMBOLS[ch]
    name = unicodedata.name(ch, "")
    if name.startswith("GREEK ") and " LETTER " in name:
        letter = name.rsplit(" ", 1)[-1].lower()  # GREEK SMALL LETTER GAMMA -> gamma
        return letter.capitalize() if " CAPITAL " in name else letter
    plain = unicodedata.normalize("NFKD", ch).encode("ascii", "ignore").decode("ascii")
    if plain and "?" not in plain:  # a "?" would read as a failed conversion
        return plain  # é -> e, ﬁ -> fi
    return f"<{name.lower()}>" if name else f"<U+{ord(ch):04X}>"


def to_ascii(text: str) -> str:
    """``text`` with every non-ASCII character spelled in ASCII (see :func:`spell`)."""
    if text.isascii():
        return text
    return "".join(spell(ch) for ch in text)
