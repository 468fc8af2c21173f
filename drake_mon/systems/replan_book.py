"""The layout of the Replanner's bookkeeping state (:class:`~drake_mon.systems.replanner.
Replanner`, one discrete state vector): the index of each slot."""

(SAT_SINCE, LAST_SWITCH, LAST_FAILURE, PENDING_TIME, WINDOW_END, PLAN_INDEX, PENDING_INDEX,
 REGION, ROTATION, PENDING_ROTATION, HOLD) = range(11)
"""Slots: since when every leader saturates (−1: not), the last switch, the last failure
(or the back-off's end), the pending switch time (−1: none), the window's end [virtual s],
the plan in force and the pending one (indices), the trackers' region window, the rotation
in force and the pending one (indices), the hold's start (−1: none) [clock s]."""
