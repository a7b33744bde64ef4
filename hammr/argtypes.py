"""Argument types shared by hammr's command lines (argparse ``type=`` callables)."""

from __future__ import annotations

import argparse

__all__ = ["non_negative", "positive", "whole_number"]


def whole_number(text: str, minimum: int) -> int:
    """``text`` as an int of at least ``minimum``; else argparse's one-line error."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"expected a number of at least {minimum}, got {value}")
    return value


def positive(text: str) -> int:
    """A whole number of at least 1 (counts, image sizes, frame rates)."""
    return whole_number(text, 1)


def non_negative(text: str) -> int:
    """A whole number of at least 0 (seeds, indices)."""
    return whole_number(text, 0)
