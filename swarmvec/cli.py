"""The reading commands' argument parser (analysis, plots, merge, replay, view): argparse's,
with its errors on one line, as the sweep's (a usage block above the error is argparse's
default; a script reading stderr sees one line naming the argument and where to look)."""

from __future__ import annotations

import argparse
import sys


class Parser(argparse.ArgumentParser):
    def error(self, message: str):
        sys.stderr.write(f"{self.prog}: error: {message} (see {self.prog} --help)\n")
        sys.exit(2)


def dpi(text: str) -> int:
    """--dpi: a raster resolution a figure can be drawn at (a 30,000 dpi page is gigabytes)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a whole number of dots per inch") from None
    if not 20 <= v <= 1200:
        raise argparse.ArgumentTypeError(f"{v}: must be in 20..1200")
    return v
