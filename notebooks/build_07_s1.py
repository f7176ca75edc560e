"""Insert (or replace) the S1 section of ``notebooks/07_seed_systems.ipynb``.

Run ``python notebooks/build_07_s1.py`` from the repository root. The cells carry the
metadata tag ``s1``; running the script again removes the tagged cells first and inserts the
current ones after the S2 section (before S3), so it re-applies cleanly after a merge conflict.
"""

from pathlib import Path

import nbformat

path = Path(__file__).resolve().parent / "07_seed_systems.ipynb"
nb = nbformat.read(path, as_version=4)
nb.cells = [c for c in nb.cells if "s1" not in c.get("metadata", {}).get("tags", [])]

def md(text):
    return nbformat.v4.new_markdown_cell(text.strip("\n"), metadata={"tags": ["s1"]})

def code(text):
    return nbformat.v4.new_code_cell(text.strip("\n"), metadata={"tags": ["s1"]})

cells = [
md(r"""
## S1 — a greenhouse rover, a two-stream DDQN and a collision memory

Seed S1 (an MSc thesis) drives a four-wheel skid-steer rover, the Lynxmotion A4WD1, between tomato
rows with a Double DQN whose network has a **goal stream** (3 → 64 → 128) and a **LiDAR stream** (three
Conv1d layers), 2,756,453 parameters (its Fig. 14). Its replay keeps collisions in a separate memory and
draws 32 of every 64 samples from it. Headline (its Table 1, 30 greedy episodes from random starts):
**27/30 goals with the collision memory, 19/30 without**; the failures started close to the outer walls.
It gives no greenhouse, beam count, reward magnitudes, speeds or training length; `docs/papers.md`
(section S1) lists what we chose. The world is `rlnav_edu/Greenhouse-v0`, the experiment
`rlnav-edu reproduce s1` (`rlnav_edu/papers/s1_greenhouse.py`).
"""),
code(r"""
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from rlnav_edu.experiments import learning_episode
from rlnav_edu.nn import TwoStreamNet
from rlnav_edu.papers import s1_greenhouse as s1
from rlnav_edu.plotting import plot_trajectory
from rlnav_edu.worlds.greenhouse import Greenhouse

house = Greenhouse()
obs, info = house.reset(seed=0, options={"pair": 7})
print("observation", obs.shape, "= goal distance, local-goal distance, local-goal bearing:", obs[:3].round(3))
print("TwoStreamNet() parameters:", TwoStreamNet().flat_params.size, "(S1 Fig. 14: 2,756,453)")
print("lean network of the sweep:", TwoStreamNet(**s1.LEAN_NET).flat_params.size)
"""),
md(r"""
### S1.1 The local goal: a distance field, walked 0.6 m ahead

S1's goal vector points at a *local goal*, "the exit of a row or the right row to go in a corridor",
without a rule. Ours is read from a distance field: `planning.distance_field` runs Dijkstra from the
goal over the grid inflated by the footprint (plus a 0.1 m margin), exactly (it equals A*'s path length
bit for bit), and the local goal of a cell is the cell 0.6 m further down the field. Below: the field,
arrows from cells to their local goals, and a scripted follower (turn to the local goal, then drive) on
held-out pair 7. The follower does not look at the LiDAR: the learner must.
"""),
code(r"""
poses, locals_ = [info["pose"]], [info["local_goal"]]
while True:
    b = obs[2]
    action = 0 if abs(b) < 0.05 else ((1 if b > 0 else 2) if abs(b) < 0.3 else (3 if b > 0 else 4))
    obs, reward, terminated, truncated, info = house.step(action)
    poses.append(info["pose"])
    locals_.append(info["local_goal"])
    if terminated or truncated:
        break
fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
field = np.where(np.isfinite(house.field), house.field, np.nan)
axes[0].imshow(field, extent=house.map.extent, origin="upper", cmap="viridis")
rng = np.random.default_rng(0)
cells = np.argwhere(np.isfinite(house.field))
for row, col in cells[rng.choice(len(cells), 50, replace=False)]:
    target = house._targets[row * house.map.n_cols + col]
    start = house.map.cell_to_world(row, col)
    end = house.map.cell_to_world(*divmod(int(target), house.map.n_cols))
    axes[0].annotate("", end, start, arrowprops={"arrowstyle": "->", "color": "tab:orange", "lw": 0.8})
axes[0].plot(*house.goal_xy, "r*", ms=12)
axes[0].set_title("distance field D [m] and local goals", fontsize=9)
plot_trajectory(house.map, np.array(poses), ax=axes[1], goal=house.goal_xy, radius=house.radius,
                collided=info["collision"])
axes[1].scatter(*np.array(locals_).T, s=8, color="tab:orange", zorder=4)
axes[1].set_title(f"scripted follower: {'goal' if info['is_success'] else 'failure'}", fontsize=9);
"""),
md(r"""
### S1.2 A reward that telescopes

S1's per-step reward is "a small negative term proportional to the angular distance to the local goal";
a heading term alone rewards nothing for getting anywhere, so we add the progress along the field,
$k\,(D(s_t) - D(s_{t+1}))$. Along any path it sums to $k\,(D(s_0) - D(s_T))$: a loop earns nothing, and
the optimal policies stay those of the unshaped task (Ng, Harada & Russell 1999). Terminal rewards are
exact (−10 collision, +10 goal), so the collision memory recognises a collision by its reward.
"""),
code(r"""
obs, info = house.reset(seed=0, options={"pair": 7})
start_D, progress, rewards = info["path_distance"], 0.0, 0.0


def follow(obs):
    b = obs[2]
    return 0 if abs(b) < 0.05 else ((1 if b > 0 else 2) if abs(b) < 0.3 else (3 if b > 0 else 4))


# follow the local goal for 20 steps, turn about on the spot (10 x 0.33 rad), drive 6 steps back
plan = ["follow"] * 20 + [3] * 10 + [0] * 6
for step in plan:
    before = house.path_distance
    obs, reward, terminated, truncated, info = house.step(follow(obs) if step == "follow" else step)
    progress += before - info["path_distance"]
    rewards += reward
    if terminated or truncated:
        break
print(f"progress along the field: {progress:.3f} m = D(start) - D(now) = "
      f"{start_D - info['path_distance']:.3f} m")
print(f"return {rewards:.3f} = progress {progress:.3f} + heading costs {rewards - progress:.3f}")
"""),
md(r"""
### S1.3 The collision memory

`replay.CollisionReplay` keeps two rings: collisions (reward exactly −10) in one of half the capacity,
everything else in the other; once collisions are stored, every minibatch of 64 holds exactly 32 of them.
S1 calls it "prioritized", but nothing is prioritised by TD error: it is *stratified* sampling, which
raises the share of collision transitions in the updates from about 1 in 20 to 1 in 2.
"""),
code(r"""
no_learning = s1.with_budget(s1.QUICK, agent={**s1.AGENT, "learning_starts": 10**6})
agent = s1.make_agent("collision-replay", 0, no_learning)
house.reset(seed=1)
while len(agent.replay.collisions) < 32:
    learning_episode(agent, house)
batch = agent.replay.sample(64, np.random.default_rng(0))
share = len(agent.replay.collisions) / len(agent.replay)
print(f"stored: {len(agent.replay.regular)} regular, {len(agent.replay.collisions)} collisions "
      f"({share:.1%}); collisions in a minibatch of 64: {batch['collision'].sum()}")
"""),
md(r"""
### S1.4 The operator's demonstrations

Without help, our DDQN reached only about half the held-out goals (the run before this one: 0.53):
most failures were *stalls*, the greedy policy turning left and right on the spot. The thesis gives
no training length; on a CPU budget we start every replay with a scripted operator's trips.
`control.LocalGoalFollower` pursues the local goal (pure pursuit) behind a `SafetyShield` and reaches
all 100 held-out goals. Its transitions are kept apart from the replay and learnt with DQfD's loss
(Hester et al. 2018): the TD loss plus a *large margin* that pushes the demonstrated action's value
above every other action's by $m = 0.8$,
$J_E = \max_a [Q(s, a) + m\,[a \ne a_E]] - Q(s, a_E)$, first alone (pre-training), then in 16 of
every 64 samples. Below: a few trips and a short pre-training on them alone, with no step of the
learner's own. The committed run uses 100 trips and 2,000 updates; that policy alone reached 0.84
(seed 0) of the held-out goals, and training on its own steps took it to 0.97 (`docs/papers.md`).
"""),
code(r"""
operator = s1.operator_for(house)
obs, info = house.reset(seed=0, options={"pair": 7})
operator.reset(info)
demo_poses = [info["pose"]]
while True:
    obs, reward, terminated, truncated, info = house.step(operator(info))
    demo_poses.append(info["pose"])
    if terminated or truncated:
        break
print("operator on pair 7:", "goal" if info["is_success"] else "failure", f"in {info['steps']} steps")

learner = s1.make_agent("collision-replay", 0, s1.QUICK)
added = s1.demonstrations(learner, house, trips=20, seed=50_000)
scores = {}
for label, updates in (("untrained", 0), ("after 300 pre-training updates", 300)):
    if updates:
        learner.pretrain(updates)
    frame = s1.evaluate_pairs(learner, house, house.eval_pairs[:12], seed=20_000)
    scores[label] = frame["success"].mean()
print(f"{added} demonstrated transitions; greedy success on 12 held-out pairs:",
      {k: round(float(v), 2) for k, v in scores.items()})
fig, ax = plt.subplots(figsize=(5.5, 4.6))
plot_trajectory(house.map, np.array(demo_poses), ax=ax, goal=house.goal_xy, radius=house.radius)
ax.set_title("the shielded local-goal follower (the demonstrator), pair 7", fontsize=9);
"""),
md(r"""
### S1.5 The committed run (`docs/papers/s1/`)

`rlnav-edu reproduce s1` trains `collision-replay` and `uniform-replay` on five paired seeds with the
lean network, and `paper-net` (the thesis's 2.76M-parameter network, collision replay) on two, every one
from the same operator's demonstrations, keeping the best greedy check; every policy is scored on the 100
held-out pairs and on the thesis's own protocol (30 random starts per seed).
"""),
code(r"""
try:
    committed = s1.load_committed()
except FileNotFoundError as error:
    committed = None
    print(error)
if committed is not None:
    summary = committed["summary"]
    print(summary.pivot(index="metric", columns="setting", values="ours").round(3).to_string())
    print()
    print(committed["differences"].round(3).to_string(index=False))
"""),
code(r"""
if committed is not None:
    print("held-out outcomes by the start's distance to the outer walls (S1: failures start near them):")
    print(committed["walls"].round(3).to_string(index=False))
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    runs = committed["trajectories"]
    for ax, setting in zip(axes, ("collision-replay", "uniform-replay")):
        mine = runs[(runs.setting == setting) & (runs.seed == 0)]
        s1.plot_trajectories(mine, house, ax=ax)
        ax.set_title(f"{setting}, seed 0: greedy paths and their local goals", fontsize=9)
"""),
]
# Insert after the S2 section (before S3 if present, else at the end).
position = len(nb.cells)
for i, c in enumerate(nb.cells):
    if c.cell_type == "markdown" and c.source.startswith("## S3"):
        position = i
        break
nb.cells[position:position] = cells
nbformat.write(nb, path)
print("inserted", len(cells), "cells at", position)
