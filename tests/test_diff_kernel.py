"""diff's native loops (ops/diff/_native.pyx: face samples, attribute pass) against the numpy definitions."""

import numpy as np
import pytest
from meshes import grid
from primitives import uv_sphere

from meshtool.core.native import load
from meshtool.mesh import Mesh
from meshtool.ops.diff import diff
from meshtool.ops.diff.distance import attribute_deviation, attribute_deviations, closest
from meshtool.ops.diff.sampling import Frame, Surface, sample

kernel = load("meshtool.ops.diff._native")


def _same(native: dict, numpy: dict):
    """The same samples and values: UV distances to the bit, normal angles to float rounding
    (numpy's arctan2 and libm's atan2 may differ in the last digit)."""
    assert sorted(native) == sorted(numpy)
    if "uv" in native:
        np.testing.assert_array_equal(native["uv"], numpy["uv"])
    if "normal_angle" in native:
        np.testing.assert_allclose(native["normal_angle"], numpy["normal_angle"], rtol=1e-14, atol=1e-14)


def _both_ways(a: Mesh, b: Mesh, n: int = 3000):
    frame = Frame.of(a)
    own, target = Surface(a, frame), Surface(b, frame)
    samples = sample(own, n, np.random.default_rng(1))
    found = closest(samples, target)
    return (attribute_deviation(samples, own, target, found, backend="native"),
            attribute_deviation(samples, own, target, found, backend="numpy"))


@pytest.mark.parametrize("mesh", [uv_sphere(16, 32), grid(5, lift=0.5)], ids=["triangles", "quads"])
def test_native_face_samples_are_the_numpy_samples_bit_for_bit(mesh):
    surface = Surface(mesh, Frame.of(mesh))
    for n in (1, 7, 5000):
        native = sample(surface, n, np.random.default_rng(3), backend="native")
        numpy = sample(surface, n, np.random.default_rng(3), backend="numpy")
        assert len(native.xyz) == len(surface.points) + n
        for field in ("xyz", "triangle", "weights"):
            np.testing.assert_array_equal(getattr(native, field), getattr(numpy, field))
        assert native.triangle.dtype == np.int64 and native.n_vertices == len(surface.points)


def test_face_samples_refuse_bad_triangles():
    positions = np.eye(3)
    out = np.zeros((2, 3)), np.zeros(2, np.int64), np.zeros((2, 3))
    one = np.ones(2) / 2
    with pytest.raises(ValueError, match="out of range in triangle 0"):
        kernel.face_samples(np.array([1.0]), one, one, one, positions, np.array([[0, 1, 3]]), *out, 0)
    with pytest.raises(ValueError, match="offset"):
        kernel.face_samples(np.array([1.0]), one, one, one, positions, np.array([[0, 1, 2]]), *out, 1)


def _perturbed_sphere():
    sphere = uv_sphere(16, 32)
    rng = np.random.default_rng(0)
    angle = np.radians(7)
    rot = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    return sphere, sphere.replace(positions=sphere.positions + rng.normal(0, 1e-2, sphere.positions.shape),
                                  texcoords=sphere.texcoords + rng.normal(0, 1e-3, sphere.texcoords.shape),
                                  normals=3.0 * sphere.normals @ rot.T)


def test_native_attribute_pass_gives_the_numpy_values():
    a, b = _perturbed_sphere()
    native, numpy = _both_ways(a, b)
    assert sorted(native) == ["normal_angle", "uv"]
    assert len(native["uv"]) == len(native["normal_angle"]) == 3000
    _same(native, numpy)
    assert 6.0 < native["normal_angle"].max() < 10.0   # 7 degrees of turn plus the position noise
    _same(*_both_ways(b, a))


def test_both_directions_at_once_in_threads_give_each_direction_alone():
    a, b = _perturbed_sphere()
    frame = Frame.of(a)
    surface_a, surface_b = Surface(a, frame), Surface(b, frame)
    rng = np.random.default_rng(2)
    samples_a, samples_b = sample(surface_a, 2000, rng), sample(surface_b, 3000, rng)
    directions = [(samples_a, surface_a, surface_b, closest(samples_a, surface_b)),
                  (samples_b, surface_b, surface_a, closest(samples_b, surface_a))]
    together = attribute_deviations(directions)
    numpy = attribute_deviations(directions, backend="numpy")
    assert [len(d["uv"]) for d in together] == [2000, 3000]
    for i, direction in enumerate(directions):
        alone = attribute_deviation(*direction)
        for key in ("uv", "normal_angle"):
            np.testing.assert_array_equal(together[i][key], alone[key])
        _same(together[i], numpy[i])


def test_corners_without_attributes_and_degenerate_triangles_match_numpy():
    a, b = _perturbed_sphere()
    tex, nrm = b.corner_texcoord.copy(), b.corner_normal.copy()
    tex[::7], nrm[::5] = -1, -1   # some corners lose their texcoord or normal
    # collapse some triangles of B to a point or a segment (the nearest-corner rule)
    positions = b.positions.copy()
    tri = b.corner_position.reshape(-1, 3)
    positions[tri[10:40:3, 1]] = positions[tri[10:40:3, 0]]
    b = b.replace(positions=positions, corner_texcoord=tex, corner_normal=nrm)
    native, numpy = _both_ways(a, b)
    for key in ("uv", "normal_angle"):
        assert 0 < len(native[key]) < 3000
    _same(native, numpy)
    _same(*_both_ways(b, a))


def test_polygons_and_a_target_without_normals():
    a, b = grid(6), grid(6, lift=0.4)
    a = a.replace(normals=np.array([[0.0, 0.0, 1.0]]), corner_normal=np.zeros(a.n_corners, np.int64))
    native, numpy = _both_ways(a, b)
    assert native == numpy == {}
    b = b.replace(normals=np.array([[0.0, 1.0, 1.0]]), corner_normal=np.zeros(b.n_corners, np.int64))
    native, numpy = _both_ways(a, b, 500)
    assert list(native) == ["normal_angle"] and len(native["normal_angle"]) == 500
    _same(native, numpy)
    np.testing.assert_allclose(native["normal_angle"], 45.0, rtol=1e-12)


def _one_triangle_call(**change):
    one = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    args = dict(triangle=np.array([0]), weights=np.array([[0.2, 0.3, 0.5]]), hit=np.array([0]),
                point=np.array([[0.25, 0.5, 0.0]]), target_positions=one,
                target_triangles=np.array([[0, 1, 2]]), own_corners=np.array([[0, 1, 2]]),
                target_corners=np.array([[0, 1, 2]]),
                own_uv_index=np.arange(3), own_uv=one[:, :2].copy(),
                target_uv_index=np.arange(3), target_uv=one[:, :2] + 0.1,
                own_normal_index=np.zeros(0, np.int64), own_normals=np.zeros((0, 3)),
                target_normal_index=np.zeros(0, np.int64), target_normals=np.zeros((0, 3)))
    args.update(change)
    return kernel.deviation(*args.values())


def test_the_kernel_interpolates_at_the_closest_point():
    uv, uv_ok, angle, angle_ok = _one_triangle_call()
    # own: 0.3 * (1, 0) + 0.5 * (0, 1) = (0.3, 0.5); target at (0.25, 0.5) shifted by 0.1
    assert uv_ok.tolist() == [1] and angle_ok.tolist() == [0]
    assert uv[0] == pytest.approx(np.hypot(0.3 - 0.35, 0.5 - 0.6), rel=1e-12)


def test_a_degenerate_target_triangle_takes_its_nearest_corner():
    segment = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    uv, uv_ok, _, _ = _one_triangle_call(target_positions=segment, point=np.array([[1.8, 0.0, 0.0]]))
    # the nearest corner is the third: target uv (0, 1) + 0.1 against own (0.3, 0.5)
    assert uv_ok.tolist() == [1] and uv[0] == pytest.approx(np.hypot(0.3 - 0.1, 0.5 - 1.1), rel=1e-12)
    point = np.zeros((1, 3))
    uv, _, _, _ = _one_triangle_call(target_positions=np.zeros((3, 3)), point=point)
    assert uv[0] == pytest.approx(np.hypot(0.3 - 0.1, 0.5 - 0.1), rel=1e-12)   # a tie: the first corner


@pytest.mark.parametrize("change", [dict(hit=np.array([1])), dict(triangle=np.array([3])),
                                    dict(target_triangles=np.array([[0, 1, 3]])),
                                    dict(own_corners=np.array([[0, 1, 5]])),
                                    dict(target_uv_index=np.array([0, 1, 4]))])
def test_the_kernel_refuses_indices_out_of_range(change):
    with pytest.raises(ValueError, match="out of range at sample 0"):
        _one_triangle_call(**change)


def test_the_public_diff_is_the_same_on_either_backend():
    a, b = _perturbed_sphere()
    reports = [diff(a, b, samples=4000, seed=5, backend=backend) for backend in ("native", "numpy")]
    assert reports[0]["distance"] == reports[1]["distance"]   # the same samples, the same distances
    uv, angle = (reports[0]["attributes"][k] for k in ("uv", "normal_angle"))
    assert uv == reports[1]["attributes"]["uv"]
    assert angle == pytest.approx(reports[1]["attributes"]["normal_angle"], rel=1e-12)
    assert 6.0 < angle["max"] < 10.0
