"""The improved APF (eqs. 4-11, 6-7) against hand-computed values and a per-robot loop."""

import dataclasses

import numpy as np
import pytest

from rrtapf_flight.apf import ApfParams, ApfWorkspace, apf_step, in_box_mask
from rrtapf_flight.bench.apf import apf_step_naive_numpy, apf_step_python, random_inputs

UNIT = ApfParams(
    length_unit_m=1.0,
    influence_m=25.0,
    goal_scale_m=25.0,
    distance_factor_m=2.0,
    lookahead_m=2.0,
    robot_radius_m=0.0,
    min_distance_m=0.1,
    sensing_range_m=10.0,
    perturbation="never",
)


def one_robot(position, local_goal, goal, centers, radii, params=UNIT, safe=False, rng=None):
    return apf_step(
        np.array([position], dtype=float),
        np.array([local_goal], dtype=float),
        np.array(goal, dtype=float),
        np.array(centers, dtype=float).reshape(-1, 2),
        np.array(radii, dtype=float),
        np.array([safe]),
        params,
        rng,
    )


def test_that_eq5_is_linear_within_the_distance_factor():
    forces = one_robot((0, 0), (1, 0), (50, 50), [], [])
    np.testing.assert_allclose(forces.attractive[0], [0.5, 0.0])


def test_that_eq5_has_constant_magnitude_d_k_att_beyond_the_distance_factor():
    forces = one_robot((0, 0), (3, 4), (50, 50), [], [])
    np.testing.assert_allclose(forces.attractive[0], [2 * 0.5 * 3 / 5, 2 * 0.5 * 4 / 5])


def test_that_eq9_pushes_away_from_the_obstacle_and_pulls_towards_the_goal():
    params = dataclasses.replace(UNIT, goal_distance="final")
    # Obstacle surface 1 unit to the left of the robot, goal 10 units straight up.
    forces = one_robot((0, 0), (0, 0), (0, 10), [(-2, 0)], [1.0], params)
    a = 1.0 / 1.0 - 1.0 / 25.0
    away = 0.5 * a * 10**2 / 1.0**2  # eta A rho_g^n / rho^2 along a1 = +x
    to_goal = 1.0 * 0.5 * a**2 * 10  # n/2 eta A^2 rho_g^(n-1) along a2 = +y
    np.testing.assert_allclose(forces.repulsive_obstacles[0], [away, to_goal])


def test_that_final_scaled_divides_the_goal_distance_by_the_scale():
    forces = one_robot((0, 0), (0, 0), (0, 10), [(-2, 0)], [1.0])
    a = 1.0 - 1.0 / 25.0
    rho_g = 10 / 25
    np.testing.assert_allclose(
        forces.repulsive_obstacles[0], [0.5 * a * rho_g**2, 0.5 * a**2 * rho_g]
    )


def test_that_local_goal_distance_uses_the_local_goal_for_rho_and_a2():
    params = dataclasses.replace(UNIT, goal_distance="local")
    forces = one_robot((0, 0), (0, -3), (0, 10), [(-2, 0)], [1.0], params)
    a = 1.0 - 1.0 / 25.0
    np.testing.assert_allclose(forces.repulsive_obstacles[0], [0.5 * a * 9.0, -(0.5 * a**2 * 3.0)])


def test_that_eq10_gives_no_repulsion_beyond_the_influence_distance():
    beyond = one_robot((0, 0), (0, 0), (0, 10), [(-27, 0)], [1.0])  # surface 26 away
    edge = one_robot((0, 0), (0, 0), (0, 10), [(-26, 0)], [1.0])  # surface exactly rho_0
    inside = one_robot((0, 0), (0, 0), (0, 10), [(-25, 0)], [1.0])
    assert np.all(beyond.repulsive_obstacles == 0.0)
    np.testing.assert_allclose(edge.repulsive_obstacles, 0.0, atol=1e-15)
    assert inside.repulsive_obstacles[0, 0] > 0.0


def test_that_distances_are_measured_to_the_surface_including_the_robot_radius():
    params = dataclasses.replace(UNIT, robot_radius_m=0.5)
    forces = one_robot((0, 0), (0, 0), (0, 0), [(-3, 0)], [1.5], params)
    a = 1.0 / 1.0 - 1.0 / 25.0  # surface distance 3 - 1.5 - 0.5 = 1
    assert forces.repulsive_obstacles[0, 0] == pytest.approx(0.5 * a * 0.0)  # rho_g = 0 at goal
    forces = one_robot((0, 0), (0, 0), (0, 25), [(-3, 0)], [1.5], params)
    assert forces.repulsive_obstacles[0, 0] == pytest.approx(0.5 * a * 1.0)


def test_that_eq11_total_adds_attraction_and_both_repulsions_computed_by_hand():
    """Robot A at the origin: local goal (1, 0) (eq. 5, within d), the obstacle's surface 1 to
    its left, final goal (0, 10) (eq. 9, final_scaled), robot B 3 below it (plain law)."""
    positions = np.array([[0.0, 0.0], [0.0, -3.0]])
    forces = apf_step(
        positions,
        np.array([[1.0, 0.0], [0.0, -3.0]]),
        np.array([0.0, 10.0]),
        np.array([[-2.0, 0.0]]),
        np.array([1.0]),
        np.array([False, False]),
        UNIT,
    )
    attraction = np.array([0.5 * 1.0, 0.0])
    a, rho_g = 1.0 - 1.0 / 25.0, 10.0 / 25.0
    obstacle = np.array([0.5 * a * rho_g**2, 0.5 * a**2 * rho_g])
    robot = np.array([0.0, 0.5 * (1 / 3.0 - 1 / 10.0) / 3.0**2])
    np.testing.assert_allclose(forces.total[0], attraction + obstacle + robot, rtol=1e-12)


def two_robots(gap, safe=False, params=UNIT):
    positions = np.array([[10.0, 10.0], [10.0 + gap, 10.0]])
    return apf_step(
        positions,
        positions.copy(),
        np.array([50.0, 50.0]),
        np.zeros((0, 2)),
        np.zeros(0),
        np.array([safe, safe]),
        params,
    )


def test_that_other_robots_repel_within_the_sensing_range_with_the_plain_law():
    forces = two_robots(2.0)
    expected = 0.5 * (1 / 2.0 - 1 / 10.0) / 2.0**2
    np.testing.assert_allclose(forces.repulsive_robots, [[-expected, 0.0], [expected, 0.0]])
    assert np.all(two_robots(10.5).repulsive_robots == 0.0)


def test_that_the_eq9_robot_law_adds_the_goal_factor():
    params = dataclasses.replace(UNIT, robot_repulsion="eq9")
    plain = two_robots(2.0).repulsive_robots
    eq9 = two_robots(2.0, params=params).repulsive_robots
    assert not np.allclose(plain, eq9)
    a = 1 / 2.0 - 1 / 10.0
    rho_g = np.hypot(38.0, 40.0) / 25.0  # the right-hand robot at (12, 10), goal (50, 50)
    a2x = 38.0 / np.hypot(38.0, 40.0)
    assert eq9[1, 0] == pytest.approx(plain[1, 0] * rho_g**2 + 0.5 * a**2 * rho_g * a2x)


def test_that_the_safe_zone_ignores_obstacles_reduces_attraction_and_raises_robot_repulsion():
    outside = one_robot((0, 0), (1, 0), (0, 10), [(-2, 0)], [1.0])
    inside = one_robot((0, 0), (1, 0), (0, 10), [(-2, 0)], [1.0], safe=True)
    assert np.all(inside.repulsive_obstacles == 0.0)
    assert np.abs(outside.repulsive_obstacles).max() > 0.0
    np.testing.assert_allclose(inside.attractive, 0.5 * outside.attractive)
    np.testing.assert_allclose(
        two_robots(2.0, safe=True).repulsive_robots, 3.0 * two_robots(2.0).repulsive_robots
    )


def test_that_the_equilibrium_test_ignores_the_perturbation():
    params = dataclasses.replace(UNIT, perturbation="every_step")
    forces = one_robot((5, 5), (5, 5), (5, 5), [], [], params, rng=np.random.default_rng(1))
    assert np.abs(forces.perturbation).max() > params.equilibrium_threshold / 10
    assert np.all(np.abs(forces.perturbation) <= 0.05)
    assert forces.unperturbed_norm[0] == 0.0
    assert forces.at_equilibrium[0]
    # Force 0.04 > 0.03: not at equilibrium whatever the perturbation does.
    moving = one_robot((5, 5), (5.08, 5), (5, 5), [], [], params, rng=np.random.default_rng(1))
    assert moving.unperturbed_norm[0] == pytest.approx(0.04)
    assert not moving.at_equilibrium[0]


def test_that_when_stuck_perturbs_only_stuck_robots_outside_the_safe_zone():
    params = dataclasses.replace(UNIT, perturbation="when_stuck")
    positions = np.array([[5.0, 5.0], [20.0, 5.0], [90.0, 90.0]])
    local_goals = np.array([[5.0, 5.0], [21.0, 5.0], [90.0, 90.0]])
    forces = apf_step(
        positions,
        local_goals,
        np.array([90.0, 90.0]),
        np.zeros((0, 2)),
        np.zeros(0),
        np.array([False, False, True]),
        params,
        np.random.default_rng(0),
    )
    assert np.abs(forces.perturbation[0]).max() > 0.0  # stuck
    assert np.all(forces.perturbation[1] == 0.0)  # moving
    assert np.all(forces.perturbation[2] == 0.0)  # in the safe zone
    never = apf_step(
        positions,
        local_goals,
        np.array([90.0, 90.0]),
        np.zeros((0, 2)),
        np.zeros(0),
        np.array([False, False, True]),
        UNIT,
        np.random.default_rng(0),
    )
    assert np.all(never.perturbation == 0.0)


VARIANTS = [
    UNIT,
    dataclasses.replace(UNIT, goal_distance="local", robot_repulsion="eq9", robot_radius_m=0.5),
    dataclasses.replace(UNIT, goal_distance="final", n=3.0, sensing_range_m=30.0),
    dataclasses.replace(UNIT, length_unit_m=0.5, safe_attraction_factor=1.0),
]


@pytest.mark.parametrize("params", VARIANTS)
@pytest.mark.parametrize(("n", "m"), [(1, 0), (3, 10), (6, 20), (30, 200), (100, 200)])
def test_that_the_vectorised_step_equals_a_per_robot_loop(params, n, m):
    rng = np.random.default_rng(n * 1000 + m)
    positions, local_goals, goal, centers, radii, _ = random_inputs(rng, n, m)
    goal = np.array([88.0, 79.0])  # x != y: a swapped coordinate shows
    positions[: n // 2] = rng.uniform(65.0, 100.0, (n // 2, 2))
    safe = in_box_mask(positions, 70.0, 100.0, 70.0, 100.0)
    args = (positions, local_goals, goal, centers, radii, safe, params)
    fast = apf_step(*args, None, ApfWorkspace(n, radii, params))
    loop, loop_norms = apf_step_python(*args)
    naive, _ = apf_step_naive_numpy(*args)
    scale = max(1.0, np.abs(np.array(loop)).max())
    np.testing.assert_allclose(fast.total, np.array(loop), atol=1e-9 * scale, rtol=1e-9)
    np.testing.assert_allclose(fast.unperturbed_norm, loop_norms, atol=1e-9 * scale, rtol=1e-9)
    np.testing.assert_allclose(naive, np.array(loop), atol=1e-9 * scale, rtol=1e-9)


def test_that_the_forces_do_not_depend_on_the_length_unit_when_the_scene_scales_with_it():
    rng = np.random.default_rng(7)
    positions, local_goals, goal, centers, radii, safe = random_inputs(rng, 6, 20)
    cm = dataclasses.replace(
        UNIT,
        **{
            f.name: getattr(UNIT, f.name) * 0.01
            for f in dataclasses.fields(UNIT)
            if f.name.endswith("_m")
        },
    )
    grid = apf_step(positions, local_goals, goal, centers, radii, safe, UNIT)
    flight = apf_step(
        positions * 0.01, local_goals * 0.01, goal * 0.01, centers * 0.01, radii * 0.01, safe, cm
    )
    np.testing.assert_allclose(flight.total, grid.total, rtol=1e-9)


@pytest.mark.parametrize("path", ["scalar", "dense", "sparse"])
def test_that_measured_robot_positions_scale_with_the_length_unit(path):
    """robot_positions_m are lengths like the others: divided by the length unit too."""
    rng = np.random.default_rng(11)
    positions, local_goals, goal, centers, radii, safe = random_inputs(rng, 8, 20)
    positions = rng.uniform(20.0, 40.0, (8, 2))  # within each other's sensing range
    measured = positions + rng.normal(0.0, 2.0, positions.shape)
    cm = dataclasses.replace(
        UNIT,
        **{
            f.name: getattr(UNIT, f.name) * 0.01
            for f in dataclasses.fields(UNIT)
            if f.name.endswith("_m")
        },
    )
    forces = {}
    for params, scale in ((UNIT, 1.0), (cm, 0.01)):
        ws = ApfWorkspace(8, radii * scale, params)
        ws.path = path
        forces[scale] = apf_step(
            *(x * scale for x in (positions, local_goals, goal, centers, radii)),
            safe,
            params,
            None,
            ws,
            robot_positions_m=measured * scale,
        )
    assert np.abs(forces[1.0].repulsive_robots).max() > 1e-3
    np.testing.assert_allclose(forces[0.01].total, forces[1.0].total, rtol=1e-9, atol=1e-12)


def test_that_a_workspace_is_rebuilt_when_the_scene_changes():
    rng = np.random.default_rng(2)
    args = random_inputs(rng, 6, 20)
    other = random_inputs(rng, 6, 10)
    ws = ApfWorkspace(6, args[4], UNIT)
    expected = apf_step(*other, UNIT)
    np.testing.assert_allclose(apf_step(*other, UNIT, None, ws).total, expected.total)


def test_that_the_same_rng_seed_gives_the_same_perturbed_forces():
    params = dataclasses.replace(UNIT, perturbation="every_step")
    args = random_inputs(np.random.default_rng(4), 6, 20)
    a = apf_step(*args, params, np.random.default_rng(9))
    b = apf_step(*args, params, np.random.default_rng(9))
    np.testing.assert_array_equal(a.total, b.total)


def test_that_in_box_mask_includes_the_edges_and_tells_x_from_y():
    points = np.array(
        [
            [1.0, 5.0],
            [3.0, 5.0],
            [0.999, 5.0],
            [3.001, 5.0],
            [2.0, 4.0],
            [2.0, 8.0],
            [2.0, 3.999],
            [2.0, 8.001],
            [5.0, 2.0],
        ]
    )
    mask = in_box_mask(points, 1.0, 3.0, 4.0, 8.0)
    assert mask.tolist() == [True, True, False, False, True, True, False, False, False]


def test_that_the_step_accepts_integer_and_strided_arrays():
    rng = np.random.default_rng(3)
    positions, local_goals, goal, centers, radii, safe = random_inputs(rng, 6, 20)
    positions = np.round(positions)
    expected = apf_step(positions, local_goals, goal, centers, radii, safe, UNIT)
    wide = np.zeros((6, 4))
    wide[:, ::2] = positions
    strided = wide[:, ::2]
    assert not strided.flags.c_contiguous
    for given in (positions.astype(np.int64), strided, np.asfortranarray(positions)):
        got = apf_step(given, local_goals, goal, centers, radii, safe, UNIT)
        np.testing.assert_array_equal(got.total, expected.total)


def test_that_a_workspace_for_another_scene_is_never_reused():
    rng = np.random.default_rng(5)
    scene = random_inputs(rng, 6, 20)
    expected = apf_step(*scene, UNIT).total
    other_radii = scene[4] * 2.0
    other_params = dataclasses.replace(UNIT, influence_m=5.0)
    for stale in (
        ApfWorkspace(6, other_radii, UNIT),
        ApfWorkspace(6, scene[4], other_params),
        ApfWorkspace(5, scene[4], UNIT),
    ):
        np.testing.assert_allclose(apf_step(*scene, UNIT, None, stale).total, expected)


def test_that_the_length_unit_divides_every_length_before_the_equations():
    """A 2 m unit halves the scene: the force on a robot equals the one in the half-size scene."""
    rng = np.random.default_rng(8)
    positions, local_goals, goal, centers, radii, safe = random_inputs(rng, 6, 20)
    lengths = {
        f.name: getattr(UNIT, f.name)
        for f in dataclasses.fields(UNIT)
        if f.name.endswith("_m") and f.name != "length_unit_m"
    }
    half = dataclasses.replace(
        UNIT,
        robot_radius_m=0.3,
        **{k: v * 0.5 for k, v in lengths.items() if k != "robot_radius_m"},
    )
    doubled = dataclasses.replace(UNIT, length_unit_m=2.0, robot_radius_m=0.6)
    small = apf_step(
        positions * 0.5, local_goals * 0.5, goal * 0.5, centers * 0.5, radii * 0.5, safe, half
    )
    big = apf_step(positions, local_goals, goal, centers, radii, safe, doubled)
    np.testing.assert_allclose(big.total, small.total, rtol=1e-9, atol=1e-12)
    assert np.abs(big.repulsive_obstacles).max() > 0.0


def test_that_the_equilibrium_threshold_itself_is_not_equilibrium():
    # Binary fractions, so |F_att| = K_att * 0.0625 equals the threshold exactly.
    params = dataclasses.replace(UNIT, equilibrium_threshold=0.5 * 0.0625)
    at_threshold = one_robot((5, 5), (5.0625, 5), (5, 5), [], [], params)
    assert at_threshold.unperturbed_norm[0] == params.equilibrium_threshold
    assert not at_threshold.at_equilibrium[0]
    assert one_robot((5, 5), (5.0624, 5), (5, 5), [], [], params).at_equilibrium[0]


def test_that_the_perturbation_is_eq6_centred_rand_minus_a_half_times_the_amplitude():
    params = dataclasses.replace(UNIT, perturbation="every_step")
    forces = one_robot((5, 5), (5, 5), (5, 5), [], [], params, rng=np.random.default_rng(11))
    draw = np.random.default_rng(11).random((1, 2))
    np.testing.assert_allclose(forces.perturbation, (draw - 0.5) * params.perturbation_amplitude)
    np.testing.assert_allclose(forces.total, forces.perturbation)  # at the goal: eq. 6 alone


PATH_SCENES = [(1, 0), (2, 3), (3, 10), (6, 20), (30, 200), (120, 60)]
EXACT = dataclasses.replace(UNIT, goal_gradient="exact")


@pytest.mark.parametrize(
    "params", [*VARIANTS, EXACT, dataclasses.replace(EXACT, robot_repulsion="eq9")]
)
@pytest.mark.parametrize(("n", "m"), PATH_SCENES)
def test_that_the_scalar_dense_and_tree_paths_give_the_same_forces(params, n, m):
    """Every field of the result, perturbation included, whichever path a scene takes."""
    params = dataclasses.replace(params, perturbation="when_stuck")
    rng = np.random.default_rng(n * 31 + m)
    positions, local_goals, goal, centers, radii, _ = random_inputs(rng, n, m)
    goal = np.array([88.0, 79.0])  # x != y: a swapped coordinate shows
    positions[: n // 2] = rng.uniform(65.0, 100.0, (n // 2, 2))
    # local goals from on the robot to well beyond eq. 5's distance d (the cone's edge)
    heading = rng.uniform(0.0, 2 * np.pi, n)
    reach = rng.uniform(0.0, 3.0 * params.distance_factor_m, n)
    local_goals = positions + reach[:, None] * np.stack([np.cos(heading), np.sin(heading)], 1)
    if n > 2:
        positions[1] = positions[2] + 0.3  # robots within reach of each other
        local_goals[1] = positions[1]  # one robot at rest: at equilibrium, perturbed
    safe = in_box_mask(positions, 70.0, 100.0, 70.0, 100.0)
    results = {}
    for path in ("scalar", "dense", "sparse"):
        ws = ApfWorkspace(n, radii, params)
        ws.path = path
        results[path] = apf_step(
            positions, local_goals, goal, centers, radii, safe, params, np.random.default_rng(3), ws
        )
    reference = results["dense"]
    scale = max(1.0, np.abs(reference.total).max())
    for path, got in results.items():
        for field in dataclasses.fields(got):
            np.testing.assert_allclose(
                getattr(got, field.name),
                getattr(reference, field.name),
                atol=1e-12 * scale,
                rtol=1e-12,
                err_msg=(path, field.name),
            )


@pytest.mark.parametrize(
    ("n", "m", "path"),
    [(1, 0, "scalar"), (3, 10, "scalar"), (6, 20, "dense"), (100, 200, "sparse")],
)
def test_that_a_scene_takes_the_path_its_size_calls_for(n, m, path):
    assert ApfWorkspace(n, np.ones(m), UNIT).path == path


def _eq8_potential(q: np.ndarray, center, radius: float, goal, params: ApfParams) -> float:
    """Eq. 8 with the rho_g the params use: 0.5 eta (1/rho - 1/rho_0)^2 rho_g^n."""
    rho = np.hypot(*(q - center)) - radius - params.robot_radius_m
    a = max(1.0 / rho - 1.0 / params.influence_m, 0.0)
    rho_g = np.hypot(*(q - goal)) / params.goal_scale_m
    return 0.5 * params.eta * a * a * rho_g**params.n


@pytest.mark.parametrize("q", [(3.0, 4.0), (15.0, 10.0), (10.0, -5.0)])
def test_that_the_exact_goal_gradient_is_minus_the_gradient_of_eq8(q):
    """Central differences of eq. 8 (final_scaled rho_g) against the obstacle repulsion; the
    printed eq. 9 (unit a2) differs by the scale on its goal-ward term."""
    center, radius, goal = np.array([0.0, 0.0]), 1.0, np.array([60.0, 70.0])
    q = np.array(q)
    h = 1e-6
    grad = np.array(
        [
            (
                _eq8_potential(q + h * e, center, radius, goal, EXACT)
                - _eq8_potential(q - h * e, center, radius, goal, EXACT)
            )
            / (2 * h)
            for e in np.eye(2)
        ]
    )
    exact = one_robot(q, q, goal, [center], [radius], EXACT).repulsive_obstacles[0]
    np.testing.assert_allclose(exact, -grad, rtol=1e-6, atol=1e-12)
    printed = one_robot(q, q, goal, [center], [radius], UNIT).repulsive_obstacles[0]
    rho = np.hypot(*(q - center)) - radius
    a = 1.0 / rho - 1.0 / UNIT.influence_m
    rho_g = np.hypot(*(q - goal)) / UNIT.goal_scale_m
    away = (q - center) / np.hypot(*(q - center))
    first_term = UNIT.eta * a * rho_g**2 / rho**2 * away
    # the goal-ward term as printed is goal_scale (25) times the gradient's
    np.testing.assert_allclose(
        printed - first_term, UNIT.goal_scale_m * (exact - first_term), rtol=1e-9
    )
    assert np.linalg.norm(printed - first_term) > 1e-6


@pytest.mark.parametrize("params", [UNIT, dataclasses.replace(UNIT, robot_repulsion="eq9")])
@pytest.mark.parametrize(("n", "m"), PATH_SCENES)
def test_that_robots_repelling_from_other_positions_agree_on_every_path(params, n, m):
    """robot_positions_m: the same forces from the scalar, dense and k-d tree paths; equal to
    the default when the positions are the same."""
    rng = np.random.default_rng(n * 7 + m)
    positions, local_goals, goal, centers, radii, _ = random_inputs(rng, n, m)
    measured = positions + rng.normal(0.0, 1.0, positions.shape)
    if n > 2:
        measured[1] = positions[2] + 0.4  # one measured pose right beside another robot
    safe = in_box_mask(positions, 70.0, 100.0, 70.0, 100.0)
    results = {}
    for path in ("scalar", "dense", "sparse"):
        ws = ApfWorkspace(n, radii, params)
        ws.path = path
        args = (positions, local_goals, goal, centers, radii, safe, params, None, ws)
        results[path] = apf_step(*args, robot_positions_m=measured)
        same = apf_step(*args, robot_positions_m=positions.copy())
        default = apf_step(*args)
        np.testing.assert_allclose(same.total, default.total, atol=1e-9, rtol=1e-9)
    scale = max(1.0, np.abs(results["dense"].total).max())
    for path, got in results.items():
        np.testing.assert_allclose(
            got.total, results["dense"].total, atol=1e-12 * scale, rtol=1e-12, err_msg=path
        )


def test_that_a_robot_is_repelled_from_the_others_given_positions_not_its_own():
    """Two robots: robot 0 at the origin, robot 1's reference 8 units away but its measured
    pose 3 units away: robot 0 feels the plain law from 3 units, never from itself."""
    positions = np.array([[0.0, 0.0], [8.0, 0.0]])
    measured = np.array([[0.5, 0.0], [3.0, 0.0]])
    forces = apf_step(
        positions,
        positions,
        np.array([50.0, 50.0]),
        np.zeros((0, 2)),
        np.zeros(0),
        np.array([False, False]),
        UNIT,
        None,
        robot_positions_m=measured,
    )
    a = 1.0 / 3.0 - 1.0 / UNIT.sensing_range_m
    np.testing.assert_allclose(forces.repulsive_robots[0], [-UNIT.eta_robot * a / 9.0, 0.0])
    rho = 7.5  # robot 1 at 8 sees robot 0's measured pose at 0.5
    a1 = 1.0 / rho - 1.0 / UNIT.sensing_range_m
    np.testing.assert_allclose(forces.repulsive_robots[1], [UNIT.eta_robot * a1 / rho**2, 0.0])
