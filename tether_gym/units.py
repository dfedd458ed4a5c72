"""Unit conversions used at the package's edges (plots, user options named with units).

Everything inside tether_gym is SI; these constants convert to and from the paper's units.
"""

FT = 0.3048
"""metres per foot (exact)."""

FT3 = FT**3
"""cubic metres per cubic foot."""

LBF = 4.4482216152605
"""newtons per pound-force (exact)."""

PSF = LBF / FT**2
"""pascals per pound-force per square foot."""

LB = 0.45359237
"""kilograms per pound-mass (exact)."""

FPS = FT
"""metres per second per foot per second."""
