# A feedback loop broken by a non-feedthrough input is not an algebraic loop.
amflow: 1
name: loop_with_delay
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  delay: { type: delay, rate: 10 }
  relay: { type: relay, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - delay.out -> relay.in
  - relay.out -> delay.in
  - relay.out -> dst.in
