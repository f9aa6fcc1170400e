"""A minimal reproduction, for mink's maintainers, of how mink 1.3.0's CollisionAvoidanceLimit bounds a step.

One slide joint along x carries a sphere (radius 10 mm) towards a plane 40 mm away; the minimum distance is
5 mm, mink's default, so the remaining margin is d − d_min = 35 mm. A frame task pulls the sphere 1 m along x
and a VelocityLimit allows 10 m/s. mink's solve_ik solves for the displacement Δq (VelocityLimit bounds it by
v_max·dt); its CollisionAvoidanceLimit bounds the normal displacement by gain·(d − d_min)/dt. The docstring's
gain "determines how fast the geoms are allowed to move towards each other at each iteration", in (0, 1]: a
step would close at most gain·(d − d_min) = 0.85 × 35 mm = 29.75 mm. At dt = 10 ms the bound is 100 times
that, and the step the QP returns is the velocity limit's 100 mm: the sphere passes the plane in one step.

Run: python scripts/mink-collision-bound.py (needs mink and mujoco only). Prints, per dt, the collision row's
bound, the docstring's bound, the displacement of one solve_ik step, and the signed distance after it.
"""

from importlib.metadata import version

import mink
import mujoco
import numpy as np

MJCF = """
<mujoco>
  <worldbody>
    <body name="wall" mocap="true">  <!-- mink leaves out the pairs of a body and its weld parent: not the world -->
      <geom name="plane" type="plane" size="1 1 0.01" pos="0.05 0 0" zaxis="-1 0 0"/>
    </body>
    <body name="slider">
      <joint name="x" type="slide" axis="1 0 0" range="-2 2"/>
      <geom name="ball" type="sphere" size="0.01" mass="1"/>
      <site name="tip"/>
    </body>
  </worldbody>
</mujoco>
"""
GAIN, D_MIN, DETECTION = 0.85, 0.005, 0.1  # mink's default gain and minimum distance; the plane within detection


def one_step(dt: float) -> tuple[float, float, float, float]:
    """(collision row's bound on the normal displacement, the docstring's gain·(d − d_min), the displacement
    of one solve_ik step, the signed distance after it), all in m."""
    model = mujoco.MjModel.from_xml_string(MJCF)
    configuration = mink.Configuration(model, np.zeros(1))
    task = mink.FrameTask("tip", "site", position_cost=1.0, orientation_cost=0.0)
    task.set_target(mink.SE3.from_translation(np.array([1.0, 0.0, 0.0])))
    collision = mink.CollisionAvoidanceLimit(model, [(["ball"], ["plane"])], gain=GAIN,
                                             minimum_distance_from_collisions=D_MIN,
                                             collision_detection_distance=DETECTION)
    limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, {"x": 10.0}), collision]
    distance = mujoco.mj_geomDistance(model, configuration.data, 0, 1, DETECTION, np.zeros(6))
    bound = float(collision.compute_qp_inequalities(configuration, dt).h[0])
    velocity = mink.solve_ik(configuration, [task], dt, "daqp", limits=limits)
    configuration.integrate_inplace(velocity, dt)
    after = mujoco.mj_geomDistance(model, configuration.data, 0, 1, DETECTION, np.zeros(6))
    return bound, GAIN * (distance - D_MIN), float(velocity[0] * dt), float(after)


if __name__ == "__main__":
    print(f"mink {version('mink')}, mujoco {mujoco.__version__}: sphere 40 mm from a plane, "
          f"d_min {D_MIN * 1e3:g} mm, gain {GAIN}")
    for dt in (1.0, 0.1, 0.01):
        bound, documented, step, after = one_step(dt)
        print(f"dt = {dt:g} s: row bound {bound * 1e3:.2f} mm, docstring's bound {documented * 1e3:.2f} mm, "
              f"step {step * 1e3:.2f} mm, distance after {after * 1e3:.2f} mm")
