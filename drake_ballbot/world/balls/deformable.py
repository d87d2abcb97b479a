"""A deformable ball: a soft FEM solid (Drake's DeformableModel) on a box.

Issue 20, part 2: the pieces a scene needs to put a deformable ball in the
plant instead of the rigid one, as functions (the scene itself is not
changed here):

- `add_deformable_ball(plant, ...)` registers a sphere meshed by Drake as a
  linear-tetrahedron FEM body, with the mass density that gives the stated
  mass on *that* mesh (a coarse mesh holds much less than 4/3 pi R^3), and
  returns a `DeformableBall` with what a caller needs (ids, the reference
  nodes, their lumped masses);
- `modulus_for_sag(load, radius, sag)` chooses Young's modulus so that the
  solid sags as much as another ball model (the `inflated` one) under the
  same load, from Hertz's sphere-on-plane contact;
- `check_resolution(radius, hint)` and `check_contact_approximation(...)`
  refuse, with one line naming the scenario key, a mesh too fine to run and
  a plant SAP cannot serve (Drake throws at registration, naming no key);
- `add_box_ground(plant, friction)`: a rigid HalfSpace does not touch
  deformable bodies (Drake warns and reports no contact), so the ground is
  a large box whose top face is z = 0;
- `add_deformable_contact_properties(props, hint)`: the resolution hint
  Drake's examples give rigid geometries that touch deformables (feet,
  legs, trunk; 1.58 was measured not to need it).

The ball's plant state in the rigid layout (13) comes from the
`DeformableBallState` system (deformable_ball_state.py), fed by the plant's
`deformable_body_configuration` output port.

Mesh (Drake's `MakeSphereVolumeMesh`, dense interior vertices): an
octahedron refined L times, L = max(0, ceil(log2(pi / asin(h / 2R))) - 2)
for a resolution hint h, with (2n + 1)(2n^2 + 2n + 3)/3 vertices, n = 2^L:
7, 25, 129, 833, 6017 for L = 0..4, and 8^(L+1) tetrahedra. Its volume is
0.318, 0.703, 0.911, 0.977 of the sphere's for L = 0..3.

Cost, the 0.325 m, 1 kg ball under a 9 kg rigid box on the box ground, 1 ms
step, lagged, linear corotated, CPU time of one process (2-core machine,
load average about 4, 2026-12-17): 25 vertices 1.1 ms per step (0.9 x real
time), 129 vertices 5.2 ms (0.19 x), 833 vertices 135 ms (0.007 x); SAP
costs the same as lagged. So `MAX_VERTICES` allows L <= 2. Measured with

    python benchmarks/deformable_ball_timing.py --hint 0.26 0.1625
    python benchmarks/deformable_ball_timing.py --hint 0.1 --allow-fine
"""

import dataclasses as dc
import functools
import math

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    GeometryInstance,
    IllustrationProperties,
    ProximityProperties,
    Rgba,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.fem import DeformableBodyConfig, MaterialModel
from pydrake.multibody.plant import CoulombFriction

from drake_ballbot.core import robot
from drake_ballbot.core.errors import ScenarioError
from drake_ballbot.core.physics import GRAVITY
from drake_ballbot.world.balls import inflated
from drake_ballbot.world.colors import BALL_COLOR, GROUND_COLOR
from drake_ballbot.world.ground import GROUND_SIZE

MAX_VERTICES = 400   # L <= 2 (129 vertices); L = 3 has 833, runs 0.007 x
MIN_VERTICES = 25    # L >= 1; L = 0 is an octahedron (7 vertices), no ball
SAP_APPROXIMATIONS = ("sap", "lagged", "similar")
DEFAULT_HINT_FRACTION = 0.5   # of R: L = 2, 129 vertices
GROUND_THICKNESS = 1.0        # m


@dc.dataclass(frozen=True)
class DeformableBall:
    """What `add_deformable_ball` registered.

    Attributes:
        body_id: DeformableBodyId (plant.deformable_model().GetBody(body_id)).
        geometry_id: its GeometryId, the key of the ball's vertex positions
            in the plant's `deformable_body_configuration` output.
        radius, mass: as asked (m, kg); mass_density = mass / mesh_volume.
        mesh_volume: volume of the tetrahedral mesh (m^3).
        reference_positions: (N, 3) node positions at registration, world.
        vertex_masses: (N,) lumped masses (kg): each tetrahedron's mass
            split equally among its four nodes, which is what Drake's
            one-point quadrature uses for the centre of mass.
        tetrahedra: (8^(L+1), 4) node indices of the elements.
        element_masses: (8^(L+1),) rho V_e (kg).
    """
    body_id: object
    geometry_id: object
    radius: float
    mass: float
    mass_density: float
    mesh_volume: float
    reference_positions: np.ndarray
    vertex_masses: np.ndarray
    tetrahedra: np.ndarray
    element_masses: np.ndarray

    @property
    def num_vertices(self):
        return len(self.vertex_masses)


def element_inertia(vertices, tetrahedra, element_masses):
    """I about the centre of mass (3x3) of point masses at the tetrahedra's
    centroids (DeformableBall.rotational_inertia)."""
    m = element_masses
    centroids = vertices[tetrahedra].mean(axis=1)
    r = centroids - m @ centroids / m.sum()
    return (np.eye(3) * np.sum(m * np.sum(r * r, axis=1))
            - (m[:, None] * r).T @ r)


def mesh_rotational_inertia(radius, mass, resolution_hint):
    """DeformableBall.rotational_inertia() of the ball `add_deformable_ball`
    would register, without a plant (for the controller's I_b)."""
    vertices, tets, volumes = mesh_arrays(sphere_mesh(radius,
                                                      resolution_hint))
    return element_inertia(vertices, tets, mass * volumes / volumes.sum())


def sphere_refinement_level(radius, resolution_hint):
    """How many times Drake refines the octahedron for this hint (its
    MakeSphereVolumeMesh: the equator's 4 * 2^L chords no longer than the
    hint)."""
    edge = min(resolution_hint, 2.0 * radius)
    return max(0, math.ceil(math.log2(math.pi / math.asin(
        edge / (2.0 * radius)))) - 2)


def level_vertex_count(level):
    """Vertices of Drake's sphere mesh at refinement level L: the points of
    |x|+|y|+|z| <= n on an integer lattice, n = 2^L."""
    n = 2 ** level
    return (2 * n + 1) * (2 * n * n + 2 * n + 3) // 3


def sphere_vertex_count(radius, resolution_hint):
    """Vertices of the mesh Drake makes of Sphere(radius) at this hint."""
    return level_vertex_count(sphere_refinement_level(radius,
                                                      resolution_hint))


def allowed_levels():
    """The refinement levels whose vertex count the guard allows (1, 2)."""
    return [level for level in range(9)
            if MIN_VERTICES <= level_vertex_count(level) <= MAX_VERTICES]


def level_hint_bound(radius, level):
    """The smallest hint that meshes at `level` or coarser: 2R sin(pi /
    2^(L+2)) (the level's chord at the equator)."""
    return 2.0 * radius * math.sin(math.pi / 2 ** (level + 2))


def resolution_hint_range(radius):
    """(lowest, highest) hint allowed, the highest not included: for levels
    1-2, 2R sin(pi/16) (129 vertices) up to 2R sin(pi/4) (at it, 7)."""
    levels = allowed_levels()
    return (level_hint_bound(radius, levels[-1]),
            level_hint_bound(radius, levels[0] - 1))


def default_resolution_hint(radius):
    """0.5 R: the 129-vertex mesh, the finest the guard allows."""
    return DEFAULT_HINT_FRACTION * radius


def check_resolution(radius, resolution_hint, origin="scenario"):
    """Refuses a hint whose mesh is too fine to run (more than MAX_VERTICES)
    or too coarse to be a ball (fewer than MIN_VERTICES), naming the key
    `ball.resolution_hint` and the allowed range; returns the vertex count.
    The count is Drake's own (same formula), so nothing is meshed here."""
    if not resolution_hint > 0.0:
        raise ScenarioError(
            f"{origin}: ball.resolution_hint must be > 0 for a deformable "
            f"ball, got {resolution_hint}")
    count = sphere_vertex_count(radius, resolution_hint)
    if MIN_VERTICES <= count <= MAX_VERTICES:
        return count
    low, high = resolution_hint_range(radius)
    what = ("more than the", "at most") if count > MAX_VERTICES else (
        "fewer than the", "at least")
    limit = MAX_VERTICES if count > MAX_VERTICES else MIN_VERTICES
    steps = ", ".join(
        f"{level_vertex_count(L)} from {level_hint_bound(radius, L):.4g}"
        for L in reversed(allowed_levels()))
    raise ScenarioError(
        f"{origin}: ball.resolution_hint {resolution_hint:g} m meshes the "
        f"{radius:g} m deformable ball with {count} vertices, {what[0]} "
        f"{limit} allowed; use {low:.4g} <= ball.resolution_hint < "
        f"{high:.4g} m (vertices: {steps} m)")


def check_contact_approximation(discrete_contact_approximation, time_step,
                                origin="scenario"):
    """Refuses a plant a DeformableModel cannot run in: it needs a discrete
    plant (time_step > 0) whose contact approximation is one SAP solves
    (sap, lagged, similar; Drake 1.58 has no other, but a scenario may
    name one). Drake refuses a continuous plant at registration with a
    message that does not name the scenario key."""
    if not time_step > 0.0:
        raise ScenarioError(
            f"{origin}: plant.time_step must be > 0 (a discrete plant) for a "
            f"deformable ball, got {time_step}")
    if discrete_contact_approximation not in SAP_APPROXIMATIONS:
        raise ScenarioError(
            f"{origin}: plant.discrete_contact_approximation "
            f"{discrete_contact_approximation!r} cannot run a deformable "
            f"ball; use one of {', '.join(SAP_APPROXIMATIONS)}")


def plant_contact_approximation(plant):
    """The plant's discrete contact approximation as the scenario spells it
    ('lagged', ...); '' when the plant has none of SAP's."""
    name = plant.get_discrete_contact_approximation().name   # kLagged, ...
    return name[1:].lower() if name.startswith("k") else ""


def modulus_for_sag(load_n, radius, sag_m, poissons_ratio=0.45):
    """Young's modulus E (Pa) of a solid ball of radius R that sags by
    `sag_m` under `load_n` on a rigid plane.

    Hertz, sphere on a rigid half-space: F = (4/3) E* sqrt(R) d^(3/2) with
    E* = E / (1 - nu^2) and d the approach of the centre to the plane, so
    E = 3 F (1 - nu^2) / (4 sqrt(R) d^(3/2)). The sag is the drop of the
    ball's centre under the load F at its ground contact.

    Hertz assumes a small contact on a continuum; the FEM ball's sag is
    its coarse mesh's (stiffer than the continuum) plus the contact's own
    penetration (Drake's deformable contact is a penalty of 1e8 Pa/m over
    the contact polygons' area, and the mesh touches down on a vertex).
    Measured centre sag under 98.1 N (1 kg ball, 9 kg on top, R 0.325 m,
    nu 0.45) against Hertz's:

        vertices  E (Pa)  FEM sag   Hertz    of which contact penetration
        129       3e4     22.2 mm   22.8 mm  4.4 mm
        129       1e5     11.5 mm   10.2 mm  6.2 mm
        129       3e5      8.6 mm    4.9 mm  6.9 mm
        25        3e4     20.5 mm   22.8 mm  10.2 mm
        25        1e5     14.1 mm   10.2 mm  11.0 mm
        833       1e5     10.1 mm   10.2 mm  2.3 mm

    So at 129 vertices Hertz's modulus gives the asked sag within about
    15 % for sags of 1 cm or more; below that the penetration (about 7 mm
    at this load) is a floor no modulus removes.
    """
    if not (load_n > 0 and radius > 0 and sag_m > 0):
        raise ValueError("load, radius and sag must be positive")
    return (3.0 * load_n * (1.0 - poissons_ratio**2)
            / (4.0 * math.sqrt(radius) * sag_m**1.5))


def hertz_sag(load_n, radius, youngs_modulus, poissons_ratio=0.45):
    """The inverse of `modulus_for_sag`: d = (3 F / (4 E* sqrt(R)))^(2/3)."""
    e_star = youngs_modulus / (1.0 - poissons_ratio**2)
    return (3.0 * load_n / (4.0 * e_star * math.sqrt(radius)))**(2.0 / 3.0)


def sphere_mesh(radius, resolution_hint):
    """The VolumeMesh Drake makes for Sphere(radius) at this hint, centred
    at the origin: meshed in a scratch SceneGraph with Drake's own mesher,
    so that the mass density can be chosen for this mesh's volume before
    the body is registered (the density is fixed at registration)."""
    scene_graph = SceneGraph()
    source = scene_graph.RegisterSource("deformable_ball_mesh")
    instance = GeometryInstance(RigidTransform(), Sphere(radius), "ball")
    instance.set_proximity_properties(ProximityProperties())
    geometry = scene_graph.RegisterDeformableGeometry(
        source, scene_graph.world_frame_id(), instance, resolution_hint)
    return scene_graph.model_inspector().GetReferenceMesh(geometry)


def mesh_arrays(mesh):
    """(vertices (N, 3), tetrahedra (M, 4), tetrahedron volumes (M,))."""
    vertices = np.array([mesh.vertex(i) for i in range(mesh.num_vertices())])
    tets = np.array([[mesh.element(e).vertex(k) for k in range(4)]
                     for e in range(mesh.num_elements())], dtype=int)
    volumes = np.array([mesh.CalcTetrahedronVolume(e)
                        for e in range(mesh.num_elements())])
    return vertices, tets, volumes


def boundary_faces(tetrahedra):
    """The tetrahedra's faces that belong to one element only: (F, 3)
    vertex indices, and (F,) the fourth vertex of each one's element."""
    tetrahedra = np.asarray(tetrahedra)
    faces = np.concatenate([np.delete(tetrahedra, k, axis=1)
                            for k in range(4)])
    opposite = np.concatenate([tetrahedra[:, k] for k in range(4)])
    _, inverse, counts = np.unique(np.sort(faces, axis=1), axis=0,
                                   return_inverse=True, return_counts=True)
    boundary = counts[inverse.ravel()] == 1
    return faces[boundary], opposite[boundary]


def surface_triangles(vertices, tetrahedra):
    """The mesh's boundary as (F, 3) vertex indices wound counter-clockwise
    seen from outside (each face's normal points away from its element's
    fourth vertex). Drake's sphere of 129 vertices has 128 triangles over
    66 surface vertices, as MeshcatVisualizer draws it."""
    vertices = np.asarray(vertices, dtype=float)
    faces, opposite = boundary_faces(tetrahedra)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    inward = np.sum(np.cross(b - a, c - a) * (vertices[opposite] - a),
                    axis=1) > 0.0
    faces[inward] = faces[inward][:, [0, 2, 1]]
    return faces


def surface_vertices(tetrahedra):
    """Sorted indices of the vertices on the mesh's boundary."""
    return np.unique(boundary_faces(tetrahedra)[0])


def lumped_masses(num_vertices, tetrahedra, volumes, density):
    """Each tetrahedron's mass rho V_e split equally among its four nodes."""
    masses = np.zeros(num_vertices)
    np.add.at(masses, tetrahedra.ravel(), np.repeat(density * volumes / 4, 4))
    return masses


def body_config(youngs_modulus, poissons_ratio, mass_density,
                stiffness_damping=0.05, mass_damping=0.0,
                material=MaterialModel.kLinearCorotated):
    """The FEM material. Linear corotated: linear elasticity in a frame
    that turns with each element, so right under the large rotations of a
    rolling ball and for the small strains of a few centimetres' sag, and
    about 4 times cheaper per step than Drake's default corotated model
    (5 vs 21 ms CPU per 1 ms step at 129 vertices under a 9 kg load),
    whose stiffness is re-linearized in every Newton iteration. The
    stiffness damping (s) damps the mesh's ringing (Rayleigh: about
    E stiffness_damping of viscosity)."""
    config = DeformableBodyConfig()
    config.set_youngs_modulus(youngs_modulus)
    config.set_poissons_ratio(poissons_ratio)
    config.set_mass_density(mass_density)
    config.set_stiffness_damping_coefficient(stiffness_damping)
    config.set_mass_damping_coefficient(mass_damping)
    config.set_material_model(material)
    return config


def add_deformable_ball(plant, radius, mass, youngs_modulus, poissons_ratio,
                        resolution_hint, friction, initial_position, *,
                        stiffness_damping=0.05, mass_damping=0.0,
                        material=MaterialModel.kLinearCorotated, name="ball",
                        origin="scenario"):
    """Registers a deformable sphere in `plant` (not yet finalized); returns
    a DeformableBall.

    `initial_position` is the centre (x, y, z) in world (on the ground:
    z = radius). The mass density is mass / (the mesh's volume), so the
    FEM body holds exactly `mass`. The guards run first, so a bad hint or
    plant is refused with the scenario key before Drake sees it.
    """
    check_resolution(radius, resolution_hint, origin)
    check_contact_approximation(plant_contact_approximation(plant),
                                plant.time_step(), origin)
    vertices, tets, volumes = mesh_arrays(sphere_mesh(radius,
                                                      resolution_hint))
    mesh_volume = float(volumes.sum())
    density = mass / mesh_volume
    X_WG = RigidTransform(np.asarray(initial_position, dtype=float))
    instance = GeometryInstance(X_WG, Sphere(radius), name)
    props = ProximityProperties()
    AddContactMaterial(friction=CoulombFriction(friction, friction),
                       properties=props)
    instance.set_proximity_properties(props)
    illustration = IllustrationProperties()
    illustration.AddProperty("phong", "diffuse", Rgba(*BALL_COLOR))
    instance.set_illustration_properties(illustration)
    config = body_config(youngs_modulus, poissons_ratio, density,
                         stiffness_damping, mass_damping, material)
    model = plant.mutable_deformable_model()
    body_id = model.RegisterDeformableBody(instance, config, resolution_hint)
    reference = model.GetReferencePositions(body_id).reshape(-1, 3)
    expected = vertices + X_WG.translation()
    if reference.shape != expected.shape or not np.allclose(
            reference, expected, atol=1e-9):
        raise RuntimeError("Drake's mesh of the ball differs from the one "
                           "its mass density was computed for")
    return DeformableBall(
        body_id=body_id, geometry_id=model.GetGeometryId(body_id),
        radius=radius, mass=mass, mass_density=density,
        mesh_volume=mesh_volume, reference_positions=reference,
        vertex_masses=lumped_masses(len(reference), tets, volumes, density),
        tetrahedra=tets, element_masses=density * volumes)


def add_deformable_contact_properties(props, resolution_hint):
    """Adds to a rigid geometry's ProximityProperties the resolution hint
    (hydroelastic group) with which Drake's examples tessellate rigid
    shapes for deformable contact; friction must be there already
    (AddContactMaterial). In pydrake 1.58 a Sphere, a Capsule and a Box
    were measured to touch the FEM ball with or without it (the same
    forces), so this is for Drake versions that need it. Only the hint: no
    compliance type, so the geometry's rigid contacts stay what they were.
    A rigid geometry that starts deep inside the ball is not pushed out
    (a capsule placed 5 cm into it fell through): start feet on or above
    the mesh, whose facets lie inside the sphere."""
    if not props.HasProperty("hydroelastic", "resolution_hint"):
        props.AddProperty("hydroelastic", "resolution_hint",
                          float(resolution_hint))
    return props


def add_box_ground(plant, friction, *, size=GROUND_SIZE,
                   thickness=GROUND_THICKNESS, dissipation=5.0,
                   point_stiffness=1e6, resolution_hint=0.1):
    """The ground as a rigid box on the world body, top face at z = 0, with
    collision and visual geometry; returns its collision GeometryId.

    A HalfSpace does not touch deformable bodies, a box does; it carries the
    same contact material as the scene's half-space ground (friction,
    dissipation, point stiffness, rigid hydroelastic) with the resolution
    hint deformable contact needs, so the robot's contacts see it as before.
    """
    props = ProximityProperties()
    AddContactMaterial(dissipation=dissipation,
                       point_stiffness=point_stiffness,
                       friction=CoulombFriction(friction, friction),
                       properties=props)
    AddRigidHydroelasticProperties(resolution_hint, props)
    X_WG = RigidTransform([0.0, 0.0, -thickness / 2])
    box = Box(size, size, thickness)
    geometry = plant.RegisterCollisionGeometry(
        plant.world_body(), X_WG, box, "ground_collision", props)
    plant.RegisterVisualGeometry(plant.world_body(), X_WG, box,
                                 "ground_visual", GROUND_COLOR)
    return geometry


def surface_facets(tetrahedra):
    """(F, 3) vertex indices of the mesh's boundary triangles: the faces
    that belong to one tetrahedron only (an interior face has two)."""
    faces = np.concatenate([
        tetrahedra[:, [1, 2, 3]], tetrahedra[:, [0, 3, 2]],
        tetrahedra[:, [0, 1, 3]], tetrahedra[:, [0, 2, 1]]])
    keys, index, counts = np.unique(np.sort(faces, axis=1), axis=0,
                                    return_index=True, return_counts=True)
    return faces[index[counts == 1]]


@functools.lru_cache(maxsize=8)
def reference_surface(radius, resolution_hint):
    """(vertices (N, 3) about the centre, boundary facets (F, 3)) of the
    mesh Drake makes of Sphere(radius) at this hint (cached: validation
    and the scene ask for the same mesh)."""
    vertices, tets, _ = mesh_arrays(sphere_mesh(radius, resolution_hint))
    return vertices, surface_facets(tets)


def surface_under(vertices, facets, xy):
    """(z, n): the height of the mesh's upper surface above the point xy
    (about the mesh's frame) and that facet's unit normal; the facets'
    planes, not the sphere, are what a foot touches (they lie inside it).
    Raises ValueError when no upward facet lies above xy."""
    a, b, c = (vertices[facets[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    best = None
    for i in np.flatnonzero(n[:, 2] > 1e-12):
        # Barycentric coordinates of xy in the facet's projection.
        T = np.column_stack([b[i, :2] - a[i, :2], c[i, :2] - a[i, :2]])
        s, t = np.linalg.solve(T, np.asarray(xy, dtype=float) - a[i, :2])
        if s >= -1e-12 and t >= -1e-12 and s + t <= 1.0 + 1e-12:
            z = a[i, 2] + s * (b[i, 2] - a[i, 2]) + t * (c[i, 2] - a[i, 2])
            if best is None or z > best[0]:
                best = (z, n[i] / np.linalg.norm(n[i]))
    if best is None:
        raise ValueError(f"no facet of the ball's mesh above {list(xy)}")
    return best


def sphere_on_surface(vertices, facets, xy, sphere_radius, clearance=0.0):
    """Height of the centre of a sphere above xy that rests on the mesh's
    facet there (tangent to its plane: z_s + r / n_z), plus `clearance`.
    The mesh is convex, so a sphere tangent to one facet's plane does not
    enter the others."""
    z, n = surface_under(vertices, facets, xy)
    return z + sphere_radius / n[2] + clearance


# --------------------------------------------------------------------------
# The scenario's FEM ball.


def fem_resolution_hint(ball):
    """The FEM mesh's hint: ball.resolution_hint, 0 meaning 0.5 R."""
    return (ball.resolution_hint
            or default_resolution_hint(ball.radius))


def fem_youngs_modulus(scenario):
    """E (Pa): ball.youngs_modulus, or (0) the E whose Hertz sag under W
    equals the inflated ball's ground sag W / (2 pi R p) at ball.pressure
    (modulus_for_sag, inflated.ground_stiffness)."""
    ball = scenario.ball
    if ball.youngs_modulus > 0.0:
        return ball.youngs_modulus
    load = inflated.ball_load(scenario)
    sag = load / inflated.ground_stiffness(ball.radius, ball.pressure)
    return modulus_for_sag(load, ball.radius, sag, ball.poissons_ratio)


def fem_sags(scenario, stance_feet=inflated.STANDING_FEET):
    """(ground sag, foot sag) (m) of the FEM ball by Hertz: the centre's
    drop under W on the ground, and a rigid foot sphere's (radius r_f,
    effective radius R r_f / (R + r_f)) under the robot's weight shared
    by `stance_feet` feet."""
    ball = scenario.ball
    E, nu, R, r = (fem_youngs_modulus(scenario), ball.poissons_ratio,
                   ball.radius, robot.FOOT_RADIUS)
    ground = hertz_sag(inflated.ball_load(scenario), R, E, nu)
    foot = hertz_sag(
        robot.TOTAL_MASS * GRAVITY / stance_feet, R * r / (R + r),
        E, nu)
    return ground, foot


def add_fem_ball(plant, scenario):
    """The FEM ball of `scenario` (add_deformable_ball),
    resting undeformed on the ground: centre at z = R."""
    ball = scenario.ball
    return add_deformable_ball(
        plant, ball.radius, ball.mass, fem_youngs_modulus(scenario),
        ball.poissons_ratio, fem_resolution_hint(ball), ball.friction,
        [*ball.initial_position, ball.radius])
