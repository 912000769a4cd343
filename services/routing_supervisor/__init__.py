"""The routing supervisor: the loop of the paper's Figure 6, from touch to clipping.

Shell (the service's I/O), one idea per module: `app` (wiring, watchers, the route server),
`procedure` (the Figure 6 steps, the only writer of a `Route`), `transitions` (the current
state and its publication), `inputs` (freshness and HOLD), `robot_link` (commands to the
robot gateway, the motion guard, aborts), `requests` (shape estimator and field planner),
`skill` (the clipping skill's motions).

Pure (numpy, scipy and `shared` types only; no time, logging or I/O): `route` (a route's
bookkeeping and its rules), `machine` (states and transitions), `touch` (α, q, γ), `closing`
(finding D), `alignment`, `lookahead` (Δχ), `progress` (ΔS), `clipping` (the skill's
poses), `near_target`, `retention`, `waypoints`, `pose`.
"""
