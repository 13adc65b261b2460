"""Column layout of the autopilot's tables: parameters and states of N vessels, field-major.

The compiled step reads table[FIELD, vessel]; each field is one contiguous numpy row, so
`state[DESIRED_SPEED]` is the vector of every vessel's desired speed.
"""

# Parameters, set once (float): switching, speed profile, steering limits, reference-model
# coefficients (a1, a2, a3 of Eq. 3.17), scheduled gains (0: displacement, 1: planing),
# operating points, speed feed-forward, follow-me, the course of the COURSE mode.
(R_A, SLIP_RADIUS, MISSED_K, V_MIN, V_MAX, SIGMA, TURN_THROTTLE, MAX_HANDLEBAR,
 HEAD_A1, HEAD_A2, HEAD_A3, SPEED_A1, SPEED_A2, SPEED_A3,
 KP_H0, KP_H1, KI_H0, KI_H1, KD_H0, KD_H1, KP_S0, KP_S1, KI_S0, KI_S1,
 U_DISPLACEMENT, U_PLANING, X_U, X_UU, THRUST_IDLE, THRUST_SPAN,
 FOLLOW_DISTANCE, FOLLOW_ANGLE, CRUMB_SPACING, CRUMB_INTERVAL, GAP_GAIN, LOOKAHEAD,
 COURSE_HEADING, COURSE_SPEED) = range(38)
PARAM_FIELDS = 38

# Float state: the current leg, the switch's timers, the continuous LOS angle, the two
# reference models (value, rate, acceleration), the integrators, the outputs, the last
# breadcrumb drop.
(LEG_X, LEG_Y, TIME_ON_WP, CLOSEST, DIST_AT_START, LOS_ACC, LOS_PREV,
 HEAD_REF, HEAD_REF_RATE, HEAD_REF_ACC, SPEED_REF, SPEED_REF_RATE, SPEED_REF_ACC,
 INT_HEADING, INT_SPEED, DESIRED_SPEED, HANDLEBAR_CMD, THROTTLE_CMD,
 DROP_X, DROP_Y, DROP_T) = range(21)
STATE_FIELDS = 21

# Integer state: waypoints appended so far, the active one's number, the mode, the leader
# (-1: none), and two switches.
COUNT, ACTIVE, MODE, LEADER, CAPTURE_LINE, SLOW_OFF_COURSE = range(6)
INT_FIELDS = 6

# Modes: COURSE holds a heading at a speed (the thesis GUI's Semi manual).
HOLD, ROUTE, FOLLOW, COURSE = range(4)
MODE_NAMES = ("hold", "route", "follow", "course")

# Events the compiled steps report: rows KIND, VESSEL, WAYPOINT of an event buffer.
(REACHED_RADIUS, REACHED_SLIP, REACHED_CAPTURE_LINE, MISSED_TIMEOUT, MISSED_QUEUE_FULL,
 MODE_CHANGED) = range(6)
EVENT_KIND, EVENT_VESSEL, EVENT_WAYPOINT = range(3)
