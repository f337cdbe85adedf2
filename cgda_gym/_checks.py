"""Kept for the modules that import ``check_int`` from here: the checks live in
:mod:`cgda_gym.validation`."""

from .validation import check_int

__all__ = ["check_int"]
