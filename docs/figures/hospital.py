"""Draw docs/figures/hospital.png: the lobby, A, B, the 8 obstacles, the shortest route,
the 4 verification starts and the A* follower's trajectories from them.

Run from the repository root: ``python docs/figures/hospital.py``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle

from rlnav_edu.control import AStarFollower
from rlnav_edu.planning import field_path
from rlnav_edu.plotting.grid import plot_map
from rlnav_edu.worlds.hospital import GOAL, START_REGION, VERIFICATION_STARTS, HospitalLobby

OUT = Path(__file__).with_name("hospital.png")


def main(out: Path = OUT) -> None:
    env = HospitalLobby()
    follower = AStarFollower(env.map, env.radius, env.commands, margin=0.1, look_ahead=0.5, dt=env.dt)
    fig, ax = plt.subplots(figsize=(10, 7))
    plot_map(env.map, ax, show_start_goal=False)
    x0, x1, y0, y1 = START_REGION
    ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec="tab:green", lw=1.5, ls="--"))
    ax.text(x0, y1 + 0.1, "A (start region)", color="tab:green")
    centre = env.map.world_to_cell((x0 + x1) / 2, (y0 + y1) / 2)
    cells, length = field_path(env.field, env.map.resolution, centre)
    xy = np.array([env.map.cell_to_world(*c) for c in cells])
    ax.plot(xy[:, 0], xy[:, 1], ":", color="k", lw=1.5, label=f"shortest route on the field, {length:.2f} m")
    colours = ["tab:blue", "tab:orange", "tab:purple", "tab:red"]
    for j, pose in enumerate(VERIFICATION_STARTS):
        _, info = env.reset(options={"verification": j})
        follower.reset(info)
        poses = [info["pose"]]
        while True:
            _, _, terminated, truncated, info = env.step(follower(info))
            poses.append(info["pose"])
            if terminated or truncated:
                break
        poses = np.array(poses)
        ax.plot(poses[:, 0], poses[:, 1], "-", color=colours[j], lw=1.3,
                label=f"A* follower, trip {j + 1}: {info['path_length']:.2f} m, {info['time_s']:.1f} s")
        ax.plot(*pose[:2], "o", color=colours[j], mec="k")
        ax.arrow(pose[0], pose[1], 0.3 * np.cos(pose[2]), 0.3 * np.sin(pose[2]), head_width=0.08,
                 color=colours[j])
    ax.plot(*GOAL, "*", color="tab:green", ms=16, mec="k")
    ax.text(GOAL[0] - 0.2, GOAL[1] + 0.3, "B (ward)", color="tab:green")
    dx, dy, dw, dh = env.map.meta["desk"]
    ax.text(dx + dw + 0.1, dy + dh / 2, "reception", fontsize=8)
    ax.set_title("HospitalLobby-v0: 12 m x 8 m lobby, 8 obstacles of 1.22 m, ward corridor")
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(out, dpi=90)


if __name__ == "__main__":
    main()
