"""Feature maps φ(s) for linear function approximation: tile coding, one-hot, RBF, Fourier.

A linear agent represents action values as a dot product of weights and features,

.. math::  \\hat q(s, a, \\mathbf w) = \\mathbf w_a^\\top \\boldsymbol\\phi(s)
           = \\sum_i w_{a,i}\\, \\phi_i(s)

(Sutton & Barto 2018, eq. 9.8 and §10.1; seed S4 eq. 8). Every feature map here is a
callable ``phi(obs)`` with an attribute :attr:`n_features` and a flag :attr:`sparse`:

* **sparse** maps (:class:`TileCoder`, :class:`OneHot`) return the *active indices*,
  an integer array: the features are binary and φ(s) is 1 exactly at those indices,
  so :math:`\\hat q(s, a) = \\sum_{i \\in \\text{active}} w_{a,i}`;
* **dense** maps (:class:`RBF`, :class:`Fourier`) return a float vector of length
  :attr:`n_features`.

Continuous maps normalise each observation dimension from bounds ``[low, high]``;
:func:`box_bounds` takes them from a ``gymnasium.spaces.Box`` and refuses unbounded
dimensions unless the caller gives bounds. Every map can describe itself as JSON
(:meth:`get_config`) and be rebuilt from it (:func:`feature_map_from_config`), which is
how saved linear agents carry their features.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

__all__ = [
    "RBF",
    "FeatureMap",
    "Fourier",
    "HashReport",
    "OneHot",
    "TileCoder",
    "box_bounds",
    "feature_map_from_config",
]

#: Largest unhashed tile coder (number of weights per action) built without ``size=``.
MAX_UNHASHED_FEATURES = 2**27
#: Largest lookup table (rows x tilings) of one dimension group in the fast path.
_MAX_TABLE_ENTRIES = 2**18
_HASH_MULTIPLIER = np.uint64(0x9E3779B97F4A7C15)
_HASH_SHIFT = np.uint64(29)


def box_bounds(space, low=None, high=None) -> tuple[np.ndarray, np.ndarray]:
    """Bounds ``(low, high)`` of a 1-D ``gymnasium.spaces.Box`` for normalising features.

    Parameters
    ----------
    space : gymnasium.spaces.Box
        A box of shape ``(d,)``.
    low, high : array_like of shape (d,), optional
        Bounds to use instead of the space's own (needed where the space is
        unbounded, e.g. CartPole's velocities). Either may be given alone.

    Returns
    -------
    low, high : ndarray of float64, shape (d,)

    Raises
    ------
    TypeError
        ``space`` is not a Box.
    ValueError
        The box is not 1-D, a bound is infinite and no replacement was given, or
        ``high <= low`` somewhere.
    """
    from gymnasium import spaces

    if not isinstance(space, spaces.Box):
        raise TypeError(f"feature bounds come from a gymnasium Box space, got {type(space).__name__} "
                        f"({space})")
    if len(space.shape) != 1:
        raise ValueError(f"feature maps take flat observations; the Box has shape {space.shape}, "
                         "expected (d,) (flatten it with gymnasium.wrappers.FlattenObservation)")
    space_low = np.asarray(space.low, dtype=np.float64)
    space_high = np.asarray(space.high, dtype=np.float64)
    low = space_low if low is None else np.asarray(low, dtype=np.float64)
    high = space_high if high is None else np.asarray(high, dtype=np.float64)
    for name, value in (("low", low), ("high", high)):
        if value.shape != space.shape:
            raise ValueError(f"{name} bounds have shape {value.shape}, expected {space.shape} "
                             "(one bound per observation dimension)")
    unbounded = np.flatnonzero(~(np.isfinite(low) & np.isfinite(high)))
    if unbounded.size:
        raise ValueError(f"observation dimension(s) {unbounded.tolist()} of {space} are unbounded; "
                         "features need finite bounds: pass low=/high= (e.g. "
                         "TileCoder.from_space(space, low=..., high=...))")
    return _check_bounds(low, high)


def _check_bounds(low, high) -> tuple[np.ndarray, np.ndarray]:
    low = np.atleast_1d(np.asarray(low, dtype=np.float64))
    high = np.atleast_1d(np.asarray(high, dtype=np.float64))
    if low.ndim != 1 or low.shape != high.shape or low.size == 0:
        raise ValueError(f"low and high must be 1-D, non-empty and of equal length, got shapes {low.shape} "
                         f"and {high.shape}")
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        raise ValueError(f"bounds must be finite, got low={low.tolist()}, high={high.tolist()}")
    bad = np.flatnonzero(~(high > low))
    if bad.size:
        raise ValueError(f"need high > low in every dimension; dimension(s) {bad.tolist()} have "
                         f"low={low[bad].tolist()}, high={high[bad].tolist()}")
    return low, high


def _wrong_shape(kind: str, expected: int, obs) -> ValueError:
    shape = np.shape(obs)
    return ValueError(f"{kind} expected an observation of shape ({expected},), got shape {shape}")


class FeatureMap:
    """Base class: ``phi(obs)`` with :attr:`n_features` and :attr:`sparse`."""

    kind: ClassVar[str]
    #: True: ``phi(obs)`` returns active indices (int array); False: a dense float vector.
    sparse: ClassVar[bool]
    n_features: int

    def __call__(self, obs) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def get_config(self) -> dict[str, Any]:
        """JSON-serialisable description; :func:`feature_map_from_config` rebuilds the map."""
        raise NotImplementedError  # pragma: no cover - interface

    def __repr__(self) -> str:
        config = self.get_config()
        config.pop("kind")
        items = ", ".join(f"{k}={v!r}" for k, v in config.items())
        return f"{type(self).__name__}({items})"


@dataclass(frozen=True)
class HashReport:
    """How well a hashed tile coder's table holds its tiles (see :meth:`TileCoder.collisions`).

    Attributes
    ----------
    n_tiles : int
        Distinct tiles counted (all tiles, or those the given points activate).
    n_slots : int
        Table entries available (``size``).
    n_used : int
        Table entries those tiles land in.
    n_collisions : int
        Tiles that share their entry with another counted tile, ``n_tiles - n_used``.
    """

    n_tiles: int
    n_slots: int
    n_used: int
    n_collisions: int

    @property
    def collision_rate(self) -> float:
        """Fraction of counted tiles that landed on an already-used entry."""
        return self.n_collisions / self.n_tiles if self.n_tiles else 0.0


class TileCoder(FeatureMap):
    """Tile coding: ``n_tilings`` offset grids over a box; one active tile per tiling.

    Each dimension of ``[low, high]`` is cut into ``tiles_per_dim`` tiles of width
    :math:`w_i = (\\text{high}_i - \\text{low}_i) / \\text{tiles\\_per\\_dim}`. Tiling
    :math:`t` is the same grid displaced by :math:`b_{t,i}\\, w_i / n` where
    :math:`n` = ``n_tilings``; one extra tile per dimension keeps the displaced grids
    covering the box, so without hashing

    .. math::  n_\\text{features} = n \\,(\\text{tiles\\_per\\_dim} + 1)^d .

    Tile coordinate in tiling :math:`t`, with :math:`u_i = (x_i - \\text{low}_i)/w_i`
    clipped to :math:`[0, \\text{tiles\\_per\\_dim}]`:

    .. math::  c_{t,i} = \\left\\lfloor u_i + b_{t,i}/n \\right\\rfloor
               = \\left\\lfloor \\frac{\\lfloor n u_i \\rfloor + b_{t,i}}{n} \\right\\rfloor

    (the integer form is Sutton's ``tiles3``). The active feature of tiling
    :math:`t` is :math:`t\\,(T+1)^d + \\sum_i c_{t,i} (T+1)^i` with
    :math:`T` = ``tiles_per_dim``.

    Offsets (Sutton & Barto 2018, §9.5.4): ``"asymmetric"`` (default) displaces
    tiling :math:`t` by :math:`b_{t,i} = t\\,(2i+1) \\bmod n`, i.e. by the vector
    (1, 3, 5, …) in units of :math:`w/n` — uniform offsets (all dimensions displaced
    alike) would stack the tilings along the diagonal. Choose ``n_tilings`` a power
    of two ≥ 4d so every odd displacement is coprime with it. ``"random"`` gives each
    dimension an independent random permutation of :math:`\\{0, \\dots, n-1\\}` drawn
    from ``seed``: the same :math:`w/n` resolution, random pairing across dimensions.
    An explicit integer array of shape ``(n_tilings, d)`` with entries in
    ``[0, n_tilings)`` is accepted too.

    Periodic dimensions (angles) listed in ``wrap`` have ``tiles_per_dim`` tiles
    around the circle and coordinates taken modulo ``tiles_per_dim``, so
    ``low`` and ``high`` (e.g. −π and π) fall in the same tiles.

    Hashing: with ``size`` given, tiling :math:`t` owns the slots
    ``[t*m, (t+1)*m)`` with ``m = size // n_tilings`` and its tiles are hashed into
    them by a fixed 64-bit mixing function. Active indices therefore stay distinct
    (exactly ``n_tilings`` of them), collisions happen only between tiles of one
    tiling, and :meth:`collisions` counts them. ``n_features`` is then ``size``.

    Parameters
    ----------
    low, high : array_like, shape (d,)
        Bounds of the box (observation units). Values outside are clipped to the
        edge tiles (wrapped for ``wrap`` dimensions).
    n_tilings : int
        Number of tilings :math:`n` (the number of active features).
    tiles_per_dim : int
        Tiles across ``[low, high]`` in each dimension.
    size : int, optional
        Hash the tiles into this many weights (``size >= n_tilings``).
    seed : int or numpy.random.Generator, optional
        Source of random offsets. Giving a seed selects ``offsets="random"``
        unless ``offsets`` says otherwise.
    wrap : sequence of int or bool mask, optional
        Periodic dimensions.
    offsets : {"asymmetric", "random"} or array_like of int, optional

    Examples
    --------
    >>> coder = TileCoder([-1.2, -0.07], [0.6, 0.07], n_tilings=8, tiles_per_dim=8)
    >>> coder.n_features, coder([-0.5, 0.0]).shape
    (648, (8,))
    """

    kind = "TileCoder"
    sparse = True

    def __init__(self, low, high, n_tilings: int = 8, tiles_per_dim: int = 8, size: int | None = None,
                 seed=None, wrap=None, offsets=None):
        self.low, self.high = _check_bounds(low, high)
        d = self.low.size
        self.n_dims = d
        self.n_tilings = _positive_int("n_tilings", n_tilings)
        self.tiles_per_dim = _positive_int("tiles_per_dim", tiles_per_dim)
        self.wrap = self._wrap_mask(wrap, d)
        self.offsets = self._make_offsets(offsets, seed, d)
        n, T = self.n_tilings, self.tiles_per_dim
        self.n_tiles_per_tiling = (T + 1) ** d
        self.n_unhashed = n * self.n_tiles_per_tiling
        if size is None:
            if self.n_unhashed > MAX_UNHASHED_FEATURES:
                raise ValueError(f"an unhashed TileCoder with {n} tilings of {T + 1}^{d} tiles needs "
                                 f"{self.n_unhashed:,} weights per action; pass size= to hash them into "
                                 "a smaller table")
            self.size = None
            self.n_features = self.n_unhashed
        else:
            self.size = _positive_int("size", size)
            if self.size < n:
                raise ValueError(f"size={size} is smaller than n_tilings={n}; each tiling needs at "
                                 "least one slot")
            if self.n_unhashed >= 2**62:
                raise ValueError(f"{n} tilings of {T + 1}^{d} tiles cannot be indexed in 64 bits; "
                                 "use fewer dimensions or tiles")
            self.n_features = self.size
            self._block = self.size // n
            self._slot_base = np.arange(n, dtype=np.int64) * self._block
        # Scale to units of 1/n tile: q = floor((x - low) * n T / (high - low)).
        self._scale = n * T / (self.high - self.low)
        self._cap = float(n * T)
        self._strides = (T + 1) ** np.arange(d, dtype=np.int64)
        self._tiling_base = np.arange(n, dtype=np.int64) * self.n_tiles_per_tiling
        self._build_fast_path()

    # -- construction helpers -------------------------------------------------------------
    @classmethod
    def from_space(cls, space, *, low=None, high=None, **kwargs) -> TileCoder:
        """A tile coder over a Box space's bounds (see :func:`box_bounds`)."""
        low, high = box_bounds(space, low, high)
        return cls(low, high, **kwargs)

    @staticmethod
    def _wrap_mask(wrap, d: int) -> np.ndarray:
        mask = np.zeros(d, dtype=bool)
        if wrap is None:
            return mask
        wrap = np.asarray(wrap)
        if wrap.dtype == bool:
            if wrap.shape != (d,):
                raise ValueError(f"a boolean wrap mask needs shape ({d},), got {wrap.shape}")
            return wrap.copy()
        for index in wrap.ravel().tolist():
            if not isinstance(index, int) or not -d <= index < d:
                raise ValueError(f"wrap lists dimension indices in [0, {d}), got {index!r}")
            mask[index] = True
        return mask

    def _make_offsets(self, offsets, seed, d: int) -> np.ndarray:
        n = self.n_tilings
        if offsets is None:
            offsets = "asymmetric" if seed is None else "random"
        if isinstance(offsets, str):
            if offsets == "asymmetric":
                self.offset_kind = "asymmetric"
                t = np.arange(n)[:, None]
                return (t * (2 * np.arange(d)[None, :] + 1)) % n
            if offsets == "random":
                if seed is None:
                    raise ValueError("offsets='random' needs a seed (an int or a numpy Generator)")
                rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
                self.offset_kind = "random"
                return np.stack([rng.permutation(n) for _ in range(d)], axis=1).astype(np.int64)
            raise ValueError(f"offsets must be 'asymmetric', 'random' or an integer array, got {offsets!r}")
        array = np.asarray(offsets)
        if array.shape != (n, d) or not np.issubdtype(array.dtype, np.integer):
            raise ValueError(f"explicit offsets must be an integer array of shape ({n}, {d}), got "
                             f"{array.dtype} array of shape {array.shape}")
        if array.min() < 0 or array.max() >= n:
            raise ValueError(f"explicit offsets are in units of 1/n_tilings tile and must lie in [0, {n})")
        self.offset_kind = "explicit"
        return array.astype(np.int64)

    def _build_fast_path(self) -> None:
        """Precompute lookup tables for the single-observation path.

        With :math:`q_i = \\lfloor n u_i \\rfloor = n h_i + r_i`, the coordinate is
        :math:`c_{t,i} = h_i + [r_i + b_{t,i} \\ge n]` (minus :math:`T` when a wrapped
        coordinate passes the last tile). The bracket depends only on the digit
        :math:`r_i` (and, for a wrapped dimension, on whether :math:`h_i = T-1`), so a
        table indexed by the digits of a group of dimensions holds that group's part
        of every tiling's index. Dimensions are grouped so each table stays small
        (one group, hence one lookup, for low-dimensional boxes).
        """
        n, T, d = self.n_tilings, self.tiles_per_dim, self.n_dims
        digits, contributions = [], []
        for i in range(d):
            rows = []
            for last in ((0, 1) if self.wrap[i] else (0,)):
                for r in range(n):
                    carry = ((r + self.offsets[:, i]) >= n).astype(np.int64)
                    rows.append((carry - T * carry * last) * self._strides[i])
            digits.append(len(rows))
            contributions.append(np.array(rows, dtype=np.int64))
        groups: list[list[int]] = [[]]
        n_rows = 1
        for i in range(d):
            if groups[-1] and n_rows * digits[i] * n > _MAX_TABLE_ENTRIES:
                groups.append([])
                n_rows = 1
            groups[-1].append(i)
            n_rows *= digits[i]
        # One mixed-radix key over all digits; group g's row is (key // group_radix) % rows.
        self._tables, self._groups = [], []
        dims = [None] * d
        key_radix = 1
        for g, members in enumerate(groups):
            group_radix, table_rows = key_radix, 1
            for i in members:
                dims[i] = (float(self.low[i]), float(self._scale[i]), bool(self.wrap[i]),
                           int(self._strides[i]), key_radix)
                table_rows *= digits[i]
                key_radix *= digits[i]
            rows = np.arange(table_rows)
            table = np.zeros((table_rows, n), dtype=np.int64) + (self._tiling_base if g == 0 else 0)
            for i in members:
                within = dims[i][4] // group_radix
                table += contributions[i][(rows // within) % digits[i]]
            self._tables.append(table)
            self._groups.append((group_radix, table_rows))
        self._dims = dims

    # -- the map ----------------------------------------------------------------------------
    def __call__(self, obs) -> np.ndarray:
        """Active feature indices of one observation, int64 array of shape (n_tilings,).

        One pass over the d dimensions in Python computes the digits of
        :math:`\\lfloor n u_i \\rfloor`; one table row per dimension group then holds
        every tiling's index.
        """
        if isinstance(obs, np.ndarray):
            if obs.ndim != 1:
                raise _wrong_shape("TileCoder", self.n_dims, obs)
            values = obs.tolist()
        else:
            values = obs
        if not isinstance(values, (list, tuple)) or len(values) != self.n_dims:
            raise _wrong_shape("TileCoder", self.n_dims, obs)
        n, cap, last_tile = self.n_tilings, self._cap, self.tiles_per_dim - 1
        key = common = 0
        for value, (low, scale, wrap, stride, radix) in zip(values, self._dims):
            u = (value - low) * scale
            if wrap:
                if not math.isfinite(u):
                    raise ValueError(f"TileCoder got a NaN or infinite value in a periodic (wrap) "
                                     f"dimension: {values}")
                q = int(u % cap)
                if q >= cap:  # u % cap rounds up to cap for tiny negative u
                    q = 0
                high, digit = divmod(q, n)
                if high == last_tile:
                    digit += n
            else:
                if u > 0.0:
                    if u > cap:
                        u = cap
                elif u != u:
                    raise ValueError(f"TileCoder got a NaN observation: {values}")
                else:
                    u = 0.0
                high, digit = divmod(int(u), n)
            common += high * stride
            key += digit * radix
        tables = self._tables
        if len(tables) == 1:
            indices = tables[0][key] + common
        else:
            groups = self._groups
            indices = tables[0][key % groups[0][1]] + common
            for table, (group_radix, rows) in zip(tables[1:], groups[1:]):
                indices += table[(key // group_radix) % rows]
        if self.size is not None:  # the same hash as _hash, for one row of tilings 0..n-1
            z = indices.view(np.uint64) * _HASH_MULTIPLIER
            z ^= z >> _HASH_SHIFT
            z %= self._block
            return z.view(np.int64) + self._slot_base
        return indices

    def tiles(self, observations) -> np.ndarray:
        """Active indices of many observations at once, shape (N, n_tilings) (vectorised).

        Gives exactly what calling the coder on each row gives.
        """
        x = np.asarray(observations, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != self.n_dims:
            raise ValueError(f"TileCoder.tiles expected observations of shape (N, {self.n_dims}), got "
                             f"shape {x.shape}")
        if np.isnan(x).any() or not np.isfinite(x[:, self.wrap]).all():
            raise ValueError("TileCoder.tiles got NaN observations (or infinite values in a periodic "
                             "dimension)")
        unhashed = self._unhashed_batch(x)
        return self._hash(unhashed) if self.size is not None else unhashed

    def coordinates(self, observations) -> np.ndarray:
        """Tile coordinates :math:`c_{t,i}` of many observations, int array (N, n_tilings, d).

        Tile :math:`c` of tiling :math:`t` spans
        :math:`[\\text{low}_i + (c - b_{t,i}/n)\\, w_i,\\ \\text{low}_i + (c + 1 - b_{t,i}/n)\\, w_i)`
        in dimension :math:`i` (what :func:`rlnav_edu.plotting.plot_tilings` draws).
        """
        x = np.asarray(observations, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] != self.n_dims:
            raise ValueError(f"TileCoder.coordinates expected observations of shape (N, {self.n_dims}), "
                             f"got shape {x.shape}")
        n, T = self.n_tilings, self.tiles_per_dim
        u = (x - self.low) * self._scale
        w = self.wrap
        u[:, ~w] = np.clip(u[:, ~w], 0.0, self._cap)
        u[:, w] = np.mod(u[:, w], self._cap)
        q = u.astype(np.int64)
        q[:, w] = np.where(q[:, w] >= n * T, 0, q[:, w])
        coords = (q[:, None, :] + self.offsets[None, :, :]) // n  # (N, n_tilings, d)
        coords[:, :, w] %= T
        return coords

    def _unhashed_batch(self, x: np.ndarray) -> np.ndarray:
        return self.coordinates(x) @ self._strides + self._tiling_base

    def _hash(self, unhashed: np.ndarray) -> np.ndarray:
        """Multiplicative hash of the unhashed index, folded into its tiling's block.

        .. math::  z = (a\\,k \\bmod 2^{64}), \\quad
                   \\text{slot} = t\\,m + \\big((z \\oplus (z \\gg 29)) \\bmod m\\big)

        with :math:`k` the unhashed index, :math:`a` a fixed odd 64-bit constant (the
        golden-ratio multiplier), :math:`t` the tiling and :math:`m` the block size.
        """
        unhashed = np.asarray(unhashed, dtype=np.int64)
        z = unhashed.astype(np.uint64) * _HASH_MULTIPLIER
        z ^= z >> _HASH_SHIFT
        return (z % self._block).astype(np.int64) + self._slot_base[unhashed // self.n_tiles_per_tiling]

    def collisions(self, observations=None) -> HashReport:
        """Count hash collisions, over every tile or over the tiles ``observations`` activate.

        Parameters
        ----------
        observations : array_like, shape (N, d), optional
            If given, only the tiles these points activate are counted (what a run
            actually uses); otherwise every tile of every tiling (at most
            ``2**25`` tiles are enumerated).

        Returns
        -------
        HashReport
            Without hashing the report has ``n_collisions == 0``.
        """
        if observations is None:
            if self.n_unhashed > 2**25:
                raise ValueError(f"{self.n_unhashed:,} tiles are too many to enumerate; pass the "
                                 "observations whose tiles should be counted")
            unhashed = np.arange(self.n_unhashed, dtype=np.int64)
        else:
            x = np.asarray(observations, dtype=np.float64)
            if x.ndim != 2 or x.shape[1] != self.n_dims:
                raise ValueError(f"collisions() expected observations of shape (N, {self.n_dims}), "
                                 f"got shape {x.shape}")
            unhashed = np.unique(self._unhashed_batch(x))
        if self.size is None:
            return HashReport(unhashed.size, self.n_features, unhashed.size, 0)
        used = np.unique(self._hash(unhashed)).size
        return HashReport(int(unhashed.size), self.size, int(used), int(unhashed.size - used))

    def get_config(self) -> dict[str, Any]:
        return {"kind": self.kind, "low": self.low.tolist(), "high": self.high.tolist(),
                "n_tilings": self.n_tilings, "tiles_per_dim": self.tiles_per_dim, "size": self.size,
                "wrap": np.flatnonzero(self.wrap).tolist(), "offsets": self.offsets.tolist()}


class OneHot(FeatureMap):
    """One feature per discrete state: the tabular special case (state aggregation).

    .. math::  \\phi_i(s) = [i = s], \\qquad \\hat q(s, a, \\mathbf w) = w_{a,s}

    so the semi-gradient updates reduce exactly to the tabular ones (Sutton & Barto
    2018, §9.3: state aggregation with one state per group). Returns the one active
    index as an int64 array of shape (1,).

    Parameters
    ----------
    n_states : int
        Number of states; observations must be integers in ``[0, n_states)``.
    """

    kind = "OneHot"
    sparse = True

    def __init__(self, n_states: int):
        self.n_states = _positive_int("n_states", n_states)
        self.n_features = self.n_states
        self._rows = np.arange(self.n_states, dtype=np.int64)[:, None]
        self._rows.setflags(write=False)

    @classmethod
    def from_space(cls, space) -> OneHot:
        """One-hot features of a ``gymnasium.spaces.Discrete`` space (``start`` must be 0)."""
        from gymnasium import spaces

        if not isinstance(space, spaces.Discrete):
            raise TypeError(f"OneHot needs a Discrete observation space, got {space}")
        if int(space.start) != 0:
            raise ValueError(f"OneHot needs a Discrete space starting at 0, got start={space.start}")
        return cls(int(space.n))

    def __call__(self, obs) -> np.ndarray:
        if isinstance(obs, (int, np.integer)) and not isinstance(obs, bool):
            state = int(obs)
        elif isinstance(obs, np.ndarray) and obs.size == 1 and np.issubdtype(obs.dtype, np.integer):
            state = int(obs.reshape(()))
        else:
            raise TypeError(f"OneHot expects an integer state in [0, {self.n_states}), got {obs!r}")
        if not 0 <= state < self.n_states:
            raise ValueError(f"OneHot state {state} is out of range [0, {self.n_states})")
        return self._rows[state]

    def get_config(self) -> dict[str, Any]:
        return {"kind": self.kind, "n_states": self.n_states}


class _DenseBoxMap(FeatureMap):
    """Shared parts of dense maps on a box: bounds, normalisation to [0, 1]^d, checks."""

    sparse = False

    def __init__(self, low, high):
        self.low, self.high = _check_bounds(low, high)
        self.n_dims = self.low.size
        self._inverse_width = 1.0 / (self.high - self.low)

    @classmethod
    def from_space(cls, space, *, low=None, high=None, **kwargs):
        """The map over a Box space's bounds (see :func:`box_bounds`)."""
        low, high = box_bounds(space, low, high)
        return cls(low, high, **kwargs)

    def normalise(self, obs) -> np.ndarray:
        """:math:`\\tilde x = \\mathrm{clip}((x - \\text{low}) / (\\text{high} - \\text{low}), 0, 1)`."""
        x = np.asarray(obs, dtype=np.float64)
        if x.shape != (self.n_dims,):
            raise _wrong_shape(type(self).__name__, self.n_dims, obs)
        if np.isnan(x).any():
            raise ValueError(f"{type(self).__name__} got a NaN observation: {x.tolist()}")
        return np.clip((x - self.low) * self._inverse_width, 0.0, 1.0)


class RBF(_DenseBoxMap):
    """Gaussian radial basis functions with centres on a regular grid over the box.

    .. math::  \\phi_i(s) = \\exp\\!\\left(-\\frac{\\lVert \\tilde x - c_i \\rVert^2}{2\\sigma^2}\\right)

    (Sutton & Barto 2018, eq. 9.23) with :math:`\\tilde x` the observation normalised
    to :math:`[0, 1]^d` and centres :math:`c_i` on a grid of ``centres_per_dim`` points
    per dimension (``centres_per_dim ** d`` features, plus a constant 1 if ``bias``).

    Parameters
    ----------
    low, high : array_like, shape (d,)
    centres_per_dim : int
    sigma : float, optional
        Width in normalised units; default the grid spacing ``1 / (centres_per_dim - 1)``.
    bias : bool
        Append a constant feature 1 (seed S4's :math:`f_0`).
    """

    kind = "RBF"

    def __init__(self, low, high, centres_per_dim: int = 5, sigma: float | None = None, bias: bool = False):
        super().__init__(low, high)
        self.centres_per_dim = _positive_int("centres_per_dim", centres_per_dim)
        if self.centres_per_dim < 2 and sigma is None:
            raise ValueError("RBF with one centre per dimension needs an explicit sigma")
        self.sigma = float(sigma) if sigma is not None else 1.0 / (self.centres_per_dim - 1)
        if not self.sigma > 0:
            raise ValueError(f"RBF sigma must be > 0, got {sigma}")
        self.bias = bool(bias)
        grid = np.linspace(0.0, 1.0, self.centres_per_dim)
        self.centres = np.array(list(itertools.product(grid, repeat=self.n_dims)), dtype=np.float64)
        self.n_features = len(self.centres) + int(self.bias)

    def __call__(self, obs) -> np.ndarray:
        x = self.normalise(obs)
        squared = ((self.centres - x) ** 2).sum(axis=1)
        phi = np.exp(-squared / (2.0 * self.sigma**2))
        return np.append(phi, 1.0) if self.bias else phi

    def get_config(self) -> dict[str, Any]:
        return {"kind": self.kind, "low": self.low.tolist(), "high": self.high.tolist(),
                "centres_per_dim": self.centres_per_dim, "sigma": self.sigma, "bias": self.bias}


class Fourier(_DenseBoxMap):
    """Fourier cosine basis of order ``order`` (Konidaris, Osentoski & Thomas 2011).

    .. math::  \\phi_i(s) = \\cos\\!\\left(\\pi\\, \\mathbf c^{(i)} \\cdot \\tilde x\\right),
               \\qquad \\mathbf c^{(i)} \\in \\{0, \\dots, \\text{order}\\}^d

    with :math:`\\tilde x \\in [0, 1]^d` (Sutton & Barto 2018, eq. 9.18); ``(order+1)^d``
    features, the first (:math:`\\mathbf c = 0`) constant 1. Konidaris et al. scale the
    step size of feature :math:`i` by :math:`1/\\lVert \\mathbf c^{(i)} \\rVert` (1 for
    :math:`\\mathbf c = 0`): :attr:`alpha_scale` holds these factors; pass
    ``alpha * fourier.alpha_scale`` as a linear agent's ``alpha`` to use them.

    Parameters
    ----------
    low, high : array_like, shape (d,)
    order : int
        Highest frequency per dimension (≥ 0).
    """

    kind = "Fourier"

    def __init__(self, low, high, order: int = 3):
        super().__init__(low, high)
        if not isinstance(order, (int, np.integer)) or order < 0:
            raise ValueError(f"Fourier order must be an integer >= 0, got {order!r}")
        self.order = int(order)
        self.coefficients = np.array(list(itertools.product(range(self.order + 1), repeat=self.n_dims)),
                                     dtype=np.float64)
        self.n_features = len(self.coefficients)
        norms = np.linalg.norm(self.coefficients, axis=1)
        self.alpha_scale = np.where(norms > 0, 1.0 / np.where(norms > 0, norms, 1.0), 1.0)

    def __call__(self, obs) -> np.ndarray:
        return np.cos(np.pi * (self.coefficients @ self.normalise(obs)))

    def get_config(self) -> dict[str, Any]:
        return {"kind": self.kind, "low": self.low.tolist(), "high": self.high.tolist(),
                "order": self.order}


_KINDS = {cls.kind: cls for cls in (TileCoder, OneHot, RBF, Fourier)}


def feature_map_from_config(config: dict[str, Any]) -> FeatureMap:
    """Rebuild a feature map from :meth:`FeatureMap.get_config` output (e.g. from a saved agent)."""
    if not isinstance(config, dict) or "kind" not in config:
        raise ValueError(f"a feature-map config is a dict with a 'kind' entry, got {config!r}")
    kwargs = dict(config)
    kind = kwargs.pop("kind")
    if kind not in _KINDS:
        raise ValueError(f"unknown feature map kind {kind!r}; expected one of {sorted(_KINDS)}")
    try:
        return _KINDS[kind](**kwargs)
    except TypeError as error:
        raise ValueError(f"bad {kind} config {config!r}: {error}") from None


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)

