"""Append (or replace) the S3 section at the end of ``notebooks/07_seed_systems.ipynb``.

Run ``python notebooks/build_07_s3.py`` from the repository root. The cells carry the
metadata tag ``s3-section``; running the script again removes the tagged cells first and
appends the current ones at the end, so it re-applies cleanly after a merge conflict
(resolve by taking the other side, then run this script).
"""

from __future__ import annotations

from pathlib import Path

import nbformat

NOTEBOOK = Path(__file__).resolve().parent / "07_seed_systems.ipynb"
TAG = "s3-section"

CELLS: list[tuple[str, str]] = [
    ("markdown", r"""## S3 — line tracking from camera frames: D3QN vs DQN

**The paper** (S3, Özalp et al. 2019, "An Implementation of Vision Based Deep Reinforcement
Learning for Humanoid Robot Locomotion") teaches a walking humanoid (Robotis-OP2 in Webots) to
follow a white line on a black floor from its camera: the last four 160 x 128 frames in, four
actions out (left, right, straight at two speeds), rewards +1 / +0.5 / −1 and a fall penalty.
Its headline: the dueling double DQN (D3QN) "learns its way after just 57 training epochs"; the
DQN "is not able" to. But the D3QN was given a fall penalty of −10 and the DQN −1, so the
comparison is confounded, and no success rate or number of trials is reported.

**The rebuild.** `rlnav_edu/LineTrack-v0` (`rlnav_edu.worlds.line_track`): the humanoid becomes a
differential-drive robot on exact arcs; its camera looks down at a 0.3 m x 0.4 m floor patch
ahead, rendered *exactly* from the track geometry (each pixel centre mapped to the floor). Two
closed tracks: an oval (3 m x 2 m, corner radius 0.5 m) and an S-curved track whose bends reach
0.3 m radius and whose bottom side is a dashed line with gaps longer than the camera patch."""),
    ("code", r"""import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from rlnav_edu.papers import s3_line_tracking as s3
from rlnav_edu.worlds.line_track import LINE_ACTION_NAMES, LineTrackWorld

world = LineTrackWorld(track="s-curves", render_mode="rgb_array")
dashed = next(seg for seg in world.track.segments if seg.dashes is not None)
poses = {"on the line": {"s": 0.4, "direction": 1, "offset": 0.0, "heading_error": 0.0},
         "4 cm to the left": {"s": 0.4, "direction": 1, "offset": 0.04, "heading_error": 0.0},
         "into an S-bend": {"s": 5.05, "direction": 1, "offset": 0.0, "heading_error": 0.0},
         "in a dashed gap": {"s": dashed.s0 + 0.12, "direction": 1, "offset": 0.0, "heading_error": 0.0}}
fig, axes = plt.subplots(1, 5, figsize=(14, 2.8), gridspec_kw={"width_ratios": [2.2, 1, 1, 1, 1]})
for ax, (name, start) in zip(axes[1:], poses.items()):
    frame, info = world.reset(seed=0, options=start)
    ax.imshow(frame, cmap="gray", vmin=0, vmax=255)
    ax.set_title(f"{name}\ne = {100 * info['lateral_offset']:.0f} cm", fontsize=9)
    ax.axis("off")
world.reset(seed=0, options=poses["into an S-bend"])
axes[0].imshow(world.render())
axes[0].set_title("s-curves: the robot and its camera footprint", fontsize=9)
axes[0].axis("off")
print("actions:", LINE_ACTION_NAMES, "| frame", frame.shape, frame.dtype)"""),
    ("markdown", r"""### S3.1 Rewards, the fall, and the frame stack

S3 §III words its +1 and +0.5 conditions identically ("if the robot is on right or left side
of line"); we read them as two bands of the lateral offset $e$ of the robot's centre: $+1$ for
$|e| \le 1.25$ cm, $+0.5$ for $|e| \le 5$ cm (half the line plus a margin), $-1$ otherwise, and
the humanoid's fall becomes leaving the line, $|e| > 15$ cm: the episode terminates with the
fall penalty (a constructor argument). A lap ends the episode as a success.

One frame cannot tell which way the line is moving, and in a dashed gap it shows nothing at
all. S3 stacks the last four frames (`gymnasium.wrappers.FrameStackObservation`); below, four
consecutive stacks while driving straight into the dashed stretch: the line's last sighting
survives in the older frames while the newest is blank."""),
    ("code", r"""env = s3.make_env("s-curves-d3qn")          # 24 x 32 frames, 4 stacked
start = {"s": dashed.s0 - 0.02, "direction": 1, "offset": 0.0, "heading_error": 0.0}
obs, _ = env.reset(seed=0, options=start)
fig, axes = plt.subplots(3, 4, figsize=(8, 4.6))
for row in range(3):
    for k in range(4):
        axes[row, k].imshow(obs[k], cmap="gray", vmin=0, vmax=255)
        axes[row, k].set_xticks([]), axes[row, k].set_yticks([])
    axes[row, 0].set_ylabel(f"step {2 * row}", fontsize=8)
    for _ in range(2):
        obs, *_ = env.step(2)                 # straight, slow
for k in range(4):
    axes[0, k].set_title("oldest" if k == 0 else "newest" if k == 3 else f"frame {k}", fontsize=8)"""),
    ("markdown", r"""### S3.2 The networks (Tables I and II), scaled to 24 x 32 frames

Both keep S3's three convolutions (on 160 x 128 frames: 8x8 stride 4, 4x4 stride 2, 3x3 stride 1,
with 32 / 64 / 64 filters; Table I's first row "10,14 -8" is garbled, Table II's is the Nature
DQN's). Our frames have 1/27 of S3's pixels, so the kernels become 4x4/2, 3x3/2, 3x3/1 (feature
maps 11x15, 5x7, 3x5) with 16 / 32 / 32 filters and FC layers of 256. The DQN (Table II) max-pools
after the last convolution and has one FC layer; the D3QN (Table I) has value and advantage
branches, combined as $Q = V + A - \bar A$. Table I prints **2** advantage outputs for 4 actions;
a dueling head needs one advantage per action, so ours has 4. Convolutions are numpy im2col
(`rlnav_edu.nn.Conv2d`, checked by central differences and against torch)."""),
    ("code", r"""for setting in ("oval-d3qn", "oval-dqn"):
    agent = s3.make_agent(setting, seed=0)
    print(f"{setting}: {agent.algo}, {agent.online.n_params:,} parameters, "
          f"features {agent.online.feature_shape}")
    for layer in agent.online.layers:
        if layer.param_names:
            print("   ", type(layer).__name__, [tuple(p.shape) for p in layer.params])"""),
    ("markdown", r"""### S3.3 A short training run, and what the first convolution learned

A D3QN on the oval for 2,000 steps (0.4k warm-up), then its greedy policy from 4 fixed starts,
both directions (`s3.evaluate_policy`). The full experiment trains up to 8k / 10k steps per run; this is
the same code on a lesson's budget, so its numbers mean little."""),
    ("code", r"""from rlnav_edu.worlds.line_track import line_track_starts

lesson = s3.with_budget(s3.FULL, agent={**s3.AGENT, "learning_starts": 400, "epsilon": (1.0, 0.05, 1_200)})
agent, env = s3.make_agent("oval-d3qn", 0, lesson), s3.make_env("oval-d3qn", lesson)
env.reset(seed=0)
laps = []
while agent.steps < 2_000:
    obs, info = env.reset()
    action = agent.start(obs)
    while True:
        obs, reward, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            agent.end(reward, obs, terminated)
            break
        action = agent.step(reward, obs)
    laps.append(info["is_success"])
starts = line_track_starts(4, seed=1)
check = s3.evaluate_policy(agent, [s3.make_env("oval-d3qn", lesson) for _ in starts], starts)
print(f"{len(laps)} episodes, {sum(laps)} training laps; greedy check:")
print(check[["direction", "success", "length", "lateral_error_m"]])
weights = agent.online.layers[0].W             # (16 filters, 4 frames, 4, 4)
fig, axes = plt.subplots(4, 16, figsize=(12, 3.2))
for f in range(16):
    for k in range(4):
        axes[k, f].imshow(weights[f, k], cmap="RdBu_r", vmin=-abs(weights).max(), vmax=abs(weights).max())
        axes[k, f].axis("off")
fig.suptitle("first-layer filters: one column per filter, one row per frame of the stack (oldest on top)",
             fontsize=9)"""),
    ("markdown", r"""### S3.4 The full run (committed in `docs/papers/s3/`)

`rlnav-edu reproduce s3 --out docs/papers/s3 --workers 2`: six settings x 5 paired seeds, at
most 8k (oval) / 10k (S-curves) environment steps each, stopping after two consecutive perfect
checks. The oval with the fair penalty (−10 for both), the oval with S3's own
−1 for the DQN, the S-curves with D3QN and DQN, and the S-curves without the frame stack.
`episodes_to_learn` counts training episodes after the 1k-step warm-up until a greedy check
from 6 fixed starts (both directions) completes every lap; `lap_success` scores the best
check's policy from 20 held-out starts."""),
    ("code", r"""from pathlib import Path

import rlnav_edu

folder = Path(rlnav_edu.__file__).resolve().parents[1] / "docs" / "papers" / "s3"
if (folder / "summary.csv").is_file():
    summary = pd.read_csv(folder / "summary.csv")
    table = summary.pivot(index="setting", columns="metric", values="ours").loc[list(s3.SETTINGS)]
    print(table[["lap_success", "episodes_to_learn", "lateral_error_m", "train_s"]].round(3).to_string())
    print()
    print(pd.read_csv(folder / "paired_differences.csv").round(3).to_string(index=False))
    checks = pd.read_csv(folder / "checks.csv")
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
    for ax, track in zip(axes, ("oval", "s-curves")):
        for setting in [s for s in s3.SETTINGS if s3.SETTINGS[s][0] == track]:
            mine = checks[(checks.setting == setting) & (checks.episode_after_warmup % 5 == 0)]
            binned = mine.assign(k=mine.steps // 1000 * 1000 + 500)
            per_bin = binned.groupby(["k", "seed"]).check_success.mean()
            curve = per_bin.groupby("k").agg(["mean", "min", "max"])
            ax.plot(curve.index, curve["mean"], label=setting)
            ax.fill_between(curve.index, curve["min"], curve["max"], alpha=0.15)
        ax.set_title(f"{track}: greedy check laps (mean and range over seeds)", fontsize=9)
        ax.set_xlabel("environment steps")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("check laps completed")
else:
    print("no committed full run here: "
          "`rlnav-edu reproduce s3 --out docs/papers/s3 --workers 2` writes it")"""),
]


CELLS.append(("markdown", r"""### S3.5 What we measured

* **Targets met.** `oval-d3qn` completes 0.98 [0.92, 1.00] of the held-out laps after
  **81 [74, 88] episodes** past the warm-up (S3: 57; the warm-up is 85–99 random episodes,
  1k steps); `s-curves-d3qn` completes 0.90 [0.78, 1.00].
* **"DQN fails" does not survive a fair penalty on the oval**: with −10 for both, D3QN minus DQN
  is 0.00 [−0.09, 0.09] in lap success and −13 [−31, 4] episodes to learn; with S3's −1 the DQN
  learns as well (1.00). The dense centring reward makes the oval nearly a one-step problem.
* **On the S-curves the D3QN is more reliable**: +0.22 [0.02, 0.42] lap success, −0.76 [−1.44,
  −0.07] cm lateral error, and no difference in learning speed (−6 [−47, 35] episodes).
* **The frame stack did not help**: one frame completes 0.96 [0.89, 1.00] (4 minus 1 frame:
  −0.06 [−0.24, 0.12]). Every held-out failure on the S-curves is on the dashed stretch, where a
  4-frame stack (20 cm of slow travel) is as blank as one frame in mid-gap (35 cm).

Try: longer stacks (`SETTINGS` with 8 frames), gaps on a tight bend, `sway=0.05` for a
gait-like wobble, or γ = 0 (the probe in the issue found it learns the oval as fast)."""))


def main() -> None:
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    notebook.cells = [c for c in notebook.cells if TAG not in c.get("metadata", {}).get("tags", [])]
    for k, (kind, source) in enumerate(CELLS):
        make = nbformat.v4.new_markdown_cell if kind == "markdown" else nbformat.v4.new_code_cell
        cell = make(source)
        cell.metadata["tags"] = [TAG]
        if "id" in cell:
            cell["id"] = f"s3-{k:02d}"  # stable ids: re-running the script changes nothing
        notebook.cells.append(cell)
    nbformat.validate(notebook)
    nbformat.write(notebook, NOTEBOOK)


if __name__ == "__main__":
    main()
