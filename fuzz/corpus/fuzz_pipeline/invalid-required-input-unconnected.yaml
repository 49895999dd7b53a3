# expect-error: invalid-required-input-unconnected.yaml:6:3 nodes.est.inputs.state: required input 'est.state' \(amflow.msgs.BaseState\) is not connected; add 'state: producer.output' under nodes.est.inputs
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  est: { type: state_sink, rate: 10 }
