# expect-error: invalid-param-range.yaml:6:46 nodes.plant.params.mass: value -1.0 is out of range >= 9.9999999999999995e-07 kg
amflow: 2
plugins: [basic]
clock: { duration: 1.0 }
nodes:
  plant: { type: mass_plant, params: { mass: -1 } }
