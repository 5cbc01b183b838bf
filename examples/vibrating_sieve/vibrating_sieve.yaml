# A vibrating sieve: 120 J-17 soybean seeds (Yan-13B model, 7.60 x 6.80 x 5.57 mm) fall onto a
# horizontal galvanized-steel sieve with round 7.0 mm holes, in a frame, above a pan. A seed
# passes a hole only on end (its 6.80 x 5.57 mm cross-section down). The still sieve passes 102
# of them by 0.6 s and then no more: 18 lie flat on it. From 0.6 s the sieve and its frame
# vibrate as a linear screen: 2 mm along x and 2 mm along z in phase (a 2.8 mm stroke at 45 deg)
# at 12 Hz, Gamma = A w^2 / g = 1.16 vertically: the seeds are tossed at each stroke, turn over
# and pass, 119 of the 120 by 1.6 s.
#   build/soydem run examples/vibrating_sieve/vibrating_sieve.yaml --out out/sieve --threads 1
# Outputs: regions.csv (seeds on the sieve and passed, every 10 ms), series.pvd (ParaView),
# snapshot_*.png, summary.json. See examples/README.md;
# tests/verification/test_example_vibrating_sieve.cpp runs a shortened copy.
simulation:
  duration: 1.6             # s: the still sieve has passed what it will by 0.6 s; vibrating from 0.6 s
  gravity: [0, 0, -9.81]
  seed: 1
contact:
  law: hertz
  rolling: cdt
presets: [J-17]             # materials soybean, organic-glass, galvanized-steel and their pairs
templates:
  seed: {material: soybean, model: yan-13, variety: J-17}
walls:
  - name: sieve             # top face z = 0 in its frame, x from 0 to 160 mm, |y| < 40 mm
    type: perforated_plate
    length: 0.16
    width: 0.08
    thickness: 1 mm
    hole_diameter: 7.0 mm
    pitch: 10 mm
    lattice: staggered
    material: galvanized-steel
    pose: {translation: [-0.08, 0, 0.05]}   # centred over the origin, 50 mm above the floor
    motion: {start: 0.6, frequency: 12, amplitude: [2 mm, 0, 2 mm]}
  - name: frame             # the sieve's side walls, open at the top and bottom, moving with it
    type: box
    lo: [-0.08, -0.04, 0.049]
    hi: [0.08, 0.04, 0.09]
    faces: [x-, x+, y-, y+]
    material: galvanized-steel
    motion: {start: 0.6, frequency: 12, amplitude: [2 mm, 0, 2 mm]}
  - name: pan               # what passes lands here
    type: box
    lo: [-0.1, -0.06, 0]
    hi: [0.1, 0.06, 0.04]
    faces: [x-, x+, y-, y+, z-]
    material: galvanized-steel
factories:
  - name: fill
    template: seed
    count: 120
    region: {lo: [-0.072, -0.032, 0.056], hi: [0.072, 0.032, 0.085]}
    method: random
regions:                    # seeds counted by their centre
  - {name: on_sieve, lo: [-0.1, -0.06, 0.045], hi: [0.1, 0.06, 0.2]}
  - {name: passed, lo: [-0.1, -0.06, 0], hi: [0.1, 0.06, 0.045]}
outputs:
  vtk: 0.01                 # series.pvd: a frame every 10 ms
  snapshots: [0, 0.3, 0.6, 1.6]
  snapshot_view: front
  color_by: velocity
  regions: 0.01
