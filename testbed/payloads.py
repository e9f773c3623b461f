"""Payloads a person mounts on the link and takes off again: the rig's dynamic modes.

The model file holds payload bodies ``payload_1`` .. ``payload_N`` (models/actuator.xml:
steel discs on free joints, parked on a shelf by gravity compensation) and, for each,
a weld ``payload_k_mount`` that holds it on the link with its centre at the model's
``payload_mount`` site (models/arm2.xml: the tip flange of link 2), or, without that
site, at 0.10 m from the axis along the link (models/actuator.xml).  A *mode* is an index into a list of masses (kg); mass 0 means nothing
mounted, any other mass takes the next payload body, whose mass is set to it (its
inertia scaled with it).  Mounting a payload puts it on the link's mount point
moving with the link (position, orientation, velocity), switches its gravity
compensation off and its weld on: the load's state is untouched, so a mount at rest
leaves the load at rest, and a mount in motion adds only the payload's own kinetic
energy, as a hand that brings it along would.  Taking it off parks it again.

:class:`PayloadRack` is the rig's handle on this (``Rig.payloads``);
:class:`PayloadSchedule` is a seeded, immutable plan of changes over a run that
:func:`testbed.loop.run` carries out and records as ground truth (``Trajectory.mode``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import mujoco

__all__ = ["MOUNT_RADIUS", "PayloadError", "PayloadRack", "PayloadSchedule", "check_masses"]

#: m: where a mounted payload's centre sits, from the axis along the link, in a model
#: without a ``payload_mount`` site (actuator.xml).
MOUNT_RADIUS = 0.10
#: The site where a mounted payload's centre sits, when the model has it (arm2.xml).
MOUNT_SITE = "payload_mount"


class PayloadError(ValueError):
    """A payload list or schedule the rig cannot carry out."""


def check_masses(masses, slots: int | None = None) -> tuple[float, ...]:
    """The mode masses (kg) as a tuple, refused (one line) when one is negative, not
    finite, repeated, or when more non-zero masses are asked than ``slots`` bodies."""
    try:
        out = tuple(float(m) for m in masses)
    except (TypeError, ValueError):
        raise PayloadError(f"payload masses must be numbers in kg, got {masses!r}") from None
    if len(out) < 1:
        raise PayloadError("give at least one payload mass (kg), e.g. 0,0.3,0.6")
    for m in out:
        if not (math.isfinite(m) and m >= 0):
            raise PayloadError(f"payload mass {m!r} kg: masses must be finite and >= 0")
    if len(set(out)) != len(out):
        raise PayloadError(f"payload masses {list(out)} repeat a value: each mode needs its own mass")
    heavy = sum(1 for m in out if m > 0)
    if slots is not None and heavy > slots:
        raise PayloadError(f"{heavy} non-zero payload masses asked but the model holds {slots} payload "
                           "bodies (payload_1 ..): use fewer, or add bodies to the model file")
    return out


@dataclass(frozen=True)
class _Slot:
    body: int
    qpos: int  # first of 7
    dof: int  # first of 6
    eq: int
    mass0: float
    inertia0: tuple[float, float, float]
    park: tuple[float, ...]  # qpos0 pose (7)


class PayloadRack:
    """The payload bodies of a model and which of them is mounted.

    ``configure(masses)`` sets the modes (kg per mode); ``select(mode)`` mounts that
    mode's payload at once (taking off the one before); ``mode`` is the mode now
    (ground truth).  ``mgr(mode)`` and ``inertia(mode)`` are the load's m g r (N m)
    and inertia about the axis (kg m^2) with that payload, in closed form.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, load_body: int,
                 link_mgr, link_inertia, joints=None) -> None:
        import mujoco

        self._m, self._d, self._load = model, data, load_body
        self._link_mgrs = tuple(float(x) for x in np.atleast_1d(link_mgr))
        self._link_mgr, self._link_inertia = self._link_mgrs[0], link_inertia
        self._g = float(np.linalg.norm(model.opt.gravity))
        self._site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, MOUNT_SITE)
        #: m: the mount's distance from each joint's axis with the data's pose (qpos0 when
        #: the rig builds the rack), one per load-joint id of ``joints``
        self.arms = self._mount_arms(joints) if self._site >= 0 else (MOUNT_RADIUS,)
        if len(self.arms) != len(self._link_mgrs):
            raise PayloadError(f"{len(self._link_mgrs)} joints' m g r for {len(self.arms)} mount levers")
        self._slots = tuple(self._find_slots(model))
        self.masses: tuple[float, ...] = (0.0,)
        self._slot_of: tuple[int | None, ...] = (None,)
        self.mode = 0

    @staticmethod
    def _find_slots(m: mujoco.MjModel):
        import mujoco  # here, not at the top: check_masses serves argument parsing without MuJoCo

        k = 1
        while True:
            body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"payload_{k}")
            joint = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"payload_{k}_joint")
            eq = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"payload_{k}_mount")
            if min(body, joint, eq) < 0:
                return
            qpos = int(m.jnt_qposadr[joint])
            yield _Slot(body, qpos, int(m.jnt_dofadr[joint]), eq, float(m.body_mass[body]),
                        tuple(float(x) for x in m.body_inertia[body]), tuple(float(x) for x in m.qpos0[qpos:qpos + 7]))
            k += 1

    def _mount_arms(self, joints) -> tuple[float, ...]:
        """Distance (m) of the mount site from each joint's axis, perpendicular to it."""
        import mujoco

        m, d = self._m, self._d
        mujoco.mj_kinematics(m, d)
        out = []
        for jnt in joints:
            a, r = d.xaxis[jnt], d.site_xpos[self._site] - d.xanchor[jnt]
            out.append(float(np.linalg.norm(r - np.dot(r, a) * a)))
        return tuple(out)

    @property
    def slots(self) -> int:
        """How many payload bodies the model holds."""
        return len(self._slots)

    def configure(self, masses) -> None:
        """Modes = ``masses`` (kg); non-zero masses go to payload_1, payload_2, .. in order.
        Takes every payload off and selects mode 0; the data are left at qpos0, so
        call it before ``Rig.reset``."""
        masses = check_masses(masses, self.slots)
        m = self._m
        slot_of, k = [], 0
        for mass in masses:
            if mass > 0:
                s = self._slots[k]
                m.body_mass[s.body] = mass
                m.body_inertia[s.body] = np.asarray(s.inertia0) * (mass / s.mass0)
                slot_of.append(k)
                k += 1
            else:
                slot_of.append(None)
        self.masses, self._slot_of = masses, tuple(slot_of)
        # constants that follow the masses (body_subtreemass, the solver's invweight0);
        # mj_setConst leaves data at qpos0: configure before a reset
        import mujoco

        mujoco.mj_setConst(m, self._d)
        self.take_off_all()
        self.mode = 0

    def mgrs(self, mode: int | None = None) -> list[float]:
        """m g r about each joint of everything it carries, payload included, N m
        (``mode`` None: the mounted one); one per joint."""
        mass = self.masses[self.mode if mode is None else mode]
        return [link + mass * self._g * arm for link, arm in zip(self._link_mgrs, self.arms)]

    def added_mgrs(self, mode: int | None = None) -> list[float]:
        """The payload's own m g r about each joint, N m (0 for a mass of 0)."""
        mass = self.masses[self.mode if mode is None else mode]
        return [mass * self._g * arm for arm in self.arms]

    def mgr(self, mode: int | None = None):
        """m g r of link and payload, N m (``mode`` None: the mounted one); per joint
        (shape (n,)) for n > 1."""
        out = self.mgrs(mode)
        return out[0] if len(out) == 1 else np.array(out)

    def added_mgr(self, mode: int | None = None):
        """The payload's own m g r, N m (0 for a mass of 0); per joint for n > 1."""
        out = self.added_mgrs(mode)
        return out[0] if len(out) == 1 else np.array(out)

    def inertia(self, mode: int | None = None) -> float:
        """Load inertia about the axis with the payload, kg m^2 (parallel axes)."""
        if len(self.arms) != 1 or self._site >= 0:
            raise PayloadError("PayloadRack.inertia is the 1-DOF load's inertia about its axis; an n-joint "
                               "load's inertia depends on the pose (use mujoco.mj_fullM)")
        k = self.mode if mode is None else mode
        slot = self._slot_of[k]
        if slot is None:
            return self._link_inertia
        s = self._slots[slot]
        own = float(self._m.body_inertia[s.body][1])  # about the disc's axis, parallel to the hinge
        return self._link_inertia + self.masses[k] * MOUNT_RADIUS ** 2 + own

    def take_off_all(self) -> None:
        """Park every payload (weld off, gravity compensation on, at rest on its shelf)."""
        m, d = self._m, self._d
        for s in self._slots:
            d.eq_active[s.eq] = 0
            m.body_gravcomp[s.body] = 1.0
            d.qpos[s.qpos:s.qpos + 7] = s.park
            d.qvel[s.dof:s.dof + 6] = 0.0

    def select(self, mode: int) -> None:
        """Mount mode ``mode``'s payload now, moving with the link (see module doc)."""
        if not (isinstance(mode, (int, np.integer)) and 0 <= mode < len(self.masses)):
            raise PayloadError(f"mode {mode!r} is not an index into the payload masses {list(self.masses)}")
        self.take_off_all()
        self.mode = int(mode)
        slot = self._slot_of[self.mode]
        if slot is None:
            return
        import mujoco

        m, d, s = self._m, self._d, self._slots[slot]
        mujoco.mj_kinematics(m, d)
        R = d.xmat[self._load].reshape(3, 3)
        origin = d.xpos[self._load]
        if self._site >= 0:  # the weld's relpose puts the payload's centre on the site
            p = d.site_xpos[self._site].copy()
        else:
            p = origin + R[:, 2] * -MOUNT_RADIUS  # the link's -z, as the weld's relpose
        d.qpos[s.qpos:s.qpos + 3] = p
        d.qpos[s.qpos + 3:s.qpos + 7] = d.xquat[self._load]
        omega = np.zeros(6)
        # (angular, linear) velocity of the body frame's origin, world orientation
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, self._load, omega, 0)
        w = omega[:3]
        d.qvel[s.dof:s.dof + 3] = omega[3:] + np.cross(w, p - origin)
        d.qvel[s.dof + 3:s.dof + 6] = R.T @ w  # a free joint's angular velocity is in its body frame
        m.body_gravcomp[s.body] = 0.0
        d.eq_active[s.eq] = 1


@dataclass(frozen=True)
class PayloadSchedule:
    """Which mode is on when: ``initial`` mode from t = 0, then ``modes[i]`` from
    ``times[i]`` (s, increasing).  ``masses``: kg per mode (mass 0: nothing mounted)."""

    masses: tuple[float, ...]
    initial: int = 0
    times: tuple[float, ...] = ()
    modes: tuple[int, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "masses", check_masses(self.masses))
        K = len(self.masses)
        if len(self.times) != len(self.modes):
            raise PayloadError("a payload schedule needs one mode per switch time")
        if any(not (0 <= k < K) for k in (self.initial, *self.modes)):
            raise PayloadError(f"schedule modes must index the {K} masses")
        if any(not b > a for a, b in zip(self.times, self.times[1:])) or any(t <= 0 for t in self.times):
            raise PayloadError("switch times must be positive and increasing (s)")

    @classmethod
    def random(cls, masses, switches: int, duration: float, rng: np.random.Generator, *,
               min_dwell: float = 3.0, margin: float = 1.0) -> "PayloadSchedule":
        """``switches`` changes at seeded times over ``duration`` s, at least
        ``min_dwell`` s apart and ``margin`` s from the ends; the modes come in shuffled
        rounds of all of them (every mode visited once ``switches >= K - 1``), never the
        same twice in a row.  Refused when they do not fit."""
        masses = check_masses(masses)
        K = len(masses)
        if switches < 0 or (switches > 0 and K < 2):
            raise PayloadError("payload switches need >= 2 masses and a count >= 0")
        span = duration - 2 * margin - (switches - 1) * min_dwell
        if switches > 0 and span <= 0:
            raise PayloadError(f"{switches} payload switches do not fit in {duration} s "
                               f"({min_dwell} s apart): use fewer or a longer run")
        # sorted uniform gaps, then the dwell added back: times at least min_dwell apart
        base = np.sort(rng.uniform(0.0, span, size=switches)) if switches else np.zeros(0)
        times = tuple(float(margin + b + i * min_dwell) for i, b in enumerate(base))
        # modes in shuffled rounds of all K, so that every mode is visited when the
        # switches allow it, and never the same twice in a row
        order: list[int] = []
        while len(order) < switches + 1:
            round_ = [int(k) for k in rng.permutation(K)]
            if order and round_[0] == order[-1]:
                round_[0], round_[-1] = round_[-1], round_[0]
            order += round_
        initial, modes = order[0], order[1:switches + 1]
        return cls(masses, initial, times, tuple(modes))

    def mode_at(self, t: np.ndarray) -> np.ndarray:
        """Mode (int) at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        i = np.searchsorted(np.asarray(self.times), t, side="right")
        table = np.array((self.initial, *self.modes), dtype=np.int64)
        return table[i]
