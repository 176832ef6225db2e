"""Progress bars (the reproduction app's): a tqdm bar fed by the ``progress(done, total)`` calls
that :func:`agonist.sim.simulate` and the sweep engine make as they advance. Every bar shows the
time elapsed and the estimated time left (ETA) from the rate so far."""

from __future__ import annotations

from typing import Any, Optional

from tqdm import tqdm

#: The options of a simulation's bar: ticks, counted in thousands, gone when the run ends.
TICKS = {"unit": "tick", "unit_scale": True, "mininterval": 0.5, "leave": False}
#: The options of a grid's bar: its runs, the bar kept when the grid ends.
RUNS = {"unit": "run", "mininterval": 0.5}
#: A bar's layout (tqdm's): done of total, the time elapsed, the ETA (the time left at the rate
#: so far, "?" before there is one) and the rate.
BAR_FORMAT = "{l_bar}{bar}| {n_fmt}/{total_fmt} [{elapsed} elapsed, ETA {remaining}, {rate_fmt}{postfix}]"


class ProgressBar:
    """A callable ``bar(done, total)`` that shows ``done`` of ``total`` on a tqdm bar made with
    ``options`` (tqdm's: ``desc``, ``unit``, ``leave``, ...; ``bar_format`` defaults to
    BAR_FORMAT, which shows the ETA).

    The bar is made at the first call (so that an unused one starts no tqdm monitor thread) and
    closed by :meth:`close` or at the end of a ``with`` block."""

    def __init__(self, **options: Any):
        self.options = {"bar_format": BAR_FORMAT, **options}
        self._bar: Optional[tqdm] = None

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            self._bar = tqdm(total=total, **self.options)
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *_exception) -> None:
        self.close()
