"""A module of the test env package that fails to import, as one whose dependency is missing."""

raise ImportError("libreach.so: cannot open shared object file")
