"""Tests of acg study and acg report."""
