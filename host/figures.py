"""The paper's figures for any run (matplotlib, PNG), from host.evaluate.aligned() output.

  fig11_velocity.png          velocity per world axis (aligned), A-SLAC vs truth
  fig12_trajectory.png        horizontal trajectory (plan view), A-SLAC vs truth
  fig14_position.png          position per axis vs time, A-SLAC vs truth
  fig15_naive_velocity.png    naive integration of the pelvis acceleration beside A-SLAC, velocity
  fig16_naive_trajectory.png  naive integration beside A-SLAC, trajectory
Figures 15-16 need the *_naive columns (host.process writes them).
A truth with no positions but a known path (host/evaluate_path.py) gets instead
  path_known.png              plan view of the estimate in its own frame (start at the origin,
                              the walk's first straight along +x) with the known legs drawn, and
                              the distance walked against time beside the known distance
"""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

AXES = ("x", "y", "z")


def _save(fig, out_dir, name):
    path = os.path.join(out_dir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def fig_axes(t, est, true, label, unit, naive=None, title=""):
    fig, axs = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for i, ax in enumerate(axs):
        ax.plot(t, true[:, i], "k-", lw=1.0, label="truth")
        ax.plot(t, est[:, i], "C0-", lw=0.9, label="A-SLAC")
        if naive is not None:
            ax.plot(t, naive[:, i], "C3--", lw=0.8, label="naive integration")
        ax.set_ylabel("%s%s (%s)" % (label, AXES[i], unit))
        ax.grid(alpha=0.3)
    axs[0].legend(loc="upper right", fontsize=8)
    axs[0].set_title(title)
    axs[-1].set_xlabel("t (s)")
    return fig


def fig_trajectory(est, true, naive=None, title=""):
    fig, ax = plt.subplots(figsize=(7, 7))
    ax.plot(true[:, 0], true[:, 1], "k-", lw=1.2, label="truth")
    ax.plot(est[:, 0], est[:, 1], "C0-", lw=1.0, label="A-SLAC")
    if naive is not None:
        ax.plot(naive[:, 0], naive[:, 1], "C3--", lw=0.8, label="naive integration")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return fig


def draw_all(A, out_dir):
    """Write the figures for one aligned run; returns the paths written."""
    os.makedirs(out_dir, exist_ok=True)
    t = A["t"]
    paths = [
        _save(fig_axes(t, A["v"], A["v_true"], "v", "m/s",
                       title="Fig. 11: root velocity per axis"), out_dir, "fig11_velocity.png"),
        _save(fig_trajectory(A["p"], A["p_true"], title="Fig. 12: trajectory"),
              out_dir, "fig12_trajectory.png"),
        _save(fig_axes(t, A["p"], A["p_true"], "p", "m", title="Fig. 14: position per axis"),
              out_dir, "fig14_position.png"),
    ]
    if "v_naive" in A:
        paths.append(_save(fig_axes(t, A["v"], A["v_true"], "v", "m/s", naive=A["v_naive"],
                                    title="Fig. 15: naive integration vs A-SLAC, velocity"),
                           out_dir, "fig15_naive_velocity.png"))
        paths.append(_save(fig_trajectory(A["p"], A["p_true"], naive=A["p_naive"],
                                          title="Fig. 16: naive integration vs A-SLAC"),
                           out_dir, "fig16_naive_trajectory.png"))
    return paths


def draw_path(est, known, out_dir):
    """path_known.png for estimate columns `est` and `known` (evaluate_path.read_path); returns
    [path]."""
    import numpy as np

    from host.evaluate_path import at_time, walk_window
    os.makedirs(out_dir, exist_ok=True)
    t = np.asarray(est["t"], float)
    p = np.column_stack([est["px"], est["py"]])
    sp = np.hypot(est["vx"], est["vy"])
    a, b = walk_window(known, t)
    legs = known["legs"]
    to = legs[0][1] if legs else b               # the first straight ends here
    q = p - at_time(t, p, a)
    d = at_time(t, q, to)
    ang = np.arctan2(d[1], d[0]) if np.hypot(*d) > 1e-6 else 0.0
    c, s_ = np.cos(-ang), np.sin(-ang)
    q = q @ np.array([[c, s_], [-s_, c]])
    m = (t >= a) & (t <= b)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.5))
    ax.plot(q[m, 0], q[m, 1], "C0-", lw=1.0, label="A-SLAC (own frame)")
    ax.plot([0], [0], "ko", ms=5, label="start")
    ax.plot(q[m][-1:, 0], q[m][-1:, 1], "C0s", ms=6, label="end")
    if legs:
        ax.plot([0, legs[0][2]], [0, 0], "k-", lw=2, alpha=0.4, label="known leg")
    elif known["known_distance_m"]:
        ax.plot([0, known["known_distance_m"]], [0, 0], "k-", lw=2, alpha=0.4,
                label="known distance, straight")
    ax.set_xlabel("along the first straight (m)")
    ax.set_ylabel("across (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Known path: trajectory")
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (sp[1:] + sp[:-1]) * np.diff(t))])
    dist = dist - np.interp(a, t, dist)
    bx.plot(t, np.where(t >= a, dist, np.nan), "C0-", lw=1.0, label="A-SLAC distance walked")
    if known["known_distance_m"]:
        bx.axhline(known["known_distance_m"], color="k", alpha=0.5, label="known distance")
    bx.axvspan(a, b, color="0.9", zorder=0, label="walk")
    bx.set_xlabel("t (s)")
    bx.set_ylabel("distance (m)")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8)
    bx.set_title("Known path: distance")
    return [_save(fig, out_dir, "path_known.png")]
