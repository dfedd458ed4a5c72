"""Physics core of tether_gym (no Gymnasium import here)."""
