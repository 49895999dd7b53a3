# expect-error: invalid-required-input-unconnected.yaml:6:3 required input 'est.state' \(amflow.msgs.BaseState\) is not connected
amflow: 1
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  est: { type: state_sink, rate: 10 }
