"""The simulated underwater world: world assembly (MjSpec), camera rendering, water image formation, lens."""
