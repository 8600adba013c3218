"""PyBullet on chimney's braced-robot task, for benches/engines.rs (issue 19).

The same task file as mujoco_brace.py: the URDF loaded with its inertias, the base
free, the walls planes with their friction, each servo tau = clamp(k (q* - q) -
b qdot, +-tau_max) applied as a joint torque every step (PyBullet's own position
control is not this law; its default velocity motors are switched off), dt as
chimney's. Prints one JSON line: steps/s of `stepSimulation` alone, and of the loop
with the servo law in Python, the total normal force, the body's creep.

Usage: python pybullet_brace.py task.json
"""

import json
import sys
import time

import numpy as np
import pybullet as p


def main():
    task = json.load(open(sys.argv[1]))
    p.connect(p.DIRECT)
    p.setGravity(0, 0, -task["gravity"])
    p.setTimeStep(task["dt"])
    w, x, y, z = task["body_quaternion_wxyz"]
    robot = p.loadURDF(task["urdf"], task["body_position"], [x, y, z, w], flags=p.URDF_USE_INERTIA_FROM_FILE)
    walls = []
    for wall in task["walls"]:
        col = p.createCollisionShape(p.GEOM_PLANE, planeNormal=wall["normal"])
        body = p.createMultiBody(0, col, basePosition=wall["point"])
        p.changeDynamics(body, -1, lateralFriction=wall["mu"])
        walls.append(body)
    mu = max(wall["mu"] for wall in task["walls"])
    names = {p.getJointInfo(robot, i)[1].decode(): i for i in range(p.getNumJoints(robot))}
    for i in range(-1, p.getNumJoints(robot)):
        p.changeDynamics(robot, i, lateralFriction=mu, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0)
    idx = [names[j["name"]] for j in task["joints"]]
    for j, i in zip(task["joints"], idx):
        p.resetJointState(robot, i, j["q"])
    p.setJointMotorControlArray(robot, idx, p.VELOCITY_CONTROL, forces=[0.0] * len(idx))
    k = np.array([j["k"] for j in task["joints"]])
    b = np.array([j["b"] for j in task["joints"]])
    rest = np.array([j["rest"] for j in task["joints"]])
    tau_max = np.array([j["tau_max"] for j in task["joints"]])

    def servo():
        s = p.getJointStates(robot, idx)
        q = np.array([x[0] for x in s])
        qd = np.array([x[1] for x in s])
        tau = np.clip(k * (rest - q) - b * qd, -tau_max, tau_max)
        p.setJointMotorControlArray(robot, idx, p.TORQUE_CONTROL, forces=tau.tolist())

    for _ in range(int(task["settle_steps"])):
        servo()
        p.stepSimulation()
    z0 = p.getBasePositionAndOrientation(robot)[0][2]
    steps = int(task["steps"])
    stepping = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        servo()
        t1 = time.perf_counter()
        p.stepSimulation()
        stepping += time.perf_counter() - t1
    wall = time.perf_counter() - t0
    z1 = p.getBasePositionAndOrientation(robot)[0][2]
    normal = sum(c[9] for wall_body in walls for c in p.getContactPoints(bodyA=robot, bodyB=wall_body))
    print(json.dumps({
        "engine": "pybullet (stepSimulation only)",
        "steps_per_s": steps / stepping,
        "loop_steps_per_s": steps / wall,
        "normal_force": normal,
        "dz": z1 - z0,
        "creep_speed": abs(z1 - z0) / (steps * task["dt"]),
    }), flush=True)


if __name__ == "__main__":
    main()
