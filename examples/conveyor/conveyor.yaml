# A conveyor belt: J-17 soybean seeds (Yan-13B model) drop onto a galvanized-steel belt
# inclined 8 deg, whose surface runs uphill at 0.25 m/s (`surface_velocity`: the belt's surface
# moves, its geometry stays put), between two organic-glass side guards. 60 seeds come at 100 a
# second from 0 to 0.6 s; each rides up the 240 mm belt at its speed and falls off the top end
# into the bin, a sink that counts it.
#   build/soydem run examples/conveyor/conveyor.yaml --out out/conveyor --threads 1
# Outputs: regions.csv (seeds on the belt and delivered, every 10 ms), sinks.csv (each seed's
# arrival), series.pvd (ParaView), snapshot_*.png, summary.json. See examples/README.md;
# tests/verification/test_example_conveyor.cpp runs a shortened copy.
simulation:
  duration: 1.8             # s: the last seed comes at 0.59 s and is delivered by about 1.6 s
  gravity: [0, 0, -9.81]
  seed: 1
contact:
  law: hertz
  rolling: cdt
presets: [J-17]             # materials soybean, organic-glass, galvanized-steel and their pairs
templates:
  seed: {material: soybean, model: yan-13, variety: J-17}
walls:
  - name: belt              # x from 0 to 240 mm in its frame, |y| < 30 mm, turned up by 8 deg
    type: rectangle
    center: [0.12, 0, 0]
    u: [1, 0, 0]
    v: [0, 1, 0]
    half_u: 0.12
    half_v: 0.03
    material: galvanized-steel
    surface_velocity: [0.25, 0, 0]   # m/s in the belt's frame: along the belt, uphill
  - name: guards            # the two side walls along the belt, and a back wall at its foot
    type: box
    lo: [0, -0.03, -0.01]
    hi: [0.24, 0.03, 0.04]
    faces: [x-, y-, y+]
    material: organic-glass
factories:
  - name: feed
    template: seed
    count: 60
    rate: 100               # seeds per second, each at a random place in the region
    region: {lo: [0.005, -0.022, 0.012], hi: [0.045, 0.022, 0.03]}
sinks:
  - name: bin               # below the belt's far end (x = 240 mm): removed and counted
    box: {lo: [0.24, -0.1, -0.1], hi: [0.4, 0.1, -0.01]}
regions:
  - {name: on_belt, lo: [-0.02, -0.03, -0.01], hi: [0.24, 0.03, 0.08]}
outputs:
  vtk: 0.01
  snapshots: [0.4, 0.9]
  snapshot_view: front
  color_by: velocity
  regions: 0.01
