"""Progress bars of the long commands (``ptc demo``, ``ptc sweep``): tqdm's.

On a terminal, tqdm's bar, redrawn in place.  Anywhere else (a log file, a pipe, a test
reading the output line by line) each refresh is a line of its own, in ASCII: no carriage
return, nothing redrawn, every line whole.
"""

from __future__ import annotations

from typing import TextIO

from tqdm import tqdm


class LineBar(tqdm):
    """tqdm for a stream that is not a terminal: each refresh is written as a line."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.update(ascii=True, leave=False)  # the last refresh is the last line
        super().__init__(*args, **kwargs)

    def display(self, msg: str | None = None, pos: int | None = None) -> bool:
        line = self.__str__() if msg is None else msg
        if not line:
            return False
        self.fp.write(line + "\n")
        self.fp.flush()
        return True

    def clear(self, nolock: bool = False) -> None:
        """Nothing to clear: the lines stay as written."""


def progress_bar(stream: TextIO, **options) -> tqdm:
    """A tqdm bar on ``stream`` (``options``: tqdm's), redrawn on a terminal, lines elsewhere."""
    isatty = getattr(stream, "isatty", None)
    bar = tqdm if isatty is not None and isatty() else LineBar
    return bar(file=stream, **options)
