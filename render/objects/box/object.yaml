name: box
mesh: mesh.obj
rgba: [0.95, 0.78, 0.08, 1.0]
material:
  specular: 0.4
  shininess: 0.5
density_kg_m3: 1300.0
mass_kg: 4.875
inertia_kg_m2:
- [0.013203125, 0.0, 0.0]
- [0.0, 0.029453125, 0.0]
- [0.0, 0.0, 0.03453125]
diameter_m: 0.308221
extents_m: [0.25, 0.15, 0.1]
symmetries_continuous: []
symmetries_discrete:
- [1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
- [-1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
- [-1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
graspable:
  power: true
  precision: false
rest_quat_xyzw: [0.0, 0.0, 0.0, 1.0]
collision:
- type: box
  size: [0.125, 0.075, 0.05]
  pos: [0.0, 0.0, 0.0]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
