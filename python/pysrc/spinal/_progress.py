"""`progress=` of `sweep`, `trials`, `simulate` and `tune`: a callable `progress(done, total)`,
`True` for a progress bar (tqdm's when tqdm is installed, else one line on stderr rewritten in
place), or None (nothing)."""

from __future__ import annotations

import sys
from typing import Any, Callable


class _Line:
    """`desc: done / total` on stderr, rewritten in place; a new line at the end."""

    def __init__(self, desc: str) -> None:
        self.desc = desc
        self.shown = False

    def __call__(self, done: float, total: float | None) -> None:
        of = f" / {total:g}" if total is not None else ""
        sys.stderr.write(f"\r{self.desc}: {done:g}{of}")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


class _Tqdm:
    def __init__(self, desc: str) -> None:
        from tqdm.auto import tqdm

        self.bar = tqdm(desc=desc)

    def __call__(self, done: float, total: float | None) -> None:
        if total is not None and self.bar.total != total:
            self.bar.total = total
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


def resolve(progress: Any, desc: str) -> tuple[Callable[[float, float | None], None] | None, Callable[[], None]]:
    """The callback to hand to the engine, and what to call when the run is over."""
    if progress is None or progress is False:
        return None, lambda: None
    if progress is True:
        try:
            bar: Any = _Tqdm(desc)
        except ImportError:
            bar = _Line(desc)
        return bar, bar.close
    if callable(progress):
        return progress, lambda: None
    raise TypeError(f"progress={progress!r}: a callable progress(done, total), True or None")


def wrap(fn: Callable[..., Any], desc: str) -> Callable[..., Any]:
    """`fn` with `progress=` resolved as above."""

    def with_progress(*args: Any, progress: Any = None, **kwargs: Any) -> Any:
        callback, close = resolve(progress, desc)
        try:
            return fn(*args, progress=callback, **kwargs)
        finally:
            close()

    with_progress.__doc__ = fn.__doc__
    with_progress.__name__ = getattr(fn, "__name__", desc)
    with_progress.__wrapped__ = fn  # type: ignore[attr-defined]
    return with_progress
