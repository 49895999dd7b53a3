# A node activated by its input instead of a rate.
amflow: 1
name: trigger
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 20 }
  relay: { type: relay, trigger: in }
  dst: { type: sink, trigger: in }
edges:
  - src.out -> relay.in
  - relay.out -> dst.in
