import numpy as np
import pytest

import egosphere as eg


def test_nodes_as_arrays():
    dome = eg.Dome(14)
    assert dome.node_count == len(dome) == 10 * 14 * 14 + 2
    assert dome.az.shape == dome.el.shape == (dome.node_count,)
    assert dome.xyz.shape == (dome.node_count, 3)
    np.testing.assert_allclose(np.linalg.norm(dome.xyz, axis=1), 1.0, atol=1e-12)
    assert dome.faces.shape == (20 * 14 * 14, 3)
    assert dome.faces.max() < dome.node_count
    counts = [len(dome.neighbours(n)) for n in range(dome.node_count)]
    assert counts.count(5) == 12 and set(counts) == {5, 6}


def test_nearest_scalar_and_vectorised_agree():
    dome = eg.Dome(14)
    rng = np.random.default_rng(3)
    az = rng.uniform(-180, 180, 2000)
    el = np.degrees(np.arcsin(rng.uniform(-1, 1, 2000)))
    nodes = dome.nearest(az, el)
    assert nodes.dtype == np.int64 and nodes.shape == (2000,)
    assert [dome.nearest(float(a), float(e)) for a, e in zip(az[:200], el[:200])] == list(nodes[:200])
    # Every direction is at least as close to its node as to any neighbour of it.
    unit = np.stack([np.cos(np.radians(el)) * np.cos(np.radians(az)),
                     np.cos(np.radians(el)) * np.sin(np.radians(az)),
                     np.sin(np.radians(el))], axis=1)
    for i in range(0, 2000, 50):
        best = unit[i] @ dome.xyz[nodes[i]]
        for n in dome.neighbours(int(nodes[i])):
            assert best >= unit[i] @ dome.xyz[n] - 1e-12
    # Lists work as arrays do; a node's own direction finds it.
    assert list(dome.nearest([0.0, 90.0], [0.0, 0.0])) == [dome.nearest(0.0, 0.0), dome.nearest(90.0, 0.0)]
    assert dome.nearest(float(dome.az[100]), float(dome.el[100])) == 100


def test_rings_and_distance():
    dome = eg.Dome(8)
    ring = dome.rings(0, 2)
    assert ring[0] == (0, 0)
    assert {n for n, h in ring if h == 1} == set(dome.neighbours(0))
    assert dome.distance(0, 0) == 0.0
    assert dome.distance(0, dome.neighbours(0)[0]) > 0.0


def test_bad_arguments_raise():
    with pytest.raises(eg.UsageError, match="frequency"):
        eg.Dome(0)
    dome = eg.Dome(4)
    with pytest.raises(eg.UsageError):
        dome.neighbours(10**6)
    with pytest.raises(eg.UsageError, match="metric"):
        dome.nearest(0.0, 0.0, metric="manhattan")
    with pytest.raises(eg.UsageError, match="as many"):
        dome.nearest([1.0, 2.0], [0.0])
    with pytest.raises(eg.UsageError, match="direction 1"):
        dome.nearest([1.0, float("nan")], [0.0, 0.0])


def test_elevations_beyond_the_poles_clamp_alike():
    dome = eg.Dome(8)
    assert list(dome.nearest([0.0, 30.0], [100.0, -95.0])) == [dome.nearest(0.0, 100.0), dome.nearest(30.0, -95.0)]
    assert dome.nearest(0.0, 100.0) == dome.nearest(0.0, 90.0)
