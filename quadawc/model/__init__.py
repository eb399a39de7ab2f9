"""The plant: what the vehicle and its world are, whatever controls them.

* :mod:`.vehicle` — the vehicle's parameters (mass, inertia, arm, thrust and drag coefficients, speed limit);
* :mod:`.presets` — published parameter sets of real quadrotors (Crazyflie 2.x, Hummingbird, x500, PX4 SIH) as Vehicles;
* :mod:`.dynamics` — the rigid body, eqs. (3)-(9) in frames I and B;
* :mod:`.saturation` — the mixer (63), its inverse, per-propeller saturation and the deadzone (2);
* :mod:`.actuators` — the propellers' first-order speed dynamics and rate limit;
* :mod:`.integrate` — RK4 over one control period;
* :mod:`.wind` — gusts, constant wind and Dryden turbulence as forces in I;
* :mod:`.world` — obstacles (spheres, boxes, cylinders) and the clearance to them;
* :mod:`.sensor` — the range sensor (rays, range noise).
"""
