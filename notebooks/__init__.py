"""Marks ``notebooks/`` as a package for pytest only.

With ``--doctest-modules`` pytest imports every ``conftest.py`` it collects; without this file
``notebooks/conftest.py`` and ``tests/conftest.py`` would both be imported as the top-level module
``conftest`` and the second one would fail with an "import file mismatch". Here the notebooks'
one becomes ``notebooks.conftest``. Nothing to import here.
"""
