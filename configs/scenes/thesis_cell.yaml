# The robot cell of the thesis experiment (thesis 4.1), for the simulator.
#
# World = robot base frame of the ABB IRB 120: z up, metres, radians. The robot
# stands at the origin on a workbench whose top is z = 0; its camera works
# about 0.3-0.6 m above the base within ~0.5 m of the base axis and looks out
# at the bench, the furniture and the walls, which are 1.1-1.4 m away, so it
# sees textured surfaces at 0.4-2 m. The robot itself is not rendered.
#
# Format: src/vilc/sim/scene.h. Quads face their local +z (the walls face
# inwards); every surface has its own procedural texture seed, so no two
# surfaces share features.
name: thesis_cell
objects:
  # shop floor 0.75 m below the robot base
  - name: floor
    type: quad
    size: [5, 5]
    world_from_object:
      translation: [0.2, 0, -0.75]
      rotation_vector: [0, 0, 0]
    texture: {procedural: mixed, seed: 101, resolution: [2048, 2048]}
  - name: ceiling
    type: quad
    size: [5, 5]
    world_from_object:
      translation: [0.2, 0, 1.85]
      rotation_vector: [3.141592654, 0, 0]
    shade: 0.8
    texture: {procedural: noise, seed: 102}
  # walls 1.1-1.4 m from the base, facing inwards
  - name: front_wall
    type: quad
    size: [3.2, 2.6]
    world_from_object:
      translation: [1.4, 0, 0.55]
      rotation_vector: [1.209199576, -1.209199576, -1.209199576]
    texture: {procedural: mixed, seed: 111, resolution: [2048, 2048]}
  - name: back_wall
    type: quad
    size: [3.2, 2.6]
    world_from_object:
      translation: [-1.1, 0, 0.55]
      rotation_vector: [1.209199576, 1.209199576, 1.209199576]
    texture: {procedural: mixed, seed: 112, resolution: [2048, 2048]}
  - name: left_wall
    type: quad
    size: [3, 2.6]
    world_from_object:
      translation: [0.15, 1.3, 0.55]
      rotation_vector: [1.570796327, 0, 0]
    texture: {procedural: mixed, seed: 113, resolution: [2048, 2048]}
  - name: right_wall
    type: quad
    size: [3, 2.6]
    world_from_object:
      translation: [0.15, -1.3, 0.55]
      rotation_vector: [0, 2.221441469, 2.221441469]
    texture: {procedural: mixed, seed: 114, resolution: [2048, 2048]}
  # label boards 1 cm in front of the walls
  - name: front_poster
    type: quad
    size: [1.2, 0.8]
    world_from_object:
      translation: [1.39, 0.25, 0.45]
      rotation_vector: [1.209199576, -1.209199576, -1.209199576]
    texture: {procedural: labels, seed: 121, resolution: [1536, 1024]}
  - name: left_poster
    type: quad
    size: [0.9, 0.6]
    world_from_object:
      translation: [0.6, 1.29, 0.35]
      rotation_vector: [1.570796327, 0, 0]
    texture: {procedural: labels, seed: 122, resolution: [1536, 1024]}
  - name: right_poster
    type: quad
    size: [1, 0.7]
    world_from_object:
      translation: [0.3, -1.29, 0.5]
      rotation_vector: [0, 2.221441469, 2.221441469]
    texture: {procedural: labels, seed: 123, resolution: [1536, 1024]}
  # the robot stands on the workbench top (z = 0)
  - name: workbench
    type: box
    size: [1.5, 1.1, 0.04]
    world_from_object:
      translation: [0.35, 0, -0.02]
      rotation_vector: [0, 0, 0]
    texture: {procedural: mixed, seed: 131}
  - name: workbench_cabinet
    type: box
    size: [1.4, 1, 0.71]
    world_from_object:
      translation: [0.35, 0, -0.395]
      rotation_vector: [0, 0, 0]
    shade: 0.85
    texture: {procedural: noise, seed: 132}
  # parts on the bench, 0.4-0.8 m from the camera
  - name: crate_a
    type: box
    size: [0.22, 0.3, 0.18]
    world_from_object:
      translation: [0.78, 0.28, 0.09]
      rotation_vector: [0, 0, 0.25]
    texture: {procedural: labels, seed: 141}
  - name: crate_b
    type: box
    size: [0.3, 0.2, 0.12]
    world_from_object:
      translation: [0.85, -0.2, 0.06]
      rotation_vector: [0, 0, -0.4]
    texture: {procedural: mixed, seed: 142}
  - name: parts_box
    type: box
    size: [0.16, 0.16, 0.24]
    world_from_object:
      translation: [0.62, -0.42, 0.12]
      rotation_vector: [0, 0, 0.6]
    texture: {procedural: labels, seed: 143}
  - name: fixture_plate
    type: box
    size: [0.3, 0.25, 0.015]
    world_from_object:
      translation: [0.55, 0.05, 0.0075]
      rotation_vector: [0, 0, 0.1]
    texture: {procedural: mixed, seed: 144}
  - name: tool_drum
    type: cylinder
    size: [0.09, 0.22]
    world_from_object:
      translation: [-0.2, 0.4, 0.11]
      rotation_vector: [0, 0, 0]
    texture: {procedural: mixed, seed: 145}
  # furniture along the walls
  - name: side_table
    type: box
    size: [0.6, 0.5, 0.7]
    world_from_object:
      translation: [0.95, -0.95, -0.4]
      rotation_vector: [0, 0, 0.05]
    texture: {procedural: mixed, seed: 151}
  - name: side_table_crate
    type: box
    size: [0.35, 0.28, 0.3]
    world_from_object:
      translation: [0.95, -0.95, 0.1]
      rotation_vector: [0, 0, -0.3]
    texture: {procedural: labels, seed: 152}
  - name: shelf
    type: box
    size: [0.4, 1, 1.6]
    world_from_object:
      translation: [1.15, 0.75, 0.05]
      rotation_vector: [0, 0, 0]
    texture: {procedural: labels, seed: 161, resolution: [2048, 2048]}
  - name: cabinet
    type: box
    size: [0.5, 0.45, 1.1]
    world_from_object:
      translation: [-0.7, -1, -0.2]
      rotation_vector: [0, 0, 0.1]
    texture: {procedural: mixed, seed: 171}
  - name: bin
    type: cylinder
    size: [0.25, 0.6]
    world_from_object:
      translation: [-0.7, 0.9, -0.45]
      rotation_vector: [0, 0, 0]
    texture: {procedural: noise, seed: 172}
  - name: pallet_stack
    type: box
    size: [0.8, 0.6, 0.5]
    world_from_object:
      translation: [-0.75, 0.1, -0.5]
      rotation_vector: [0, 0, 0.05]
    texture: {procedural: mixed, seed: 181}
