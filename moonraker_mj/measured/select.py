"""Rows of a one-wheel dataset chosen by their conditions, as ``moonraker diagnose --select`` takes
them: ``"slip_angle_deg <= 75"``, ``"load_N > 10, slip_ratio >= -0.5"``.

A condition is ``NAME OP NUMBER`` with OP one of ``<= >= < > == !=``; conditions joined by ``,`` or
``and`` must all hold. The names are the rows' conditions, never a measured output (choosing rows
by what was measured would bias what is fitted to them): ``slip_ratio``, ``slip_angle_deg`` (its
magnitude: the laws are symmetric in β), ``load_N``, ``travel_speed_m_s`` and ``rim_speed_m_s``
where the data have them, and the data's own grouping columns (``trial``, ``group``; the CMU
files' ``cmd_beta_deg``, ``cmd_Vry_mm_s``).
"""

from __future__ import annotations

import operator
import re

import numpy as np

from ..errors import MoonrakerError
from .one_wheel import OneWheelDataset

OPERATORS = {"<=": operator.le, ">=": operator.ge, "<": operator.lt, ">": operator.gt, "==": operator.eq,
             "!=": operator.ne}
_CONDITION = re.compile(r"^\s*([A-Za-z_]\w*)\s*(<=|>=|==|!=|<|>)\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*$")


def row_quantities(data: OneWheelDataset) -> dict:
    """The rows' conditions a selection may name, each an array over the rows (SI, the slip angle's
    magnitude in degrees)."""
    out = {"slip_ratio": data.slip, "slip_angle_deg": np.degrees(np.abs(data.beta)), "load_N": data.load}
    if data.speed is not None:
        out["travel_speed_m_s"] = data.speed
    if data.rim_speed is not None:
        out["rim_speed_m_s"] = data.rim_speed
    return {**out, **{k: np.asarray(v, float) for k, v in data.groups.items()}}


def select_rows(data, text: str, flag: str = "--select"):
    """(the rows of ``data`` where every condition of ``text`` holds, a record of the selection:
    ``expression``, ``rows_kept``, ``rows_left_out``). Refused, naming the condition: a condition
    that is not NAME OP NUMBER, a name the rows do not have, traverse data, no row left."""
    where = f"{flag} {text!r}"
    if not isinstance(data, OneWheelDataset):
        raise MoonrakerError(f"{where}: a selection of rows is for one-wheel data, not traverses")
    parts = [p for p in re.split(r",|\band\b", text) if p.strip()]
    if not parts:
        raise MoonrakerError(f"{where}: no condition; give e.g. 'slip_angle_deg <= 75'")
    known = row_quantities(data)
    keep = np.ones(len(data), bool)
    for part in parts:
        m = _CONDITION.match(part)
        if m is None:
            raise MoonrakerError(f"{where}: {part.strip()!r} is not NAME OP NUMBER (OP one of {' '.join(OPERATORS)})")
        name, op, number = m.groups()
        if name not in known:
            raise MoonrakerError(f"{where}: {name!r} is not a condition of these rows; known: {', '.join(known)}")
        keep &= OPERATORS[op](known[name], float(number))
    if not keep.any():
        raise MoonrakerError(f"{where}: no row of {data.name} ({len(data)} rows) meets it")
    record = {"expression": text, "rows_kept": int(keep.sum()), "rows_left_out": int((~keep).sum())}
    return data.subset(keep), record
