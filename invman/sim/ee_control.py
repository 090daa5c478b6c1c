"""ManiSkill's end-effector arm controllers (``pd_ee_delta_pos``, ``pd_ee_delta_pose``) with the hand's
pose in numpy: the same numbers, sooner.

On the CPU simulator ``PDEEPosController.set_action`` (mani-skill 3.0.1, pinned) composes the hand's
pose in the robot's frame out of batched torch quaternions twice (once for an argument the CPU
solver never reads), then one call of pinocchio's IK. Each of those few dozen torch operations on a
1 x 4 tensor costs more to dispatch than to compute, so they were most of a control step
(``bench/bench_step_costs.py`` prints it). Here each is the same float32 operation in the same order
on numpy scalars, and the IK is the same call with the same arguments. IEEE rounds a float32 sum or
product the same on either side, so the joint targets are ManiSkill's bit for bit, with no tolerance
(a ``sim`` test steps both side by side and compares the whole scene at every step). The delta
pose's turn stays ManiSkill's own torch code: numpy's sines and cosines need not round as torch's.

Only the configuration the Panda's two modes have is taken over (``_arm`` checks it: deltas, no
virtual target, no interpolation, normalised actions, the CPU simulator); any other controller, and
the gripper, are ManiSkill's.
"""

from __future__ import annotations

from typing import Any

import numpy as np

_HALF = np.float32(0.5)
_ONE = np.float32(1.0)
_ZERO = np.float32(0.0)

Quaternion = tuple[np.float32, np.float32, np.float32, np.float32]
Vector = tuple[np.float32, np.float32, np.float32]


def _raw_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """``rotation_conversions.quaternion_raw_multiply``, term for term."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def _multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """``quaternion_multiply``: the product with a nonnegative real part."""
    ab = _raw_multiply(a, b)
    return (-ab[0], -ab[1], -ab[2], -ab[3]) if ab[0] < 0 else ab


def _apply(q: Quaternion, point: Vector) -> Vector:
    """``quaternion_apply``: q (0, point) q^-1, the inverse by ``quaternion_invert``'s sign flips."""
    inverse = (q[0], -q[1], -q[2], -q[3])
    out = _raw_multiply(_raw_multiply(q, (_ZERO, *point)), inverse)
    return out[1], out[2], out[3]


def _add(a: Vector, b: Vector) -> Vector:
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


def _float32s(values: np.ndarray) -> Any:
    """The entries as numpy float32 scalars: their arithmetic rounds as torch's float32 tensors' does."""
    return tuple(np.asarray(values, dtype=np.float32))


def hand_at_base(
    root_p: np.ndarray, root_q: np.ndarray, hand_p: np.ndarray, hand_q: np.ndarray
) -> tuple[Vector, Quaternion]:
    """``root.pose.inv() * hand.pose`` (``PDEEPosController.ee_pose_at_base``) from float32 poses."""
    rp, rq, hp, hq = (_float32s(v) for v in (root_p, root_q, hand_p, hand_q))
    # Pose.inv: the conjugate, and the negated position turned by it
    inverse_q: Quaternion = (rq[0], -rq[1], -rq[2], -rq[3])
    inverse_p = _apply(inverse_q, (-rp[0], -rp[1], -rp[2]))
    # Pose.__mul__
    return _add(inverse_p, _apply(inverse_q, hp)), _multiply(inverse_q, hq)


def shifted(delta: Vector, pose_p: Vector, pose_q: Quaternion) -> tuple[Vector, Quaternion]:
    """``Pose.create(delta) * pose`` (``compute_target_pose`` in the root frame): a delta with no turn."""
    identity: Quaternion = (_ONE, _ZERO, _ZERO, _ZERO)
    return _add(delta, _apply(identity, pose_p)), _multiply(identity, pose_q)


def _arm(agent: Any) -> Any | None:
    """The arm controller of the agent's current control mode, where it is one this module takes over."""
    from mani_skill.agents.controllers.pd_ee_pose import (
        PDEEPosController,
        PDEEPosControllerConfig,
        PDEEPoseController,
        PDEEPoseControllerConfig,
    )

    combined = agent.controller
    controllers = getattr(combined, "controllers", None)
    if not isinstance(controllers, dict) or list(controllers) != ["arm", "gripper"]:
        return None
    arm = controllers["arm"]
    config = arm.config
    size = arm.action_space.shape[-1]
    kinds = {
        (PDEEPosController, PDEEPosControllerConfig): "root_translation",
        (PDEEPoseController, PDEEPoseControllerConfig): "root_translation:root_aligned_body_rotation",
    }
    plain = (
        kinds.get((type(arm), type(config))) == config.frame
        and config.use_delta
        and not config.use_target
        and not config.interpolate
        and config.normalize_action
        and combined.action_mapping["arm"] == (0, size)
        and combined.action_mapping["gripper"] == (size, size + 1)
    )
    return arm if plain else None


def set_action(unwrapped: Any, action: Any) -> bool:
    """Set ``action`` on the agent of ``unwrapped`` (a ManiSkill env) as ``_step_action`` would, and say
    so; False where this module does not take the controller over, and nothing is set but a mode switch
    (ManiSkill's own ``_step_action(action)`` then does the rest). After True, ``_step_action(None)``
    runs the physics substeps."""
    import torch
    from mani_skill.agents.controllers.pd_ee_pose import PDEEPoseController

    if unwrapped.gpu_sim_enabled:
        return False
    agent = unwrapped.agent
    values = action
    if isinstance(action, dict):
        if set(action) != {"control_mode", "action"}:
            return False
        if action["control_mode"] != agent.control_mode:  # as _step_action switches
            agent.set_control_mode(action["control_mode"])
            agent.controller.reset()
        values = action["action"]
    arm = _arm(agent)
    if arm is None:
        return False
    flat = values.numpy() if isinstance(values, torch.Tensor) else np.asarray(values)
    size = arm.action_space.shape[-1]
    if flat.size != size + 1 or flat.ndim > 2:
        return False
    flat = np.ascontiguousarray(flat.reshape(size + 1), dtype=np.float32)  # common.to_tensor's float32
    if np.isnan(flat).any():  # BaseAgent.set_action's check
        raise ValueError("Action cannot be NaN. Environment received:", flat)
    if type(arm) is PDEEPoseController:
        _set_pose_action(arm, torch.from_numpy(flat[None, :size]))
    else:
        _set_position_action(arm, flat[:size])
    agent.controller.controllers["gripper"].set_action(torch.from_numpy(flat[None, size:]))
    return True


def _hand_pose_at_base(arm: Any) -> tuple[Vector, Quaternion]:
    root, hand = arm.root_link._objs[0].entity_pose, arm.ee_link._objs[0].entity_pose
    return hand_at_base(root.p, root.q, hand.p, hand.q)


def _set_position_action(arm: Any, action: np.ndarray) -> None:
    """``PDEEPosController.set_action`` for one scene: ``action`` the arm's 3 entries in [-1, 1]."""
    low = arm.action_space_low.numpy()
    high = arm.action_space_high.numpy()
    clipped = np.clip(action, -1, 1)
    scaled = _HALF * (high + low) + _HALF * (high - low) * clipped  # gym_utils.clip_and_scale_action
    here_p, here_q = _hand_pose_at_base(arm)
    delta: Vector = (np.float32(scaled[0]), np.float32(scaled[1]), np.float32(scaled[2]))
    target_p, target_q = shifted(delta, here_p, here_q)
    _drive_to(arm, _pose(target_p, target_q))


def _set_pose_action(arm: Any, action: Any) -> None:
    """``PDEEPoseController.set_action`` for one scene: ManiSkill's own scaling and turn (sines and
    cosines, which numpy need not round as torch does); the hand's pose in numpy."""
    scaled = arm._preprocess_action(action)
    target = arm.compute_target_pose(_pose(*_hand_pose_at_base(arm)), scaled)
    _drive_to(arm, target)


def _pose(p: Vector, q: Quaternion) -> Any:
    """ManiSkill's batched ``Pose`` of one float32 position and quaternion."""
    import torch
    from mani_skill.utils.structs import Pose

    return Pose.create_from_pq(
        torch.from_numpy(np.array([p], dtype=np.float32)), torch.from_numpy(np.array([q], dtype=np.float32))
    )


def _drive_to(arm: Any, target: Any) -> None:
    """The rest of ``set_action``: the target pose kept (ManiSkill's tools read it), pinocchio's IK from
    the joints now (the same call as ``Kinematics.compute_ik`` on the CPU), the joints' drive targets
    (the start where IK fails)."""
    import sapien
    import torch

    arm._step = 0
    qpos = arm.articulation._objs[0].qpos  # float32, the articulation's active joints
    start = torch.from_numpy(qpos[None, :])[..., arm.active_joint_indices]
    arm._start_qpos = start
    arm._target_pose = target
    kinematics = arm.kinematics
    result, success, _ = kinematics.pmodel.compute_inverse_kinematics(
        kinematics.end_link_idx,
        sapien.Pose(target.p[0].numpy(), target.q[0].numpy()),
        initial_qpos=qpos[kinematics.pmodel_active_joint_indices.numpy()],
        active_qmask=kinematics.qmask,
        max_iterations=100,
    )
    if success:
        targets = np.asarray(result, dtype=np.float64)[kinematics.pmodel_controlled_joint_indices.numpy()]
        arm._target_qpos = torch.from_numpy(targets.astype(np.float32)[None, :])
    else:
        arm._target_qpos = start
    values = arm._target_qpos.numpy()[0]
    for i, joint in enumerate(arm.joints):  # Articulation.set_joint_drive_targets on the CPU
        joint._objs[0].drive_target = values[i : i + 1]
