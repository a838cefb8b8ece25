name: amphora
mesh: mesh.obj
rgba: [0.72, 0.36, 0.22, 1.0]
material:
  specular: 0.05
  shininess: 0.1
density_kg_m3: 1900.0
mass_kg: 5.169975
inertia_kg_m2:
- [0.096069477, 0.0, 0.0]
- [0.0, 0.096069477, 0.0]
- [0.0, 0.0, 0.032950486]
diameter_m: 0.505594
extents_m: [0.219984, 0.219984, 0.5]
symmetries_continuous:
- axis: [0.0, 0.0, 1.0]
  offset: [0.0, 0.0, 0.0]
symmetries_discrete: []
graspable:
  power: true
  precision: true
rest_quat_xyzw: [0.0, 0.7071068, 0.0, 0.7071068]
collision:
- type: cylinder
  size: [0.0348312, 0.025]
  pos: [0.0, 0.0, -0.2023231]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
- type: cylinder
  size: [0.061291, 0.025]
  pos: [0.0, 0.0, -0.1523231]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
- type: cylinder
  size: [0.0863978, 0.025]
  pos: [0.0, 0.0, -0.1023231]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
- type: cylinder
  size: [0.1032551, 0.025]
  pos: [0.0, 0.0, -0.0523231]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
- type: cylinder
  size: [0.1090718, 0.025]
  pos: [0.0, 0.0, -0.0023231]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
- type: cylinder
  size: [0.1053458, 0.025]
  pos: [0.0, 0.0, 0.0476769]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
- type: cylinder
  size: [0.0889352, 0.025]
  pos: [0.0, 0.0, 0.0976769]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
- type: cylinder
  size: [0.0598701, 0.025]
  pos: [0.0, 0.0, 0.1476769]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
- type: cylinder
  size: [0.0417408, 0.025]
  pos: [0.0, 0.0, 0.1976769]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
- type: cylinder
  size: [0.0436904, 0.025]
  pos: [0.0, 0.0, 0.2476769]
  quat_xyzw: [0.0, 0.0, 0.0, 1.0]
