"""`DEFAULT`: the `timeout` of a call that gives none, meaning the
client's default deadline (None would mean no deadline)."""

from typing import Any


class _Default:
    def __repr__(self) -> str:
        return "DEFAULT"


DEFAULT: Any = _Default()
