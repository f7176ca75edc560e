"""Draw docs/figures/delay_outages.png: outage schedules, and one trip through a 15 s outage per mode.

Run from the repository root: ``python docs/figures/make_delay_figure.py`` (a few seconds).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from rlnav_edu.kinematics import wrap_angle_float
from rlnav_edu.maps import parse_ascii_map
from rlnav_edu.worlds.nav import NavWorld
from rlnav_edu.worlds.wrappers import LinkOutages, TeleopLink

OUT = Path(__file__).with_name("delay_outages.png")
BOX = parse_ascii_map("resolution: 0.2\n\n" + "\n".join(
    ["#" * 50] + ["#" + "." * 48 + "#" for _ in range(48)] + ["#" * 50]), name="box")


def turn_then_drive(error: float) -> int:
    """S0 command towards a heading error [rad]: rotate, arc, or straight ahead."""
    if abs(error) > 0.4:
        return 2 if error > 0 else 3
    if abs(error) > 0.1:
        return 4 if error > 0 else 5
    return 0


class Operator:
    def reset(self, info) -> None:
        pass

    def __call__(self, info) -> int:
        x, y, theta = info["pose"]
        gx, gy = info["goal"]
        return turn_then_drive(wrap_angle_float(math.atan2(gy - y, gx - x) - theta))


def main() -> None:
    fig, (ax_schedule, ax_trip) = plt.subplots(1, 2, figsize=(11, 4.2))
    model = LinkOutages(max_outage=15.0, min_outage=1.0, mean_gap=60.0, first_at=20.0)
    rng = np.random.default_rng(0)
    for row in range(8):
        for start, end in model.intervals(rng, 300.0):
            ax_schedule.barh(row, min(end, 300.0) - start, left=start, height=0.6, color="tab:red")
    ax_schedule.set(xlim=(0, 300), xlabel="trip time [s]", ylabel="trip", yticks=range(8),
                    title="LinkOutages(first_at=20, mean_gap=60): outages (red)")

    outages = LinkOutages(max_outage=15.0, mean_gap=math.inf, latency=0.25, first_at=10.0)
    world = dict(actions="s0", start=(1.0, 1.0, 0.0), goal=(8.0, 3.0), max_steps=600)
    for mode, colour in (("stop", "tab:blue"), ("hold", "tab:orange"), ("shared", "tab:green")):
        env = TeleopLink(NavWorld(BOX, **world), Operator(), mode=mode, outages=outages, stale_after=0.5)
        obs, info = env.reset(seed=0)
        times, distances = [0.0], [info["distance"]]
        terminated = truncated = False
        while not (terminated or truncated):
            # the learned policy stands in: the same rule on the observation's sin/cos of the heading error
            action = turn_then_drive(math.atan2(float(obs[-2]), float(obs[-1])))
            obs, _, terminated, truncated, info = env.step(action)
            times.append(info["time_s"])
            distances.append(info["distance"])
        outcome = "collision" if info["collision"] else "goal" if info["is_success"] else "time limit"
        ax_trip.plot(times, distances, color=colour, label=f"{mode}: {outcome} at {info['time_s']:.1f} s")
    ax_trip.axvspan(10.0, 25.0, color="tab:red", alpha=0.15, label="link down")
    ax_trip.set(xlabel="trip time [s]", ylabel="distance to the goal [m]", ylim=(0, None),
                title="one trip, a 15 s outage from t = 10 s")
    ax_trip.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT, dpi=110)


if __name__ == "__main__":
    main()
