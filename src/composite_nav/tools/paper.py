"""The paper's reported figures (Table I), the one copy the tools and the studies compare with.

Keys are ``(scenario, mode)`` in the package's own names: the scenario files
(``strong_light``, ``waterlogged``) and the fusion modes (``fusion``, ``vision_only``,
``laser_only``).  ``paper_key`` maps free-form labels such as ``"strong light"`` or
``"Vision-only"`` onto that convention.
"""

from typing import Dict, Optional, Tuple

#: Paper Table I: (scenario, mode) -> (RMSE, MAE, MDev) of the lateral deviation from the
#: expected navigation line, in metres.
PAPER_TABLE_I: Dict[Tuple[str, str], Tuple[float, float, float]] = {
    ("strong_light", "fusion"): (0.0082, 0.0073, 0.0115),
    ("strong_light", "vision_only"): (0.0859, 0.0650, 0.1858),
    ("waterlogged", "fusion"): (0.0454, 0.0425, 0.0679),
    ("waterlogged", "laser_only"): (0.1983, 0.1742, 0.3250),
}


def _norm(label: str) -> str:
    return "_".join(str(label).strip().lower().replace("-", " ").replace("_", " ").split())


def paper_key(scenario: str, mode: str) -> Tuple[str, str]:
    """``(scenario, mode)`` in the key convention of PAPER_TABLE_I: lower case, words joined
    by ``_`` (spaces, ``-`` and ``_`` are all word separators)."""
    return _norm(scenario), _norm(mode)


def paper_row(scenario: str, mode: str) -> Optional[Tuple[float, float, float]]:
    """(RMSE, MAE, MDev) in m reported for a scenario and mode, or None when the paper has
    no such row.  Labels are normalised by ``paper_key``."""
    return PAPER_TABLE_I.get(paper_key(scenario, mode))
