"""Draw the obstacle layouts of the paper's mission (docs/layouts.png): `python docs/make_layout_figure.py`."""

from pathlib import Path

from matplotlib.figure import Figure

from quadawc.plots.figures import plot_top_view
from quadawc.analysis.reproduce import CASES, LABELS, run_cases
from quadawc.scenario.paper import PAPER_LAYOUTS

layouts = list(PAPER_LAYOUTS)
fig = Figure(figsize=(4 * len(layouts), 4))
axes = fig.subplots(1, len(layouts))
for ax, layout in zip(axes, layouts):
    results = run_cases(layout=layout)
    plot_top_view(results["1"].scenario, None, [results[c] for c in CASES], [LABELS[c] for c in CASES], title=layout,
                  ax=ax)
handles, labels = axes[0].get_legend_handles_labels()
fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
fig.tight_layout(rect=(0, 0.08, 1, 1))
fig.savefig(Path(__file__).with_name("layouts.png"), dpi=90)
