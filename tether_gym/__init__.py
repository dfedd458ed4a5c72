"""tether_gym: a high-altitude tethered-balloon simulator and winch-control RL benchmark."""

__version__ = "0.1.0"
