"""Where the tests find the repository and their committed data, from any folder under tests/."""

from pathlib import Path

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
"""The repository (pdsim/, docs/, campaigns/, benchmarks/, templates/)."""
DATA = TESTS / "data"
FIXTURES = TESTS / "fixtures"
"""Real LIGGGHTS output, short, for the parser tests."""
GOLDEN = TESTS / "golden"
"""The golden decks (tests/engines/test_deck.py)."""
