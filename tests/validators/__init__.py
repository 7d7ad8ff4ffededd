"""The real validation tools (Node packages, X_ITE in Chromium) and ``harness``, the tests' way
to run them; imported as ``from validators import harness``."""
