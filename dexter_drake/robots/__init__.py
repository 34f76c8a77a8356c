"""Any robot model in a Drake plant: a URDF or SDFormat file parsed with its packages, its root link
welded to the world, meshes Drake cannot use converted or dropped (`load_robot`); the robots of
example-robot-data by name (`example_robot`, with the ``[robots]`` extra)."""

from dexter_drake.robots.loading import (
    ExampleRobot,
    LoadedRobot,
    RobotModelError,
    example_robot,
    example_robot_data_dir,
    load_robot,
)

__all__ = [
    "ExampleRobot",
    "LoadedRobot",
    "RobotModelError",
    "example_robot",
    "example_robot_data_dir",
    "load_robot",
]
