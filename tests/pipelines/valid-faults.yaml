# Faults of every target: a base pipeline's faults (one disabled), a
# variant that switches it on and one that adds a fault of its own.
amflow: 2
plugins: [testkit]
clock: { duration: 3.0, seed: 7 }
nodes:
  src: { type: counter, rate: 100 }
  imu: { type: imu_source, rate: 200 }
  dst: { type: probe, trigger: in, inputs: { in: src.out } }
  imu_probe: { type: imu_probe, trigger: imu, inputs: { imu: imu.imu } }
  relay: { type: relay, trigger: in, on_fault: hold_last, inputs: { in: src.out } }
  relay_sink: { type: sink, trigger: in, inputs: { in: relay.out } }
faults:
  gap: { input: dst.in, kind: drop, window: [1.0, 1.5] }
  spikes: { input: imu_probe.imu, kind: spike, magnitude: 30, rate: 0.05 }
  stall: { node: relay, kind: overrun, duration: 0.05, rate: 0.01, window: [0, 1] }
  crash: { node: relay, kind: throw, window: [2.0, 2.1], enabled: false }
variants:
  crashing:
    faults.crash.enabled: true
  frozen:
    faults.frozen_imu: { output: imu.imu, kind: freeze, window: [0.5, 1.0], restamp: true }
