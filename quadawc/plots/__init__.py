"""Figures and replays of flights.

:mod:`.figures`: the paper's static figures (Matplotlib, without touching global state);
:func:`animate`: an MP4 or GIF replay (:mod:`.replay`); :func:`view`: a self-contained
HTML viewer page (:mod:`.viewer`, plotly); :mod:`.flight`: the flights they draw, from
results or from the files ``quadawc run`` and ``quadawc paper`` write. ``animate`` and
``view`` need the ``view`` extra (``pip install 'quadawc[view]'``), imported only when called.
"""

from quadawc.plots.flight import Flight, load_flights, write_scene

__all__ = ["animate", "view", "Flight", "load_flights", "write_scene"]


def animate(results, path, **options):
    """Write an MP4 or GIF replay of one or several flights (:func:`quadawc.plots.replay.animate`)."""
    from quadawc.plots.replay import animate as _animate

    return _animate(results, path, **options)


def view(results, path, **options):
    """Write the HTML viewer page of one or several flights (:func:`quadawc.plots.viewer.view`)."""
    from quadawc.plots.viewer import view as _view

    return _view(results, path, **options)
