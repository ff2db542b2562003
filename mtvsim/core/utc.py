"""UTC times written by users (ISO 8601 text) as aware datetimes."""

from __future__ import annotations

from datetime import UTC, datetime

from mtvsim.core.errors import InputError

__all__ = ["parse_utc"]


def parse_utc(text: str, where: str = "current.start_utc") -> datetime:
    """An aware UTC datetime from ISO 8601 text (``2026-06-01T12:00:00Z``).

    Text without a zone is taken as UTC; an explicit offset is converted to UTC.

    Raises
    ------
    InputError
        If the text is not ISO 8601.
    """
    s = str(text).strip()
    try:
        dt = datetime.fromisoformat(s[:-1] + "+00:00" if s.endswith(("Z", "z")) else s)
    except ValueError:
        raise InputError(
            f"{where}: {text!r} is not an ISO 8601 UTC time; write e.g. 2026-06-01T12:00:00Z"
        ) from None
    return dt.replace(tzinfo=UTC) if dt.tzinfo is None else dt.astimezone(UTC)
