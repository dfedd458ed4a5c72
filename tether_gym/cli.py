"""argparse types shared by the package's commands (quick start, evaluation, training)."""

from __future__ import annotations

import argparse

from tether_gym.physics.wind import percentile_range


def wind_percentile(text: str) -> float:
    """An argparse ``type``: a Summer I wind percentile within the profiles' range, [50, 99]."""
    low, high = percentile_range()  # the Summer I family's
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number in [{low:g}, {high:g}], got {text!r}"
        ) from None
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(
            f"the wind percentile must be in [{low:g}, {high:g}], got {value:g}"
        )
    return value
