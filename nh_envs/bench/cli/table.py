"""Plain-text number formatting and aligned tables for the terminal."""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["fmt", "table"]


def fmt(x: float) -> str:
    """Three significant digits (scientific outside [1e-2, 1e4)); ``nan`` for non-finite."""
    if isinstance(x, float) and not math.isfinite(x):
        return "nan"
    if x == 0:
        return "0"
    return f"{x:.3g}" if 1e-2 <= abs(x) < 1e4 else f"{x:.2e}"


def table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Columns padded to their widest cell: the first left-aligned, the others right-aligned."""
    widths = [
        max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(headers)
    ]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths))
    sep = "  ".join("-" * w for w in widths)
    body = [
        "  ".join(c.rjust(w) if j else c.ljust(w) for j, (c, w) in enumerate(zip(r, widths)))
        for r in rows
    ]
    return "\n".join([line, sep, *body])
