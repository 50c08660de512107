"""Figures every PTR problem shares: the convergence history (the power/energy data is adcs_planner.power)."""
from __future__ import annotations

import numpy as np


def ptr_convergence_figure(history, eps_vc: float, eps_tr: float, title: str = "PTR convergence"):
    """J_vc and J_tr per PTR iteration (semilog) with the convergence thresholds of eq. 71."""
    import matplotlib.pyplot as plt
    it = np.array([h.iteration for h in history])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogy(it, np.maximum([h.J_vc for h in history], 1e-16), "o-", label="J_vc")
    ax.semilogy(it, np.maximum([h.J_tr for h in history], 1e-16), "s-", label="J_tr")
    if eps_vc == eps_tr:
        ax.axhline(eps_vc, color="k", ls="--", lw=0.8, label="eps_vc = eps_tr")
    else:
        ax.axhline(eps_vc, color="C0", ls="--", lw=0.8, label="eps_vc")
        ax.axhline(eps_tr, color="C1", ls="--", lw=0.8, label="eps_tr")
    ax.set(xlabel="PTR iteration", ylabel="penalty", title=title)
    ax.legend()
    return fig
