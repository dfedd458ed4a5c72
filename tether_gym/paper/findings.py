"""The seven findings of DESIGN.md: one function per finding, each returning its verdict, the
numbers it rests on (all computed here) and a one-line summary.

Every verdict is computed from the converged model (N = CONVERGED_N links, CONVERGED_RULE
loads); the same checks on the paper's own model (N = 3, loads at the link centres) are in
``numbers["paper"]`` and ``numbers["verdict_by_model"]``, and the summary gives them beside the
converged numbers. Finding 1 is about the number of links itself: its verdict compares N = 3, 5
and 20 under the paper's load rule, the converged model beside it.

The findings live in one module per group (:mod:`.finding_links`, :mod:`.finding_winds`,
:mod:`.finding_rates`, :mod:`.finding_helium`, :mod:`.finding_retrieval`; what they share in
:mod:`.finding_common`); this module collects them."""

from __future__ import annotations

from .finding_common import CONV as CONV
from .finding_common import PAPER as PAPER
from .finding_helium import GRID6 as GRID6
from .finding_helium import KEYS6 as KEYS6
from .finding_helium import finding_6
from .finding_links import finding_1
from .finding_rates import finding_4, finding_5
from .finding_retrieval import GRID7 as GRID7
from .finding_retrieval import KEYS7 as KEYS7
from .finding_retrieval import finding_7
from .finding_winds import KEYS2 as KEYS2
from .finding_winds import KEYS3 as KEYS3
from .finding_winds import finding_2, finding_3
from .study import Study, branch_summary, quasi_static

__all__ = ["FINDINGS", "Study", "branch_summary", "findings", "quasi_static"]

FINDINGS = (finding_1, finding_2, finding_3, finding_4, finding_5, finding_6, finding_7)


def findings(st: Study) -> list[dict]:
    """Every finding, in order."""
    return [f(st) for f in FINDINGS]
