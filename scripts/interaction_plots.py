"""Plots of the interaction scenarios over time, each law against plain hinf on the
same scenario: docs/interaction_gravity.png (tracking error under gravity, with and without
bias removal), docs/interaction_wall.png (contact force, position and tangential error against
the 1e3 N/m wall at 10 ms) and docs/interaction_wall_stiff.png (the same against the 1e4 N/m wall
at 1 ms). Runs the scenarios of scripts/scenarios.py.

Usage: .venv/bin/python scripts/interaction_plots.py [--out DIR]   (default docs/)
"""
import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenarios  # noqa: E402
from cosim import ROOT  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    walls = {
        "interaction_wall.png": ("Wall 1e3 N/m 2 cm ahead, reference 3 cm behind it then a sine along it; dt = 10 ms", [
            ("wall_hinf", "hinf"), ("wall_hybrid_thesis", "hybrid as the thesis writes it, f_d = 10 N"),
            ("wall_hybrid", "hybrid, f_d = 10 N"), ("wall_hybrid_fd5", "hybrid, f_d = 5 N"),
            ("wall_impedance", "impedance, K = 300 N/m")]),
        "interaction_wall_stiff.png": ("Wall 1e4 N/m, the same reference; dt = 1 ms", [
            ("wall_hinf_stiff_1ms", "hinf"), ("wall_hybrid_stiff_1ms", "hybrid, f_d = 10 N"),
            ("wall_impedance_stiff_1ms", "impedance, K = 300 N/m")]),
    }
    keys = ["hinf_circle", "gravity_hinf_circle", "gravity_bias_circle"] + [k for _, c in walls.values() for k, _ in c]
    _, runs = scenarios.run_all(set(keys))
    t0 = scenarios.T_EXC

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for key, label in (("hinf_circle", "hinf, no gravity"), ("gravity_hinf_circle", "hinf, gravity"),
                       ("gravity_bias_circle", "bias_removal, gravity")):
        run = runs[key]
        c = run["t"] >= t0
        e = np.linalg.norm(run["r"][c, :2] - run["x_ee"][c], axis=1)
        ax[0].semilogy(run["t"][c], np.maximum(e, 1e-9), label=label)
        ax[1].plot(run["t"][c], run["tau"][c, 0], label=f"{label}: tau1")
    ax[0].set_ylabel("|x_r - x| [m]")
    ax[0].legend(fontsize=8)
    ax[1].set_ylabel("torque joint 1 [N m]")
    ax[1].set_xlabel("time [s]")
    ax[1].legend(fontsize=8)
    fig.suptitle("Circle under gravity (9.81 m/s2): hinf with and without bias removal")
    fig.tight_layout()
    fig.savefig(args.out / "interaction_gravity.png", dpi=90)
    plt.close(fig)

    for name, (title, cases) in walls.items():
        fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
        for key, label in cases:
            run = runs[key]
            c = run["t"] >= t0
            ax[0].plot(run["t"][c], -run["f"][c, 0], label=label)
            ax[1].plot(run["t"][c], run["x_ee"][c, 0] - scenarios.WALL["wall_offset"], label=label)
            ax[2].semilogy(run["t"][c], np.maximum(np.abs(run["r"][c, 1] - run["x_ee"][c, 1]), 1e-9), label=label)
        ax[0].set_ylim(0.0, 40.0)
        ax[0].set_ylabel("contact force [N]")
        ax[0].legend(fontsize=8)
        ax[1].set_ylim(-0.03, 0.04)
        ax[1].set_ylabel("x - wall [m]")
        ax[2].set_ylabel("|y_r - y| [m]")
        ax[2].set_xlabel("time [s]")
        fig.suptitle(title)
        fig.tight_layout()
        fig.savefig(args.out / name, dpi=90)
        plt.close(fig)
    for name in ["interaction_gravity.png", *walls]:
        print(f"wrote {args.out / name}")


if __name__ == "__main__":
    main()
