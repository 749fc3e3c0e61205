"""Names of the grain states, the cached-verdict kinds and the support codes.

Numba-free, so analysis can use the names without loading the compiled core.
Compiled kernels read these module-level integers as compile-time constants.

Grain states (``state``, int8; the state variable of every output file):

=====  ==========  =============================================
value  name        meaning
=====  ==========  =============================================
1      FREE        moving, no contact (saltation, free flight)
2      ROLL_ONE    moving on one support (rolling or sliding over it)
3      ROLL_TWO    moving on two supports
4      RESTING     at rest, able to move
5      LOCKED      at rest, no direction of motion avoids its contacts
=====  ==========  =============================================

A moving grain on ``k`` supports has state ``FREE + k``; a grain is at rest
when ``state >= RESTING``.
"""

FREE = 1
ROLL_ONE = 2
ROLL_TWO = 3
RESTING = 4
LOCKED = 5

STATE_MEANINGS = (
    "moving_no_contact moving_on_one_support moving_on_two_supports "
    "at_rest_able_to_move at_rest_locked"
)
"""CF ``flag_meanings`` of the ``state`` variable, values 1..5."""

FLOOR = -1
"""Contact or support code of the floor z = 0."""

NONE = -2
"""Empty support slot."""

# The cached verdict of a resting grain (``valid``, int8):
STALE = 0     # a neighbour or wake maker changed since it was last looked at
CACHED = 1    # its thresholds u_lo <= u <= u_hi hold until a neighbour changes
UNCACHED = 2  # looked at, verdict not cached (it must be looked at every step),
              # and nothing has changed around it since
WAKE = 3      # only its shading changed since it was last looked at: its contacts
              # (kept in ``looked``) and its locked test still hold
