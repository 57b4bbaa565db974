"""Campaign tests (a package so the tests can import the fixture data of conftest.py)."""
