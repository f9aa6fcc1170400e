"""Peers: the methods users would pick instead, run through the same harness (optional dependencies, the
``peers`` extra). One module per peer, so a reader finds each set-up by its name:

* ``pink`` (:mod:`.pink`): pink's QP differential IK with its collision barrier;
* ``drake-diffik`` (:mod:`.drake_diffik`): Drake's ``DoDifferentialInverseKinematics``;
* ``drake-diffik-collision`` (:mod:`.drake_system`): Drake's ``DifferentialInverseKinematicsSystem``;
* ``drake-ik`` (:mod:`.drake_ik`): Drake's ``InverseKinematics`` per sample;
* ``mink`` (:mod:`.mink`): mink's QP differential IK on MuJoCo kinematics (:mod:`.mjcf` writes the model);

and what they share: :mod:`.substeps` (the 10 ms sub-stepping loop and a position task's target),
:mod:`.drake_plant` (the robot as a Drake plant, its shapes and the obstacles as Drake geometry) and
:mod:`redbench.methods.failures` (counting a library's own failure signals).
"""

PEERS_HINT = "install the peers extra: pip install 'redbench[peers]'"
