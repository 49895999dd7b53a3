include: [inc.yaml]
vars: { ctrl_rate: 100 }
nodes:
  pid:
    params: { kp: ${kp} }
variants:
  soft: { nodes.pid.params.kd: 4.0, vars.kp: 15 }
#----
# A PID controller makes a damped mass follow a sine: the smallest complete
# amflow pipeline (sources, a controller, a plant, metrics, recording).
#   amflow run pipelines/examples/pid_mass.yaml
#   amflow run pipelines/examples/pid_mass.yaml --set nodes.pid.params.kp=80
amflow: 2
name: pid_mass
description: PID position control of a 1-D mass tracking a 0.5 Hz sine
plugins: [basic]
vars:
  plant_rate: 1000     # Hz: the plant integrates faster than the controller runs
  ctrl_rate: 200       # Hz
clock: { mode: sim, duration: 10.0, seed: 1 }
nodes:
  reference:
    type: signal_generator
    rate: 100
    params: { waveform: sine, amplitude: 0.5, frequency: 0.5 }
  pid:
    type: pid
    inputs: { reference: reference.signal, measurement: plant.position }
    rate: ${ctrl_rate}
    params: { kp: 60.0, ki: 20.0, kd: 12.0, output_limit: 40.0 }
  plant:
    type: mass_plant
    inputs: { force: pid.command }
    rate: ${plant_rate}
    params: { mass: 1.0, damping: 0.5 }
  metrics:
    type: tracking_metrics
    inputs: { reference: reference.signal, measured: plant.position }
    rate: 100
    params: { start_time: 2.0 }
record: [reference.signal, plant.position, pid.command]
vars: { kp: 60 }
#----
#----
soft
nodes.pid.params.ki=3
clock.duration=2
nodes.metrics=null
record=[plant.position]
