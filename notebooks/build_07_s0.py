"""Append (or replace) the S0 section of ``notebooks/07_seed_systems.ipynb``.

Run ``.venv/bin/python notebooks/build_07_s0.py`` from the repository root. The cells carry the
metadata tag ``s0``; running the script again removes the tagged cells first and appends the
current ones at the end, so it re-applies cleanly after a merge conflict.
"""

from pathlib import Path

import nbformat

path = Path(__file__).resolve().parent / "07_seed_systems.ipynb"
nb = nbformat.read(path, as_version=4)
nb.cells = [c for c in nb.cells if "s0" not in c.get("metadata", {}).get("tags", [])]


def md(text):
    return nbformat.v4.new_markdown_cell(text.strip("\n"), metadata={"tags": ["s0"]})


def code(text):
    return nbformat.v4.new_code_cell(text.strip("\n"), metadata={"tags": ["s0"]})


cells = [
md(r"""
## S0 — a telepresence robot under delay: A*, DDQN and GRU-DDQN

Seed S0 drives a telepresence robot through a hospital lobby from the main entrance A to a patient
ward B (8 static 4 x 4 ft obstacles) with three controllers: A*, a Double DQN, and a DDQN whose input
passes through GRU layers over the last 8 observations. Its Table 4 (4 trips x 3 trials): mean trip
length **A* 9.17 m, DDQN 8.49 m, GRU-DDQN 7.99 m**, mean time 86.0 / 78.8 / 80.9 s; its abstract says the
robot "acts alone" through a **15 s** communication delay. It gives no map, state, reward, delay model
or hyper-parameters; `docs/papers.md` (section S0) lists what we chose. The world is
`rlnav_edu/HospitalLobby-v0`, the experiment `rlnav-edu reproduce s0`
(`rlnav_edu/papers/s0_telepresence.py`).
"""),
code(r"""
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from rlnav_edu.nn import large_margin_loss
from rlnav_edu.papers import s0_telepresence as s0
from rlnav_edu.papers.s0_figures import plot_trips
from rlnav_edu.worlds.hospital import VERIFICATION_STARTS, HospitalLobby
from rlnav_edu.worlds.wrappers import DelayedAction

lobby = HospitalLobby()
obs, info = lobby.reset(seed=0, options={"verification": 0})
print("observation", obs.shape, "= 24 beams, Nav-v0's goal vector (3), the local goal (3)")
print("actions (S0 eq. 8):", [tuple(c) for c in lobby.commands])
print(f"shortest route A -> B for the footprint: {info['shortest_path']:.2f} m (S0's text: 10.5 m)")
"""),
md(r"""
### S0.1 The A* baseline: plan, smooth, pursue

`AStarFollower` plans with `planning.astar` on the grid inflated by the footprint (0.23 m) and a 0.1 m
margin, shortcuts the cell path to line-of-sight segments (`planning.smooth_path`) and follows it by
pure pursuit (curvature $\kappa = 2\sin\alpha / L_d$, Coulter 1992) mapped onto the eight commands.
Below: its four verification trips. A smoothed A* path is close to the shortest path a disk can drive,
so a learner can only be *shorter* than A* by cutting corners closer than A*'s margin.
"""),
code(r"""
def drive_all(env, act, options_list):
    return [s0.drive(env, act, options, seed=k, record=True) for k, options in enumerate(options_list)]


operator = s0.OperatorPolicy(s0.operator_for(lobby))
trips = drive_all(lobby, operator, [{"verification": j} for j in range(len(VERIFICATION_STARTS))])
for j, trip in enumerate(trips):
    print(f"verification trip {j}: {'goal' if trip['success'] else 'failure'}, "
          f"{trip['trip_length_m']:.2f} m in {trip['trip_time_s']:.1f} s "
          f"(shortest {trip['shortest_m']:.2f} m)")
table = pd.DataFrame([{"setting": "astar", "seed": 0, "trip": j, "outcome": "goal", "step": k, "x": x, "y": y}
                      for j, trip in enumerate(trips) for k, (x, y) in enumerate(trip["trajectory"])])
fig, ax = plt.subplots(figsize=(7, 5))
plot_trips(table, lobby.map, lobby.goal_xy, settings=("astar",), ax=ax)
ax.set_title("A* + pure pursuit: the 4 verification trips", fontsize=9);
"""),
md(r"""
### S0.2 Why a delay breaks the Markov property

`DelayedAction(env, k)` applies the command chosen at step $t$ at step $t + k$. What happens next then
depends on the $k$ commands still in flight, which the observation does not show: two histories can end
in the **same observation** with different queues, and then move differently. The state that is Markov
again is the observation *and* the queue (Katsikopoulos & Engelbrecht 2003): `augment=True` appends it.
"""),
code(r"""
a, b = DelayedAction(HospitalLobby(), 4), DelayedAction(HospitalLobby(), 4)
start = {"start": VERIFICATION_STARTS[0]}
obs_a, _ = a.reset(seed=0, options=start)
obs_b, _ = b.reset(seed=0, options=start)
for command in (0, 0, 0, 0):  # a: four "front" commands queued
    obs_a, *_, info_a = a.step(command)
for command in (2, 2, 2, 2):  # b: four "left" commands queued
    obs_b, *_, info_b = b.step(command)
print("same observation now:", np.array_equal(obs_a, obs_b), "| queues:", info_a["pending_actions"],
      info_b["pending_actions"])
for _ in range(4):
    *_, info_a = a.step(0)
    *_, info_b = b.step(0)
print("poses 4 steps later:", info_a["pose"].round(3), info_b["pose"].round(3))
"""),
md(r"""
A controller that ignores the queue steers late. The operator's A* follower, delayed by 4 steps (1 s),
reaches B less often; behind a **Smith predictor** (`control.PredictedPose`: roll the pending commands
through the exact motion model and steer from the pose the robot *will* have) it reaches B again. The
demonstrations every learner starts from are driven this way.
"""),
code(r"""
outcomes = {}
for name in ("plain operator", "with Smith predictor"):
    env = DelayedAction(HospitalLobby(), 4)
    follower = s0.operator_for(env)
    act = s0.OperatorPolicy(follower if name == "plain operator" else s0.demonstrator_for(env))
    trips = [s0.drive(env, act, {"trip": i}, seed=i) for i in range(12)]
    outcomes[name] = (np.mean([t["success"] for t in trips]), np.mean([t["collision"] for t in trips]))
for name, (success, collided) in outcomes.items():
    print(f"{name:>22}: success {success:.2f}, collision {collided:.2f} on 12 held-out trips at a 1 s delay")
"""),
md(r"""
### S0.3 What memory recovers

The history and GRU networks see the last 8 observations, each with the one-hot of the command chosen
before it (`PreviousAction`, as recurrent agents such as R2D2 are fed). With a delay of 4 ≤ 8 the
window therefore *holds* the pending queue: memory can make the problem Markov again. Without the
command the window only shows the motion of commands already applied, which is older than the queue.
"""),
code(r"""
env = s0.make_env("gru-ddqn-delay4")
obs, info = env.reset(seed=0, options={"verification": 1})
for command in (0, 4, 4, 2, 0, 5):
    obs, reward, terminated, truncated, info = env.step(command)
window_commands = obs[-4:, -8:].argmax(axis=1)  # the last 4 observations' "previous command"
print("window", obs.shape, "| its last 4 commands:", tuple(int(c) for c in window_commands),
      "| pending queue:", info["pending_actions"])
"""),
md(r"""
### S0.4 Demonstrations and the large-margin loss

S0 trained "from the teleoperator-based generated data". Here each replay starts with 20 operator
trips kept in a memory of their own, 16 of every 64 samples come from it, and on those samples the
DQfD large-margin loss (Hester et al. 2018) asks the demonstrator's action to win by a margin:
$J_E = \max_a[Q(s,a) + \ell(a_E, a)] - Q(s, a_E)$, $\ell = 0.8$ for $a \ne a_E$. The probes of
`docs/papers.md` (one seed, 30k steps, memoryless DDQN, no delay): with the demonstrations as plain
replay transitions the greedy policy reached B on 0 of 20 held-out trips (it spins: rotate-left /
rotate-right 2-cycles, the action gap of a 5 cm step is below the network's error); with the margin loss,
18 of 20.
"""),
code(r"""
q = np.array([[1.0, 0.2, 1.3, 0.9, 0.0, 0.5, 0.1, 0.0]])  # the network prefers "left" (2)
for expert in (2, 0):
    loss, grad = large_margin_loss(q, np.array([expert]), margin=0.8)
    print(f"demonstrator chose {expert}: J_E = {loss:.2f}, gradient {grad.round(2)[0]}")
"""),
md(r"""
### S0.5 A safeguarded robot: the shield under the policy

In the `shared` mode the learned policy drives while the operator's commands are stale, from
wherever the operator left the robot, and the operator gets it back wherever the policy left it.
`control.SafetyShield` is the robot's own safety layer (shielding, Alshiekh et al. 2018): the policy
ranks the commands, the shield keeps the best-ranked one whose swept footprint (radius + 3 cm, the
command held for 2 steps) touches nothing; turns on the spot are always allowed, since a disk that is
clear now can always turn. Below, a "policy" that always prefers *front* (then the forward arcs),
aimed at an obstacle: alone it crashes; shielded it never touches it, and since this "policy" knows
nothing but *front* it edges up, backs off and tries again until the time runs out. The committed
run scores the shielded `shared` mode beside the same policy unshielded (`shared-unshielded`).
"""),
code(r"""
from rlnav_edu.control import SafetyShield

front_first = np.array([1.0, 0, 0, 0, 0.5, 0.5, 0, 0])   # front, then the forward arcs
shield = SafetyShield(lobby, horizon=2, margin=0.03)
x0, y0 = lobby.map.meta["obstacles"][0]
side = lobby.map.meta["obstacle_size"]
start = (x0 - 1.0, y0 + side / 2, 0.0)                    # 1 m in front of the first obstacle, facing it
for name, act in [("alone", lambda info: int(np.argmax(front_first))),
                  ("shielded", lambda info: shield.choose(front_first, info["pose"]))]:
    _, info = lobby.reset(options={"start": start})
    for _ in range(60):
        _, _, terminated, _, info = lobby.step(act(info))
        if terminated:
            break
    print(f"{name:9s}: {'collision' if info['collision'] else 'no collision'} after {info['steps']} steps, "
          f"{info['path_length']:.2f} m driven")
"""),
md(r"""
### S0.6 The committed run (`docs/papers/s0/`)

`rlnav-edu reproduce s0` trains every learned setting on five paired seeds (keeping each run's best
greedy check), scores it on the 50 held-out trips and on S0's protocol (4 verification starts x 3
trials), and drives the outage block: every held-out trip meets a 15 s outage 8 s after the start.
"""),
code(r"""
try:
    committed = s0.load_committed()
except FileNotFoundError as error:
    committed = None
    print(error)
if committed is not None:
    summary = committed["summary"]
    headline = summary[summary.metric.isin(["success", "collision", "trip_length_m", "trip_time_s"])
                       & ~summary.setting.str.contains("-minus-")]
    print(headline.pivot(index="setting", columns="metric", values="ours").round(3).to_string())
    print()
    print(summary[summary.setting.str.contains("-minus-") & (summary.metric == "success")]
          [["setting", "ours", "ci_low", "ci_high", "n_seeds"]].round(3).to_string(index=False))
"""),
code(r"""
if committed is not None:
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    plot_trips(committed["trajectories"], lobby.map, lobby.goal_xy,
               settings=("astar", "ddqn", "gru-ddqn", "gru-ddqn-delay4"), seed=0, ax=ax)
    ax.set_title("verification trips of each controller (seed 0)", fontsize=9)
"""),
]
nb.cells.extend(cells)
nbformat.write(nb, path)
print("appended", len(cells), "cells; the notebook has", len(nb.cells))
