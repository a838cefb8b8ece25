"""The simulated underwater world: world assembly (MjSpec), object placement, scenery, textures, camera
rendering, water image formation (lights, marine snow, sensor noise), lens."""
