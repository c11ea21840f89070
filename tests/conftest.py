# conftest.py - shared pytest options: `--update-goldens` rewrites golden files; hypothesis in CI
import os

import pytest
from hypothesis import settings

# CI (`CI=true`, as `.ci/run` is started) replays the same examples every run, so a landing is
# never decided by a lucky draw; locally each run explores new ones. The database stays off in
# CI so a clean clone behaves like every other.
settings.register_profile("ci", derandomize=True, database=None)
if os.environ.get("CI"):
    settings.load_profile("ci")


def pytest_addoption(parser):
    parser.addoption("--update-goldens", action="store_true", default=False,
                     help="rewrite the golden files under tests/golden/ from the current output")


@pytest.fixture
def update_goldens(request) -> bool:
    """True when the run was asked to rewrite golden files (never done silently)."""
    return bool(request.config.getoption("--update-goldens"))
