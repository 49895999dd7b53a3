# expect-error: invalid-unknown-param.yaml:6:51 nodes.pid.params.kpp: unknown parameter 'kpp' for node type 'pid'; did you mean 'kp'\?; valid: kp, ki, kd, output_limit
amflow: 2
plugins: [basic]
clock: { duration: 1.0 }
nodes:
  pid: { type: pid, rate: 100, params: { kp: 1.0, kpp: 2.0 }, inputs: { reference: ref.signal, measurement: ref.signal } }
  ref: { type: signal_generator }
