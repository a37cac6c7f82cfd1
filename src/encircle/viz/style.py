"""The colours, markers and scale bar every figure, animation and report plot shares.

The palette is Okabe & Ito's (2008, "Color Universal Design"), distinguishable with
each common colour-vision deficiency; heat maps use ``cividis`` (Nuñez et al. 2018),
perceptually uniform and readable by viewers with deuteranopia or protanopia.

==========================  =========================================================
:data:`VECTOR_TEXT`         savefig settings for vector files (SVG text, TrueType fonts)
:data:`PURSUER_COLOUR`      the pursuers (Okabe–Ito blue)
:data:`EVADER_COLOURS`      evader 0, 1, ... (vermillion, reddish purple, orange, ...)
:data:`EVADER_MARKERS`      evader 0, 1, ... (triangle, square, diamond, ...)
:data:`SERIES_COLOURS`      one per series (strategy) of the report's plots
:data:`HEATMAP`             the colour map of heat maps
:func:`scale_bar`           a bar of a round length in metres on a map's axes
==========================  =========================================================

No matplotlib import at module level: the constants are plain strings.
"""

from __future__ import annotations

import math

__all__ = [
    "BOX_COLOUR",
    "EVADER_COLOURS",
    "EVADER_MARKERS",
    "HEATMAP",
    "OBSTACLE_COLOUR",
    "OKABE_ITO",
    "PURSUER_COLOUR",
    "SERIES_COLOURS",
    "VECTOR_TEXT",
    "WINDOW_COLOUR",
    "WORLD_COLOUR",
    "evader_colour",
    "evader_marker",
    "round_length",
    "scale_bar",
    "series_colour",
]

#: Okabe & Ito's eight colours, by name.
OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky blue": "#56B4E9",
    "bluish green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish purple": "#CC79A7",
}

PURSUER_COLOUR = OKABE_ITO["blue"]
#: Evader j is drawn in ``EVADER_COLOURS[j % len]`` with ``EVADER_MARKERS[j % len]``
#: (yellow is left out: too faint on white).
EVADER_COLOURS = tuple(OKABE_ITO[c] for c in ("vermillion", "reddish purple", "orange", "bluish green", "black"))
EVADER_MARKERS = ("^", "s", "D", "v", "P", "X", "p", "h")
#: Series (strategies) in order; blue and vermillion first, as the pursuers and the evader.
SERIES_COLOURS = tuple(
    OKABE_ITO[c] for c in ("blue", "vermillion", "bluish green", "orange", "reddish purple", "sky blue", "black")
)
OBSTACLE_COLOUR = "0.6"
BOX_COLOUR = "0.2"
WORLD_COLOUR = "0.3"
WINDOW_COLOUR = OKABE_ITO["bluish green"]
HEATMAP = "cividis"
#: matplotlib settings for vector files: text stays text in SVG and is embedded as
#: TrueType in PDF and EPS, as journals ask (IEEE's PDF check refuses the Type 3 fonts
#: matplotlib writes by default).
VECTOR_TEXT = {"svg.fonttype": "none", "pdf.fonttype": 42, "ps.fonttype": 42}


def evader_colour(j: int) -> str:
    """The colour of evader ``j``."""
    return EVADER_COLOURS[j % len(EVADER_COLOURS)]


def evader_marker(j: int) -> str:
    """The marker of evader ``j``."""
    return EVADER_MARKERS[j % len(EVADER_MARKERS)]


def series_colour(i: int) -> str:
    """The colour of series ``i``."""
    return SERIES_COLOURS[i % len(SERIES_COLOURS)]


def round_length(span: float) -> float:
    """The largest 1, 2 or 5 × 10^k [m] not above a quarter of ``span`` [m] (> 0)."""
    target = span / 4.0
    base = 10.0 ** math.floor(math.log10(target))
    return max(m * base for m in (1.0, 2.0, 5.0) if m * base <= target * (1 + 1e-9))


def scale_bar(ax, span: float, loc: str = "lower left"):
    """Add a scale bar of :func:`round_length` (``span``) metres to ``ax`` (a map in
    metres, equal aspect), labelled "L m", on a white box at ``loc``. Returns the artist
    (its ``size`` attribute holds L)."""
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    length = round_length(span)
    bar = AnchoredSizeBar(
        ax.transData, length, f"{length:g} m", loc, pad=0.4, borderpad=0.6, sep=3, frameon=True,
        size_vertical=span / 250, fontproperties={"size": "small"},
    )  # fmt: skip
    bar.patch.set(facecolor="white", edgecolor="0.6", alpha=0.85)
    bar.size = length
    bar.set_gid("scale-bar")
    ax.add_artist(bar)
    return bar
