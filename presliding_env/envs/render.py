"""rgb_array rendering: error vs the ±0.01 mm band, torque (base + residual), friction."""

from __future__ import annotations

import numpy as np

from ..simulate import REC_FRICTION, REC_U, REC_U_BASE, REC_X_MEAS, REC_X_REF


def render_episode(rows: np.ndarray, dt: float, width: int = 640, height: int = 480) -> np.ndarray:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(width / 100, height / 100), dpi=100, sharex=True)
    t = np.arange(rows.shape[0]) * dt * 1e3
    if rows.shape[0]:
        err_um = (rows[:, REC_X_REF] - rows[:, REC_X_MEAS]) * 1e3
        axes[0].plot(t, err_um, lw=1)
        axes[1].plot(t, rows[:, REC_U_BASE], lw=1, label="base")
        axes[1].plot(t, rows[:, REC_U] - rows[:, REC_U_BASE], lw=1, label="residual")
        axes[2].plot(t, rows[:, REC_FRICTION], lw=1, color="C3")
        lim = max(30.0, min(200.0, float(np.abs(err_um[-min(200, err_um.size) :]).max()) * 1.5))
        axes[0].set_ylim(-lim, lim)
    axes[0].axhspan(-10, 10, color="g", alpha=0.15)
    axes[0].set_ylabel("error µm")
    axes[1].set_ylabel("torque Nm")
    if rows.shape[0]:
        axes[1].legend(loc="upper right", fontsize=7)
    axes[2].set_ylabel("friction Nm")
    axes[2].set_xlabel("time ms")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()  # type: ignore[attr-defined]
    plt.close(fig)
    return img
