"""MuJoCo geom groups of an assembled world: what each group holds.

Group 0 holds the floor and walls, the only geoms the placement's floor probe hits; group 1 the
static clutter and decoration; group 2 the objects' visual meshes; group 3 the objects' collision
primitives (hidden by default in renders).
"""

FLOOR_GROUP, CLUTTER_GROUP, OBJECT_GROUP, COLLISION_GROUP = 0, 1, 2, 3
