# expect-error: invalid-on-fault.yaml:6:45 nodes.src.on_fault: unknown policy 'ignore'; valid: stop, hold_last, disable
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10, on_fault: ignore }
