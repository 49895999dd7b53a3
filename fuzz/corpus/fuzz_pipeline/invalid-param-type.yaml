# expect-error: invalid-param-type.yaml:6:46 nodes.pid.params.kp: expected a number, got 'high'
amflow: 2
plugins: [basic]
clock: { duration: 1.0 }
nodes:
  pid: { type: pid, rate: 100, params: { kp: high }, inputs: { reference: ref.signal, measurement: ref.signal } }
  ref: { type: signal_generator }
