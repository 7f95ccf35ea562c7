"""What the figure tests read off a drawn matplotlib Figure (artists found by their gid)."""
import itertools

import numpy as np
from matplotlib.colors import to_rgb


def by_gid(ax, prefix, artists=None):
    """ax's lines (or `artists`) whose gid is prefix-k, as {k: artist}."""
    found = {}
    for artist in (ax.lines if artists is None else artists):
        gid = artist.get_gid() or ""
        if gid.startswith(prefix + "-") and gid[len(prefix) + 1:].isdigit():
            found[int(gid[len(prefix) + 1:])] = artist
    return dict(sorted(found.items()))


def path_colors(ax):
    """Per agent, the RGB of its path line."""
    return [np.array(to_rgb(line.get_color())) for line in by_gid(ax, "path").values()]


def legend(fig, gid):
    found = [lg for lg in fig.legends if lg.get_gid() == gid]
    assert len(found) <= 1
    return found[0] if found else None


def legend_labels(fig, gid):
    return [t.get_text() for t in legend(fig, gid).get_texts()]


def boxes_overlap(boxes):
    """The index pairs of boxes (matplotlib Bbox) that overlap."""
    return [(a, b) for (a, x), (b, y) in itertools.combinations(enumerate(boxes), 2) if x.overlaps(y)]


def start_label_boxes(fig, ax):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    labels = [t for t in ax.texts if (t.get_gid() or "").startswith("start-label-")]
    return labels, [t.get_window_extent(renderer) for t in labels]
