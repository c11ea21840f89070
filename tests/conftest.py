# conftest.py - shared pytest options: `--update-goldens` rewrites golden files
import pytest


def pytest_addoption(parser):
    parser.addoption("--update-goldens", action="store_true", default=False,
                     help="rewrite the golden files under tests/golden/ from the current output")


@pytest.fixture
def update_goldens(request) -> bool:
    """True when the run was asked to rewrite golden files (never done silently)."""
    return bool(request.config.getoption("--update-goldens"))
