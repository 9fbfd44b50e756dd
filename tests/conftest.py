"""Shared fixtures: a private cache folder per test session (derived data never touches the user's cache);
the ``slow`` marker."""

import os

import pytest


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: a long test (Drake episodes, building and installing the wheel)")


@pytest.fixture(scope="session", autouse=True)
def _session_cache(tmp_path_factory):
    if "WRT_DRAKE_CACHE" not in os.environ:
        os.environ["WRT_DRAKE_CACHE"] = str(tmp_path_factory.mktemp("wrt_drake_cache"))
    yield


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: a test that takes more than about 5 s (Drake runs, subprocesses)")
