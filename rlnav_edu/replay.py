r"""Replay memories on preallocated numpy arrays.

* :class:`ReplayBuffer` — a ring of the last ``capacity`` transitions, uniform
  sampling (Mnih et al. 2015), optional n-step returns.
* :class:`CollisionReplay` — seed S1's "collision replay": transitions that ended
  in a collision go to their own ring (half the capacity by default) and every
  minibatch holds a fixed number of them (default 32). (S1 calls it prioritized;
  it is stratified sampling, not TD-error priorities.)
* :class:`PrioritizedReplay` — proportional prioritized replay (Schaul et al.
  2016): :math:`P(i) = p_i^\alpha / \sum_k p_k^\alpha` with :math:`p_i = |\delta_i| + \epsilon`,
  sampled through a sum-tree in :math:`O(\log N)`, and importance-sampling weights
  :math:`w_i = (N P(i))^{-\beta} / \max_j w_j` with :math:`\beta` annealed to 1.
* :class:`FrameStackReplay` — uniform replay of stacked camera frames (seed S3) that stores
  each frame once, not ``2k`` times.

A transition is ``(obs, action, reward, next_obs, terminated)``: ``terminated``
means the episode really ended (no bootstrap). A time-limit truncation is
stored with ``terminated=False``: its target still bootstraps from ``next_obs``.

``sample(batch_size, rng)`` returns a dict of arrays ``obs`` ``(B, *obs_shape)``,
``actions`` (B,) int64, ``rewards`` (B,) float32, ``next_obs``, ``terminated`` (B,) bool,
``indices`` (B,) int64, and, where they apply, ``discount`` (B,) float32 (n-step:
:math:`\gamma^k` for the k rewards summed), ``weights`` (prioritized) and
``collision`` (collision replay). Every random number comes from ``rng``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["CollisionReplay", "FrameStackReplay", "PrioritizedReplay", "ReplayBuffer", "SumTree",
           "n_step_return", "sum_tree_find"]


def n_step_return(rewards, gamma: float) -> float:
    r""":math:`G_{t:t+k} = \sum_{j=0}^{k-1} \gamma^j r_{t+j+1}`.

    Sutton & Barto (2018) eq. 7.1 without its bootstrap term.
    """
    total = 0.0
    for reward in reversed(list(rewards)):
        total = reward + gamma * total
    return total


def _pop_window_head(pending: list, gamma: float) -> tuple:
    r"""Close the oldest step of an open n-step window ``[(obs, action, reward), ...]``.

    Returns ``(obs, action, G, discount)``: its n-step return over the rewards in the
    window (:func:`n_step_return`) and :math:`\gamma^k` for the k rewards; pops it.
    """
    obs, action, _ = pending[0]
    rewards = [r for _, _, r in pending]
    pending.pop(0)
    return obs, action, n_step_return(rewards, gamma), gamma ** len(rewards)


class ReplayBuffer:
    r"""Uniform experience replay on a ring of preallocated arrays.

    Parameters
    ----------
    capacity : int
        Transitions kept; the oldest is overwritten first.
    obs_shape : int or tuple of int
    obs_dtype : numpy dtype, default float32
    n_step : int, default 1
        Store n-step transitions :math:`(s_t, a_t, G_{t:t+n}, s_{t+n})` with discount
        :math:`\gamma^n` (shorter at episode ends). The target becomes
        :math:`G + \gamma^k (1 - \text{terminated}) \max_a Q(s_{t+k}, a)`.
    gamma : float, default 0.99
        Only used to sum n-step returns.
    """

    def __init__(self, capacity, obs_shape, *, obs_dtype=np.float32, n_step=1, gamma=0.99):
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        if n_step < 1:
            raise ValueError(f"n_step must be >= 1, got {n_step}")
        self.capacity = int(capacity)
        self.obs_shape = (int(obs_shape),) if np.isscalar(obs_shape) else tuple(int(s) for s in obs_shape)
        self.n_step, self.gamma = int(n_step), float(gamma)
        self.obs = np.zeros((self.capacity, *self.obs_shape), dtype=obs_dtype)
        self.next_obs = np.zeros((self.capacity, *self.obs_shape), dtype=obs_dtype)
        self.actions = np.zeros(self.capacity, dtype=np.int64)
        self.rewards = np.zeros(self.capacity, dtype=np.float32)
        self.terminated = np.zeros(self.capacity, dtype=bool)
        self.discount = np.zeros(self.capacity, dtype=np.float32)
        self.pos = 0  # next slot to write
        self.size = 0
        self.n_added = 0  # transitions stored over the buffer's life
        self._pending: list[tuple] = []  # the open n-step window: (obs, action, reward)

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action, reward, next_obs, terminated, truncated=False) -> None:
        """Store one environment step. ``truncated`` (a time limit) only matters for n-step windows."""
        self._window(obs, action, reward, next_obs, terminated, truncated)

    def _window(self, obs, action, reward, next_obs, terminated, truncated) -> None:
        """Pass one step through the open n-step window to :meth:`_store` (FrameStackReplay reuses it
        with frame serials in place of the observations)."""
        if self.n_step == 1:
            self._store(obs, action, reward, next_obs, terminated, self.gamma)
            return
        self._pending.append((obs, action, reward))
        if terminated or truncated:
            while self._pending:  # flush the window with shorter horizons
                self._emit(next_obs, bool(terminated))
        elif len(self._pending) == self.n_step:
            self._emit(next_obs, False)

    def _emit(self, next_obs, terminated):
        obs, action, ret, discount = _pop_window_head(self._pending, self.gamma)
        self._store(obs, action, ret, next_obs, terminated, discount)

    def _store(self, obs, action, reward, next_obs, terminated, discount) -> int:
        i = self.pos
        self.obs[i] = obs
        self.next_obs[i] = next_obs
        self.actions[i] = action
        self.rewards[i] = reward
        self.terminated[i] = terminated
        self.discount[i] = discount
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        self.n_added += 1
        return i

    def _gather(self, indices) -> dict[str, np.ndarray]:
        batch = {
            "obs": self.obs[indices],
            "actions": self.actions[indices],
            "rewards": self.rewards[indices],
            "next_obs": self.next_obs[indices],
            "terminated": self.terminated[indices],
            "indices": indices,
        }
        if self.n_step > 1:
            batch["discount"] = self.discount[indices]
        return batch

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """``batch_size`` transitions drawn uniformly with replacement."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        return self._gather(rng.integers(0, self.size, size=batch_size))


class CollisionReplay:
    """Seed S1's collision-stratified replay: two rings, a fixed collision quota per minibatch.

    Parameters
    ----------
    capacity : int
        Capacity of the regular ring.
    obs_shape : int or tuple of int
    collision_capacity : int, optional
        Capacity of the collision ring (default ``capacity // 2``, as in S1).
    collision_batch : int, default 32
        Collision transitions in every minibatch (all of them drawn from the
        regular ring while no collision has been seen yet).
    collision_reward : float, optional
        A transition whose reward equals this is a collision (S1's rule), unless
        :meth:`add` is told explicitly with ``collision=``.
    obs_dtype : numpy dtype
    n_step : int, default 1
        n-step transitions as :class:`ReplayBuffer`'s, from one window over both rings: a
        transition goes to the collision ring when its window reaches a collision (so the
        last ``min(n, episode length)`` transitions of an episode that ends in one), to the
        regular ring otherwise (a collision that does not end the episode closes the open
        windows at its step). ``n_step=1`` is S1's replay: the collision itself.
    gamma : float, default 0.99
        Only used to sum n-step returns.
    """

    def __init__(
        self,
        capacity,
        obs_shape,
        *,
        collision_capacity=None,
        collision_batch=32,
        collision_reward=None,
        obs_dtype=np.float32,
        gamma=0.99,
        n_step=1,
    ):
        collision_capacity = max(int(capacity) // 2, 1) if collision_capacity is None else collision_capacity
        self.regular = ReplayBuffer(capacity, obs_shape, obs_dtype=obs_dtype, gamma=gamma, n_step=n_step)
        self.collisions = ReplayBuffer(collision_capacity, obs_shape, obs_dtype=obs_dtype, gamma=gamma,
                                       n_step=n_step)
        self.collision_batch = int(collision_batch)
        self.collision_reward = None if collision_reward is None else float(collision_reward)
        self.n_step, self.gamma = self.regular.n_step, self.regular.gamma
        self._pending: list[tuple] = []  # the open n-step window: (obs, action, reward)

    def __len__(self) -> int:
        return len(self.regular) + len(self.collisions)

    @property
    def n_added(self) -> int:
        return self.regular.n_added + self.collisions.n_added

    def add(self, obs, action, reward, next_obs, terminated, truncated=False, collision=None) -> None:
        if collision is None:
            collision = self.collision_reward is not None and reward == self.collision_reward
        if self.n_step == 1:
            ring = self.collisions if collision else self.regular
            ring.add(obs, action, reward, next_obs, terminated, truncated)
            return
        self._pending.append((obs, action, reward))
        if terminated or truncated:  # flush: every open window ends at this step
            ring = self.collisions if collision else self.regular
            while self._pending:
                self._emit(ring, next_obs, bool(terminated))
        elif collision:  # a collision that does not end the episode: only its own window knows
            ring = self.collisions
            while self._pending:
                self._emit(ring, next_obs, False)
        elif len(self._pending) == self.n_step:
            self._emit(self.regular, next_obs, False)

    def _emit(self, ring: ReplayBuffer, next_obs, terminated: bool) -> None:
        obs, action, ret, discount = _pop_window_head(self._pending, self.gamma)
        ring._store(obs, action, ret, next_obs, terminated, discount)

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """``collision_batch`` collisions (if any are stored) and the rest from the regular ring."""
        if len(self) == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        if len(self.regular) == 0:
            n_collisions = batch_size
        elif len(self.collisions) == 0:
            n_collisions = 0
        else:
            n_collisions = min(self.collision_batch, batch_size)
        parts = []
        if n_collisions:
            parts.append(self.collisions.sample(n_collisions, rng))
        if batch_size - n_collisions:
            parts.append(self.regular.sample(batch_size - n_collisions, rng))
        batch = {key: np.concatenate([part[key] for part in parts]) for key in parts[0]}
        batch["collision"] = np.arange(batch_size) < n_collisions
        return batch


def sum_tree_find(tree, values) -> np.ndarray:
    r"""Leaf indices whose cumulative priority range holds each value: the sum tree's sampling walk.

    ``tree`` is a sum tree in heap layout (:class:`SumTree`'s ``tree``): node 1 is the
    root, node ``k`` has children ``2k`` and ``2k + 1``, the ``L`` leaves (``L`` a power of
    two) are nodes ``L .. 2L - 1`` and every inner node holds the sum of its children.
    Leaf ``i`` owns the half-open range :math:`[\sum_{j<i} p_j, \sum_{j\le i} p_j)`. Each
    value walks down from the root: left if it is below the left child's sum, else
    right, minus that sum (Schaul et al. 2016, Appendix B.2.1). A value in
    ``[0, total)`` therefore reaches leaf ``i`` with probability :math:`p_i / \text{total}`
    when drawn uniformly, in :math:`O(\log L)` steps.

    Parameters
    ----------
    tree : ndarray, shape (2L,)
        Node sums; ``tree[0]`` is unused.
    values : array_like, shape (B,)
        Values in ``[0, tree[1])``.

    Returns
    -------
    ndarray of int64, shape (B,)
        Leaf indices in ``0 .. L - 1`` (never a leaf of priority 0).
    """
    tree = np.asarray(tree, dtype=np.float64)
    n_leaves = tree.shape[0] // 2
    if tree.ndim != 1 or n_leaves < 1 or n_leaves & (n_leaves - 1) or tree.shape[0] != 2 * n_leaves:
        raise ValueError(f"sum_tree_find: tree must have shape (2L,) with L a power of two, got {tree.shape}")
    values = np.array(values, dtype=np.float64)
    nodes = np.ones(values.shape, dtype=np.int64)
    for _ in range(n_leaves.bit_length() - 1):
        left = 2 * nodes
        left_sum = tree[left]
        # Half-open ranges [cumsum_i, cumsum_(i+1)); never step into an empty subtree
        # (a rounding error could otherwise reach a leaf of priority 0).
        go_right = (values >= left_sum) & (tree[left + 1] > 0)
        values -= np.where(go_right, left_sum, 0.0)
        nodes = left + go_right
    return nodes - n_leaves


class SumTree:
    """A binary tree whose every node holds the sum of its children (leaves: priorities).

    ``total`` is the root; :meth:`find` maps values ``u`` in ``[0, total)`` to the leaf
    whose cumulative range holds ``u``, for a whole batch at once, in ``O(log N)``.
    """

    def __init__(self, capacity: int):
        self.capacity = int(capacity)
        self.n_leaves = 1 << max(self.capacity - 1, 1).bit_length()
        self.depth = self.n_leaves.bit_length() - 1
        self.tree = np.zeros(2 * self.n_leaves, dtype=np.float64)

    @property
    def total(self) -> float:
        return float(self.tree[1])

    def __getitem__(self, indices):
        return self.tree[self.n_leaves + np.asarray(indices)]

    def set_one(self, index: int, priority: float) -> None:
        node = self.n_leaves + int(index)
        tree = self.tree
        tree[node] = priority
        node >>= 1
        while node:
            tree[node] = tree[2 * node] + tree[2 * node + 1]
            node >>= 1

    def set(self, indices, priorities) -> None:
        """Set several leaves (repeated indices: the last value wins) and refresh their ancestors."""
        nodes = self.n_leaves + np.asarray(indices, dtype=np.int64)
        self.tree[nodes] = priorities
        for _ in range(self.depth):
            nodes = np.unique(nodes >> 1)
            self.tree[nodes] = self.tree[2 * nodes] + self.tree[2 * nodes + 1]

    def find(self, values) -> np.ndarray:
        """Leaf indices for values in ``[0, total)``: the vectorised walk of :func:`sum_tree_find`."""
        return sum_tree_find(self.tree, values)


class PrioritizedReplay(ReplayBuffer):
    r"""Proportional prioritized replay (Schaul et al. 2016, Algorithm 1).

    New transitions get the largest priority seen so far, so each is replayed
    at least once soon. After a learning step, call :meth:`update_priorities`
    with the batch's ``indices`` and TD errors.

    .. math::
        P(i) = \frac{p_i^\alpha}{\sum_k p_k^\alpha}, \qquad p_i = |\delta_i| + \epsilon, \qquad
        w_i = \frac{(N\,P(i))^{-\beta}}{\max_j w_j}

    Sampling is stratified: the range ``[0, total)`` is cut into ``batch_size``
    equal segments and one value drawn uniformly in each. :math:`\beta` rises
    linearly from ``beta`` to 1 over ``beta_steps`` stored transitions (environment steps).

    Parameters
    ----------
    capacity, obs_shape, obs_dtype, n_step, gamma
        As for :class:`ReplayBuffer`.
    alpha : float, default 0.6
    beta : float, default 0.4
    beta_steps : int, default 100_000
    eps : float, default 1e-6
    """

    def __init__(
        self,
        capacity,
        obs_shape,
        *,
        alpha=0.6,
        beta=0.4,
        beta_steps=100_000,
        eps=1e-6,
        obs_dtype=np.float32,
        n_step=1,
        gamma=0.99,
    ):
        super().__init__(capacity, obs_shape, obs_dtype=obs_dtype, n_step=n_step, gamma=gamma)
        if alpha < 0 or not 0 <= beta <= 1:
            raise ValueError(f"need alpha >= 0 and 0 <= beta <= 1, got alpha={alpha}, beta={beta}")
        self.alpha, self.beta_start, self.eps = float(alpha), float(beta), float(eps)
        self.beta_steps = int(beta_steps)
        self.tree = SumTree(self.capacity)
        self.max_priority = 1.0

    @property
    def beta(self) -> float:
        r"""Current :math:`\beta`: linear from ``beta`` to 1 over ``beta_steps`` stored transitions."""
        fraction = min(1.0, self.n_added / max(self.beta_steps, 1))
        return self.beta_start + fraction * (1.0 - self.beta_start)

    def _store(self, obs, action, reward, next_obs, terminated, discount) -> int:
        i = super()._store(obs, action, reward, next_obs, terminated, discount)
        self.tree.set_one(i, self.max_priority**self.alpha)
        return i

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        total = self.tree.total
        values = (np.arange(batch_size) + rng.random(batch_size)) * (total / batch_size)
        indices = self.tree.find(values)
        probabilities = self.tree[indices] / total
        weights = (self.size * probabilities) ** (-self.beta)
        batch = self._gather(indices)
        batch["weights"] = (weights / weights.max()).astype(np.float32)
        return batch

    def update_priorities(self, indices, td_errors) -> None:
        r""":math:`p_i \leftarrow |\delta_i| + \epsilon` for the sampled ``indices``."""
        priorities = np.abs(np.asarray(td_errors, dtype=np.float64)) + self.eps
        self.max_priority = max(self.max_priority, float(priorities.max()))
        self.tree.set(indices, priorities**self.alpha)


class FrameStackReplay:
    r"""Uniform replay of stacked-frame observations that stores every frame once (seed S3).

    An observation of shape ``(k, *frame_shape)`` is the last ``k`` frames
    (``gymnasium.wrappers.FrameStackObservation``), so consecutive observations share
    ``k - 1`` frames and a plain buffer would hold each frame ``2k`` times (in ``obs`` and
    ``next_obs`` of ``k`` transitions). Here frames live once in a ring of ``frame_capacity``
    slots and a transition keeps the serial numbers of its ``2k`` frames:

    * when ``obs`` equals the previous transition's ``next_obs`` (the episode goes on), its
      frames are already stored and their serials are reused;
    * when ``next_obs[:-1]`` equals ``obs[1:]`` (a frame stack moved on by one frame), only
      ``next_obs[-1]`` is stored;
    * otherwise (an episode's first observation, or observations that are not a frame stack)
      each frame is stored, consecutive equal frames once (a stack padded at reset repeats its
      first frame).

    Every reuse is checked by equality, so a sample always returns exactly the arrays that
    were added. A transition whose oldest frame has been overwritten is dropped from the tail,
    so with many very short episodes fewer than ``capacity`` transitions may be held.

    Memory: ``frame_capacity`` frames plus 2k int64 serials and 22 bytes of action, reward, discount,
    flags per transition; with the default ``frame_capacity = 1.1 capacity + 2k`` and
    ``4 x 48 x 64`` uint8 frames, 100,000 transitions take about 346 MB (a plain buffer:
    2.46 GB). :attr:`nbytes` reports it.

    Parameters
    ----------
    capacity : int
        Transitions kept.
    obs_shape : tuple of int
        ``(k, *frame_shape)``.
    obs_dtype : numpy dtype, default uint8
    frame_capacity : int, optional
        Frame slots (default ``capacity + capacity // 10 + 2k + n_step - 1``).
    n_step : int, default 1
        n-step transitions :math:`(s_t, a_t, G_{t:t+n}, s_{t+n})` with discount :math:`\gamma^n`
        (shorter at episode ends), exactly as :class:`ReplayBuffer` stores them.
    gamma : float, default 0.99
        Only used to sum n-step returns.
    """

    def __init__(self, capacity, obs_shape, *, obs_dtype=np.uint8, frame_capacity=None, n_step=1, gamma=0.99):
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        if isinstance(n_step, bool) or int(n_step) != n_step or n_step < 1:
            raise ValueError(f"FrameStackReplay: n_step must be an integer >= 1, got {n_step}")
        obs_shape = (int(obs_shape),) if np.isscalar(obs_shape) else tuple(int(s) for s in obs_shape)
        if len(obs_shape) < 2:
            raise ValueError(f"FrameStackReplay needs observations (k, *frame_shape), got shape {obs_shape}")
        self.capacity, self.obs_shape = int(capacity), obs_shape
        self.k, self.frame_shape = obs_shape[0], obs_shape[1:]
        self.n_step, self.gamma = int(n_step), float(gamma)
        least = 2 * self.k + self.n_step - 1  # the frames of one open n-step window
        self.frame_capacity = (self.capacity + self.capacity // 10 + least if frame_capacity is None
                               else int(frame_capacity))
        if self.frame_capacity < least:
            raise ValueError(f"frame_capacity must be >= 2k + n_step - 1 = {least}, got {frame_capacity}")
        self.frames = np.zeros((self.frame_capacity, *self.frame_shape), dtype=obs_dtype)
        self.frame_ids = np.zeros((self.capacity, 2 * self.k), dtype=np.int64)  # obs, then next_obs
        self.actions = np.zeros(self.capacity, dtype=np.int64)
        self.rewards = np.zeros(self.capacity, dtype=np.float32)
        self.terminated = np.zeros(self.capacity, dtype=bool)
        self.discount = np.zeros(self.capacity, dtype=np.float32)
        self.pos = 0
        self.size = 0
        self.n_added = 0
        self.n_frames = 0  # frames written over the buffer's life (the next serial)
        self._last_next = None  # (array, serials) of the last next_obs
        self._pending: list[tuple] = []  # the open n-step window: (obs serials, action, reward)

    def __len__(self) -> int:
        return self.size

    @property
    def nbytes(self) -> int:
        """Bytes held by the buffer's arrays."""
        arrays = (self.frames, self.frame_ids, self.actions, self.rewards, self.terminated, self.discount)
        return sum(a.nbytes for a in arrays)

    def _store_frame(self, frame) -> int:
        serial = self.n_frames
        self.frames[serial % self.frame_capacity] = frame
        self.n_frames += 1
        return serial

    def _store_stack(self, stack) -> list[int]:
        serials = [self._store_frame(stack[0])]
        for j in range(1, self.k):
            same = np.array_equal(stack[j], stack[j - 1])
            serials.append(serials[-1] if same else self._store_frame(stack[j]))
        return serials

    def add(self, obs, action, reward, next_obs, terminated, truncated=False) -> None:
        """Store one environment step (``truncated`` is accepted for the common signature)."""
        obs, next_obs = np.asarray(obs), np.asarray(next_obs)
        if obs.shape != self.obs_shape or next_obs.shape != self.obs_shape:
            raise ValueError(f"FrameStackReplay: observations must have shape {self.obs_shape}, "
                             f"got {obs.shape} and {next_obs.shape}")
        last = self._last_next
        if last is not None and np.array_equal(obs, last[0]):
            obs_ids = last[1]
        else:
            obs_ids = self._store_stack(obs)
        if np.array_equal(next_obs[:-1], obs[1:]):
            next_ids = [*obs_ids[1:], self._store_frame(next_obs[-1])]
        else:
            next_ids = self._store_stack(next_obs)
        self._last_next = (next_obs.copy(), next_ids)
        self._window(obs_ids, action, reward, next_ids, terminated, truncated)

    # n-step windows exactly as ReplayBuffer's, on frame serials instead of observations
    _window = ReplayBuffer._window
    _emit = ReplayBuffer._emit

    def _store(self, obs_ids, action, reward, next_ids, terminated, discount) -> None:
        # drop the oldest transitions whose frames have just been overwritten
        oldest_kept = self.n_frames - self.frame_capacity
        while self.size and self.frame_ids[(self.pos - self.size) % self.capacity].min() < oldest_kept:
            self.size -= 1
        i = self.pos
        self.frame_ids[i, : self.k] = obs_ids
        self.frame_ids[i, self.k :] = next_ids
        self.actions[i] = action
        self.rewards[i] = reward
        self.terminated[i] = terminated
        self.discount[i] = discount
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)
        self.n_added += 1

    def sample(self, batch_size: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """``batch_size`` transitions drawn uniformly with replacement (stacks rebuilt from the frames)."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        offsets = rng.integers(0, self.size, size=batch_size)
        # the live transitions are the ring slots pos - size .. pos - 1; when full, slot j is draw j,
        # as in ReplayBuffer (so equal generators draw the same transitions from both)
        tail = 0 if self.size == self.capacity else self.pos - self.size
        indices = (tail + offsets) % self.capacity
        slots = self.frame_ids[indices] % self.frame_capacity
        stacks = self.frames[slots]  # (B, 2k, *frame_shape)
        batch = {"obs": stacks[:, : self.k], "actions": self.actions[indices],
                 "rewards": self.rewards[indices],
                 "next_obs": stacks[:, self.k :], "terminated": self.terminated[indices], "indices": indices}
        if self.n_step > 1:
            batch["discount"] = self.discount[indices]
        return batch
