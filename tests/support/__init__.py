"""What the tests share and the product does not ship: flight builders, a synthetic log, short
scenarios. Importable as ``support`` with tests/ on the path (pytest puts it there through
tests/conftest.py; the benchmarks that write a synthetic log are run with PYTHONPATH=tests)."""
