"""The scene: what a routing task is (`model`), its checks (`checks`), its board frame
(`board`) and its file (`file`). Import every public name from here.
"""

from shared.scene.board import BoardPose, board_to_world
from shared.scene.checks import MAX_CABLE_LENGTH_M, MAX_CLIP_DISTANCE_M, MILLIMETRES_HINT
from shared.scene.file import Generated, SceneFile, load_scene, parse_scene_file, read_scene_file
from shared.scene.model import Cable, Clip, Obstacle, Scene, Solid, Vec3, parse_scene

__all__ = [
    "MAX_CABLE_LENGTH_M",
    "MAX_CLIP_DISTANCE_M",
    "MILLIMETRES_HINT",
    "BoardPose",
    "Cable",
    "Clip",
    "Generated",
    "Obstacle",
    "Scene",
    "SceneFile",
    "Solid",
    "Vec3",
    "board_to_world",
    "load_scene",
    "parse_scene",
    "parse_scene_file",
    "read_scene_file",
]
