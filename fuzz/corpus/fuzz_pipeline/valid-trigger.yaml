# A node activated by its input instead of a rate.
amflow: 2
name: trigger
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 20 }
  relay: { type: relay, trigger: in, inputs: { in: src.out } }
  dst: { type: sink, trigger: in, inputs: { in: relay.out } }
