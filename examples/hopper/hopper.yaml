# A hopper discharge with your own geometry from an STL file: 300 J-17 soybean seeds (Yan-13B
# model) fall into a pyramidal galvanized-steel hopper (hopper.stl, in millimetres, written by
# make_hopper_stl.py: 40 mm square outlet, walls 30 deg from the vertical, a 100 mm square bin
# on top) and settle on a slide gate under the outlet. At 0.25 s the gate is pulled out and
# the seeds flow into an open box below.
#   build/soydem run examples/hopper/hopper.yaml --out out/hopper --threads 1
# Outputs: regions.csv (seeds in the hopper and in the box every 10 ms), series.pvd (ParaView),
# snapshot_*.png, summary.json. See examples/README.md; tests/verification/test_example_hopper.cpp
# runs a shortened copy.
simulation:
  duration: 0.6             # s: seeds on the gate by 0.15 s, gate open from 0.25 s, empty by ~0.5 s
  gravity: [0, 0, -9.81]
  seed: 1                   # random placement and orientation of the seeds
contact:
  law: hertz
  rolling: cdt
presets: [J-17]             # materials soybean, organic-glass, galvanized-steel and their pairs
templates:
  seed: {material: soybean, model: yan-13, variety: J-17}
walls:
  - name: hopper
    type: stl
    file: hopper.stl        # relative to this file; ASCII or binary STL
    unit: mm                # the file's coordinates are millimetres (m, cm or mm)
    translate: [0, 0, 0.08] # metres, applied after unit and rotation: the outlet 80 mm above the floor
    # rotate_axis: [0, 0, 1]  # optional rotation of the mesh about the origin, before translate
    # rotate_deg: 45
    material: galvanized-steel
  - name: gate              # slide gate 1 mm under the outlet; pulled out along +x from 0.25 s
    type: rectangle
    center: [0, 0, 0.079]
    u: [1, 0, 0]
    v: [0, 1, 0]
    half_u: 0.03
    half_v: 0.03
    material: galvanized-steel
    motion: {start: 0.25, velocity: [0.5, 0, 0], distance: 70 mm}
  - name: box               # receiving box, open at the top
    type: box
    lo: [-0.12, -0.12, 0]
    hi: [0.12, 0.12, 0.08]
    faces: [x-, x+, y-, y+, z-]
    material: galvanized-steel
factories:
  - name: fill
    template: seed
    count: 300
    # A box inside the hopper's vertical bin section (|x|, |y| < 50 mm, z 132 to 192 mm). The
    # placement keeps seeds clear of the walls but does not know which side of a wall is
    # inside: the region must lie inside the hopper (soydem run warns when a wall cuts it).
    region: {lo: [-0.05, -0.05, 0.133], hi: [0.05, 0.05, 0.175]}
    method: random
regions:                    # seeds counted by their centre
  - {name: hopper, lo: [-0.05, -0.05, 0.08], hi: [0.05, 0.05, 0.2]}
  - {name: box, lo: [-0.12, -0.12, 0], hi: [0.12, 0.12, 0.08]}
outputs:
  vtk: 0.01                 # series.pvd: a frame every 10 ms
  snapshots: [0, 0.25, 0.4, 0.6]
  snapshot_view: front
  color_by: velocity
  regions: 0.01             # a row of regions.csv every 10 ms
