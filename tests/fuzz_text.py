"""Text mutations shared by the fuzz tests: what a slip of the keyboard does to a file."""

from __future__ import annotations

from hypothesis import strategies as st

YAML_CHARS = ":-[]{},#&*!|>'\"%@`$ \t\n?~0123456789.aZ"
"""Characters that mean something to YAML, and a few that do not."""


@st.composite
def mutants(draw: st.DrawFn, text: str, alphabet: str = YAML_CHARS) -> str:
    """The text with a few characters or lines deleted, inserted, replaced, swapped,
    re-indented or made up from its own lines; new characters from `alphabet`, from the
    text itself, or any at all."""
    for _ in range(draw(st.integers(1, 4))):
        lines = text.split("\n")
        kind = draw(
            st.sampled_from(
                [
                    "delete",
                    "insert",
                    "replace",
                    "del_line",
                    "dup_line",
                    "swap",
                    "indent",
                    "new_line",
                ]
            )
        )
        at = draw(st.integers(0, max(len(text) - 1, 0)))
        line = draw(st.integers(0, len(lines) - 1))
        any_char = st.characters(exclude_categories=("Cs",))  # no file holds a lone surrogate
        char = draw(st.one_of(st.sampled_from(alphabet), st.sampled_from(text or "x"), any_char))
        if kind == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 8)) :]
        elif kind == "insert":
            text = text[:at] + char + text[at:]
        elif kind == "replace":
            text = text[:at] + char + text[at + 1 :]
        elif kind == "del_line":
            del lines[line]
            text = "\n".join(lines)
        elif kind == "dup_line":
            lines.insert(line, lines[line])
            text = "\n".join(lines)
        elif kind == "swap":
            other = draw(st.integers(0, len(lines) - 1))
            lines[line], lines[other] = lines[other], lines[line]
            text = "\n".join(lines)
        elif kind == "indent":
            delta = draw(st.integers(-4, 4))
            lines[line] = " " * delta + lines[line] if delta > 0 else lines[line][-delta:]
            text = "\n".join(lines)
        else:
            lines.insert(line, draw(st.sampled_from(lines)) + draw(st.sampled_from(alphabet)))
            text = "\n".join(lines)
    return text
