"""Test campaigns: run many simulation cases of one model and report on them (DESIGN.md §5)."""
