"""How the report tables print a number: an integral value as an integer, any other to 3 significant digits,
a missing one (None or NaN) as "–"."""

from __future__ import annotations

import math

import numpy as np


def fmt(x: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if isinstance(x, (int, np.integer)) or float(x).is_integer() and abs(x) < 1e6:
        return str(int(x))
    return f"{x:.3g}"
