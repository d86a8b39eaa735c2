"""Generated reports that compare bike_pin with other tools (re-exports)."""
from .bicycles import compare_bicycles, markdown

__all__ = ["compare_bicycles", "markdown"]
