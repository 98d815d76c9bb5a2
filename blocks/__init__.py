"""The block library. Importing this package registers every block type."""

from blocks import linear, sources  # noqa: F401
