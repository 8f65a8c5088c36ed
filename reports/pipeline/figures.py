"""matplotlib for the report's figures (Debian's python3-matplotlib), and how each is saved."""
import os
import sys


def pyplot():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        return plt
    except ImportError:
        sys.exit(f"report: {sys.executable} cannot import matplotlib, which draws the report's figures. Install "
                 "Debian's python3-matplotlib (scripts/install-deps does), or name a python3 that has it: "
                 "make compare PYTHON=/path/to/python3")


def save(fig, out, name, tight=True):
    import matplotlib.pyplot as plt
    if tight:
        fig.tight_layout()
    fig.savefig(os.path.join(out, name), dpi=100)
    plt.close(fig)
    return name
