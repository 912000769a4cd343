"""The simulated cell: MuJoCo physics standing in for the robot cell.

`mjcf` turns a scene into a MuJoCo model (hose as a discrete elastic rod, clips,
obstacles, parallel gripper with tactile pads); `world.SimWorld` steps it synchronously,
composed of `motion` (TCP set-points), `fingers`, `taxels`, `contacts`, `hose_truth`,
`clamp_forces` and `clip_capture`; `app` serves it in real time.
"""
