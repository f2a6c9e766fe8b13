"""Planning whole manipulations on the floor: from a start pose to a goal pose by slides, tumbles and pivots.

The room is built on the rest of the solver (plans, placements, sweeps'
schedules, the executor) and nothing in the rest of the solver imports it.
"""
