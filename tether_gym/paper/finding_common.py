"""What the findings share: the two chain models' labels and specs, a finding's check under
both models, and the phrases their summaries repeat."""

from __future__ import annotations

from .cases import MODEL_LABELS, MODELS
from .study import Study, by_model

CONV, PAPER = MODEL_LABELS["converged"], MODEL_LABELS["paper"]


def model_specs() -> dict:
    """Each model's load rule and number of links ("gauss, N = 20"), by name."""
    return {name: f"{rule}, N = {n}" for name, (n, rule) in MODELS.items()}


def paper_tag(v: dict) -> str:
    """The paper's model's label, with its verdict where it differs from the converged one."""
    same = v["paper"] == v["converged"]
    return f"{PAPER} ({'same verdict' if same else 'verdict: ' + v['paper']})"


def both_models(st: Study, fn) -> tuple[dict, dict]:
    """``fn(model)`` (a dict with a "verdict") per model, and the verdicts."""
    res = by_model(st, fn)
    return res, {k: r["verdict"] for k, r in res.items()}


def break_text(x: dict) -> str:
    """Where a launch's cable breaks, or "intact"."""
    return f"breaks at {x['break_altitude_ft']:,.0f} ft" if x["broken"] else "intact"


def ratios_text(x) -> str:
    """Numbers (tension ratios) to two decimals, joined by "/"."""
    return "/".join(f"{v:.2f}" for v in x)
