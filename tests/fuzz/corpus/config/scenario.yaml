belt_speed: 0.3
parts: 2
seed: 4
fast: true
lcm-url: "memq://"
place_rad: [0.1, -1.2, 1.5, 0, 0.7, 0]
