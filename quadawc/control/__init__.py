"""The controller of Figure 2, from destination to nominal wrench and its anti-windup term.

* :mod:`.gains` — the gains of the controller and the AWC (:class:`~.gains.Gains`);
* :mod:`.guidance` — attractive and repulsive velocities (50)-(52) and the filter (58);
* :mod:`.laws` — desired attitude (49), desired body rate, attitude (11) and thrust (12) control;
* :mod:`.awc` — the static AWC of Remark 4.2: its deadzone readings and its algebraic loop;
* :mod:`.px4` — PX4's multicopter cascade (position, attitude, rate control with its integrators'
  anti-windup), ported from PX4's sources, as one compiled step (``docs/px4_cascade.md``).
"""
