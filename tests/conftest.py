"""Test-suite set-up: ``tests/`` is on sys.path (pytest's rootdir conftest), so test modules
import the independent references as ``reference.numpy_oracle``."""
