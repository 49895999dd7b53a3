# A feedback loop broken by a non-feedthrough input is not an algebraic loop.
amflow: 2
name: loop_with_delay
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  delay: { type: delay, rate: 10, inputs: { in: relay.out } }
  relay: { type: relay, rate: 10, inputs: { in: delay.out } }
  dst: { type: sink, rate: 10, inputs: { in: relay.out } }
