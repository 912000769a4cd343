"""Contact bits of the cell's geoms: a pair collides when ``contype`` of one meets
``conaffinity`` of the other.

Hose 1, gripper 2, obstacles and table 4, clips 8. The hose touches the gripper, the
obstacles and the table; the gripper touches everything but itself and the hose touches
no clip.
"""

HOSE_BIT = 1
GRIPPER_BIT = 2
FIXTURE_BIT = 4
CLIP_BIT = 8
