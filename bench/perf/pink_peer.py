"""pink's ``solve_ik`` timed the way ``redbench perf`` times a method's step, for the QP IK's ratio.

Set up as the QP IK is: a FrameTask on the task frame (position cost 1, orientation cost 0, the
position task of the scene), a PostureTask to q0 with a small cost (1e-3), pink's configuration
limits, the same solver, and, with ``barriers``, pink's ``SelfCollisionBarrier`` over the scene's
collision pairs (the robot–obstacle pairs of the problem's geometry model; d_min = the QP's d_s).
One step: set the target, ``solve_ik``, integrate, ``Configuration.update`` (FK and distances).
pink is optional: without it the comparison is reported as not measured.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin


def pink_available() -> bool:
    try:
        import pink  # noqa: F401
    except ImportError:
        return False
    return True


def pink_step_times(problem, solver: str, barriers: bool, d_safety: float, rounds: int) -> list[int]:
    """ns per step of pink on ``problem`` (positions tasks), after one warm-up pass."""
    import pink
    from pink.barriers import SelfCollisionBarrier
    from pink.tasks import FrameTask, PostureTask

    robot, dm = problem.robot, problem.distance_model
    samples = problem.samples
    frame = robot.model.frames[robot.task_frame_id].name
    times: list[int] = []
    for round_ in range(rounds + 1):
        geometry_data = pin.GeometryData(dm.geometry)
        config = pink.Configuration(robot.model, robot.model.createData(), np.array(problem.q0, float),
                                    collision_model=dm.geometry, collision_data=geometry_data)
        cost = [1.0, 1.0, 0.0] if problem.task_space == "xy" else 1.0  # a planar task: z is free
        task = FrameTask(frame, position_cost=cost, orientation_cost=0.0)
        posture = PostureTask(cost=1e-3)
        posture.set_target(np.array(problem.q0, float))
        rotation = config.get_transform_frame_to_world(frame).rotation.copy()
        barrier_list = [SelfCollisionBarrier(n_collision_pairs=len(dm.geometry.collisionPairs), gain=1.0,
                                             safe_displacement_gain=1.0, d_min=d_safety)] if barriers else None
        for k in range(1, len(samples)):
            dt = float(samples.times[k] - samples.times[k - 1])
            start = time.perf_counter_ns()
            task.set_target(pin.SE3(rotation, samples.points[k]))
            v = pink.solve_ik(config, [task, posture], dt, solver=solver, barriers=barrier_list, safety_break=False)
            config.update(config.integrate(v, dt))
            elapsed = time.perf_counter_ns() - start
            if round_:
                times.append(elapsed)
    return times
