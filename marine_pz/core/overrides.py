"""Config fields from the command lines' ``--env FIELD=VALUE`` strings: one parser for the trainers and the
evaluation."""

from __future__ import annotations

from typing import Any

__all__ = ["parse_overrides"]


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """Flat config fields from ``FIELD=VALUE`` strings (the command lines' ``--env``): each value a number,
    ``true``/``false``, ``none``, or the string itself. The fields are not checked here (``EnvConfig.from_flat``
    does).

    Raises:
        ValueError: an item without ``=`` or without a field name, named.
    """
    fields: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--env takes FIELD=VALUE, got {item!r}")
        fields[name.strip()] = _parse_value(text)
    return fields


def _parse_value(text: str) -> Any:
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    if lowered in ("none", "null"):
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text
