"""MuJoCo on chimney's braced-robot task, for benches/engines.rs (issue 19).

Reads the task chimney wrote (its URDF, the settled state, the servo springs, the
walls) and runs the same model in MuJoCo: the URDF loaded directly, the body on a
free joint, each servo a position actuator tau = clamp(k (q* - q) - b qdot, +-tau_max)
held at chimney's rests, the walls planes with the walls' friction, elliptic cones and
impratio 100 (MuJoCo's advice against slip under large tangential loads), dt as
chimney's. After a settle, times `steps` steps in one `mj_step(nstep=)` call (no
Python in the loop) and prints one JSON line per variant: steps/s, the total normal
force, the body's height change and creep.

Variants (measured here on the brace, 10 s):
- "holding": contacts as stiff as MuJoCo allows at this dt (solref timeconst 2 dt)
  and 3 noslip iterations: normal force within 0.3 % of chimney's, no creep;
- "defaults": MuJoCo's default contacts (solref 0.02 s): 5 % less normal force (the
  feet sink into the soft contacts), the body creeping down 0.18 mm/s; without noslip
  at the stiffest contacts it still creeps 0.04 mm/s.

Usage: python mujoco_brace.py task.json
"""

import json
import re
import sys
import time

import mujoco
import numpy as np


def quat_from_z(n):
    """A quaternion (w, x, y, z) turning local z onto unit vector n."""
    z = np.array([0.0, 0.0, 1.0])
    n = np.asarray(n, float) / np.linalg.norm(n)
    c = float(np.dot(z, n))
    if c < -0.999999:
        return [0.0, 1.0, 0.0, 0.0]
    a = np.cross(z, n)
    q = np.array([1.0 + c, a[0], a[1], a[2]])
    return list(q / np.linalg.norm(q))


def build(task, variant):
    urdf = open(task["urdf"]).read()
    tag = '<mujoco><compiler discardvisual="true" fusestatic="false" balanceinertia="false" strippath="false"/></mujoco>'
    urdf = re.sub(r"(<robot[^>]*>)", r"\1" + tag, urdf, count=1)
    spec = mujoco.MjSpec.from_string(urdf)
    spec.option.timestep = task["dt"]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 100.0
    spec.option.gravity = [0.0, 0.0, -task["gravity"]]
    body = spec.body(task["body_link"])
    body.add_freejoint()
    mu = max(w["mu"] for w in task["walls"])
    for g in spec.geoms:
        g.contype = 1
        g.conaffinity = 2
        g.friction = [mu, 0.005, 0.0001]
    for w in task["walls"]:
        spec.worldbody.add_geom(
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0.0, 0.0, 1.0],
            pos=w["point"],
            quat=quat_from_z(w["normal"]),
            contype=2,
            conaffinity=1,
            friction=[w["mu"], 0.005, 0.0001],
        )
    for j in task["joints"]:
        spec.joint(j["name"]).damping = [0.0, 0.0, 0.0]
        spec.add_actuator(
            name=j["name"],
            target=j["name"],
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[j["k"]] + [0.0] * 9,
            biasprm=[0.0, -j["k"], -j["b"]] + [0.0] * 7,
            forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            forcerange=[-j["tau_max"], j["tau_max"]],
        )
    m = spec.compile()
    if variant == "holding":
        m.geom_solref[:] = (2.0 * task["dt"], 1.0)
        m.opt.noslip_iterations = 3
    return m


def normal_force(m, d):
    f = np.zeros(6)
    total = 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, f)
        total += f[0]
    return total


def run(task, variant):
    m = build(task, variant)
    d = mujoco.MjData(m)
    # The free joint: position, then quaternion (w, x, y, z).
    d.qpos[0:3] = task["body_position"]
    d.qpos[3:7] = task["body_quaternion_wxyz"]
    for j in task["joints"]:
        d.qpos[m.joint(j["name"]).qposadr[0]] = j["q"]
        d.ctrl[m.actuator(j["name"]).id] = j["rest"]
    mujoco.mj_forward(m, d)
    mujoco.mj_step(m, d, nstep=int(task["settle_steps"]))
    z0 = float(d.qpos[2])
    steps = int(task["steps"])
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=steps)
    wall = time.perf_counter() - t0
    z1 = float(d.qpos[2])
    return {
        "engine": "mujoco " + mujoco.__version__ + " (" + variant + ")",
        "steps_per_s": steps / wall,
        "normal_force": normal_force(m, d),
        "dz": z1 - z0,
        "creep_speed": abs(z1 - z0) / (steps * task["dt"]),
        "dof": int(m.nv),
        "contacts": int(d.ncon),
    }


def main():
    task = json.load(open(sys.argv[1]))
    for variant in ["holding", "defaults"]:
        print(json.dumps(run(task, variant)), flush=True)


if __name__ == "__main__":
    main()
