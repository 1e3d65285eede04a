"""Checks against other tools (Jupyter, MoviePy): `make test-integrations`, run by CI."""
