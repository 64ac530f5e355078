"""Reprs that describe arrays instead of printing them: a reply or an
observation holds arrays of millions of values, and its repr names each by
dtype and shape (`float32 (10, 200, 250)`), never its values."""

from __future__ import annotations

from typing import Any

import numpy as np


class Raw(str):
    """Text `described` shows as it is (`<3 candidates>`), not quoted."""


def array_text(value: Any) -> str:
    """`float32 (10, 200, 250)` for an array; `None`; else the value's repr."""
    if isinstance(value, np.ndarray):
        return f"{value.dtype} {tuple(value.shape)}"
    return repr(value)


def described(name: str, **attributes: Any) -> str:
    """`Name(a=1, path=float32 (34, 2), ...)`: floats in 6 significant
    digits, arrays as `array_text`, dicts of arrays entry by entry."""
    parts = []
    for key, value in attributes.items():
        if isinstance(value, Raw):
            text = str(value)
        elif isinstance(value, float):
            text = f"{value:.6g}"
        elif isinstance(value, dict) and any(isinstance(v, np.ndarray) for v in value.values()):
            text = "{" + ", ".join(f"{k!r}: {array_text(v)}" for k, v in value.items()) + "}"
        else:
            text = array_text(value)
        parts.append(f"{key}={text}")
    return f"{name}({', '.join(parts)})"
