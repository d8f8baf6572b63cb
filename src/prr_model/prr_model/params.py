"""Robot parameters loaded from the one parameter file (config/robot.yaml).

Everything that describes the robot (geometry, inertia, friction, limits) comes from
here; the MuJoCo model, the kinematics and the dynamics are built from a
:class:`RobotParams`. SI units, angles in radians once loaded.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import yaml

PARAMS_ENV = "PRR_ROBOT_PARAMS"
N_CHAINS = 3


@dataclasses.dataclass(frozen=True)
class ChainParams:
    """One R-R-R chain: base joint A_i (world, m), angles in rad, friction in SI."""

    base: np.ndarray
    psi: float
    beta: float
    l1: float
    l2: float
    active_viscous: float
    active_coulomb: float
    elbow_viscous: float
    elbow_coulomb: float


@dataclasses.dataclass(frozen=True)
class RobotParams:
    """All robot parameters. Angles in rad, lengths in m, masses in kg."""

    name: str
    chains: tuple[ChainParams, ...]
    platform_radius: float
    platform_mass: float
    platform_contact_radius: float
    m1: float
    lc1: float
    l1_nominal: float
    m2: float
    lc2: float
    l2_nominal: float
    link_radius: float
    gravity: np.ndarray
    sample_time: float
    torque_limit: float
    motor_encoder_bits: int
    elbow_encoder_counts: int
    elbow_sign: int
    home_pose: np.ndarray
    max_translation: float
    max_rotation: float
    active_min: float
    active_max: float
    min_type1: float
    min_type2: float
    min_link_distance: float
    source: str = ""

    @property
    def I1(self) -> float:
        """Link 1 inertia about its centre of mass, m l^2 / 12 (kg m^2)."""
        return self.m1 * self.l1_nominal**2 / 12.0

    @property
    def I2(self) -> float:
        """Link 2 inertia about its centre of mass (kg m^2)."""
        return self.m2 * self.l2_nominal**2 / 12.0

    @property
    def Ip(self) -> float:
        """Platform inertia about its centre, m r^2 / 2 (kg m^2)."""
        return self.platform_mass * self.platform_radius**2 / 2.0

    @property
    def bases(self) -> np.ndarray:
        """Base joints A_i stacked, shape (3, 2), world frame (m)."""
        return np.array([c.base for c in self.chains])

    def replace(self, **changes) -> RobotParams:
        """A copy with some fields changed (e.g. for a model with parameter error)."""
        return dataclasses.replace(self, **changes)

    def scaled(self, inertia: float = 1.0, friction: float = 1.0) -> RobotParams:
        """A copy with all masses/inertias and all friction values scaled."""
        chains = tuple(
            dataclasses.replace(
                c,
                active_viscous=c.active_viscous * friction,
                active_coulomb=c.active_coulomb * friction,
                elbow_viscous=c.elbow_viscous * friction,
                elbow_coulomb=c.elbow_coulomb * friction,
            )
            for c in self.chains
        )
        return dataclasses.replace(
            self,
            chains=chains,
            m1=self.m1 * inertia,
            m2=self.m2 * inertia,
            platform_mass=self.platform_mass * inertia,
        )


def default_params_path() -> Path:
    """Where robot.yaml is: $PRR_ROBOT_PARAMS, the installed share dir, or the source tree."""
    env = os.environ.get(PARAMS_ENV)
    if env:
        return Path(env)
    here = Path(__file__).resolve().parent
    candidates = [
        here.parent / "config" / "robot.yaml",  # source tree (src/prr_model/config)
    ]
    # Installed by colcon: <prefix>/lib/python3.X/site-packages/prr_model -> <prefix>/share
    for parent in here.parents:
        candidates.append(parent / "share" / "prr_model" / "config" / "robot.yaml")
    for c in candidates:
        if c.is_file():
            return c
    raise FileNotFoundError(
        f"robot.yaml not found (set {PARAMS_ENV} or install prr_model); looked in "
        + ", ".join(str(c) for c in candidates[:3])
    )


def _require(d: dict, key: str, where: str):
    if key not in d:
        raise KeyError(f"robot parameter file: missing '{where}{key}'")
    return d[key]


def _positive(value, name: str) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"robot parameter '{name}' must be positive and finite, got {value}")
    return value


def _nonneg(value, name: str) -> float:
    value = float(value)
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f"robot parameter '{name}' must be >= 0 and finite, got {value}")
    return value


def load_params(path: str | os.PathLike | None = None) -> RobotParams:
    """Load and validate the robot parameter file (default: :func:`default_params_path`)."""
    p = Path(path) if path is not None else default_params_path()
    with open(p, encoding="utf-8") as f:
        raw = yaml.safe_load(f)
    chains_raw = _require(raw, "chains", "")
    if len(chains_raw) != N_CHAINS:
        raise ValueError(f"robot parameter file: expected {N_CHAINS} chains, got {len(chains_raw)}")
    chains = []
    for i, c in enumerate(chains_raw):
        w = f"chains[{i}]."
        base = np.asarray(_require(c, "base", w), dtype=float)
        if base.shape != (2,) or not np.all(np.isfinite(base)):
            raise ValueError(f"robot parameter '{w}base' must be two finite numbers")
        chains.append(
            ChainParams(
                base=base,
                psi=np.deg2rad(float(_require(c, "psi_deg", w))),
                beta=np.deg2rad(float(_require(c, "beta_deg", w))),
                l1=_positive(_require(c, "link1_length", w), w + "link1_length"),
                l2=_positive(_require(c, "link2_length", w), w + "link2_length"),
                active_viscous=_nonneg(_require(c, "active_viscous", w), w + "active_viscous"),
                active_coulomb=_nonneg(_require(c, "active_coulomb", w), w + "active_coulomb"),
                elbow_viscous=_nonneg(_require(c, "elbow_viscous", w), w + "elbow_viscous"),
                elbow_coulomb=_nonneg(_require(c, "elbow_coulomb", w), w + "elbow_coulomb"),
            )
        )
    pl, ine = _require(raw, "platform", ""), _require(raw, "inertia", "")
    act, ws = _require(raw, "actuation", ""), _require(raw, "workspace", "")
    home = np.asarray(_require(raw, "home_pose", ""), dtype=float)
    home[2] = np.deg2rad(home[2])
    sign = int(_require(_require(raw, "working_mode", ""), "elbow_sign", "working_mode."))
    if sign not in (-1, 1):
        raise ValueError("robot parameter 'working_mode.elbow_sign' must be +1 or -1")
    return RobotParams(
        name=str(raw.get("name", "prr")),
        chains=tuple(chains),
        platform_radius=_positive(_require(pl, "coupling_radius", "platform."), "coupling_radius"),
        platform_mass=_positive(_require(pl, "mass", "platform."), "platform.mass"),
        platform_contact_radius=_positive(
            _require(pl, "contact_radius", "platform."), "contact_radius"
        ),
        m1=_positive(_require(ine, "link1_mass", "inertia."), "link1_mass"),
        lc1=_positive(_require(ine, "link1_com", "inertia."), "link1_com"),
        l1_nominal=_positive(
            _require(ine, "link1_nominal_length", "inertia."), "link1_nominal_length"
        ),
        m2=_positive(_require(ine, "link2_mass", "inertia."), "link2_mass"),
        lc2=_positive(_require(ine, "link2_com", "inertia."), "link2_com"),
        l2_nominal=_positive(
            _require(ine, "link2_nominal_length", "inertia."), "link2_nominal_length"
        ),
        link_radius=_positive(
            _require(_require(raw, "geometry", ""), "link_radius", "geometry."), "link_radius"
        ),
        gravity=np.asarray(_require(raw, "gravity", ""), dtype=float),
        sample_time=_positive(_require(act, "sample_time", "actuation."), "sample_time"),
        torque_limit=_positive(_require(act, "torque_limit", "actuation."), "torque_limit"),
        motor_encoder_bits=int(_require(act, "motor_encoder_bits", "actuation.")),
        elbow_encoder_counts=int(_require(act, "elbow_encoder_counts", "actuation.")),
        elbow_sign=sign,
        home_pose=home,
        max_translation=_positive(_require(ws, "max_translation", "workspace."), "max_translation"),
        max_rotation=np.deg2rad(
            _positive(_require(ws, "max_rotation_deg", "workspace."), "max_rotation_deg")
        ),
        active_min=np.deg2rad(float(_require(ws, "active_min_deg", "workspace."))),
        active_max=np.deg2rad(float(_require(ws, "active_max_deg", "workspace."))),
        min_type1=_positive(_require(ws, "min_type1_measure", "workspace."), "min_type1_measure"),
        min_type2=_positive(_require(ws, "min_type2_measure", "workspace."), "min_type2_measure"),
        min_link_distance=_nonneg(
            _require(ws, "min_link_distance", "workspace."), "min_link_distance"
        ),
        source=str(p),
    )
