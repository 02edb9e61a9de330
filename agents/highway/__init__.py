"""Drive the ego of highway-env's ``intersection-v0`` / ``-v1`` with a GTP-UDrive agent.

highway-env's intersection task (``highway_env/envs/intersection_env.py``) puts
the ego on the south arm of a four-way crossing, with a random stream of
IDM-driven cars on all arms. :class:`HighwayAdapter` lets any agent with the
shared interface (:mod:`agents.base`; by default :class:`agents.GTPAgent`)
drive that ego. At every highway-env decision (1 Hz by default) it

1. reads the road (``env.unwrapped.road.vehicles``, the ego
   ``controlled_vehicles[0]``) and each car's route (arm and destination);
2. lists the cars whose route crosses or merges into the ego's route
   (:func:`find_threats`), ranked by their predicted time to the conflict,
   and whether highway-env gives them the right of way
   (:func:`has_right_of_way`);
3. builds one of *our* two-player :class:`~gtp_env.model.scene.Scene` per leading
   threat (``n_threats`` of them; :func:`threat_scene`): the ego as our
   ``"ego"`` (south arm), the threat as our ``"opponent"`` on its arm and
   route, arc lengths shifted so both models agree on each vehicle's distance
   to the conflict (:class:`Conflict`);
4. asks the agent for its strategy in each game, rolls it out
   (:func:`gtp_env.model.scene.rollout_agent`) and checks every plan against every
   threat in highway-env's own geometry (the *shield*, below), then drives
   the safe plan with the best worst-case payoff;
5. turns the planned speed of the next 0.5-1 s into highway-env's action
   (:class:`Actuator`): the meta action ``SLOWER``/``IDLE``/``FASTER`` whose
   speed response tracks it best (``-v0``), or the acceleration that reaches
   it at the end of the window (``-v1``, steering by a route-following
   controller). A car ahead on the ego's route caps the plan with
   highway-env's own IDM.

What is mapped
--------------
=========================  ==========================================================
highway-env                our model (:func:`highway_scenario`)
=========================  ==========================================================
lane width 4 m             ``road.lane_width = 4`` (strategy boxes scaled by 4/3.5)
access lanes 100 m         ``road.R = 100`` (frame origin 100 m before the stop line)
speed limit 10 m/s         ``safety.v_max = 10``, cruise-speed boxes ``[0, 10]``
cars 5 m x 2 m             ``vehicle.length = 5``, ``vehicle.width = 2``
arms o0..o3 (S, W, N, E)   ego ``south``; the threat's arm -> ``west``/``north``/``east``
destination o(a+1/2/3)     route ``left`` / ``straight`` / ``right``
position on its lanes      arc length ``s`` from the stop line, shifted per pair
                           (:class:`Conflict`)
speed                      speed, clipped into ``[0, v_max]``
right of way (priorities)  a threat with priority over the ego gets a one-point
                           strategy box: cruise at the speed its IDM tracks, no wait
=========================  ==========================================================

What is approximated **[choice: highway-approximations]**
---------------------------------------------------------
- Geometry. highway-env's stop lines are 11 m from the centre and its turns
  are circular arcs (left radius 13 m, right 9 m); ours are clothoids in a
  box of half-width ``l`` = 4 m. Each vehicle is placed so that its distance
  to where its body enters the other's lane strip is the same in both models;
  the stretch it then spends in that strip is shorter in our compact box
  (7.8 m instead of 10.2 m for the left turn against the oncoming car), which
  the other car's length makes up for (:attr:`Conflict.extra_length`). "Stop
  at the line" (``tau > 0``) stops the ego at a pair-dependent point of
  highway-env's road (about 2 m past its stop line against the oncoming car).
- Waypoints. highway-env's cars follow their lanes, so both vehicles'
  waypoints are committed to the route's nominal ones: the game is played over
  the speed plan ``(v_c, tau)`` only.
- Turning speed. highway-env has no lateral-comfort limit (its cars take every
  turn at up to 10 m/s) and our clothoids are tighter than its arcs: the cap
  is lifted (``a_lat_max = 100`` m/s^2) and ``kappa_max = 1`` 1/m (our right
  turn peaks at 0.86 1/m).
- Limits. ``a_max = 3`` m/s^2, ``b_max = 5`` m/s^2 (the continuous action's
  range is +-5 m/s^2; the meta actions track a target speed with a 0.6 s time
  constant).
- The other drivers. Our game assumes a rational opponent; highway-env's cars
  follow IDM and stop only when its priority rule makes them yield. A car with
  the right of way therefore does not negotiate in the game (``right_of_way=True``,
  default). On ``intersection-v0``'s default task (left turn from the minor
  road) every conflicting car has the right of way, so each game reduces to
  the ego's best response; ``right_of_way=False`` plays the paper's symmetric
  game with every car.
- Two players. The game has two; with several threats the ego solves one
  game per leading threat and the shield checks all of them.
- Shield. A gap in our geometry does not guarantee one in highway-env's, so
  each plan is checked there: the ego's occupancy of each threat's strip must
  be ``margin`` seconds (0.25 s; 0.5 s from a car merging into the ego's exit
  lane, ``merge_margin``) apart from the threat's occupancy of the ego's
  strip, each threat predicted by highway-env's own road rolled forward
  without the ego (:func:`road_rollout`). When no plan of the agent passes, the adapter yields (brake to
  rest before a strip, wait, go) or goes at ``v_max``, whichever passes.

Interface: every policy here (:class:`HighwayAdapter`, :class:`IDMPolicy`,
:class:`ConstantSpeedPolicy`, :class:`RandomPolicy`) has ``reset(seed=None)``
and ``act(env) -> action``, where ``env`` is the (wrapped) highway-env
environment and ``action`` what its ``step`` takes::

    from agents.highway import HighwayAdapter, make_highway_env

    env = make_highway_env("intersection-v0")
    policy = HighwayAdapter()            # or HighwayAdapter(agent=any_shared_interface_agent)
    obs, info = env.reset(seed=0)
    policy.reset(seed=0)
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy.act(env))
        done = terminated or truncated

Modules
-------
- :mod:`~agents.highway.scenario`: the mapping constants, :func:`highway_scenario`,
  :func:`make_highway_env`;
- :mod:`~agents.highway.road`: routes (:class:`RoutePath`), their conflict points in
  both models (:class:`Conflict`, :class:`HighwayGeometry`), a car's route;
- :mod:`~agents.highway.threats`: :func:`find_threats`, :func:`has_right_of_way`,
  :func:`threat_scene`, :func:`scene_observation`;
- :mod:`~agents.highway.actuator`: :class:`Actuator`, :func:`leader_acceleration`;
- :mod:`~agents.highway.shield`: candidate plans and their time separation;
- :mod:`~agents.highway.plans`: the plans highway-env's actions drive exactly
  (:func:`action_sequences`);
- :mod:`~agents.highway.simulate`: the shield's threat model (default since issue 21):
  highway-env's road rolled forward without the ego (:func:`road_rollout`);
- :mod:`~agents.highway.predict`: the threat model before it, each car by highway-env's
  own IDM (:func:`~agents.highway.predict.idm_arc_lengths`);
- :mod:`~agents.highway.adapter`: :class:`HighwayAdapter`, :class:`Decision`, the
  diagnosis of an episode's waits (:func:`wait_diagnosis`);
- :mod:`~agents.highway.policies`: :class:`IDMPolicy`, :class:`ConstantSpeedPolicy`,
  :class:`RandomPolicy`, :data:`POLICIES`, :func:`make_policy`.
"""

from __future__ import annotations

from agents.highway.actuator import Actuator, leader_acceleration
from agents.highway.adapter import (
    WAIT_FIELDS,
    Decision,
    HighwayAdapter,
    default_gtp_agent,
    wait_diagnosis,
)
from agents.highway.plans import action_sequences
from agents.highway.policies import (
    POLICIES,
    ConstantSpeedPolicy,
    IDMPolicy,
    RandomPolicy,
    make_policy,
)
from agents.highway.road import Conflict, HighwayGeometry, RoutePath, vehicle_route
from agents.highway.scenario import ARM_APPROACH, DESTINATION, highway_scenario, make_highway_env
from agents.highway.shield import Candidate
from agents.highway.simulate import road_rollout
from agents.highway.threats import (
    Threat,
    find_threats,
    has_right_of_way,
    scene_observation,
    threat_scene,
)

__all__ = [
    "ARM_APPROACH",
    "DESTINATION",
    "POLICIES",
    "WAIT_FIELDS",
    "Actuator",
    "action_sequences",
    "Candidate",
    "Conflict",
    "ConstantSpeedPolicy",
    "Decision",
    "HighwayAdapter",
    "HighwayGeometry",
    "IDMPolicy",
    "RandomPolicy",
    "RoutePath",
    "Threat",
    "default_gtp_agent",
    "find_threats",
    "has_right_of_way",
    "highway_scenario",
    "leader_acceleration",
    "make_highway_env",
    "make_policy",
    "road_rollout",
    "scene_observation",
    "threat_scene",
    "vehicle_route",
    "wait_diagnosis",
]
