"""The benchmark's plain-Python baseline: a dual-arm environment written with PyPI's `mujoco`
bindings and numpy, stepping the same scene (our generated MJCF) with the same 1 kHz law as
the Rust controller's defaults (src/control/): per arm τ = Jᵀ(K Δx − D ẋ) + Nᵀ τ_posture +
τ_limits + qfrc_bias with K saturated (eq. 14) and scaled by β (eq. 15), Δx saturated so that
|D⁻¹KΔx| ≤ v_max (eq. 9) and |KΔx| ≤ F_max, D = 2√K (the paper's), the arm's block of M read
each step as the Rust state does (Λ = (J M⁻¹ Jᵀ)⁻¹ is not formed: like the Rust law, the
paper's damping and the default kinematic projector do not use it), the kinematic nullspace
projector, the joint-limit repulsion, torque clamping and the torque-rate limit; the coupling
(eq. 16–17) between the arms, regulated by β. Only the isotropic stiffness the environments
use is implemented (K = k I).

PyPI's `mujoco` is a newer MuJoCo than Debian's 2.2.2 (the version is printed), so the
trajectories differ in detail; the point is the cost of the same work done from Python.
"""

from __future__ import annotations

import re

import numpy as np

# Parameters (the Rust defaults, src/control/ and src/robot/panda.rs).
K_LIN, K_ANG = 600.0, 30.0
V_MAX, F_MAX = np.sqrt(600.0) * 0.05 / 2, 30.0
W_MAX, T_MAX = np.sqrt(30.0) * 0.15 / 2, 4.5
NULL_K, NULL_D = 10.0, 2 * np.sqrt(10.0)
TORQUE_MAX = np.array([87, 87, 87, 87, 12, 12, 12], float)
RATE_MAX = 1000.0  # Nm/s
Q_RANGE = np.array(
    [[-2.8973, 2.8973], [-1.7628, 1.7628], [-2.8973, 2.8973], [-3.0718, -0.0698],
     [-2.8973, 2.8973], [-0.0175, 3.7525], [-2.8973, 2.8973]]
)
REP_MARGIN, REP_GAIN, REP_LEN, REP_MAX = 0.1, 4.0, 0.05, 5.0
K_C = 800.0
C_MAX_ERR = 0.05


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def orientation_error(goal, cur):
    """Axis-angle of goal · cur⁻¹ on the short hemisphere."""
    rel = quat_mul(goal, cur * np.array([1, -1, -1, -1]))
    if rel[0] < 0:
        rel = -rel
    s = np.linalg.norm(rel[1:])
    if s < 1e-12:
        return np.zeros(3)
    return rel[1:] / s * 2 * np.arctan2(s, rel[0])


def block(k_nominal, v_max, f_max, beta, dx, vel):
    """Eq. 14, 15, 9 and the paper's damping (ζ = 1) for an isotropic block: the wrench
    K Δx − D ẋ, with Δx shrunk until both the speed it drives, |D⁻¹KΔx|, is at most v_max and
    the static force |KΔx| at most F_max (the library's default "norm" saturation)."""
    k = min(k_nominal, (f_max / (2 * v_max)) ** 2) * beta
    d = 2 * np.sqrt(k)
    n = np.linalg.norm(dx)
    if k > 0 and n > 0:
        dx = dx * min(1.0, v_max * d / (k * n), f_max / (k * n))
    return k * dx - d * vel


def loadable(mujoco, xml: str) -> tuple[str, list[str]]:
    """Our MJCF with the attributes the installed MuJoCo no longer knows taken out (MuJoCo 4
    dropped geom `solmix`, which our foam pads use), and their names."""
    removed = []
    for _ in range(20):
        try:
            mujoco.MjModel.from_xml_string(xml)
            return xml, removed
        except ValueError as e:
            m = re.search(r"unrecognized attribute: '(\w+)'", str(e))
            if not m:
                raise
            removed.append(m.group(1))
            xml = re.sub(r'\s%s="[^"]*"' % m.group(1), "", xml)
    raise ValueError(f"the scene does not load in MuJoCo {mujoco.__version__}")


class NumpyDualArmEnv:
    """The same scene stepped from Python: `step(action16, beta=(1, 1))` runs the control
    cycles of one 30 Hz policy step."""

    def __init__(self, mujoco, xml: str, coupled: bool = True, rate_hz: float = 30.0):
        self.mj = mujoco
        xml, self.removed = loadable(mujoco, xml)
        self.m = mujoco.MjModel.from_xml_string(xml)
        self.d = mujoco.MjData(self.m)
        key = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_KEY, "ready")
        mujoco.mj_resetDataKeyframe(self.m, self.d, key)
        mujoco.mj_forward(self.m, self.d)
        self.coupled, self.period = coupled, 1.0 / rate_hz
        self.arms = []
        for side in ("left", "right"):
            jid = [mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_JOINT, f"{side}_joint{i}") for i in range(1, 8)]
            aid = [mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{side}_motor{i}") for i in range(1, 8)]
            site = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_SITE, f"{side}_ee")
            self.arms.append({
                "qadr": np.array([self.m.jnt_qposadr[j] for j in jid]),
                "dadr": np.array([self.m.jnt_dofadr[j] for j in jid]),
                "act": np.array(aid), "site": site, "last": None,
            })
        self.jacp = np.zeros((3, self.m.nv))
        self.jacr = np.zeros((3, self.m.nv))
        self.full_m = np.zeros((self.m.nv, self.m.nv))
        self.t = 0.0
        self.next_tick = 0.0
        self.cycles = 0
        self.goal = [None, None]

    def _state(self, a):
        mj, m, d = self.mj, self.m, self.d
        mj.mj_jacSite(m, d, self.jacp, self.jacr, a["site"])
        dof = a["dadr"]
        jac = np.vstack([self.jacp[:, dof], self.jacr[:, dof]])
        mass = self.full_m[np.ix_(dof, dof)]
        q, dq = d.qpos[a["qadr"]], d.qvel[dof]
        pos = d.site_xpos[a["site"]].copy()
        quat = np.zeros(4)
        mj.mju_mat2Quat(quat, d.site_xmat[a["site"]])
        return {"q": q, "dq": dq, "jac": jac, "pos": pos, "quat": quat, "twist": jac @ dq,
                "mass": mass, "bias": d.qfrc_bias[dof]}

    def _torque(self, s, goal, beta, q_null, f_couple):
        pos, quat, g = goal
        f = block(K_LIN, V_MAX, F_MAX, beta, pos - s["pos"], s["twist"][:3])
        mom = block(K_ANG, W_MAX, T_MAX, beta, orientation_error(quat, s["quat"]), s["twist"][3:])
        posture = (q_null - s["q"]) * NULL_K - s["dq"] * NULL_D
        # The kinematic projector I − Jᵀ (J Jᵀ)⁻¹ J (the library's default).
        jac = s["jac"]
        n_t = np.eye(7) - jac.T @ np.linalg.solve(jac @ jac.T, jac)
        lo, hi = Q_RANGE[:, 0], Q_RANGE[:, 1]
        push = lambda depth: np.where(depth > 0, np.minimum(REP_GAIN * (np.exp(np.maximum(depth, 0) / REP_LEN) - 1), REP_MAX), 0.0)
        rep = push(lo + REP_MARGIN - s["q"]) - push(s["q"] - (hi - REP_MARGIN))
        wrench = np.concatenate([f + f_couple, mom])
        return s["jac"].T @ wrench + n_t @ posture + rep + s["bias"]

    def step(self, action, beta=(1.0, 1.0)):
        mj, m, d = self.mj, self.m, self.d
        a = np.asarray(action, float)
        goals = [(a[0:3], a[3:7] / np.linalg.norm(a[3:7]), a[7]), (a[8:11], a[11:15] / np.linalg.norm(a[11:15]), a[15])]
        # The posture spring at the posture of the tick, as the Rust session does.
        q_null = [d.qpos[arm["qadr"]].copy() for arm in self.arms]
        desired_rel = goals[1][0] - goals[0][0]
        self.next_tick += self.period
        dt = m.opt.timestep
        while True:
            mj.mj_step1(m, d)
            # The dense inertia: mj_fullM(m, dst, qM) up to MuJoCo 3, mj_fullM(m, d, dst) in 4.
            if hasattr(d, "qM"):
                mj.mj_fullM(m, self.full_m, d.qM)
            else:
                mj.mj_fullM(m, d, self.full_m)
            states = [self._state(arm) for arm in self.arms]
            fc = [np.zeros(3), np.zeros(3)]
            if self.coupled:
                # K_c = 800 N/m is at its own saturation (the limits are made from it), then
                # regulated by the smaller β (eq. 15; the library's default).
                k = K_C * min(beta)
                err = states[1]["pos"] - states[0]["pos"] - desired_rel
                dmp = 2 * np.sqrt(k)
                n = np.linalg.norm(err)
                # Eq. 9 for the coupling: |Δ| ≤ 2 v_max / √k = 0.05 m · √(K_c / k).
                if k > 0 and n > C_MAX_ERR * np.sqrt(K_C / k):
                    err = err * (C_MAX_ERR * np.sqrt(K_C / k) / n)
                fl = k * err + dmp * (states[1]["twist"][:3] - states[0]["twist"][:3])
                fc = [fl, -fl]
            for i, arm in enumerate(self.arms):
                tau = self._torque(states[i], goals[i], beta[i], q_null[i], fc[i])
                tau = np.clip(tau, -TORQUE_MAX, TORQUE_MAX)
                if arm["last"] is not None:
                    step = RATE_MAX * dt
                    tau = arm["last"] + np.clip(tau - arm["last"], -step, step)
                arm["last"] = tau
                d.ctrl[arm["act"]] = tau
            mj.mj_step2(m, d)
            self.cycles += 1
            t = self.cycles * dt
            if t + 0.5 * dt >= self.next_tick:
                break
        return np.concatenate([states[0]["pos"], states[0]["quat"], [0.0], states[1]["pos"], states[1]["quat"], [0.0]])
