"""Feature maps: tile-coder properties and geometry, hashing, one-hot, RBF, Fourier, errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

from rlnav_edu.features import (
    RBF,
    Fourier,
    OneHot,
    TileCoder,
    box_bounds,
    feature_map_from_config,
)
from tests.benchmarks.test_bench_features import tiles3_style_indices

MC_LOW, MC_HIGH = [-1.2, -0.07], [0.6, 0.07]


def mountain_car_coder(**kwargs) -> TileCoder:
    return TileCoder(MC_LOW, MC_HIGH, n_tilings=8, tiles_per_dim=8, **kwargs)


def decode(coder: TileCoder, index: int) -> tuple[int, list[int]]:
    """Unhashed index -> (tiling, per-dimension tile coordinates)."""
    base = coder.tiles_per_dim + 1
    tiling, rest = divmod(int(index), coder.n_tiles_per_tiling)
    coords = []
    for _ in range(coder.n_dims):
        rest, c = divmod(rest, base)
        coords.append(c)
    return tiling, coords


points_2d = st.tuples(st.floats(-1.5, 0.9), st.floats(-0.1, 0.1))


# ------------------------------------------------------------------ tile coder basics
def test_n_features_formula_and_hand_values():
    coder = mountain_car_coder()
    assert coder.n_features == 8 * 9**2 == 648
    # the lower-left corner is tile (0, 0) of every tiling except where the offset pushes it up
    assert coder([-1.2, -0.07]).tolist() == [t * 81 for t in range(8)]
    # the upper-right corner: coordinate 8 (the extra tile) only in tilings with a non-zero offset
    top = coder([0.6, 0.07]).tolist()
    assert top[0] == 8 + 8 * 9
    assert TileCoder([0.0], [1.0], n_tilings=4, tiles_per_dim=2).n_features == 4 * 3
    assert TileCoder(np.zeros(3), np.ones(3), n_tilings=4, tiles_per_dim=5).n_features == 4 * 6**3


def test_asymmetric_offsets_are_odd_multiples():
    coder = TileCoder([0, 0], [1, 1], n_tilings=4, tiles_per_dim=3)
    # b[t, i] = t (2i + 1) mod n  (Sutton & Barto §9.5.4: displacements 1, 3, 5, ...)
    assert coder.offsets.tolist() == [[0, 0], [1, 3], [2, 2], [3, 1]]
    assert coder.offset_kind == "asymmetric"


def test_random_offsets_from_seed_are_reproducible_permutations():
    a = TileCoder(np.zeros(3), np.ones(3), n_tilings=8, seed=5)
    b = TileCoder(np.zeros(3), np.ones(3), n_tilings=8, seed=5)
    c = TileCoder(np.zeros(3), np.ones(3), n_tilings=8, seed=6)
    assert a.offset_kind == "random"
    np.testing.assert_array_equal(a.offsets, b.offsets)
    assert not np.array_equal(a.offsets, c.offsets)
    for column in a.offsets.T:
        assert sorted(column.tolist()) == list(range(8))
    g = TileCoder(np.zeros(3), np.ones(3), n_tilings=8, offsets="random", seed=np.random.default_rng(5))
    np.testing.assert_array_equal(g.offsets, a.offsets)
    asym = TileCoder(np.zeros(3), np.ones(3), n_tilings=8, seed=5, offsets="asymmetric")
    assert asym.offset_kind == "asymmetric"


@settings(max_examples=200, deadline=None)
@given(points_2d)
def test_exactly_n_tilings_distinct_active_indices_one_per_tiling(point):
    coder = mountain_car_coder()
    indices = coder(np.array(point))
    assert indices.dtype == np.int64 and indices.shape == (8,)
    assert len(set(indices.tolist())) == 8
    assert (indices >= 0).all() and (indices < coder.n_features).all()
    assert (indices // coder.n_tiles_per_tiling).tolist() == list(range(8))


@settings(max_examples=100, deadline=None)
@given(st.floats(-1.1, 0.5), st.floats(-0.065, 0.065))
def test_active_tile_contains_the_point(x, v):
    """Geometry, independent of the index formula: the point lies inside each active tile."""
    coder = mountain_car_coder()
    width = (coder.high - coder.low) / coder.tiles_per_dim
    for index in coder([x, v]):
        tiling, coords = decode(coder, index)
        for i, value in enumerate((x, v)):
            shift = coder.offsets[tiling, i] / coder.n_tilings
            left = coder.low[i] + (coords[i] - shift) * width[i]
            assert left - 1e-12 <= value < left + width[i] + 1e-12


@settings(max_examples=150, deadline=None)
@given(st.floats(0.0, 0.999), st.floats(0.0, 0.999))
def test_neighbours_share_tiles_in_proportion_to_distance(u, delta):
    """1-D: x and x + δ·w differ in floor(n(u+δ)) − floor(n u) tilings (u, δ in tile units)."""
    n, T = 8, 4
    coder = TileCoder([0.0], [float(T)], n_tilings=n, tiles_per_dim=T)
    x = 1.0 + u
    a, b = set(coder([x]).tolist()), set(coder([x + delta]).tolist())
    q = coder._scale[0]
    changed = int((x + delta) * q) - int(x * q)
    assert len(a & b) == n - changed


def test_near_points_share_most_far_points_share_none():
    coder = mountain_car_coder()
    rng = np.random.default_rng(0)
    width = (coder.high - coder.low) / coder.tiles_per_dim
    for _ in range(200):
        p = rng.uniform(coder.low, coder.high)
        near = p + rng.uniform(-1, 1, 2) * width / 100
        assert len(set(coder(p).tolist()) & set(coder(near).tolist())) >= 6
        far = p.copy()
        dim = rng.integers(2)
        far[dim] = p[dim] + (1.01 * width[dim] if p[dim] < 0.5 * (coder.low[dim] + coder.high[dim])
                             else -1.01 * width[dim])
        assert not set(coder(p).tolist()) & set(coder(far).tolist())


def test_outside_the_box_is_clipped_to_edge_tiles():
    coder = mountain_car_coder()
    np.testing.assert_array_equal(coder([-5.0, -1.0]), coder([-1.2, -0.07]))
    np.testing.assert_array_equal(coder([3.0, 0.5]), coder([0.6, 0.07]))
    np.testing.assert_array_equal(coder([math.inf, -math.inf]), coder([0.6, -0.07]))


# ------------------------------------------------------------------ wrap-around
def test_wrap_dimension_is_periodic():
    coder = TileCoder([-math.pi, 0.0], [math.pi, 1.0], n_tilings=8, tiles_per_dim=6, wrap=[0])
    assert coder.wrap.tolist() == [True, False]
    for y in (0.0, 0.3, 1.0):
        np.testing.assert_array_equal(coder([-math.pi, y]), coder([math.pi, y]))
        np.testing.assert_array_equal(coder([0.4, y]), coder([0.4 + 2 * math.pi, y]))
        np.testing.assert_array_equal(coder([0.4, y]), coder([0.4 - 4 * math.pi, y]))
    # just below +π and just above −π are neighbours: they share most tiles
    a, b = coder([math.pi - 1e-3, 0.5]), coder([-math.pi + 1e-3, 0.5])
    assert len(set(a.tolist()) & set(b.tolist())) >= 7
    # without wrap they would be at opposite ends and share nothing
    flat = TileCoder([-math.pi, 0.0], [math.pi, 1.0], n_tilings=8, tiles_per_dim=6)
    assert not set(flat([math.pi - 1e-3, 0.5]).tolist()) & set(flat([-math.pi + 1e-3, 0.5]).tolist())


def test_wrapped_coordinates_stay_below_tiles_per_dim():
    coder = TileCoder([0.0], [1.0], n_tilings=4, tiles_per_dim=3, wrap=[True])
    xs = np.linspace(-2, 2, 4001)
    coords = [decode(coder, i)[1][0] for x in xs for i in coder([x])]
    assert max(coords) == 2 and min(coords) == 0
    np.testing.assert_array_equal(coder([-1e-300]), coder([0.0]))  # tiny negatives wrap to tile 0, not 3
    with pytest.raises(ValueError, match="infinite value in a periodic"):
        coder([math.inf])
    with pytest.raises(ValueError, match="infinite values in a periodic"):
        coder.tiles([[math.inf]])


# ------------------------------------------------------------- agreement of the paths
@settings(max_examples=100, deadline=None)
@given(st.integers(1, 4), st.sampled_from([1, 2, 4, 8, 16]), st.integers(1, 6), st.integers(0, 10**6),
       st.booleans(), st.booleans())
def test_fast_path_batch_and_reference_loop_agree(d, n, T, seed, random_offsets, with_wrap):
    rng = np.random.default_rng(seed)
    low = rng.uniform(-3, 0, d)
    high = low + rng.uniform(0.1, 3, d)
    wrap = [i for i in range(d) if with_wrap and rng.random() < 0.5]
    coder = TileCoder(low, high, n_tilings=n, tiles_per_dim=T, wrap=wrap,
                      offsets="random" if random_offsets else "asymmetric", seed=seed)
    points = rng.uniform(low - 0.3 * (high - low), high + 0.3 * (high - low), (20, d))
    points[0] = low
    points[1] = high
    batch = coder.tiles(points)
    for point, row in zip(points, batch):
        fast = coder(point)
        assert fast.tolist() == row.tolist() == tiles3_style_indices(coder, point)


def test_grouped_tables_for_high_dimensions_agree_with_reference():
    rng = np.random.default_rng(1)
    coder = TileCoder(-np.ones(7), np.ones(7), n_tilings=32, tiles_per_dim=3, wrap=[2, 5])
    assert len(coder._tables) > 1
    for point in rng.uniform(-1.5, 1.5, (50, 7)):
        assert coder(point).tolist() == tiles3_style_indices(coder, point)
    np.testing.assert_array_equal(coder.tiles(rng.uniform(-1, 1, (5, 7)))[:, 0] // coder.n_tiles_per_tiling,
                                  np.zeros(5))


def test_accepts_lists_tuples_float32():
    coder = mountain_car_coder()
    expected = coder(np.array([-0.5, 0.01], dtype=np.float32)).tolist()
    assert coder([float(np.float32(-0.5)), float(np.float32(0.01))]).tolist() == expected
    assert coder((float(np.float32(-0.5)), float(np.float32(0.01)))).tolist() == expected


# -------------------------------------------------------------------------- hashing
def test_hashing_bounds_distinctness_and_determinism():
    coder = TileCoder(np.zeros(4), np.ones(4), n_tilings=8, tiles_per_dim=6, size=1000)
    assert coder.n_features == 1000
    rng = np.random.default_rng(2)
    points = rng.uniform(-0.2, 1.2, (300, 4))
    block = 1000 // 8
    for point in points:
        indices = coder(point)
        assert indices.shape == (8,) and len(set(indices.tolist())) == 8
        assert ((indices >= 0) & (indices < 8 * block)).all()
        assert (indices // block).tolist() == list(range(8))
    np.testing.assert_array_equal(coder.tiles(points), np.stack([coder(p) for p in points]))
    again = TileCoder(np.zeros(4), np.ones(4), n_tilings=8, tiles_per_dim=6, size=1000)
    np.testing.assert_array_equal(again.tiles(points), coder.tiles(points))


def test_collision_report_counts_shared_slots():
    small = TileCoder([0.0, 0.0], [1.0, 1.0], n_tilings=4, tiles_per_dim=4, size=4)
    report = small.collisions()
    # one slot per tiling: every tiling's 25 tiles share it
    assert (report.n_tiles, report.n_slots, report.n_used, report.n_collisions) == (100, 4, 4, 96)
    assert report.collision_rate == pytest.approx(0.96)
    big = TileCoder([0.0, 0.0], [1.0, 1.0], n_tilings=4, tiles_per_dim=4, size=4096)
    full = big.collisions()
    assert full.n_tiles == 100 and full.n_used + full.n_collisions == 100
    assert full.n_collisions < 10  # 25 tiles per 1024-slot block: a handful of birthday collisions
    # counted over observed points only = a brute-force count over their tiles
    points = np.random.default_rng(3).uniform(0, 1, (40, 2))
    observed = big.collisions(points)
    unhashed = np.unique(big._unhashed_batch(points))
    assert observed.n_tiles == unhashed.size
    assert observed.n_used == np.unique(big._hash(unhashed)).size
    plain = TileCoder([0.0, 0.0], [1.0, 1.0], n_tilings=4, tiles_per_dim=4)
    assert plain.collisions().n_collisions == 0 and plain.collisions().n_tiles == 100


# ----------------------------------------------------------------- one-hot, RBF, Fourier
def test_one_hot_is_the_tabular_case():
    phi = OneHot(5)
    assert phi.n_features == 5 and phi.sparse
    assert phi(3).tolist() == [3] and phi(np.int64(0)).tolist() == [0]
    assert phi(np.array(4)).tolist() == [4]
    assert OneHot.from_space(spaces.Discrete(7)).n_features == 7
    with pytest.raises(ValueError, match=r"OneHot state 5 is out of range \[0, 5\)"):
        phi(5)
    with pytest.raises(ValueError, match="out of range"):
        phi(-1)
    with pytest.raises(TypeError, match="integer state"):
        phi(1.5)
    with pytest.raises(TypeError, match="Discrete"):
        OneHot.from_space(spaces.Box(0, 1, (2,)))
    with pytest.raises(ValueError, match="start"):
        OneHot.from_space(spaces.Discrete(3, start=1))


def test_rbf_values_by_hand():
    rbf = RBF([0.0, 0.0], [2.0, 4.0], centres_per_dim=3)
    assert rbf.n_features == 9 and not rbf.sparse and rbf.sigma == 0.5
    phi = rbf([1.0, 2.0])  # normalised (0.5, 0.5): the middle centre
    assert phi[4] == 1.0
    # centre (0, 0) is at squared distance 0.5 -> exp(-0.5 / (2 * 0.25)) = e^-1
    assert phi[0] == pytest.approx(math.exp(-1.0))
    np.testing.assert_allclose(phi, phi[::-1])  # symmetric about the middle
    assert RBF([0.0], [1.0], centres_per_dim=4, bias=True)([0.2])[-1] == 1.0


def test_fourier_values_by_hand():
    basis = Fourier([0.0, 0.0], [1.0, 2.0], order=2)
    assert basis.n_features == 9 and not basis.sparse
    x = np.array([0.25, 1.0])  # normalised (0.25, 0.5)
    expected = [math.cos(math.pi * (c0 * 0.25 + c1 * 0.5)) for c0 in range(3) for c1 in range(3)]
    np.testing.assert_allclose(basis(x), expected, atol=1e-15)
    assert basis(x)[0] == 1.0
    assert basis.alpha_scale[0] == 1.0
    assert basis.alpha_scale[basis.coefficients.tolist().index([1.0, 1.0])] == pytest.approx(1 / math.sqrt(2))


# ------------------------------------------------------------------------- spaces
def test_bounds_from_a_box_space():
    box = spaces.Box(np.array([-1.2, -0.07]), np.array([0.6, 0.07]), dtype=np.float64)
    coder = TileCoder.from_space(box, n_tilings=4, tiles_per_dim=4)
    np.testing.assert_array_equal(coder.low, [-1.2, -0.07])
    low, high = box_bounds(box, high=[1.0, 1.0])
    assert high.tolist() == [1.0, 1.0] and low.tolist() == [-1.2, -0.07]


def test_unbounded_space_needs_bounds():
    box = spaces.Box(np.array([-1.0, -np.inf]), np.array([1.0, np.inf]), dtype=np.float64)
    with pytest.raises(ValueError, match=r"dimension\(s\) \[1\] .* unbounded; .*pass low=/high="):
        TileCoder.from_space(box)
    with pytest.raises(ValueError, match="unbounded"):
        RBF.from_space(box)
    coder = TileCoder.from_space(box, low=[-1.0, -5.0], high=[1.0, 5.0], n_tilings=4)
    assert coder.high.tolist() == [1.0, 5.0]
    with pytest.raises(ValueError, match=r"low bounds have shape \(3,\), expected \(2,\)"):
        box_bounds(box, low=[0, 0, 0], high=[1, 1, 1])
    with pytest.raises(TypeError, match="Box space, got Discrete"):
        box_bounds(spaces.Discrete(3))
    with pytest.raises(ValueError, match=r"shape \(2, 2\).*FlattenObservation"):
        box_bounds(spaces.Box(0, 1, (2, 2)))


# ------------------------------------------------------------------------- errors
def test_wrong_shaped_observations_are_value_errors():
    coder = mountain_car_coder()
    for bad in ([0.0], [0.0, 0.0, 0.0], np.zeros((2, 1)), np.float64(0.3)):
        with pytest.raises(ValueError, match=r"TileCoder expected an observation of shape \(2,\), got"):
            coder(bad)
    with pytest.raises(ValueError, match="NaN"):
        coder([math.nan, 0.0])
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        coder.tiles(np.zeros(2))
    for feature_map in (RBF([0, 0], [1, 1]), Fourier([0, 0], [1, 1])):
        with pytest.raises(ValueError, match=r"expected an observation of shape \(2,\), got shape \(3,\)"):
            feature_map([0.0, 0.0, 0.0])


def test_bad_construction_arguments():
    with pytest.raises(ValueError, match="high > low"):
        TileCoder([0.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="finite"):
        TileCoder([0.0], [np.inf])
    with pytest.raises(ValueError, match="non-empty"):
        TileCoder([], [])
    with pytest.raises(ValueError, match="n_tilings must be a positive integer"):
        TileCoder([0.0], [1.0], n_tilings=0)
    with pytest.raises(ValueError, match="size=3 is smaller than n_tilings=8"):
        TileCoder([0.0], [1.0], size=3)
    with pytest.raises(ValueError, match="pass size= to hash"):
        TileCoder(np.zeros(12), np.ones(12), n_tilings=8, tiles_per_dim=8)
    with pytest.raises(ValueError, match="needs a seed"):
        TileCoder([0.0], [1.0], offsets="random")
    with pytest.raises(ValueError, match=r"shape \(8, 1\)"):
        TileCoder([0.0], [1.0], offsets=np.zeros((2, 1), dtype=int))
    with pytest.raises(ValueError, match="wrap lists dimension indices"):
        TileCoder([0.0], [1.0], wrap=[3])
    with pytest.raises(ValueError, match="Fourier order"):
        Fourier([0.0], [1.0], order=-1)


def test_configs_round_trip_through_json():
    maps = [mountain_car_coder(), mountain_car_coder(seed=4), mountain_car_coder(size=512),
            TileCoder([-math.pi, 0], [math.pi, 1], wrap=[0]), OneHot(9), RBF([0, 0], [1, 2], 4, bias=True),
            Fourier([0, 0], [1, 2], order=3)]
    rng = np.random.default_rng(7)
    for original in maps:
        copy = feature_map_from_config(json.loads(json.dumps(original.get_config())))
        assert type(copy) is type(original) and copy.n_features == original.n_features
        for _ in range(20):
            obs = int(rng.integers(9)) if isinstance(original, OneHot) else rng.uniform(-1, 1.5, 2)
            np.testing.assert_array_equal(copy(obs), original(obs))
        assert repr(copy) == repr(original)
    with pytest.raises(ValueError, match="unknown feature map kind 'Nope'"):
        feature_map_from_config({"kind": "Nope"})
    with pytest.raises(ValueError, match="bad OneHot config"):
        feature_map_from_config({"kind": "OneHot", "n_states": 3, "extra": 1})


# ------------------------------------------------------------------------- figures
def test_coordinates_match_the_indices_and_the_figures_draw():
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from rlnav_edu.plotting import plot_cost_to_go, plot_tilings

    coder = TileCoder([0.0, 0.0], [1.0, 1.0], n_tilings=4, tiles_per_dim=4)
    point = np.array([0.37, 0.61])
    coords = coder.coordinates(point[None, :])[0]
    assert [decode(coder, i)[1] for i in coder(point)] == coords.tolist()
    ax = plot_tilings(coder, point=point)
    shaded = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_fill()]
    assert len(shaded) == 4  # one active tile per tiling
    for patch in shaded:  # each shaded tile contains the point
        x, y = patch.get_xy()
        assert x <= point[0] < x + patch.get_width() and y <= point[1] < y + patch.get_height()
    with pytest.raises(ValueError, match="two different dimensions"):
        plot_tilings(coder, dims=(0, 0))
    x, y = np.linspace(0, 1, 5), np.linspace(0, 2, 3)
    ax3 = plot_cost_to_go(x, y, np.zeros((3, 5)), title="t")
    assert ax3.get_title() == "t" and ax3.name == "3d"
    with pytest.raises(ValueError, match=r"cost must have shape \(len\(y\), len\(x\)\) = \(3, 5\)"):
        plot_cost_to_go(x, y, np.zeros((5, 3)))
    plt.close("all")
