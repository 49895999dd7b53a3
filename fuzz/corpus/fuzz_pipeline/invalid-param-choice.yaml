# expect-error: invalid-param-choice.yaml:6:54 nodes.ref.params.waveform: 'sinus' is not a valid choice; did you mean 'sine'\?; valid: sine, square, step, constant
amflow: 2
plugins: [basic]
clock: { duration: 1.0 }
nodes:
  ref: { type: signal_generator, params: { waveform: sinus } }
