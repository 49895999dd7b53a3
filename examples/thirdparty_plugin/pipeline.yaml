# Smooths a noisy sine with the third-party moving_average node and measures
# how far the result is from the clean sine.
amflow: 2
name: thirdparty_example
plugins: [basic, moving_average]
clock: { mode: sim, duration: 5.0, seed: 3 }
nodes:
  clean: { type: signal_generator, rate: 100, params: { frequency: 0.2 } }
  noisy: { type: signal_generator, rate: 100, params: { frequency: 0.2, noise_std: 0.2 } }
  smooth:
    type: moving_average
    trigger: in
    inputs: { in: noisy.signal }
    params: { window: 20 }
  raw_error:
    type: tracking_metrics
    rate: 100
    inputs: { reference: clean.signal, measured: noisy.signal }
    params: { prefix: "raw_", start_time: 1.0 }
  smooth_error:
    type: tracking_metrics
    rate: 100
    inputs: { reference: clean.signal, measured: smooth.out }
    params: { prefix: "smooth_", start_time: 1.0 }
