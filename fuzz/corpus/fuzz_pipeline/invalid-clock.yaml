# expect-error: invalid-clock.yaml:4:16 clock.mode: unknown mode 'fast'; valid: sim, realtime
amflow: 2
plugins: [testkit]
clock: { mode: fast, duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
