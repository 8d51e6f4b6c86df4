"""The benchmarks' verdict: each target checked, a line each, and the exit status."""

from __future__ import annotations


def report(checks: dict[str, bool]) -> int:
    """Print ``ok`` or ``MISS`` before each target's name; 0 if every target was met, else 1."""
    for name, ok in checks.items():
        print(f"  {'ok  ' if ok else 'MISS'} {name}")
    return 0 if all(checks.values()) else 1
