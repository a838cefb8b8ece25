name: can
mesh: mesh.obj
rgba: [0.62, 0.64, 0.67, 1.0]
material:
  specular: 0.9
  shininess: 0.8
density_kg_m3: 1100.0
mass_kg: 3.099751
inertia_kg_m2:
- [0.018860116, 0.0, 0.0]
- [0.0, 0.018860116, 0.0]
- [0.0, 0.0, 0.005561834]
diameter_m: 0.273942
extents_m: [0.12, 0.12, 0.25]
symmetries_continuous:
- axis: [0.0, 0.0, 1.0]
  offset: [0.0, 0.0, 0.0]
symmetries_discrete:
- [1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
graspable:
  power: true
  precision: false
rest_quat_xyzw: [0.0, 0.0, 0.0, 1.0]
collision:
- type: cylinder
  size: [0.06, 0.125]
  pos: [0.0, 0.0, 0.0]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
