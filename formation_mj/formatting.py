"""Numbers and text as the report prints them (markdown tables)."""

import math


def fmt(x) -> str:
    """A number in four significant digits, whole numbers whole, NaN as n/a."""
    if isinstance(x, float):
        if math.isnan(x):
            return "n/a"
        return str(int(x)) if x.is_integer() and abs(x) < 1e12 else f"{x:.4g}"
    return str(x)


def cell(text: str) -> str:
    """Text safe inside a markdown table cell (norms are written with bars)."""
    return text.replace("|", "\\|")
