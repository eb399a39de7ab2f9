"""Vehicle presets: published parameter sets of real quadrotors, converted to :class:`Vehicle`.

Every number below is copied from the source file named beside it, at the commit named in
:data:`PRESETS`; the conversion into quadawc's convention is a function of those raw
numbers, written out here and in ``docs/vehicles.md``. quadawc's convention
(:class:`quadawc.model.vehicle.Vehicle`): a quad-X whose propeller ``i`` gives thrust
``k w_i^2`` along -b3 and yaw torque ``b w_i^2``; ``arm_length_m`` is the moment arm ``l``
of each rotor's thrust about the roll and pitch axes (the perpendicular distance, half the
distance between the left and right rotors), so that ``tau_1 = k l (w1^2 - w2^2 - w3^2 +
w4^2)`` (:data:`quadawc.model.saturation.MIXER_SIGNS`); one first-order lag ``tau_m`` on the
propeller speed; ``w`` in ``[0, w_max]``.

What quadawc does not model of these sources (rotor drag, induced inflow, translational
lift, parasitic frame drag, PX4 SIH's linear damping, Gazebo's different up and down time
constants) is listed per preset in ``docs/vehicles.md``. Gravity stays quadawc's 9.81 m/s^2
for every preset.

>>> preset("crazyflie-2").mass_kg
0.03
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from quadawc.model.vehicle import Vehicle
from quadawc.validate import shown

__all__ = ["Source", "Preset", "PRESETS", "preset", "preset_names", "thrust_to_weight", "thrust_margin",
           "speed_margin", "inertia_scaled_k_omega", "from_rotorpy", "from_gazebo_x500", "from_px4_sih"]

_SQRT_HALF = 0.70710678118  # the factor RotorPy writes in its rotor positions d * (0.70710678118, ...)


@dataclass(frozen=True)
class Source:
    """One file a preset's numbers are taken from.

    Parameters
    ----------
    repository : str
        GitHub ``owner/name``.
    path : str
        The file inside the repository.
    commit : str
        The commit that was read (40 hex digits).
    """

    repository: str
    path: str
    commit: str

    @property
    def url(self) -> str:
        """The file at that commit on GitHub."""
        return f"https://github.com/{self.repository}/blob/{self.commit}/{self.path}"

    def __str__(self) -> str:
        return f"{self.repository}/{self.path}@{self.commit[:7]}"


@dataclass(frozen=True)
class Preset:
    """A named vehicle and where its numbers come from.

    Parameters
    ----------
    name : str
        The name a scenario file or a sweep gives (``vehicle = "crazyflie-2"``).
    description : str
        What the vehicle is, in a few words.
    vehicle : Vehicle
        The parameters in quadawc's convention.
    sources : tuple of Source
        The files read, at their commits.
    """

    name: str
    description: str
    vehicle: Vehicle
    sources: tuple[Source, ...]


# ----------------------------------------------------------------------------- conversions
def from_rotorpy(*, mass: float, Ixx: float, Iyy: float, Izz: float, d: float, k_eta: float, k_m: float,
                 rotor_speed_max: float, tau_m: float, rotor_radius: float) -> Vehicle:
    """A :class:`Vehicle` from a RotorPy ``quad_params`` dict's entries (``rotorpy/vehicles/*_params.py``).

    RotorPy places rotor ``i`` at ``d * (+-0.70710678118, +-0.70710678118, 0)``: ``d`` is the
    distance from the centre of mass to the rotor, so the moment arm about the roll and pitch
    axes is ``l = 0.70710678118 d``. Thrust ``k_eta w^2`` and yaw moment ``k_m w^2`` are
    quadawc's ``k`` and ``b``; ``rotor_speed_max`` is ``w_max``; RotorPy's motor model is the
    first-order lag ``w' = (w_c - w) / tau_m`` on the speed, quadawc's ``tau_m``. RotorPy has
    no rate limit. Parameters are named as in RotorPy (kg, kg m^2, m, N/(rad/s)^2,
    N m/(rad/s)^2, rad/s, s); ``rotor_radius`` (m) sizes the collision sphere, ``d + rotor_radius``.
    """
    return Vehicle(mass_kg=mass, arm_length_m=_SQRT_HALF * d, thrust_coefficient=k_eta, drag_coefficient=k_m,
                   max_propeller_speed_rad_s=float(rotor_speed_max), inertia_kg_m2=(Ixx, Iyy, Izz),
                   radius_m=d + rotor_radius, motor_time_constant_s=tau_m)


def from_gazebo_x500(*, base_mass: float, base_inertia: tuple[float, float, float], rotor_mass: float,
                     rotor_inertia: tuple[float, float, float], rotor_pose: tuple[float, float, float],
                     motor_constant: float, moment_constant: float, max_rot_velocity: float,
                     time_constant_up: float, rotor_collision_length: float) -> Vehicle:
    """A :class:`Vehicle` from the x500's Gazebo model (``model.sdf``: the ``base_link`` and four ``rotor_i`` links).

    * Mass: ``base_link`` plus the four rotor links (Gazebo flies all five bodies).
    * Inertia about the combined centre of mass: ``base_link``'s plus, per rotor, its own
      inertia averaged over a revolution (``(ixx + iyy) / 2`` about b1 and b2, ``izz`` about
      b3) and the parallel-axis term of its mass at ``rotor_pose = (x, y, z)`` (``|x| = |y|``,
      ``z`` above the base link's origin).
    * ``gz::sim::systems::MulticopterMotorModel``: thrust ``motorConstant w^2`` at the rotor,
      yaw moment ``momentConstant`` times the thrust, so ``k = motorConstant`` and
      ``b = momentConstant motorConstant``; the command is clipped to ``maxRotVelocity`` (w_max);
      the moment arm is ``|x|`` (rotors at ``(+-x, +-x)``).
    * The plugin filters the speed with ``timeConstantUp`` when it rises and
      ``timeConstantDown`` when it falls; quadawc has one time constant and takes the rising
      one (reaching w_max is what saturation is about). The down constant is documented, not flown.
    * Collision sphere: rotor distance ``sqrt(2) |x|`` plus half the rotor's collision box length.
    """
    x, y, z = rotor_pose
    mass = base_mass + 4.0 * rotor_mass
    z_centre = 4.0 * rotor_mass * z / mass  # above the base link's origin
    rotor_spin_average = 0.5 * (rotor_inertia[0] + rotor_inertia[1])
    ixx = (base_inertia[0] + base_mass * z_centre**2
           + 4.0 * (rotor_spin_average + rotor_mass * (y**2 + (z - z_centre) ** 2)))
    iyy = (base_inertia[1] + base_mass * z_centre**2
           + 4.0 * (rotor_spin_average + rotor_mass * (x**2 + (z - z_centre) ** 2)))
    izz = base_inertia[2] + 4.0 * (rotor_inertia[2] + rotor_mass * (x**2 + y**2))
    return Vehicle(mass_kg=mass, arm_length_m=abs(x), thrust_coefficient=motor_constant,
                   drag_coefficient=moment_constant * motor_constant, max_propeller_speed_rad_s=max_rot_velocity,
                   inertia_kg_m2=(ixx, iyy, izz), radius_m=math.hypot(x, y) + 0.5 * rotor_collision_length,
                   motor_time_constant_s=time_constant_up)


def from_px4_sih(*, SIH_MASS: float, SIH_IXX: float, SIH_IYY: float, SIH_IZZ: float, SIH_T_MAX: float,
                 SIH_Q_MAX: float, SIH_L_ROLL: float, SIH_T_TAU: float, max_speed: float,
                 propeller_radius: float) -> Vehicle:
    """A :class:`Vehicle` from PX4's SIH (simulation-in-hardware) multicopter parameters.

    SIH has no propeller speed: rotor ``i`` gives ``SIH_T_MAX u_i`` of thrust and
    ``SIH_Q_MAX u_i`` of yaw torque for a throttle ``u_i`` in ``[0, 1]``, at the arm
    ``SIH_L_ROLL`` (``sih.cpp``, ``generate_force_and_torques``). Reading ``u_i = (w_i /
    w_max)^2`` with a chosen ``max_speed = w_max`` gives ``k = SIH_T_MAX / w_max^2`` and
    ``b = SIH_Q_MAX / w_max^2`` for any ``w_max``: thrust-to-weight and the speed margin do
    not depend on it, hover speed scales with it. SIH lags the throttle ``u`` with
    ``SIH_T_TAU``; quadawc lags ``w``, the same time constant to first order about a speed.
    The collision sphere is the rotor distance ``sqrt(2) SIH_L_ROLL`` plus ``propeller_radius``.
    """
    w_max = float(max_speed)
    return Vehicle(mass_kg=SIH_MASS, arm_length_m=SIH_L_ROLL, thrust_coefficient=SIH_T_MAX / w_max**2,
                   drag_coefficient=SIH_Q_MAX / w_max**2, max_propeller_speed_rad_s=w_max,
                   inertia_kg_m2=(SIH_IXX, SIH_IYY, SIH_IZZ),
                   radius_m=math.sqrt(2.0) * SIH_L_ROLL + propeller_radius, motor_time_constant_s=SIH_T_TAU)


# ----------------------------------------------------------------------------- the sources
_ROTORPY = "spencerfolk/rotorpy"
_CRAZYFLIE_PARAMS = Source(_ROTORPY, "rotorpy/vehicles/crazyflie_params.py", "fd0c03966a00be2c938b95ca1b61ccddf575973b")
_HUMMINGBIRD_PARAMS = Source(_ROTORPY, "rotorpy/vehicles/hummingbird_params.py",
                             "7e74ea75207e7209dbf0ceb43a8f41f5567e3636")
_DRONE_MODELS_PARAMS = Source("utiasDSL/drone-models", "drone_models/data/params.toml",
                              "35982d3f62020961db661a08ef4585f2b83d90f5")
_X500_BASE = Source("PX4/PX4-gazebo-models", "models/x500_base/model.sdf", "4551be41146e450a824b59e36a4c8700baba8745")
_X500 = Source("PX4/PX4-gazebo-models", "models/x500/model.sdf", "4551be41146e450a824b59e36a4c8700baba8745")
_GZ_MOTOR_MODEL = Source("gazebosim/gz-sim", "src/systems/multicopter_motor_model/MulticopterMotorModel.cc",
                         "50dba8e636d0842b83bd64af0737fd8083f16182")
_SIH_PARAMS = Source("PX4/PX4-Autopilot", "src/modules/simulation/simulator_sih/sih_params.yaml",
                     "676c4b0916ea6556c0b8dad26b80cae141c86ed9")
_SIH = Source("PX4/PX4-Autopilot", "src/modules/simulation/simulator_sih/sih.cpp",
              "124ffbc5f76002464e056d0a20f8d022157f6cc9")
_SIH_AIRFRAME = Source("PX4/PX4-Autopilot", "ROMFS/px4fmu_common/init.d-posix/airframes/10040_sihsim_quadx",
                       "15c4f0887da95b50c9b17e2a64dabe42dbd7a683")
_ROTORPY_SIH = Source(_ROTORPY, "rotorpy/vehicles/px4_sihsim_quadx_params.py",
                      "1d0e3362ba7d35b57f7cc1af4ee9cce6008d6f19")


def _crazyflie() -> Vehicle:
    # RotorPy crazyflie_params.py: d = 0.043; 'mass': 0.03, 'Ixx': 1.43e-5, 'Iyy': 1.43e-5, 'Izz': 2.89e-5,
    # 'k_eta': 2.3e-08, 'k_m': 7.8e-10, 'tau_m': 0.072, 'rotor_speed_max': 2500. RotorPy gives no rotor
    # radius for it: drone-models' cf2x_L250 prop_radius = 23.55e-3 (m, marked "TODO check" there).
    return from_rotorpy(mass=0.03, Ixx=1.43e-5, Iyy=1.43e-5, Izz=2.89e-5, d=0.043, k_eta=2.3e-08, k_m=7.8e-10,
                        rotor_speed_max=2500, tau_m=0.072, rotor_radius=23.55e-3)


def _hummingbird() -> Vehicle:
    # RotorPy hummingbird_params.py: d = 0.17; 'mass': 0.500, 'Ixx': 3.65e-3, 'Iyy': 3.68e-3, 'Izz': 7.03e-3,
    # 'rotor_radius': 0.10, 'k_eta': 5.57e-06, 'k_m': 1.36e-07, 'tau_m': 0.005, 'rotor_speed_max': 1500.
    return from_rotorpy(mass=0.500, Ixx=3.65e-3, Iyy=3.68e-3, Izz=7.03e-3, d=0.17, k_eta=5.57e-06, k_m=1.36e-07,
                        rotor_speed_max=1500, tau_m=0.005, rotor_radius=0.10)


def _x500() -> Vehicle:
    # x500_base/model.sdf: base_link <mass>2.0</mass>, <ixx>0.02166666666666667</ixx>,
    # <iyy>0.02166666666666667</iyy>, <izz>0.04000000000000001</izz>; rotor_0 <pose>0.174 -0.174 0.06 0 0 0</pose>
    # (rotors 1-3 at (+-0.174, +-0.174, 0.06)), <mass>0.016076923076923075</mass>,
    # <ixx>3.8464910483993325e-07</ixx>, <iyy>2.6115851691700804e-05</iyy>, <izz>2.649858234714004e-05</izz>,
    # collision <box><size>0.2792307692307692 ...</size>. x500/model.sdf, each MulticopterMotorModel:
    # <timeConstantUp>0.0125</timeConstantUp>, <timeConstantDown>0.025</timeConstantDown>,
    # <maxRotVelocity>1000.0</maxRotVelocity>, <motorConstant>8.54858e-06</motorConstant>,
    # <momentConstant>0.016</momentConstant>.
    return from_gazebo_x500(base_mass=2.0, base_inertia=(0.02166666666666667, 0.02166666666666667,
                                                         0.04000000000000001),
                            rotor_mass=0.016076923076923075,
                            rotor_inertia=(3.8464910483993325e-07, 2.6115851691700804e-05, 2.649858234714004e-05),
                            rotor_pose=(0.174, -0.174, 0.06), motor_constant=8.54858e-06, moment_constant=0.016,
                            max_rot_velocity=1000.0, time_constant_up=0.0125,
                            rotor_collision_length=0.2792307692307692)


def _px4_sih() -> Vehicle:
    # sih_params.yaml defaults: SIH_MASS 1.0, SIH_IXX 0.025, SIH_IYY 0.025, SIH_IZZ 0.03, SIH_T_MAX 5.0,
    # SIH_Q_MAX 0.1, SIH_L_ROLL 0.2 (= SIH_L_PITCH), SIH_T_TAU 0.05. w_max = 1000 rad/s is RotorPy's choice in
    # px4_sihsim_quadx_params.py ('k_eta': 5e-6 "computed as SIH_T_MAX/(rotor_speed_max^2)"); SIH publishes no
    # propeller size, so the collision sphere takes the paper's rule of a 0.08 m propeller.
    return from_px4_sih(SIH_MASS=1.0, SIH_IXX=0.025, SIH_IYY=0.025, SIH_IZZ=0.03, SIH_T_MAX=5.0, SIH_Q_MAX=0.1,
                        SIH_L_ROLL=0.2, SIH_T_TAU=0.05, max_speed=1000.0, propeller_radius=0.08)


#: The presets by name, in the order ``quadawc vehicles`` lists them.
PRESETS: dict[str, Preset] = {p.name: p for p in (
    Preset("paper", "the paper's vehicle (Section 4): quadawc's defaults", Vehicle(), ()),
    Preset("crazyflie-2", "Bitcraze Crazyflie 2.x, RotorPy's parameter set (Forster 2015 identification)",
           _crazyflie(), (_CRAZYFLIE_PARAMS, _DRONE_MODELS_PARAMS)),
    Preset("hummingbird", "AscTec Hummingbird, RotorPy's parameter set", _hummingbird(), (_HUMMINGBIRD_PARAMS,)),
    Preset("x500", "Holybro/NXP x500 of PX4's Gazebo simulation (gz_x500)", _x500(),
           (_X500_BASE, _X500, _GZ_MOTOR_MODEL)),
    Preset("px4-sih-quadx", "PX4's SIH quad-X (10040_sihsim_quadx, default SIH_* parameters), w_max = 1000 rad/s",
           _px4_sih(), (_SIH_PARAMS, _SIH, _SIH_AIRFRAME, _ROTORPY_SIH)),
)}


def preset_names() -> tuple[str, ...]:
    """The names of :data:`PRESETS`."""
    return tuple(PRESETS)


def preset(name: str, field: str = "vehicle") -> Vehicle:
    """The :class:`Vehicle` of the preset ``name``.

    Raises
    ------
    ValueError
        One line naming ``field`` (unless it is empty) and the known presets, for an unknown name.
    """
    if not isinstance(name, str) or name not in PRESETS:
        raise ValueError(f"{field}: " * bool(field) + f"unknown vehicle preset {shown(name)}; expected one of "
                         f"{', '.join(PRESETS)}")
    return PRESETS[name].vehicle


# ----------------------------------------------------------------------------- margins
def thrust_to_weight(vehicle: Vehicle) -> float:
    """Thrust-to-weight ratio 4 k w_max^2 / (m g), dimensionless."""
    return vehicle.max_thrust_n / vehicle.hover_thrust_n


def thrust_margin(vehicle: Vehicle) -> float:
    """Thrust left above hover, as a fraction of the weight: T/W - 1 (the paper's vehicle: 0.20)."""
    return thrust_to_weight(vehicle) - 1.0


def speed_margin(vehicle: Vehicle) -> float:
    """Propeller speed left above hover, as a fraction of the hover speed: w_max / w_hover - 1."""
    return vehicle.max_propeller_speed_rad_s / vehicle.hover_propeller_speed_rad_s - 1.0


# ----------------------------------------------------------------------------- gains
def inertia_scaled_k_omega(k_omega, vehicle: Vehicle, reference: Vehicle | None = None) -> tuple:
    """K_omega of eq. (11) scaled to ``vehicle``'s inertia: ``diag(J / J_ref) K_omega`` (N m s/rad), a 3x3 tuple.

    The rate loop of (11) gives ``e_omega' = -J^-1 K_omega e_omega``; scaling each row by
    the axis's inertia ratio to ``reference`` (the paper's vehicle by default) keeps
    ``J^-1 K_omega``, the loop's rates (about 150 /s for the paper), as they are. The other
    gains of :class:`quadawc.control.gains.Gains` (K_W, K_Gamma, K_U, K_V in 1/s, K_A and
    K_a dimensionless) act per unit mass or inertia already. This is a rule for trying the
    paper's controller on another vehicle, not a tuning: ``docs/vehicles.md`` shows what it gives.
    """
    reference = Vehicle() if reference is None else reference
    rows = [[float(v) for v in row] for row in k_omega]
    if len(rows) != 3 or any(len(row) != 3 for row in rows):
        raise ValueError(f"k_omega: expected a 3x3 matrix, got {shown(k_omega)}")
    ratios = [j / j_ref for j, j_ref in zip(vehicle.inertia_kg_m2, reference.inertia_kg_m2)]
    return tuple(tuple(ratio * v for v in row) for ratio, row in zip(ratios, rows))


# ----------------------------------------------------------------------------- the table
def preset_rows() -> list[dict]:
    """One row per preset: name, mass (kg), T/W, hover speed, w_max (rad/s), margins, tau_m (s), sources."""
    rows = []
    for item in PRESETS.values():
        v = item.vehicle
        rows.append({"name": item.name, "mass_kg": v.mass_kg, "thrust_to_weight": thrust_to_weight(v),
                     "hover_propeller_speed_rad_s": v.hover_propeller_speed_rad_s,
                     "max_propeller_speed_rad_s": v.max_propeller_speed_rad_s, "thrust_margin": thrust_margin(v),
                     "speed_margin": speed_margin(v), "motor_time_constant_s": v.motor_time_constant_s,
                     "description": item.description, "sources": [s.url for s in item.sources]})
    return rows


def format_presets() -> str:
    """The presets as a text table, then each preset's sources (what ``quadawc vehicles`` prints)."""
    head = (f"{'name':<14} {'mass kg':>8} {'T/W':>6} {'hover rad/s':>11} {'w_max rad/s':>11} {'thrust margin':>13} "
            f"{'speed margin':>12} {'tau_m s':>8}")
    lines = [head, "-" * len(head)]
    for row in preset_rows():
        lines.append(f"{row['name']:<14} {row['mass_kg']:>8.4g} {row['thrust_to_weight']:>6.3f} "
                     f"{row['hover_propeller_speed_rad_s']:>11.1f} {row['max_propeller_speed_rad_s']:>11.0f} "
                     f"{row['thrust_margin']:>12.1%} {row['speed_margin']:>12.1%} "
                     f"{row['motor_time_constant_s']:>8.4g}")
    lines += ["", "thrust margin = 4 k w_max^2 / (m g) - 1; speed margin = w_max / sqrt(m g / (4 k)) - 1; "
              "g = 9.81 m/s^2. Conversions: docs/vehicles.md.", ""]
    for item in PRESETS.values():
        lines.append(f"{item.name}: {item.description}")
        lines += [f"  {s.url}" for s in item.sources] or ["  quadawc.model.vehicle.Vehicle() (the paper, Section 4)"]
    from quadawc.model.rotors import ROTOR_LAYOUTS

    layouts = ", ".join(f"{name} ({layout.rotors})" for name, layout in ROTOR_LAYOUTS.items())
    lines += ["", f"Every preset is a quad-X; [vehicle] rotor_layout = one of {layouts} rotors, or positions and "
              "spins of one's own, flies it with another layout (docs/rotors.md)."]
    return "\n".join(lines)
