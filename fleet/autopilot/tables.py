"""The autopilot's tables: parameters and states of N vessels, field-major (links.table).

The compiled step reads table[FIELD, vessel]; each field is one contiguous numpy row, so
`state[ApState.DESIRED_SPEED]` is the vector of every vessel's desired speed.
"""

from enum import IntEnum

from links.table import Fields


class ApParam(Fields):
    """Autopilot parameters, set once per vessel (a GCS may retask them)."""

    R_A = "m", "radius of acceptance (Eq. 3.2)"
    R_A_SET = "m", "the radius of acceptance set; on the controller host R_A grows from it "\
        "with the link's loss"
    SLIP_RADIUS = "m", "MOOS-IvP slip radius; 0: not used"
    MISSED_K = "-", "k of the missed-waypoint timeout (Eq. 3.4); inf: none"
    V_MIN = "m/s", "lower speed of the Gaussian profile (Eq. 3.12)"
    V_MAX = "m/s", "upper speed of the Gaussian profile (Eq. 3.12)"
    SIGMA = "rad", "width of the Gaussian profile (Eq. 3.12)"
    TURN_THROTTLE = "%", "throttle kept while well off course (a jet steers with thrust)"
    MAX_HANDLEBAR = "rad", "steering saturation"
    HEAD_A1 = "1/s", "heading reference model a1 (Eq. 3.17)"
    HEAD_A2 = "1/s^2", "heading reference model a2"
    HEAD_A3 = "1/s^3", "heading reference model a3"
    SPEED_A1 = "1/s", "speed reference model a1"
    SPEED_A2 = "1/s^2", "speed reference model a2"
    SPEED_A3 = "1/s^3", "speed reference model a3"
    KP_H0 = "rad/rad", "heading P gain, displacement operating point"
    KP_H1 = "rad/rad", "heading P gain, planing operating point"
    KI_H0 = "1/s", "heading I gain, displacement"
    KI_H1 = "1/s", "heading I gain, planing"
    KD_H0 = "s", "heading D gain, displacement"
    KD_H1 = "s", "heading D gain, planing"
    KP_S0 = "%/(m/s)", "speed P gain, displacement"
    KP_S1 = "%/(m/s)", "speed P gain, planing"
    KI_S0 = "%/m", "speed I gain, displacement"
    KI_S1 = "%/m", "speed I gain, planing"
    U_DISPLACEMENT = "m/s", "operating point of the displacement gain set"
    U_PLANING = "m/s", "operating point of the planing gain set"
    X_U = "N s/m", "linear surge damping, for the speed feed-forward"
    X_UU = "N s^2/m^2", "quadratic surge damping, for the speed feed-forward"
    JET_IDLE = "m/s", "jet speed at 0 % throttle, for the speed feed-forward"
    JET_SPAN = "m/s", "jet speed from 0 % to 100 % throttle, for the speed feed-forward"
    JET_RHO_AREA = "kg/m", "rho A_n of the jet's nozzle, for the speed feed-forward"
    FOLLOW_DISTANCE = "m", "follow-me: distance of the station from the leader"
    FOLLOW_ANGLE = "rad", "follow-me: bearing of the station from the leader's bow"
    CRUMB_SPACING = "m", "follow-me: a breadcrumb each time the leader moved this far"
    CRUMB_INTERVAL = "s", "follow-me: a breadcrumb at least this often"
    GAP_GAIN = "1/s", "follow-me: extra speed per metre the station is ahead"
    LOOKAHEAD = "m", "follow-me: caught up, steer this far ahead of the station"
    PURSUIT_DISTANCE = "m", "follow-me: farther than this from the station, drop the "\
        "breadcrumbs and make for it (inf: never)"
    COURSE_HEADING = "rad", "COURSE mode: the heading held"
    COURSE_SPEED = "m/s", "COURSE mode: the speed held"
    ORBIT_N = "m", "ORBIT mode: north of the circle's centre"
    ORBIT_E = "m", "ORBIT mode: east of the circle's centre"
    ORBIT_RADIUS = "m", "ORBIT mode: the circle's radius (0: as tight as the vessel turns)"


class ApState(Fields):
    """Autopilot float state: the leg, the switch's timers, the continuous LOS angle, the two
    reference models, the integrators and the last breadcrumb drop (the outputs go into an
    Actuation table)."""

    LEG_X = "m", "north of the start of the active leg"
    LEG_Y = "m", "east of the start of the active leg"
    TIME_ON_WP = "s", "time spent on the active waypoint"
    CLOSEST = "m", "closest approach to the active waypoint so far"
    DIST_AT_START = "m", "distance to the active waypoint when it became active"
    LOS_ACC = "rad", "the continuous (unwrapped) LOS angle"
    LOS_PREV = "rad", "the last LOS angle, wrapped"
    HEAD_REF = "rad", "heading reference"
    HEAD_REF_RATE = "rad/s", "heading reference rate"
    HEAD_REF_ACC = "rad/s^2", "heading reference acceleration"
    SPEED_REF = "m/s", "speed reference"
    SPEED_REF_RATE = "m/s^2", "speed reference rate"
    SPEED_REF_ACC = "m/s^3", "speed reference acceleration"
    INT_HEADING = "rad s", "heading PID integrator"
    INT_SPEED = "m", "speed PID integrator"
    DESIRED_SPEED = "m/s", "the guidance's desired speed (NaN: decided elsewhere)"
    DROP_X = "m", "follow-me: the leader's north at the last breadcrumb"
    DROP_Y = "m", "follow-me: the leader's east at the last breadcrumb"
    DROP_T = "s", "follow-me: time of the last breadcrumb"
    AVOID_COURSE = "rad", "COLREGs avoidance: the offset added to the guidance's course "\
        "(fleet/traffic/helm.py; positive to starboard)"
    AVOID_SPEED_CUT = "-", "COLREGs avoidance: the share of the desired speed taken off "\
        "(0: none, 1: stop)"


class ApInt(Fields):
    """Autopilot integer state."""

    COUNT = "-", "waypoints ever appended to the queue"
    ACTIVE = "-", "number of the waypoint being steered to"
    MODE = "-", "ApMode"
    LEADER = "-", "row of the vessel followed; -1: none"
    CAPTURE_LINE = "0/1", "the capture-line switch is on"
    SLOW_OFF_COURSE = "0/1", "Eq. 3.12 applies to the heading error too"
    STEER_COURSE = "0/1", "the sideslip taken out: the course, not the heading, steered"


class ApMode(IntEnum):
    """What an autopilot does: HOLD idles with the helm centred, COURSE holds a heading at a
    speed (the GUI's Semi manual), ORBIT keeps a vessel that cannot stop on a circle."""

    HOLD = 0
    ROUTE = 1
    FOLLOW = 2
    COURSE = 3
    ORBIT = 4


MODE_NAMES = tuple(m.name.lower() for m in ApMode)


class ApEvent(IntEnum):
    """Kinds of event the compiled steps report."""

    REACHED_RADIUS = 0
    REACHED_SLIP = 1
    REACHED_CAPTURE_LINE = 2
    MISSED_TIMEOUT = 3
    MISSED_QUEUE_FULL = 4
    MODE_CHANGED = 5


class EventRow(Fields):
    """Rows of an autopilot event buffer, one column per event."""

    KIND = "-", "ApEvent"
    VESSEL = "-", "the vessel's row"
    WAYPOINT = "-", "the waypoint's number; -1: none"
