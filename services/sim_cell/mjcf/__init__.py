"""Scene → MJCF: the simulated cell as a MuJoCo model (hose, clips, obstacles, gripper).

Pure (numpy, scipy and the standard library): it returns an XML string and the bookkeeping
the world needs to set the model up. `layout` (which vertex sits at which arc, which a
clamp holds), `hose`, `fixtures` (clips, obstacles, table), `gripper`, `shape` (the initial
shape) and `cell`, which puts a scene's document together. The modelling choices follow
../shared/docs/sim-notes.md.
"""
