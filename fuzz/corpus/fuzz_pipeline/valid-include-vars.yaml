# Includes a base file, overrides one of its nodes and uses variables.
amflow: 2
name: include_vars
include: [common/base.yaml]
vars: { fast: 50, start_at: 7 }
nodes:
  src: { type: counter, rate: ${fast}, params: { start: ${start_at} } }
  label: { type: signal_generator, rate: 5, params: { waveform: "${shape}" } }
#----
#----
# Included by valid-include-vars.yaml: the including file wins.
amflow: 2
plugins: [testkit, basic]
vars: { shape: step }
clock: { mode: sim, duration: 0.5, seed: 3 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 100, inputs: { in: src.out } }
