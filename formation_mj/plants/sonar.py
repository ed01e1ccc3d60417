"""Seed 003's sonar robots on the taped circle in MuJoCo (§3.1-3.2): the hardware the paper blames
for its deviations from (1) and (3).

Three (or N) castor-wheeled robots (``mjcf/sonar.xml``, diffdrive.xml's chassis) on the taped
circle of ``mjcf/track.xml`` move pause-and-go. One iteration (``advance``) is one control period
of p steps (55 s in the paper), made of:

1. the go: each robot drives its commanded phase move u_i as an arc of R u_i metres, measured by
   wheel-encoder odometry, steered by a line-following PID on three downward light sensors, in
   inner control periods of ``INNER`` physics steps (50 ms); it stops at the target arc;
2. the idle pause: wheels held at zero (velocity servos at 0 rad/s);
3. the sonar sweep at the end of the pause: the servo turns the sonar to three positions
   ``sonar.spacing`` apart facing forward and three facing backward; at each, after settling, it
   takes ``sonar.readings`` readings at ``PING`` Hz; the pipeline of §3.1 turns them into the
   proximity distances behind and ahead that the next ``observe`` returns.

Exactly ``period`` seconds of simulated time pass per ``advance``. The constructor runs one sweep
from ``data.time = -T_sweep`` so that the first observation has readings and the first iteration
starts at t = 0 (its physics steps are set-up: ``physics_steps`` counts from t = 0).

The plant holds R runs of one track (a ``mujoco.batch.Batch``, persistent for the sleeping
islands; a single run is a batch of one): every array has the run axis first. The runs step
together; a run whose robots have all stopped leaves the go for its pause at once, as it would
alone, and every draw of a run comes from its own streams, so that each run's bits are its own
run's. The rays (the sonars' fans, the light sensors) are cast per run with ``mj_multiRay`` and
``mj_ray`` on a copy of the run's MjData, whose kinematics are those of its last step's start, as
MjData's after ``mj_step``.

Choices where the paper is silent (each is a module constant or an MJCF number):

- Tape: black 19 mm on white 50 mm (``mjcf/track.xml``); the plant moves the discs to
  ``track.radius`` on the dm_control elements after ``compose``, before compiling.
- Light sensors: three, 12 mm apart, 45 mm ahead of the axle; each casts a ray down against the
  floor and tape groups and reads the hit geom's reflectance (black 0.05, white 0.85, floor 0.35)
  plus Gaussian noise (std ``LIGHT_NOISE``); a reading under ``BLACK_THRESHOLD`` is black (an
  Arduino line follower's threshold). The line's position is the mean lateral offset of the sensors
  that see black; when none does, the line is taken ``LOST`` beyond the side it was last seen.
- Line following: the robot drives at ``CRUISE`` (0.1 m/s) with a yaw rate from a PID on that
  position (``KP``, ``KI``, ``KD``; the integral, kept across goes, learns the circle's
  curvature); the yaw rate is scaled with the speed, so the steering is per metre, not per second.
  The three binary sensors quantise the line position to 0, +-6, +-12 mm, the sensors lead the axle
  by 45 mm and the loop runs at 20 Hz (a Python loop on the Raspberry Pi over the Arduino's serial
  link): the PID hunts, which is the paper's zig-zag (``lateral``, ``wobble``); KP is 2/3 of the
  gain at which the loop at 10 Hz spins out (600).
- Odometry: encoders of ``ENCODER_COUNTS`` per revolution; the go ends when the encoder arc
  r (phi_L + phi_R) / 2 reaches R u_i, the speed ramped down over the last inner period to land on
  it. Robots drive forward only (the light sensors are at the front; driving backwards with them
  trailing is unstable): a negative u_i is driven as 0, its demand ratio still |R u_i| / arc_max.
- Demand ratio: |R u_i| over the longest arc a go can drive, ``CRUISE`` times the go window
  (the period less the sweep and ``REST``); a longer arc is cut at the window's end.
- Sonar (``mjcf/sonar.xml``): a transducer 0.02 m out from the robot's centre on a servo, 0.05 m
  up, its beam horizontal. Each reading is the nearest return of ``sonar.rays`` rays fanned across
  +-``sonar.beam`` in the horizontal plane (mj_multiRay), against geom group 3 only (the robots'
  collision geoms: never the tape, group 1, nor visual geoms, group 2), with bodyexclude = the
  robot's own chassis; nothing else of the robot is in group 3 above its wheels (the mast has
  visual geoms only), so no re-cast is needed. Rays are cast at every ping (the robots are at rest
  but the physics runs between pings).
- Faults per reading, drawn from ``rng``: a miss (``sonar.miss``: no echo); another robot's ping
  (``sonar.echoes``: half the distance between the two sonars, the other robot drawn uniformly
  among those present); per servo position, an obstruction (``sonar.obstruction``: a foreign
  object at one raw distance uniform in [near, range] for the whole position, which hides a robot
  behind it but not one in front of it); bounded noise uniform in [-noise, noise] on every reading.
- Pipeline (§3.1): raw readings in [near, 2R] are kept, converted to the centre-to-centre
  proximity distance d~ = raw + ``SHELL`` + ``OFFSET`` (a calibration the robot knows: the target's
  shell radius 0.07 m and the transducer's 0.02 m from its own centre), those over r_v discarded
  (so d~ <= r_v, as in (3)); a position's distance is the median of those left; each way, the
  smallest of its positions' (the nearest robot that way), or n.a. (NaN). ``false`` is set where
  the winning position's median involves an obstruction or an echo (one of its middle values).
- Geometric bias of a clean reading, d~ - d: the fan's nearest ray meets the shell off its centre
  line, so d~ reads long (never short): measured without noise on R = 0.7 m, 0 to +4 mm for
  d <= 0.55 m, up to +15 mm to 0.87 m and +25 mm near 0.875 m (between two rays), so a robot just
  inside r_v can be read beyond it and dropped; +53 mm at 1.2 m (on a larger circle), where the
  rays are farther apart than the shell is wide. More ``sonar.rays`` shrink it.
- Departures: a robot that leaves at iteration k is parked at rest far outside (``PARK``), beyond
  every sonar's cutoff, in the pause before k (the sweep the observation of k shows is without
  it), and reported with NaN readings, frozen phase and position (where it left the track), NaN
  lateral, wobble and clearance. A stalled robot's wheels are held at zero.
- ``lateral`` and ``wobble``: RMS over the inner periods while a robot drives; a robot that did not
  drive gives its offset and heading error where it stands.
- ``clearance``: the least centre-to-centre distance to another present robot, sampled every inner
  period of the go and at the end of the period (the robots are at rest otherwise).
- Island sleeping (``SLEEP``): on for speed; see its comment.
"""

import functools
import math

import mujoco
import numpy as np

from formation_mj.errors import ConfigError
from formation_mj.observations import TrackObservation
from formation_mj.plants.base import MujocoBatch, period_ratio, planar_yaw
from formation_mj.plants.ring import LIGHT_SENSORS, faulty
from formation_mj.plants.scene import compile_scene, compose

INNER = 25  # physics steps per inner control period (50 ms at 2 ms): the Raspberry Pi's loop
CRUISE = 0.1  # line-following speed [m/s] (a slow, careful line follower)
KP, KI, KD = 400.0, 50.0, 1.0  # PID of the yaw rate on the line position [rad/s per m, m s, m/s]
I_CLAMP = 0.5  # yaw rate the integral term may give at most [rad/s] (anti-windup)
LOST = 0.02  # line position taken when no sensor sees black [m] (beyond the outer sensors)
REFLECTANCE = {"black": 0.05, "white": 0.85, "floor": 0.35}  # light sensor readings [0-1]
BLACK_THRESHOLD = 0.2  # below: black (between black and floor)
LIGHT_NOISE = 0.03  # std of a light sensor reading's Gaussian noise
ENCODER_COUNTS = 360  # per wheel revolution
REST = 1.0  # the least idle time between the go and the sweep [s]: the robots come to rest
SETTLE = 0.3  # servo settling time at each position [s] (critically damped, 2 % in 0.23 s)
SWING = 0.2  # extra settling for the swing from forward to backward (1.92 rad) [s]
PING = 20.0  # sonar ping rate [Hz]
SHELL = 0.07  # radius of a robot's shell [m]: the calibration adds it to a raw range
OFFSET = 0.02  # the transducer's distance from its robot's centre [m]: added too
PARK = 100.0  # x of the parking spot of robots that left [m], far beyond every sonar's cutoff
LIGHTS = ("light_left", "light_center", "light_right")
assert len(LIGHTS) == LIGHT_SENSORS  # the observation's shape on both plants
# Island sleeping (MuJoCo 4.1, mjENBL_SLEEP) for the idle pause: a robot at rest for mjMINAWAKE
# steps sleeps and costs next to nothing. An actuated tree is never put to sleep by default
# (mjSLEEP_AUTO_NEVER), so the plant allows it (tree_sleep_policy). A new ctrl does not wake a
# sleeping tree (measured), an applied force does: while the robots must act (the go, the sweep)
# each robot's first dof carries qfrc_applied = WAKE, a force nothing can feel (1e-30 N against
# forces of 0.1 N and more, far under a double's resolution of them), and in the idle pause none.
# Same seed, same qpos bits (tested).
SLEEP = True
WAKE = 1e-30  # [N]: keeps a robot awake (see SLEEP)


class MujocoSonarTeam(MujocoBatch):
    """R runs of N sonar robots on the taped circle, pause-and-go (see the module docstring).

    Args:
        tracks: each run's validated ``Track`` (radius, sonar, faults; one radius and team size).
        phases: (R, N) initial phases [rad]: robot i's axle midpoint at R (cos, sin), heading along
            the counter-clockwise tangent.
        period: one iteration [s] (p steps of the paper), a whole number of MJCF timesteps.
        rngs: each run's sensor stream; all randomness of a run's plant comes from it.
        threads: the batch's threads.

    Raises:
        ConfigError: the period is not a whole number of timesteps or too short for a go, the
            rest and a sweep.
        ValueError: the scene does not compile, or the runs differ in radius or team size.
    """

    def __init__(self, tracks: list, phases: np.ndarray, period: float,
                 rngs: list[np.random.Generator], threads: int = 1) -> None:  # fmt: skip
        phases = np.asarray(phases, dtype=float)
        runs, n = phases.shape
        track = tracks[0]
        if any((t.radius, t.count, t.body) != (track.radius, track.count, track.body)
               for t in tracks):  # fmt: skip
            raise ValueError("a batch of sonar runs needs one track radius, team and body")
        self.tracks, self.rngs, self.period = tracks, rngs, period
        # the light sensors draw as often as the goes take inner periods (the physics decides):
        # a stream of their own keeps the sonar's draws the same whatever the goes do
        self._light_rngs = [rng.spawn(1)[0] for rng in rngs]
        self.radius = radius = float(track.radius)
        model = _scene(n, radius)
        self.physics_steps = 0
        self.substeps = period_ratio(period, model.opt.timestep, "run.control_period")
        if not math.isclose(track.body, 2 * SHELL):
            raise ConfigError(
                "robots.track.body",
                f"{track.body:g} m, but the sonar robot's shell is {2 * SHELL:g} m across "
                "(mjcf/sonar.xml)",
            )
        self._ids(model, n)
        self._open(model, n, runs, threads)
        self._ctrl = self.ctrl[:, self._ctrl_index]  # (R, N, 3) copies; written back in _send
        self._qfrc = self.batch.bind("qfrc_applied")
        self._time = self.batch.bind("time")
        self._site_xpos, self._site_xmat = (
            self.batch.bind("site_xpos"),
            self.batch.bind("site_xmat"),
        )
        self._sensordata = self.batch.bind("sensordata")
        self._scratch = mujoco.MjData(model)  # a run's MjData, copied out for its rays
        dt = model.opt.timestep
        self._inner_dt = INNER * dt
        sonars = [t.sonar for t in tracks]
        sonar = sonars[0]
        if any((o.spacing, o.positions, o.readings, o.rays, o.beam) !=
               (sonar.spacing, sonar.positions, sonar.readings, sonar.rays, sonar.beam)
               for o in sonars):  # fmt: skip
            raise ValueError("a batch of sonar runs needs one sweep (positions, readings, rays)")
        a = sonar.spacing * (np.arange(sonar.positions) - (sonar.positions - 1) / 2)  # 0, +-s
        self._angles = np.concatenate([a, np.pi + a])  # forward positions, then backward
        servo = model.actuator_ctrlrange[self._ctrl_index[0, 2]]
        if self._angles.min() < servo[0] or self._angles.max() > servo[1]:
            raise ConfigError(
                "robots.track.sonar.spacing",
                f"servo positions {self._angles.min():.3f} to {self._angles.max():.3f} rad "
                f"exceed the servo's range {servo[0]:g} to {servo[1]:g} rad (mjcf/sonar.xml)",
            )
        self._settle = round(SETTLE / dt)
        self._swing = round(SWING / dt)
        self._ping = round(1 / (PING * dt))
        self.sweep_steps = len(self._angles) * (self._settle + sonar.readings * self._ping)
        self.sweep_steps += self._swing
        self._rest = round(REST / dt)
        window = self.substeps - self.sweep_steps - self._rest
        self._go_max = window // INNER * INNER
        if self._go_max < INNER:
            raise ConfigError(
                "run.control_period",
                f"{period:g} s leaves no time to drive: the sweep takes "
                f"{self.sweep_steps * dt:g} s and the robots rest {REST:g} s",
            )
        self.arc_max = CRUISE * self._go_max * dt
        offsets = np.linspace(-sonar.beam, sonar.beam, sonar.rays) if sonar.rays > 1 else [0.0]
        self._fan = np.array(offsets)
        shape = (runs, n)
        self.rays = np.zeros(runs, dtype=int)  # sonar rays cast so far, per run
        self.light_rays = np.zeros(runs, dtype=int)  # light-sensor rays cast so far, per run
        self.iteration = 0
        self._integral = np.zeros(shape)  # PID integral, kept across goes
        self._previous = np.zeros(shape)  # the line position of the last inner period (D term)
        self._started = np.zeros(runs, dtype=bool)  # whether a run has had an inner period yet
        self._last_line = np.zeros(shape)  # last line position seen [m] (its sign: where to search)
        self._u = np.zeros(shape)
        self._parked = np.zeros(shape, dtype=bool)
        self._left_xy = np.full((*shape, 2), np.nan)
        self._failed: dict = {}
        # each robot's free joint at its pose on the circle, heading along the tangent
        heading = 0.5 * (phases + np.pi / 2)
        root = np.zeros((runs, n, 7))
        root[..., 0], root[..., 1] = radius * np.cos(phases), radius * np.sin(phases)
        root[..., 3], root[..., 6] = np.cos(heading), np.sin(heading)
        self.qpos[:, self._qpos_index] = root
        self._ctrl[..., 2] = self._angles[0]  # servo at its home, the sweep's first position
        self._send()
        self.qpos[:, self._servo_qpos] = self._angles[0]
        for r in range(runs):
            self._park(r, faulty(tracks[r].leaves, n, 0))
        self.start()
        self._phase = phases.copy()
        self._update_phase()
        self.moved = np.zeros(shape)
        self.lateral, self.wobble = self._where_they_stand()
        self._clear = np.full(shape, np.inf)
        # what a recording shows of the sensors: each light sensor's spot and reading at the
        # last inner period of a go, and each servo position's ray at the last sweep
        self.light_hits = np.full((*shape, len(LIGHTS), 3), np.nan)
        self.beams = np.full((*shape, len(self._angles), 4), np.nan)
        self._time[:] = -self.sweep_steps * dt
        self._sweep()
        self._time[:] = 0.0  # exactly (the sum of 2 ms steps from -T_sweep is 0 to ~1e-13)
        # the pause before k = 0 is the team's set-up, as mj_forward is: the run's physics steps
        # are those of its simulated time (sim_time / timestep)
        self.physics_steps = 0
        self._clearance_sample(np.ones(runs, dtype=bool))
        self.clearance = self._finish_clearance()
        if self._failed:  # the set-up itself broke down: no run of it can start
            raise next(iter(self._failed.values()))

    # -- building ------------------------------------------------------------------------------

    def _ids(self, model: mujoco.MjModel, n: int) -> None:
        """Resolve every name to ids once."""
        obj = mujoco.mjtObj

        def idx(kind, name: str) -> int:
            k = mujoco.mj_name2id(model, kind, name)
            if k < 0:
                raise ValueError(f"the sonar scene has no {name}")
            return k

        qpos, qvel, ctrl, enc = (np.zeros((n, k), dtype=int) for k in (7, 6, 3, 2))
        self._chassis = np.zeros(n, dtype=int)
        self._sonar = np.zeros(n, dtype=int)
        self._lights = np.zeros((n, len(LIGHTS)), dtype=int)
        self._servo_qpos = np.zeros(n, dtype=int)
        for i in range(n):
            p = f"r{i + 1}/"
            self._chassis[i] = chassis = idx(obj.mjOBJ_BODY, p + "chassis")
            free = model.body_jntadr[model.body_rootid[chassis]]
            qpos[i] = model.jnt_qposadr[free] + np.arange(7)
            qvel[i] = model.jnt_dofadr[free] + np.arange(6)
            for k, name in enumerate(("left_wheel_motor", "right_wheel_motor", "servo_motor")):
                ctrl[i, k] = idx(obj.mjOBJ_ACTUATOR, p + name)
            for k, name in enumerate(("left_wheel_encoder", "right_wheel_encoder")):
                enc[i, k] = model.sensor_adr[idx(obj.mjOBJ_SENSOR, p + name)]
            self._sonar[i] = idx(obj.mjOBJ_SITE, p + "sonar")
            self._lights[i] = [idx(obj.mjOBJ_SITE, p + s) for s in LIGHTS]
            self._servo_qpos[i] = model.jnt_qposadr[idx(obj.mjOBJ_JOINT, p + "servo")]
        self._qpos_index, self._qvel_index, self._ctrl_index, self._enc_index = (
            qpos,
            qvel,
            ctrl,
            enc,
        )
        wheel = idx(obj.mjOBJ_GEOM, "r1/left_wheel_geom")
        self.wheel_radius = float(model.geom_size[wheel][0])
        left = model.body_pos[idx(obj.mjOBJ_BODY, "r1/left_wheel")]
        right = model.body_pos[idx(obj.mjOBJ_BODY, "r1/right_wheel")]
        self.track_width = float(np.linalg.norm(left - right))
        self.wheel_limit = float(model.actuator_ctrlrange[ctrl[0, 0], 1])
        self.max_speed = self.wheel_radius * self.wheel_limit
        self._light_y = model.site_pos[self._lights[0], 1].copy()  # lateral offsets [m]
        # reflectance of every geom a light ray can hit (the floor, the floor-coloured disc)
        self._reflect = np.full(model.ngeom, REFLECTANCE["floor"])
        for name, colour in (("tape_outer_white", "white"), ("tape_inner_white", "white"),
                             ("tape_black", "black")):  # fmt: skip
            self._reflect[idx(obj.mjOBJ_GEOM, name)] = REFLECTANCE[colour]
        # the robot each body belongs to (-1: the world), for the hit geoms of the sonar rays
        self._body_robot = np.full(model.nbody, -1)
        for i, c in enumerate(self._chassis):
            self._body_robot[model.body_rootid == model.body_rootid[c]] = i
        self._light_mask = np.array([1, 1, 0, 0, 0, 0], dtype=np.uint8)  # floor and tape
        self._sonar_mask = np.array([0, 0, 0, 1, 0, 0], dtype=np.uint8)  # robots' collision

    # -- Plant protocol --------------------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of robots of a run."""
        return len(self._chassis)

    @property
    def time(self) -> float:
        """Simulated time of the first run [s] (the runs step together)."""
        return float(self._time[0])

    @property
    def track(self):
        """The first run's track (what the runs share: radius, team, sweep)."""
        return self.tracks[0]

    def observe(self) -> TrackObservation:
        """The last pause's readings, the true unwrapped phases now, and the last go's numbers,
        (R, N, ...) each."""
        gone = self._parked
        nan = np.where(gone, np.nan, 1.0)
        return TrackObservation(
            readings=np.where(gone[..., None], np.nan, self.readings),
            phases=self._phase.copy(),
            positions=np.where(gone[..., None], self._left_xy, self._xy_heading()[0]),
            false=self.false & ~gone[..., None],
            moved=np.where(gone, 0.0, self.moved),
            lateral=self.lateral * nan,
            wobble=self.wobble * nan,
            clearance=self.clearance * nan,
            lights=np.where(gone[..., None, None], np.nan, self.light_hits),
            beams=np.where(gone[..., None, None], np.nan, self.beams),
        )

    def _still(self) -> np.ndarray:
        """(R, N) the robots that cannot move this iteration: stalled or departed."""
        n, k = self.n, self.iteration
        return np.array([faulty(t.stalls, n, k) | faulty(t.leaves, n, k) for t in self.tracks])

    def actuate(self, u: np.ndarray) -> np.ndarray:
        """Hold (R, N) phase moves [rad] for the next go; stalled and departed robots do not move.

        Returns:
            (R, N) |R u_i| over the longest arc a go can drive (``arc_max``).
        """
        u = np.asarray(u, dtype=float)
        self._u = np.where(self._still(), 0.0, np.maximum(u, 0.0))
        return np.abs(self.radius * u) / self.arc_max

    def advance(self) -> dict:
        """One iteration of ``period`` seconds: the go, the idle pause, the sonar sweep; returns
        the runs that diverged in it."""
        self._failed = {}
        start = self._phase.copy()
        self._clear[:] = np.inf
        go = self._go()
        self._ctrl[..., :2] = 0.0  # the pause: wheels held
        self._send()
        self._awake(False)
        self._steps(self.substeps - self.sweep_steps - go)
        # a robot that leaves at iteration k is gone from the pause before k: the sweep that
        # the observation of k shows does not see it (as the ideal plant and the law take it)
        for r, t in enumerate(self.tracks):
            self._park(r, faulty(t.leaves, self.n, self.iteration + 1) & ~self._parked[r])
        self._sweep()
        self._update_phase()
        self._clearance_sample(np.ones(self.runs, dtype=bool))
        self.clearance = self._finish_clearance()
        self.moved = self._phase - start
        self.iteration += 1
        return self._failed

    def _steps(self, n: int) -> None:
        """Step the live runs n steps; the runs that fail are kept for ``advance`` to return."""
        if n > 0:
            self._failed.update(self.steps(n))

    def _send(self) -> None:
        """Write the controls (R, N, 3) into the batch."""
        self.ctrl[:, self._ctrl_index] = self._ctrl

    # -- the go ----------------------------------------------------------------------------------

    def _go(self) -> int:
        """Drive every robot its arc R u_i on the line follower; returns the physics steps used.

        The runs step together; a run whose robots have all stopped is in its pause from the next
        inner period on (wheels held, asleep), as on its own."""
        r = self.wheel_radius
        target = self.radius * self._u
        driving = target > 0
        tick = 2 * np.pi / ENCODER_COUNTS
        enc0 = np.floor(self._encoders() / tick)
        shape = driving.shape
        lat_sq, wob_sq, count = np.zeros(shape), np.zeros(shape), np.zeros(shape)
        here_lat, here_wob = np.zeros(shape), np.zeros(shape)
        self._ctrl[..., 2] = self._angles[0]  # the servo goes home for the next sweep
        self._send()
        self._awake(True)
        going = np.ones(self.runs, dtype=bool)
        used = 0
        while True:
            stopping = going & ~(driving.any(axis=1) & (used < self._go_max))
            if stopping.any():  # these runs' goes end here: where they stand, then the pause
                lat, wob = self._where_they_stand()
                here_lat[stopping], here_wob[stopping] = lat[stopping], wob[stopping]
                self._ctrl[stopping, :, :2] = 0.0
                self._send()
                self._awake(False, stopping)
                going &= ~stopping
            if not going.any():
                break
            travelled = r * 0.5 * tick * (np.floor(self._encoders() / tick) - enc0).sum(axis=2)
            remaining = target - travelled
            driving &= remaining > 0
            v = np.where(driving, np.minimum(CRUISE, remaining / self._inner_dt), 0.0)
            line = self._line_position(driving, going)
            w = self._pid(line, driving, going) * (v / CRUISE)
            half = 0.5 * self.track_width * w
            wheels = np.stack([v - half, v + half], axis=-1) / r
            self._ctrl[going, :, :2] = np.clip(wheels, -self.wheel_limit, self.wheel_limit)[going]
            self._send()
            self._steps(INNER)
            used += INNER
            lateral, wobble = self._offsets()
            lat_sq += np.where(driving, lateral**2, 0.0)
            wob_sq += np.where(driving, wobble**2, 0.0)
            count += driving
            self._clearance_sample(going)
        some = count > 0
        self.lateral = np.where(some, np.sqrt(lat_sq / np.maximum(count, 1)), here_lat)
        self.wobble = np.where(some, np.sqrt(wob_sq / np.maximum(count, 1)), here_wob)
        return used

    def _encoders(self) -> np.ndarray:
        """(R, N, 2) the wheel encoders' angles [rad]."""
        return self._sensordata[:, self._enc_index]

    def _line_position(self, driving: np.ndarray, going: np.ndarray) -> np.ndarray:
        """(R, N) lateral position of the black stripe seen by the light sensors [m], left +, of
        the runs ``going`` (R,) (the others draw nothing: they are in their pause).

        Each sensor casts a ray down (its site's +Z) against the floor and the tape; the hit geom's
        reflectance plus noise under BLACK_THRESHOLD is black. Kinematics are one physics step old
        (those of the last step's start): 0.2 mm at 0.1 m/s.
        """
        model, data = self.model, self._scratch
        n, k = self._lights.shape
        reading = np.full((*driving.shape, k), REFLECTANCE["floor"])
        geom = np.zeros(1, dtype=np.int32)
        down = np.array([0.0, 0.0, -1.0])
        for run in np.flatnonzero(going):
            if driving[run].any():
                self.batch.get_data(int(run), data)
            for i in np.flatnonzero(driving[run]):
                for j, site in enumerate(self._lights[i]):
                    mujoco.mj_ray(
                        model, data, data.site_xpos[site], down, self._light_mask, 1, -1, geom
                    )
                    if geom[0] >= 0:
                        reading[run, i, j] = self._reflect[geom[0]]
            self.light_rays[run] += int(driving[run].sum()) * k
            reading[run] += self._light_rngs[run].normal(0.0, LIGHT_NOISE, (n, k))
        hits = self.light_hits  # where each sensor looks (its site, on the floor) and reads
        spots = self._site_xpos[:, self._lights]  # (R, N, k, 3)
        hits[driving, :, :2] = spots[driving][..., :2]
        hits[driving, :, 2] = reading[driving]
        black = reading < BLACK_THRESHOLD
        seen = black.any(axis=-1)
        mean = (black * self._light_y).sum(axis=-1) / np.maximum(black.sum(axis=-1), 1)
        line = np.where(seen, mean, np.copysign(LOST, self._last_line))
        self._last_line = np.where(seen & driving, mean, self._last_line)
        return line

    def _pid(self, line: np.ndarray, driving: np.ndarray, going: np.ndarray) -> np.ndarray:
        """(R, N) yaw rate [rad/s] of the line follower's PID on the line position [m], in the
        runs ``going`` (R,) an inner period of their go."""
        dt = self._inner_dt
        clamp = I_CLAMP / KI
        self._integral = np.where(driving, np.clip(self._integral + line * dt, -clamp, clamp),
                                  self._integral)  # fmt: skip
        first = going & ~self._started  # a run's first inner period: no kick at its start
        previous = np.where(first[:, None], line, self._previous)
        self._started |= going
        self._previous = np.where(driving, line, previous)
        return KP * line + KI * self._integral + KD * (line - previous) / dt

    # -- the pause's sweep -----------------------------------------------------------------------

    def _sweep(self) -> None:
        """Turn the sonar through its positions, settle, ping; set readings and false."""
        runs, n = self.runs, self.n
        sonar = self.track.sonar
        positions, m = len(self._angles), sonar.readings
        self._awake(True)
        # every draw of the sweep at once, whatever the probabilities: the same bits per seed
        draws = []
        for rng, t in zip(self.rngs, self.tracks, strict=True):
            o = t.sonar
            draws.append((
                rng.random((n, positions)) < o.obstruction,
                rng.uniform(o.near, o.range, (n, positions)),
                rng.random((n, positions, m)) < o.miss,
                rng.random((n, positions, m)) < o.echoes,
                rng.random((n, positions, m)),
                rng.uniform(-o.noise, o.noise, (n, positions, m)),
            ))  # fmt: skip
        obstructed, obstacle, missed, echoed, partner, noise = (
            np.stack(x) for x in zip(*draws, strict=True)
        )
        raw = np.full((runs, n, positions, m), np.nan)
        fake = np.zeros((runs, n, positions, m), dtype=bool)  # not a robot's body
        present = ~self._parked
        origin, heading = np.zeros((runs, n, positions, 2)), np.zeros((runs, n, positions))
        robots = np.arange(n)
        for p, angle in enumerate(self._angles):
            self._ctrl[..., 2] = angle
            self._send()
            self._steps(self._settle + (self._swing if p == len(self._angles) // 2 else 0))
            beam = self._site_xmat[:, self._sonar].reshape(runs, n, 3, 3)[..., 2]
            origin[:, :, p] = self._site_xpos[:, self._sonar, :2]
            heading[:, :, p] = np.arctan2(beam[..., 1], beam[..., 0])
            for q in range(m):
                body = self._ranges()  # (R, N) nearest robot return [m], inf for none
                sonars = self._site_xpos[:, self._sonar]
                for run in range(runs):
                    for i in np.flatnonzero(present[run]):
                        value, false = body[run, i], False
                        if obstructed[run, i, p] and obstacle[run, i, p] < value:
                            value, false = obstacle[run, i, p], True
                        others = np.flatnonzero(present[run] & (robots != i))
                        if echoed[run, i, p, q] and len(others):
                            j = others[int(partner[run, i, p, q] * len(others))]
                            value = 0.5 * float(np.linalg.norm(sonars[run, j] - sonars[run, i]))
                            false = True
                        if missed[run, i, p, q] or not np.isfinite(value):
                            continue
                        raw[run, i, p, q] = value + noise[run, i, p, q]
                        fake[run, i, p, q] = false
                self._steps(self._ping)
        self._awake(False)
        self.readings, self.false, median = self._pipeline(raw, fake)
        # each position's return as a ray: from the transducer along its beam to the median range
        reach = np.where(np.isfinite(median), median - SHELL - OFFSET, np.nan)
        self.beams[..., :2] = origin
        self.beams[..., 2:] = origin + reach[..., None] * np.stack(
            [np.cos(heading), np.sin(heading)], -1
        )

    def _ranges(self) -> np.ndarray:
        """(R, N) nearest return [m] of each present robot's fan of rays against the other robots'
        collision geoms (group 3), its own chassis excluded; inf for none."""
        model, data = self.model, self._scratch
        fan, nray = self._fan, len(self._fan)
        cutoff = 2 * self.radius + 0.5
        out = np.full(self._parked.shape, np.inf)
        geom = np.zeros(nray, dtype=np.int32)
        dist = np.zeros(nray)
        for run in range(self.runs):
            self.batch.get_data(run, data)
            for i in np.flatnonzero(~self._parked[run]):
                site = self._sonar[i]
                beam = data.site_xmat[site].reshape(3, 3)[:, 2]
                heading = math.atan2(beam[1], beam[0])
                vec = np.zeros((nray, 3))
                vec[:, 0], vec[:, 1] = np.cos(heading + fan), np.sin(heading + fan)
                mujoco.mj_multiRay(model, data, data.site_xpos[site], vec.ravel(),
                                   self._sonar_mask, 0, self._chassis[i], geom, dist, None, nray,
                                   cutoff)  # fmt: skip
                hit = (geom >= 0) & (self._body_robot[model.geom_bodyid[geom]] != i)
                if hit.any():
                    out[run, i] = dist[hit].min()
                self.rays[run] += nray
        return out

    def _pipeline(self, raw: np.ndarray, fake: np.ndarray) -> tuple[np.ndarray, ...]:
        """§3.1: (R, N, positions, m) raw readings [m] -> (R, N, 2) proximity distances [behind,
        ahead] [m] (NaN: n.a.), (R, N, 2) false flags, and (R, N, positions) each position's
        median (the calibrated distance, NaN: none)."""
        near = np.array([t.sonar.near for t in self.tracks])[:, None, None, None]
        reach = np.array([t.sonar.range for t in self.tracks])[:, None, None, None]
        kept = (raw >= near) & (raw <= 2 * self.radius)
        distance = raw + SHELL + OFFSET  # the calibration: centre-to-centre
        kept &= distance <= reach  # (3): n.a. beyond r_v
        distance = np.where(kept, distance, np.nan)
        runs, n, positions = raw.shape[:3]
        median = np.full((runs, n, positions), np.nan)
        false = np.zeros((runs, n, positions), dtype=bool)
        for run in range(runs):
            for i in range(n):
                for p in range(positions):
                    values = distance[run, i, p]
                    ok = np.flatnonzero(np.isfinite(values))
                    if not len(ok):
                        continue
                    order = ok[np.argsort(values[ok], kind="stable")]
                    mid = order[(len(order) - 1) // 2 : len(order) // 2 + 1]  # one or two middles
                    median[run, i, p] = values[mid].mean()
                    false[run, i, p] = fake[run, i, p, mid].any()
        readings = np.full((runs, n, 2), np.nan)
        flags = np.zeros((runs, n, 2), dtype=bool)
        half = positions // 2
        for side, sl in ((1, slice(0, half)), (0, slice(half, positions))):  # ahead, behind
            part = median[..., sl]
            seen = np.isfinite(part).any(axis=-1)
            best = np.argmin(np.where(np.isfinite(part), part, np.inf), axis=-1)[..., None]
            readings[..., side] = np.where(seen, np.take_along_axis(part, best, -1)[..., 0], np.nan)
            flags[..., side] = seen & np.take_along_axis(false[..., sl], best, -1)[..., 0]
        return readings, flags, median

    # -- truth -----------------------------------------------------------------------------------

    def _xy_heading(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, N, 2) axle midpoints [m] and (R, N) headings [rad]."""
        pose = self.qpos[:, self._qpos_index]
        return pose[..., :2].copy(), planar_yaw(pose)

    def _offsets(self) -> tuple[np.ndarray, np.ndarray]:
        """(R, N) distance of the axle midpoint from the circle [m] and heading error [rad]."""
        xy, heading = self._xy_heading()
        tangent = np.arctan2(xy[..., 1], xy[..., 0]) + np.pi / 2
        wobble = np.angle(np.exp(1j * (heading - tangent)))
        return np.hypot(xy[..., 0], xy[..., 1]) - self.radius, wobble

    def _where_they_stand(self) -> tuple[np.ndarray, np.ndarray]:
        lateral, wobble = self._offsets()
        return np.abs(lateral), np.abs(wobble)

    def _update_phase(self) -> None:
        """Unwrap the phases of the robots on the track (a parked robot's stays frozen)."""
        xy, _ = self._xy_heading()
        now = np.arctan2(xy[..., 1], xy[..., 0])
        step = np.angle(np.exp(1j * (now - self._phase)))
        self._phase = np.where(self._parked, self._phase, self._phase + step)

    def _clearance_sample(self, runs: np.ndarray) -> None:
        """The least centre-to-centre distance now, into the period's of the runs ``runs``."""
        xy, _ = self._xy_heading()
        diff = xy[:, :, None, :] - xy[:, None, :, :]
        d = np.hypot(diff[..., 0], diff[..., 1])
        present = ~self._parked
        d[~(present[:, :, None] & present[:, None, :])] = np.inf
        d[:, np.arange(self.n), np.arange(self.n)] = np.inf
        self._clear = np.where(runs[:, None], np.minimum(self._clear, d.min(axis=2)), self._clear)

    def _finish_clearance(self) -> np.ndarray:
        return np.where(np.isfinite(self._clear), self._clear, np.nan)

    def _park(self, run: int, leaving: np.ndarray) -> None:
        """Put run ``run``'s robots that leave at rest far outside, in a row, wheels held."""
        for i in np.flatnonzero(leaving):
            self._left_xy[run, i] = self.qpos[run, self._qpos_index[i, :2]]  # its frozen place
            self.qpos[run, self._qpos_index[i]] = [PARK + 2.0 * i, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
            self.qvel[run, self._qvel_index[i]] = 0.0
            self._ctrl[run, i, :2] = 0.0
            self._parked[run, i] = True
        if leaving.any():
            self._send()
            self.batch.forward(ids=[run])

    def _awake(self, awake: bool, runs: np.ndarray | None = None) -> None:
        """Keep every robot of ``runs`` (default all) awake (the go, the sweep) or let them sleep
        (the idle): ``SLEEP``."""
        if SLEEP:
            runs = np.arange(self.runs) if runs is None else np.flatnonzero(runs)
            self._qfrc[np.ix_(runs, self._qvel_index[:, 0])] = WAKE if awake else 0.0


@functools.lru_cache(maxsize=4)
def _scene(n: int, radius: float) -> mujoco.MjModel:
    """The compiled track of n sonar robots, each robot's frame at the origin (a run's phases are
    its state, never its model), the tape at ``radius``, island sleeping allowed (``SLEEP``)."""
    root = compose("sonar", np.zeros((n, 3)), arena="track")
    _place_tape(root, radius)
    model = compile_scene(root)
    if SLEEP:
        model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
        model.tree_sleep_policy[:] = mujoco.mjtSleepPolicy.mjSLEEP_ALLOWED
    return model


def _place_tape(root, radius: float) -> None:
    """Move the tape discs to ``radius``: each keeps its offset from the file's centre line
    R0 = (black + inner white) / 2 (the file's widths stay)."""
    discs = {
        name: root.find("geom", name)
        for name in ("tape_outer_white", "tape_black", "tape_inner_white", "tape_inner_floor")
    }
    r0 = 0.5 * (discs["tape_black"].size[0] + discs["tape_inner_white"].size[0])
    for disc in discs.values():
        disc.size = [radius + disc.size[0] - r0, disc.size[1]]
    black = discs["tape_black"].size[0] - radius
    white = discs["tape_outer_white"].size[0] - radius
    if not 0 < black < white < radius:
        raise ValueError(f"tape of half-widths {black} and {white} m on a {radius} m circle")
