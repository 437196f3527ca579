#!/usr/bin/env python3
"""Figures of docs/reproduction.md from the measured tables beside this script.

    python3 docs/reproduction/plot.py   # writes rolling_velocity.png, arrest.png, mechanism_map.png

rolling_velocity.csv: mean velocity over the last 3/4 of each run in units of gamma_dot R
(the shear flow's velocity at the capsule's radius), with the paper's regime at that point;
arrest.csv: displacement of the capsule per 10,000 steps with bonds that (almost) never break.
Where each number comes from (command, machine): docs/reproduction.md.
"""
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

here = os.path.dirname(os.path.abspath(__file__))
colour = {"stationary": "tab:red", "saltation": "tab:orange", "rolling": "tab:green",
          "stationary/rolling": "tab:purple", "": "tab:gray"}

rows = list(csv.DictReader(open(os.path.join(here, "rolling_velocity.csv"))))
panels = [("fig3", "shear rate / gamma_dot_0", "Fig. 3 (E 0.061, k_off 7.6)"),
          ("fig5", "substrate stiffness E", "Fig. 5 (shear 0.15, k_off 7.6)"),
          ("fig7", "k_off / gamma_dot_0", "Fig. 7 (shear 0.16, E 0.073)")]
fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), sharey=True)
for ax, (name, xlabel, title) in zip(axes, panels):
    for r in (r for r in rows if r["figure"] == name):
        stiffer = r["capsule"] == "Phi 0.5"
        marker = "s" if stiffer else "o"
        x = float(r["value"]) + (0.002 if stiffer else 0.0)  # side by side with the softer
        ax.scatter(x, float(r["velocity_gamma_R"]), s=60, marker=marker,
                   color=colour[r["paper_regime"]], edgecolor="black", zorder=3)
    ax.axhline(1.0, color="gray", lw=0.8, ls="--")
    ax.axhline(0.0, color="tab:red", lw=0.8)
    ax.set_xlabel(xlabel)
    ax.set_title(title, fontsize=10)
axes[0].set_ylabel("capsim: mean velocity / (gamma_dot R)")
axes[0].set_ylim(-0.05, 1.25)
handles = [plt.Line2D([], [], marker="o", ls="", color=c, markeredgecolor="black", label=l)
           for l, c in colour.items() if l]
handles.append(plt.Line2D([], [], marker="s", ls="", color="white", markeredgecolor="black",
                          label="stiffer capsule (Phi 0.5)"))
fig.legend(handles=handles, title="colour: the paper's regime", loc="lower center", ncol=5,
           fontsize=8, title_fontsize=8)
fig.suptitle("Every point rolls in capsim at about gamma_dot R (the paper's stationary points "
             "would be at 0)", fontsize=10)
fig.tight_layout(rect=(0, 0.12, 1, 0.95))
fig.savefig(os.path.join(here, "rolling_velocity.png"), dpi=110)

rows = list(csv.DictReader(open(os.path.join(here, "arrest.csv"))))
fig, ax = plt.subplots(figsize=(5.5, 3.8))
for k_off in sorted({r["k_off"] for r in rows}, key=float):
    pts = [r for r in rows if r["k_off"] == k_off]
    ax.plot([int(r["interval"]) * 10 for r in pts], [float(r["displacement_dx"]) for r in pts],
            "o-", label=f"k_off = {k_off} gamma_dot_0")
ax.set_xlabel("steps since the flow started [1000] (s = 100)")
ax.set_ylabel("displacement per 10,000 steps [dx]")
ax.set_ylim(0, 3)
ax.legend(fontsize=8)
ax.set_title("Fig. 3 curve-1 point with bonds that outlive the run", fontsize=10)
fig.tight_layout()
fig.savefig(os.path.join(here, "arrest.png"), dpi=110)

# The mechanism map (mechanism.csv: collect_mechanism.py) and the force-velocity curves
# (force_velocity.csv: collect_force_velocity.py).
rows = list(csv.DictReader(open(os.path.join(here, "mechanism.csv"))))
variants = list(dict.fromkeys(r["variant"] for r in rows))
markers = dict(zip(variants, "os^vDP*XhH"))
regime_colour = {"stationary": "tab:red", "saltation": "tab:orange", "rolling": "tab:green",
                 "stopped after moving": "tab:purple"}
fig, axes = plt.subplots(1, 4, figsize=(17, 4.2))
panels = [("fig3", "shear_rate", "shear rate / gamma_dot_0", "Fig. 3 points (E 0.061, k_off 7.6)",
           "log"),
          ("fig7", "k_off", "k_off / gamma_dot_0", "Fig. 7 points (E 0.073, shear 0.16)", "linear"),
          ("onset", "k_off_over_gamma_dot", "k_off / gamma_dot",
           "onset: shear 0.1, E 0.061, lower k_off", "log")]
for ax, (name, xkey, xlabel, title, scale) in zip(axes, panels):
    pts = [r for r in rows if r["sweep"] == name and r["velocity_gamma_R"] not in ("", "nan")]
    if name == "onset":  # bonds that never break (k_off 0, 1e7 steps), drawn left of the scan
        pts += [dict(r, k_off_over_gamma_dot="0.012") for r in rows if r["sweep"] == "arrest"
                and r["velocity_gamma_R"] not in ("", "nan")]
    for i, v in enumerate(variants):
        mine = sorted((r for r in pts if r["variant"] == v), key=lambda r: float(r[xkey]))
        if not mine:
            continue
        xs = [float(r[xkey]) * (1 + 0.03 * (i - 3)) if scale == "log" else
              float(r[xkey]) + 0.06 * (i - 3) for r in mine]
        ys = [float(r["velocity_gamma_R"]) for r in mine]
        ax.plot(xs, ys, "-", color="gray", lw=0.6, zorder=1)
        for x, y, r in zip(xs, ys, mine):
            ax.scatter(x, y, marker=markers[v], s=45, zorder=3, edgecolor="black",
                       color=regime_colour.get(r["point_regime"], "tab:gray"))
    ax.set_xscale(scale)
    if name == "fig3":
        ax.set_xticks([0.1, 0.19, 0.6], ["0.1", "0.19", "0.6"])
        ax.minorticks_off()
    if name == "onset":
        ax.set_xticks([0.012, 0.05, 0.5, 5], ["k_off 0\n(1e7 steps)", "0.05", "0.5", "5"])
        ax.minorticks_off()
    ax.axhline(1.0, color="gray", lw=0.8, ls="--")
    ax.axhline(0.0, color="tab:red", lw=0.8)
    ax.set_xlabel(xlabel)
    ax.set_title(title, fontsize=9)
    ax.set_ylim(-0.05, 1.3)
axes[0].set_ylabel("mean velocity / (gamma_dot R)")
fv = list(csv.DictReader(open(os.path.join(here, "force_velocity.csv"))))
ax = axes[3]
for (fluid, ref), style in {("yes", "paper"): "o-", ("yes", "tether"): "s--",
                            ("no", "paper"): "o-", ("no", "tether"): "s--"}.items():
    mine = sorted((r for r in fv if r["fluid"] == fluid and r["bond_reference"] == ref),
                  key=lambda r: float(r["load_s1"]))
    if mine:
        ax.plot([float(r["load_s1"]) / 2.15e-4 for r in mine],
                [float(r["v_second_half_gamma0_R"]) for r in mine], style,
                color="tab:blue" if fluid == "yes" else "tab:brown",
                label="%s fluid, %s" % ("with" if fluid == "yes" else "no", ref))
ax.set_xlabel("load / (shear force at 0.1 gamma_dot_0)")
ax.set_ylabel("velocity, 2nd half of the load [gamma_dot_0 R]")
ax.set_title("load-controlled probe (E 0.061, k_off 7.6)", fontsize=9)
ax.legend(fontsize=7)
handles = [plt.Line2D([], [], marker=markers[v], ls="", color="white", markeredgecolor="black",
                      label=v) for v in variants]
handles += [plt.Line2D([], [], marker="o", ls="", color=c, markeredgecolor="black", label=l)
            for l, c in regime_colour.items()]
fig.legend(handles=handles, loc="lower center", ncol=6, fontsize=7)
fig.suptitle("The mechanism map: capsim's regime (colour) and velocity for each model choice "
             "(marker), 3 seeds per point, demo box, s = 400", fontsize=10)
fig.tight_layout(rect=(0, 0.14, 1, 0.94))
fig.savefig(os.path.join(here, "mechanism_map.png"), dpi=100)
