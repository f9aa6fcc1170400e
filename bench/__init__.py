"""redbench: a benchmark suite for redundancy resolution of redundant manipulators."""

__version__ = "0.1.0"
