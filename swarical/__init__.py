"""Shared ground floor of swarical: version, user-facing errors, safe file output."""

__version__ = "0.1.0"
